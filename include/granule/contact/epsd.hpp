// SPDX-License-Identifier: MIT
#pragma once
// Epsd: elastic-plastic spring rolling resistance with history, exactly as LIGGGHTS 3.8
// `rolling_friction epsd2` (src/rolling_model_epsd2.h; Iwashita & Oda 1998 J. Eng. Mech.
// 124:285, doi:10.1061/(ASCE)0733-9399(1998)124:3(285); Ai, Chen, Rotter, Ooi 2011 Powder
// Technol. 206:269, doi:10.1016/j.powtec.2010.09.030, "model C" without its dashpot).
// Per contact, with w_t = w_rel - (w_rel.n) n the rolling (non-torsional) relative angular
// velocity (against a wall the spin scaled by (r - dn/2)/(r - dn), LIGGGHTS' sidata.wr:
// ContactGeometry), kt the tangential stiffness from the normal law and R* = g.r_eff (R* for
// a pair, the particle radius r_i against a wall, as LIGGGHTS):
//   kr = kt R*^2                                  rolling stiffness [N m/rad]
//   M  = M_old + kr w_t dt                        incremental spring torque
//   if |M| > mu_r R* |F_n|:  M *= mu_r R* |F_n| / |M|   (F_n the total, damped normal force)
//   M_old = M;   torque on i = -M, on j = +M
// No viscous part (epsd2). At rest (w_t = 0) the torque stays at the stored spring value and
// does not flip sign, so a resting sphere stays at rest instead of rocking as under CDT; while
// rolling at the cap it equals CDT's torque magnitude mu_r R* |F_n| (CDT uses kn dn: the same
// to O(damping) for a resting or rolling contact).
// The stored torque is not projected into the new tangent plane when the normal turns (as in
// LIGGGHTS). History: M_old, the spring torque [N m]; it starts at zero with each new contact.
// In the set-up force pass the increment is applied and not stored (LIGGGHTS epsd2 with
// shearupdate = 0; the pass discards what the laws write to their state).
// With a ranged normal law (one that acts apart: Jkr, a cohesive user law) the spring is
// released (M = 0) while the normal law's kt is 0, i.e. while the spheres are apart and not in
// contact; LIGGGHTS' laws act only in contact, so this never changes a LIGGGHTS-identical run.
#include <granule/core/contact_geometry.hpp>
#include <granule/core/math.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/materials.hpp>

#include <cmath>
#include <string_view>

namespace granule {

struct Epsd {
  static constexpr std::string_view name = "epsd";

  struct Params {
    double rolling;  ///< mu_r [-]
  };
  /// Per-contact state, a template on the number type (the batched kernel runs State<Batch>).
  template <class T>
  struct State {
    Vec3T<T> torque = Vec3T<T>::Zero();  ///< spring torque M [N m]
  };
  using History = State<double>;
  Params make_params(const MaterialPair& mp) const { return {mp.pair.rolling}; }

  /// One body for every number type T (core/math.hpp); the cap test on squares and the
  /// rescaling by one rsqrt.
  template <class T>
  Vec3T<T> torque(const ContactGeometry<T>& g, const Params& p, const NormalForce<T>& fn,
                  State<T>& h) const {
    const Vec3T<T>& w = g.relative_angular_velocity;
    const Vec3T<T> w_t = w - w.dot(g.normal) * g.normal;
    const T kr = fn.kt * g.r_eff * g.r_eff;
    Vec3T<T>& m = h.torque;
    m += (kr * g.dt) * w_t;
    const T mag2 = m.squaredNorm();
    const T cap = p.rolling * g.r_eff * abs(fn.total);
    const auto over = mag2 > cap * cap;  // then mag2 > 0
    // released while a ranged normal law reports no contact (kt = 0: apart, not bonded)
    m *= select(fn.kt > T(0.0), select(over, cap * rsqrt(select(over, mag2, T(1.0))), T(1.0)), T(0.0));
    return -m;
  }
};

}  // namespace granule
