// SPDX-License-Identifier: MIT
#pragma once
// Hooke: linear spring-dashpot normal law, exactly as LIGGGHTS 3.8 `model hooke`
// (src/normal_model_hooke.h), whose stiffness comes from a characteristic impact velocity V so
// that the linear spring gives the Hertzian maximum overlap at V:
//   kn = 16/15 sqrt(R*) E* (15 m* V^2 / (16 sqrt(R*) E*))^(1/5)
//   gamma_n = sqrt(4 m* kn / (1 + (pi / ln e)^2))        (0 for e = 1)
//   F_n = kn dn - gamma_n v_n
// Tangential law inputs as LIGGGHTS: kt = kn, gamma_t = gamma_n (0 with tangential_damping off).
// For a linear spring-dashpot the restitution is exactly e = exp(-pi zeta / sqrt(1 - zeta^2))
// with zeta = gamma_n / (2 sqrt(m* kn)), which the formula above inverts.
// Evaluated as kn = c (R*^2 m*)^(1/5) with the material pair's c = 16/15 E*^(4/5) (15 V^2/16)^(1/5)
// (the same powers collected: R*^(1/2 - 1/10) m*^(1/5)): one fifth root per contact and no
// square root or reciprocal; it differs from LIGGGHTS' order of operations by round-off.
#include <granule/core/contact_geometry.hpp>
#include <granule/core/math.hpp>
#include <granule/core/mixing.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/materials.hpp>

#include <cmath>
#include <string_view>

namespace granule {

struct Hooke {
  static constexpr std::string_view name = "hooke";
  double characteristic_velocity = 1.0;  ///< V [m/s] (LIGGGHTS characteristicVelocity)
  bool limit_force = false;              ///< clip F_n at zero
  bool tangential_damping = true;

  struct Params {
    double young_eff;  ///< E* [Pa]
    double damp;       ///< 1 / (1 + (pi/ln e)^2) [-]; 0 for e = 1
    double stiffness;  ///< c = 16/15 E*^(4/5) (15 V^2 / 16)^(1/5): kn = c (R*^2 m*)^(1/5)
  };
  Params make_params(const MaterialPair& mp) const {
    const double l = std::log(mp.pair.restitution);
    const double damp = l == 0.0 ? 0.0 : 1.0 / (1.0 + (pi / l) * (pi / l));
    const double e = effective_young(mp.a, mp.b), v2 = characteristic_velocity * characteristic_velocity;
    return {e, damp, 16.0 / 15.0 * std::pow(e, 0.8) * std::pow(15.0 / 16.0 * v2, 0.2)};
  }

  /// One body for every number type T (core/math.hpp).
  template <class T>
  NormalForce<T> force(const ContactGeometry<T>& g, const Params& p) const {
    // x^(1/5) as exp(log(x) / 5) (x > 0): a few ulps, without pow's special cases (about twice
    // as fast batched)
    const T kn = p.stiffness * exp(0.2 * log(g.r_eff * g.r_eff * g.m_eff));
    const T gamma_n = sqrt_nonneg(4.0 * g.m_eff * kn * p.damp);
    const T elastic = kn * g.overlap;
    T total = elastic - gamma_n * g.normal_velocity;
    if (limit_force) total = select(total < T(0.0), T(0.0), total);
    return {total, elastic, kn, kn, gamma_n, tangential_damping ? gamma_n : T(0.0)};
  }
};

}  // namespace granule
