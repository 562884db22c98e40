// SPDX-License-Identifier: MIT
#pragma once
// Cdt: constant directional torque rolling resistance, exactly as LIGGGHTS 3.8
// `rolling_friction cdt` (src/rolling_model_cdt.h; Zhou et al. 1999 Physica A 269:536,
// doi:10.1016/S0378-4371(99)00183-1; Ai et al. 2011 Powder Technol. 206:269 "model A"):
//   tau_i = -mu_r R_r (kn dn) w_rel/|w_rel|, then its normal (torsion) component removed;
//   tau_j = -tau_i.
// kn dn is the elastic part of the normal force (not the damped total); w_rel = w_i - w_j;
// R_r = R* for a pair and the particle radius r against a wall (LIGGGHTS sets reff = radi for
// a wall; ContactGeometry::rolling_radius). tau = 0 when w_rel = 0. No history.
// A heap under CDT never comes exactly to rest (the torque does not vanish at w_rel -> 0);
// EPSD-type laws with a History fit the same RollingLaw interface.
#include <granule/core/contact_geometry.hpp>
#include <granule/core/math.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/materials.hpp>

#include <cmath>
#include <string_view>

namespace granule {

struct Cdt {
  static constexpr std::string_view name = "cdt";
  bool torsion_torque = false;  ///< keep the normal component (LIGGGHTS torsionTorque on)

  struct Params {
    double rolling;  ///< mu_r [-]
  };
  Params make_params(const MaterialPair& mp) const { return {mp.pair.rolling}; }

  /// One body for every number type T (core/math.hpp): scale = mu_r kn dn R_r / |w_rel|
  /// with 1/|w_rel| as one rsqrt of |w_rel|^2.
  template <class T>
  Vec3T<T> torque(const ContactGeometry<T>& g, const Params& p, const NormalForce<T>& fn,
                  NoHistory&) const {
    const Vec3T<T>& w = g.relative_angular_velocity;
    const T w2 = w.squaredNorm();
    const auto spinning = w2 > T(0.0);
    const T inv = rsqrt(select(spinning, w2, T(1.0)));
    const T scale = select(spinning, p.rolling * fn.elastic * g.rolling_radius * inv, T(0.0));
    Vec3T<T> tau = scale * w;
    if (!torsion_torque) tau -= tau.dot(g.normal) * g.normal;
    return -tau;
  }
};

}  // namespace granule
