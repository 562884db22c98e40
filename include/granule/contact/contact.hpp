// SPDX-License-Identifier: MIT
#pragma once
// Contact<Normal, Tangential, Rolling>: a contact model composed by value of three laws.
// evaluate() runs them in a fixed order, passing values explicitly:
//   1. fn = normal.force(g, p.n[, h.n])
//   2. ft = tangential.force(g, p.t, fn, h.t)
//   3. tr = rolling.torque(g, p.r, fn, h.r)
//   4. force on i = fn.total n + ft;  torque_i = -arm_i n x ft + tr;  torque_j = -arm_j n x ft - tr
// (the contact point lies at -arm_i n from i's centre and at +arm_j n from j's; j receives -force).
// evaluate() is a template on the number type: the scalar reference (double) and the batched
// kernel (simd::Batch, simd::Pack<N>) run this one composition.
#include <granule/core/contact_geometry.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/concepts.hpp>
#include <granule/core/materials.hpp>

#include <algorithm>
#include <string>
#include <type_traits>

namespace granule {

struct NoFriction;
struct NoRolling;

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

template <class Normal, class Tangential = NoFriction, class Rolling = NoRolling>
struct Contact {
  static_assert(check_normal_law<Normal>() && check_tangential_law<Tangential>() &&
                check_rolling_law<Rolling>());

  Normal normal{};
  Tangential tangential{};
  Rolling rolling{};

  struct Params {
    typename Normal::Params n;
    typename Tangential::Params t;
    typename Rolling::Params r;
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
                                   RollingLawFor<Rolling, B>;

  Params make_params(const MaterialPair& mp) const {
    return {normal.make_params(mp), tangential.make_params(mp), rolling.make_params(mp)};
  }

  /// The largest gap at which the laws act [m] (their range(); RangedLaw), when any law has one.
  double range(const Params& p) const
    requires(RangedLaw<Normal> || RangedLaw<Tangential> || RangedLaw<Rolling>)
  {
    double r = 0.0;
    if constexpr (RangedLaw<Normal>) r = std::max(r, static_cast<double>(normal.range(p.n)));
    if constexpr (RangedLaw<Tangential>) r = std::max(r, static_cast<double>(tangential.range(p.t)));
    if constexpr (RangedLaw<Rolling>) r = std::max(r, static_cast<double>(rolling.range(p.r)));
    return r;
  }

  static std::string name() {
    return std::string(Normal::name) + "+" + std::string(Tangential::name) + "+" +
           std::string(Rolling::name);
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
    const TangentialForce<B> ft = tangential.force(g, p.t, fn, detail::slot_ref(h.t, st));
    const Vec3T<B> tr = rolling.torque(g, p.r, fn, detail::slot_ref(h.r, sr));
    const Vec3T<B> n_x_ft = g.normal.cross(ft.force);
    return {fn.total * g.normal + ft.force, -g.arm_i * n_x_ft + tr, -g.arm_j * n_x_ft - tr};
  }
};

}  // namespace granule
