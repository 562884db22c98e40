// SPDX-License-Identifier: MIT
#pragma once
// Effective pair properties, one place for all laws (LIGGGHTS 3.8 src/normal_model_hertz.h and
// src/global_properties.cpp; Hertz/Mindlin theory, Johnson 1985 "Contact Mechanics" ch. 4 and 7).
//   E* = 1 / ((1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b)
//   G* = 1 / (2 (2 - nu_a)(1 + nu_a)/E_a + 2 (2 - nu_b)(1 + nu_b)/E_b)
//   beta(e) = ln e / sqrt(ln^2 e + pi^2)         (beta = 0 for e = 1)
#include <granule/core/materials.hpp>
#include <granule/core/types.hpp>

#include <cmath>

namespace granule {

inline double effective_young(const Material& a, const Material& b) {
  return 1.0 / ((1.0 - a.poisson * a.poisson) / a.young + (1.0 - b.poisson * b.poisson) / b.young);
}

inline double effective_shear(const Material& a, const Material& b) {
  return 1.0 / (2.0 * (2.0 - a.poisson) * (1.0 + a.poisson) / a.young +
                2.0 * (2.0 - b.poisson) * (1.0 + b.poisson) / b.young);
}

/// Damping parameter of the restitution coefficient e (Tsuji et al. 1992, as LIGGGHTS).
inline double restitution_beta(double e) {
  const double l = std::log(e);
  return l / std::sqrt(l * l + pi * pi);
}

inline double effective_radius(double ri, double rj) { return ri * rj / (ri + rj); }
inline double effective_mass(double mi, double mj) { return mi * mj / (mi + mj); }

}  // namespace granule
