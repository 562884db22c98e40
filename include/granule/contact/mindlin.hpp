// SPDX-License-Identifier: MIT
#pragma once
// Mindlin: incremental tangential spring with Coulomb limit, exactly as LIGGGHTS 3.8
// `tangential history` (src/tangential_model_history.h). Per contact, with v_t the relative
// tangential velocity at the contact point (rolling included) and kt, gamma_t from the normal law:
//   s += v_t dt;  s -= (s.n) n            (projected into the current tangent plane; neither in
//                                          the set-up force pass, where LIGGGHTS' shearupdate = 0)
//   F_s = -kt s
//   if |F_s| > mu_s |F_n|  (F_n the total damped normal force):
//        F_t = F_s mu_s |F_n| / |F_s|,  s = -F_t / kt      (sliding, no damping)
//   else F_t = F_s - gamma_t v_t
// The order (increment, then projection, then the test on the spring force alone, damping only
// when sticking) decides oblique-impact rebounds: it is kept exactly. The torque F_t produces on
// each body uses the lever arm r - dn/2 (see Contact).
// History: s, the elastic tangential displacement [m], in the frame of the pair (i, j).
#include <granule/core/contact_geometry.hpp>
#include <granule/core/math.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/materials.hpp>

#include <cmath>
#include <string_view>

namespace granule {

struct Mindlin {
  static constexpr std::string_view name = "mindlin";

  struct Params {
    double sliding;  ///< mu_s [-]
  };
  /// Per-contact state, a template on the number type (the batched kernel runs State<Batch>).
  template <class T>
  struct State {
    Vec3T<T> displacement = Vec3T<T>::Zero();  ///< s [m]
  };
  using History = State<double>;
  Params make_params(const MaterialPair& mp) const { return {mp.pair.sliding}; }

  /// One body for every number type T (core/math.hpp). |F_shear| > F_friction is compared
  /// as squares, and F_friction / |F_shear| is one rsqrt of (kt |s|)^2: one dependent root and
  /// division fewer than sqrt, then divide.
  template <class T>
  TangentialForce<T> force(const ContactGeometry<T>& g, const Params& p, const NormalForce<T>& fn,
                           State<T>& h) const {
    Vec3T<T>& s = h.displacement;
    if (g.update_history) {  // not in the set-up pass (LIGGGHTS shearupdate = 0)
      s += g.tangential_velocity * g.dt;
      s -= s.dot(g.normal) * g.normal;
    }
    const T f_shear2 = (fn.kt * fn.kt) * s.squaredNorm();
    const T f_friction = p.sliding * abs(fn.total);
    const Vec3T<T> spring = -fn.kt * s;
    // Branch-free in T: sliding scales spring and history by the same ratio, sticking adds damping.
    const auto sliding = f_shear2 > f_friction * f_friction;  // then f_shear2 > 0
    // (kt = 0: a ranged normal law reports the spheres apart and not in contact: the spring is
    // released, so no displacement gathered while apart acts at the next touch)
    const T ratio = select(fn.kt > T(0.0),
                           select(sliding, f_friction * rsqrt(select(sliding, f_shear2, T(1.0))), T(1.0)), T(0.0));
    const T damping = select(sliding, T(0.0), fn.gamma_t);
    s *= ratio;  // sliding: s = -F_t / kt
    return {ratio * spring - damping * g.tangential_velocity};
  }
};

}  // namespace granule
