// SPDX-License-Identifier: MIT
#pragma once
// Contact<Normal, Tangential, Rolling, Cohesion>: a contact model composed by value of up to four
// laws (LIGGGHTS' `model ... tangential ... rolling_friction ... cohesion ...`). evaluate() runs
// them in a fixed order, passing values explicitly:
//   1. fn = normal.force(g, p.n[, h.n])
//   2. fc = cohesion.force(g, p.c)          (not with NoCohesion, the default)
//   3. ft = tangential.force(g, p.t, fn', h.t)
//   4. tr = rolling.torque(g, p.r, fn', h.r)
//      fn' = fn, or with fn'.total = fn.total + fc when the cohesion law's tangential_reduce is
//      set (LIGGGHTS src/contact_models.h runs cohesion after the normal model and before the
//      tangential one; its `tangential_reduce on` adds the cohesive force to the F_n they read)
//   5. force on i = (fn.total + fc) n + ft;  torque_i = -arm_i n x ft + tr;  torque_j = -arm_j n x ft - tr
// (the contact point lies at -arm_i n from i's centre and at +arm_j n from j's; j receives -force).
// evaluate() is a template on the number type: the scalar reference (double) and the batched
// kernel (simd::Batch, simd::Pack<N>) run this one composition.
#include <granule/core/contact_geometry.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/concepts.hpp>
#include <granule/core/materials.hpp>
#include <granule/contact/no_cohesion.hpp>

#include <algorithm>
#include <string>
#include <type_traits>

namespace granule {

struct NoFriction;
struct NoRolling;
struct NoCohesion;

namespace detail {
/// Stand-in member for a slot whose law keeps no history. Each slot gets its own empty type, so
/// [[no_unique_address]] can fold all of them into the storage of the one that has state
/// (three NoHistory members of one type would need three distinct addresses).
template <int Slot>
struct UnusedSlot {};
template <int Slot, class H>
using slot_t = std::conditional_t<std::is_empty_v<H>, UnusedSlot<Slot>, H>;
template <class S, class W>
concept writes_itself = requires(const S& s, W& w) { s.write_state(w); };
template <class S, class R>
concept reads_itself = requires(S& s, R& r) { s.read_state(r); };
template <class W, class S>
void write_slot(W& w, const S& s) {
  if constexpr (writes_itself<S, W>) s.write_state(w);
  else if constexpr (!std::is_empty_v<S>) w.put(s);
}
template <class R, class S>
void read_slot(R& r, S& s) {
  if constexpr (reads_itself<S, R>) s.read_state(r);
  else if constexpr (!std::is_empty_v<S>) r.get(s);
}
/// The law's history: the stored one, or a scratch object for a slot without state.
template <class H, class S>
H& slot_ref(S& stored, H& scratch) {
  if constexpr (std::is_same_v<S, H>)
    return stored;
  else
    return scratch;
}
}  // namespace detail

template <class Normal, class Tangential = NoFriction, class Rolling = NoRolling, class Cohesion = NoCohesion>
struct Contact {
  static_assert(check_normal_law<Normal>() && check_tangential_law<Tangential>() &&
                check_rolling_law<Rolling>() && check_cohesion_law<Cohesion>());
  static constexpr bool has_cohesion = !std::is_same_v<Cohesion, NoCohesion>;
  /// Any of the laws cohesive (law_traits<L>::is_cohesive): the model can hold spheres together.
  static constexpr bool is_cohesive = has_cohesion || law_traits<Normal>::is_cohesive ||
                                      law_traits<Tangential>::is_cohesive || law_traits<Rolling>::is_cohesive;

  Normal normal{};
  Tangential tangential{};
  Rolling rolling{};
  [[no_unique_address]] Cohesion cohesion{};

  struct Params {
    typename Normal::Params n;
    typename Tangential::Params t;
    typename Rolling::Params r;
    [[no_unique_address]] typename Cohesion::Params c{};
  };
  /// Per-contact state for number type B: the laws' states (slots of stateless laws take no
  /// space). History = State<double> is what the contact stores keep.
  template <class B>
  struct State {
    [[no_unique_address]] detail::slot_t<0, state_t<Normal, B>> n{};
    [[no_unique_address]] detail::slot_t<1, state_t<Tangential, B>> t{};
    [[no_unique_address]] detail::slot_t<2, state_t<Rolling, B>> r{};

