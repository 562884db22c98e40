// SPDX-License-Identifier: MIT
// Effective properties and the restitution damping parameter (core/mixing.hpp).
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cmath>

using namespace granule;

TEST_CASE("effective Young and shear moduli follow the Hertz/Mindlin mixing rules") {
  // Johnson (1985) eq. 4.22: 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2; for identical materials
  // E* = E / (2 (1 - nu^2)). G* (LIGGGHTS global_properties): 1/G* = 2(2-nu1)(1+nu1)/E1 + ...,
  // for identical materials G* = E / (4 (2 - nu)(1 + nu)).
  const Material steel{208e9, 0.267, 7980};
  CHECK(effective_young(steel, steel) == doctest::Approx(208e9 / (2 * (1 - 0.267 * 0.267))).epsilon(1e-14));
  CHECK(effective_shear(steel, steel) == doctest::Approx(208e9 / (4 * (2 - 0.267) * (1 + 0.267))).epsilon(1e-14));
  const Material glass{63e9, 0.2, 2500};
  const double e_mix = 1.0 / ((1 - 0.267 * 0.267) / 208e9 + (1 - 0.04) / 63e9);
  CHECK(effective_young(steel, glass) == doctest::Approx(e_mix).epsilon(1e-14));
  CHECK(effective_young(glass, steel) == effective_young(steel, glass));
}

TEST_CASE("beta(e) = ln e / sqrt(ln^2 e + pi^2)") {
  CHECK(restitution_beta(1.0) == 0.0);
  const double l = std::log(0.3);
  CHECK(restitution_beta(0.3) == doctest::Approx(l / std::sqrt(l * l + pi * pi)).epsilon(1e-15));
  CHECK(restitution_beta(0.3) < 0.0);
  CHECK(effective_radius(1.0, 1.0) == 0.5);
  CHECK(effective_mass(2.0, 2.0) == 1.0);
}
