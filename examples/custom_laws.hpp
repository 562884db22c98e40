// SPDX-License-Identifier: MIT
#pragma once
// User-defined laws, written outside the library's include/ as an application would, and
// plugged into the library's Contact<> (used by custom_contact.cpp and the library's
// extension tests):
//  - CohesiveHooke, a normal law: a linear spring-dashpot (damping from the restitution
//    coefficient, exact for a linear oscillator) plus a constant pull-off force
//    F_c = 3/2 pi w R*, the JKR pull-off force (Johnson, Kendall, Roberts 1971, Proc. R. Soc. A
//    324:301) of surface energy w, which acts from a separation s_c on (a crude neck or
//    liquid bridge: F_c while the gap is below s_c, before and after touch). w and s_c are
//    per material pair, set as named pair properties:
//      sim.set_pair(a, b, PairProperties{.restitution = 0.3}.set("surface_energy", 5.0)
//                                                              .set("cohesion_gap", 2e-5));
//    The law declares range(params) = s_c, so the library finds contacts up to that gap (the
//    overlap is then negative) in the narrow phase, the near lists, the neighbour search and
//    the wall tests.
//  - SpringRolling, a rolling law with a history of its own: a rolling spring-slider in the
//    spirit of Iwashita & Oda 1998 (J. Eng. Mech. 124:285): M += k_r w_t dt with
//    k_r = kn R*^2 (kn the normal law's stiffness, 0 apart), capped at mu_r R* |F_n|.
// Both are written once as templates on the number type T, in the vocabulary of
// granule/core/math.hpp, so the library runs the same bodies for one contact (T = double) and
// for a batch of contacts (T = simd::Batch, simd::Pack<2>): the model runs batched.
#include <granule/granule.hpp>

#include <cmath>
#include <string_view>

namespace user {

struct CohesiveHooke {
  static constexpr std::string_view name = "cohesive_hooke";
  static constexpr bool is_cohesive = true;  // read by granule::law_traits
  double stiffness = 2.0e4;                  // kn [N/m]

  struct Params {
    double zeta;      // damping ratio from e [-]
    double pull_off;  // F_c / R* = 3/2 pi w [N/m]
    double gap;       // s_c [m]
  };
  Params make_params(const granule::MaterialPair& mp) const {
    const double l = std::log(mp.pair.restitution);
    const double w = mp.pair.get_or("surface_energy", 0.0), gap = mp.pair.get_or("cohesion_gap", 0.0);
    if (!(w >= 0.0 && gap >= 0.0))
      throw granule::InputError("surface_energy / cohesion_gap", granule::detail::to_text(w) + " / " +
                                granule::detail::to_text(gap), "must be >= 0");
    return {-l / std::sqrt(l * l + granule::pi * granule::pi), 1.5 * granule::pi * w, gap};
  }
  /// The largest gap at which the law acts [m] (granule::RangedLaw).
  double range(const Params& p) const { return p.gap; }

  template <class T>
  granule::NormalForce<T> force(const granule::ContactGeometry<T>& g, const Params& p) const {
    // the library's vocabulary by using-declarations: a using-directive would make
    // granule::sqrt(double) ambiguous with the C library's ::sqrt
    using granule::select, granule::sqrt_nonneg;
    const auto touching = g.overlap > T(0.0);
    const T k = select(touching, T(stiffness), T(0.0));  // no spring, damping or friction apart
    const T gamma = 2.0 * p.zeta * sqrt_nonneg(k * g.m_eff);
    const T elastic = k * g.overlap - p.pull_off * g.r_eff;
    return {.total = elastic - gamma * g.normal_velocity, .elastic = elastic, .kn = k, .kt = k, .gamma_n = gamma,
            .gamma_t = gamma};
  }
};
static_assert(granule::NormalLaw<CohesiveHooke>, "CohesiveHooke must model granule::NormalLaw");
static_assert(granule::RangedLaw<CohesiveHooke>);
static_assert(granule::law_traits<CohesiveHooke>::is_cohesive);

// Per contact, with w_t = w_rel - (w_rel.n) n the rolling part of the relative angular velocity:
//   M += kn R*^2 w_t dt      (not in the set-up force pass: ContactGeometry::update_history)
//   if |M| > mu_r R* |F_n|:  M *= mu_r R* |F_n| / |M|     (the slider)
//   torque on i = -M, on j = +M (Contact applies the sign for j).
// Apart (a ranged normal law's kn = 0) the spring is released: M = 0. The state M is a
// template on T (State<T>) of Vec3T<T>: stored as State<double>, held for a batch of contacts
// as State<simd::Batch>. The cap is tested on squares and applied by one rsqrt, with select()
// in place of an `if` on T values.
struct SpringRolling {
  static constexpr std::string_view name = "spring_rolling";

  struct Params {
    double rolling;  // mu_r [-]
  };
  template <class T>
  struct State {
    granule::Vec3T<T> torque = granule::Vec3T<T>::Zero();  // spring torque M [N m]
  };
  using History = State<double>;
  Params make_params(const granule::MaterialPair& mp) const { return {mp.pair.rolling}; }

  template <class T>
  granule::Vec3T<T> torque(const granule::ContactGeometry<T>& g, const Params& p, const granule::NormalForce<T>& fn,
                           State<T>& h) const {
    using granule::abs, granule::rsqrt, granule::select;
    const granule::Vec3T<T>& w = g.relative_angular_velocity;
    granule::Vec3T<T>& m = h.torque;
    if (g.update_history) m += (fn.kn * g.dt * g.r_eff * g.r_eff) * (w - w.dot(g.normal) * g.normal);
    const T mag2 = m.squaredNorm();
    const T cap = p.rolling * g.r_eff * abs(fn.total);
    const auto over = mag2 > cap * cap;  // then mag2 > 0
    const T keep = select(fn.kn > T(0.0), T(1.0), T(0.0));
    m *= keep * select(over, cap * rsqrt(select(over, mag2, T(1.0))), T(1.0));
    return -m;
  }
};
static_assert(granule::RollingLaw<SpringRolling>);

using CohesiveModel = granule::Contact<CohesiveHooke, granule::Mindlin, SpringRolling>;
// runs batched: a compile-time requirement, with the library's sentence if a law breaks it
static_assert(granule::check_batched_model<CohesiveModel>());
static_assert(granule::InterleavedContactModel<CohesiveModel>);
static_assert(granule::RangedContactModel<CohesiveModel>);

}  // namespace user