    /// Checkpoints of a composition with a law whose history serialises itself (heap data:
    /// write_state / read_state): that slot through its own functions, the others by their bytes.
    template <class W>
      requires(detail::writes_itself<decltype(n), W> || detail::writes_itself<decltype(t), W> ||
               detail::writes_itself<decltype(r), W>)
    void write_state(W& w) const {
      detail::write_slot(w, n), detail::write_slot(w, t), detail::write_slot(w, r);
    }
    template <class R>
      requires(detail::reads_itself<decltype(n), R> || detail::reads_itself<decltype(t), R> ||
               detail::reads_itself<decltype(r), R>)
    void read_state(R& rd) {
      detail::read_slot(rd, n), detail::read_slot(rd, t), detail::read_slot(rd, r);
    }
  };
  using History = State<double>;

  /// The three laws accept number type B (each a template on T with a State<T> if it keeps
  /// state): then the whole composition runs with B (simd::Batch: the batched kernel).
  template <class B>
  static constexpr bool laws_for = NormalLawFor<Normal, B> && TangentialLawFor<Tangential, B> &&
                                   RollingLawFor<Rolling, B> && CohesionLawFor<Cohesion, B>;

  Params make_params(const MaterialPair& mp) const {
    return {normal.make_params(mp), tangential.make_params(mp), rolling.make_params(mp), cohesion.make_params(mp)};
  }

  static constexpr bool ranged =
      RangedLaw<Normal> || RangedLaw<Tangential> || RangedLaw<Rolling> || RangedLaw<Cohesion>;
  /// The largest gap at which the laws act for spheres of radius <= max_radius [m] (their
  /// range(); RangedLaw), when any law has one.
  double range(const Params& p, double max_radius) const
    requires ranged
  {
    double r = 0.0;
    if constexpr (RangedLaw<Normal>) r = std::max(r, range_of(normal, p.n, max_radius));
    if constexpr (RangedLaw<Tangential>) r = std::max(r, range_of(tangential, p.t, max_radius));
    if constexpr (RangedLaw<Rolling>) r = std::max(r, range_of(rolling, p.r, max_radius));
    if constexpr (RangedLaw<Cohesion>) r = std::max(r, range_of(cohesion, p.c, max_radius));
    return r;
  }

  static std::string name() {
    std::string s = std::string(Normal::name) + "+" + std::string(Tangential::name) + "+" + std::string(Rolling::name);
    if constexpr (has_cohesion) s += "+" + std::string(Cohesion::name);
    return s;
  }

  /// The composition, once for every number type B (double: one contact; simd::Batch or
  /// simd::Pack<N>: a batch of contacts).
  template <class B>
    requires laws_for<B>
  ContactResult<B> evaluate(const ContactGeometry<B>& g, const Params& p, State<B>& h) const {
    state_t<Normal, B> sn{};
    state_t<Tangential, B> st{};
    state_t<Rolling, B> sr{};
    NormalForce<B> fn;
    if constexpr (has_history_v<Normal>)
      fn = normal.force(g, p.n, detail::slot_ref(h.n, sn));
    else
      fn = normal.force(g, p.n);
    B f_normal = fn.total;
    if constexpr (has_cohesion) {
      const B fc = cohesion.force(g, p.c);
      f_normal = f_normal + fc;
      if constexpr (requires { cohesion.tangential_reduce; })
        if (cohesion.tangential_reduce) fn.total = f_normal;
    }
    const TangentialForce<B> ft = tangential.force(g, p.t, fn, detail::slot_ref(h.t, st));
    const Vec3T<B> tr = rolling.torque(g, p.r, fn, detail::slot_ref(h.r, sr));
    const Vec3T<B> n_x_ft = g.normal.cross(ft.force);
    return {f_normal * g.normal + ft.force, -g.arm_i * n_x_ft + tr, -g.arm_j * n_x_ft - tr};
  }
};

}  // namespace granule
