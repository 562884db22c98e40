// SPDX-License-Identifier: MIT
#pragma once
// All compile-time interfaces of the library, in one file. Each interface is an umbrella concept
// (used to constrain) composed of small concepts with one requirement each; every umbrella has a
// check_*<T>() that static_asserts the small ones with a sentence saying what to write, because
// g++ reports a failed disjunction or conditional concept with no useful detail.
#include <granule/core/contact_geometry.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/math.hpp>
#include <granule/core/fused_drift.hpp>
#include <granule/core/materials.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>

#include <concepts>
#include <span>
#include <string>
#include <type_traits>

namespace granule {


// ---- building blocks ------------------------------------------------------------------------
template <class L>
concept HasPairParams = requires(const L& law, const MaterialPair& mp) {
  typename L::Params;
  { law.make_params(mp) } -> std::same_as<typename L::Params>;
};

template <class L>
concept StatelessNormalForce = requires(const L& law, const ContactGeometry<double>& g,
                                        const typename L::Params& p) {
  { law.force(g, p) } -> std::same_as<NormalForce<double>>;
};

template <class L>
concept StatefulNormalForce = requires(const L& law, const ContactGeometry<double>& g,
                                       const typename L::Params& p, history_t<L>& h) {
  { law.force(g, p, h) } -> std::same_as<NormalForce<double>>;
};

template <class L>
concept TangentialForceLaw =
    requires(const L& law, const ContactGeometry<double>& g, const typename L::Params& p,
             const NormalForce<double>& fn, history_t<L>& h) {
      { law.force(g, p, fn, h) } -> std::same_as<TangentialForce<double>>;
    };

template <class L>
concept RollingTorqueLaw =
    requires(const L& law, const ContactGeometry<double>& g, const typename L::Params& p,
             const NormalForce<double>& fn, history_t<L>& h) {
      { law.torque(g, p, fn, h) } -> std::same_as<Vec3>;
    };

/// A cohesion law: the cohesive normal force on body i along n [N] (negative: attraction), from
/// the geometry alone (cohesion laws keep no state), added to the normal law's force.
template <class L>
concept CohesionForceLaw = requires(const L& law, const ContactGeometry<double>& g, const typename L::Params& p) {
  { law.force(g, p) } -> std::same_as<double>;
};

template <class H>
concept ContactHistory = std::semiregular<H>;

// ---- laws for a number type ------------------------------------------------------------------
// A law runs with number type T (double, simd::Batch, simd::Pack<N>) when its force() or
// torque() accepts ContactGeometry<T> and, if it keeps state, its State<T>. Only the
// declaration is checked: a law declared for every T must compile for every T, which it does
// when its body keeps to the vocabulary of core/math.hpp.
namespace detail {
template <class H>
inline constexpr bool is_batchless_state = false;
template <class L>
inline constexpr bool is_batchless_state<NoBatchedState<L>> = true;
}  // namespace detail

template <class L, class T>
concept NormalLawFor =
    !detail::is_batchless_state<state_t<L, T>> &&
    ((!has_history_v<L> && requires(const L& law, const ContactGeometry<T>& g, const typename L::Params& p) {
       { law.force(g, p) } -> std::same_as<NormalForce<T>>;
     }) ||
     (has_history_v<L> && requires(const L& law, const ContactGeometry<T>& g, const typename L::Params& p,
                                   state_t<L, T>& h) {
       { law.force(g, p, h) } -> std::same_as<NormalForce<T>>;
     }));

template <class L, class T>
concept TangentialLawFor =
    !detail::is_batchless_state<state_t<L, T>> &&
    requires(const L& law, const ContactGeometry<T>& g, const typename L::Params& p, const NormalForce<T>& fn,
             state_t<L, T>& h) {
      { law.force(g, p, fn, h) } -> std::same_as<TangentialForce<T>>;
    };

template <class L, class T>
concept RollingLawFor =
    !detail::is_batchless_state<state_t<L, T>> &&
    requires(const L& law, const ContactGeometry<T>& g, const typename L::Params& p, const NormalForce<T>& fn,
             state_t<L, T>& h) {
      { law.torque(g, p, fn, h) } -> std::same_as<Vec3T<T>>;
    };

template <class L, class T>
concept CohesionLawFor = requires(const L& law, const ContactGeometry<T>& g, const typename L::Params& p) {
  { law.force(g, p) } -> std::same_as<T>;
};

// ---- the law interfaces ------------------------------------------------------------------------
/// A normal force law: Params from the material pair, force() from the geometry (and History).
template <class L>
concept NormalLaw = std::semiregular<L> && HasPairParams<L> && ContactHistory<history_t<L>> &&
                    (has_history_v<L> ? StatefulNormalForce<L> : StatelessNormalForce<L>);

/// A tangential law: force() from the geometry, the normal result and its History.
template <class L>
concept TangentialLaw = std::semiregular<L> && HasPairParams<L> &&
                        ContactHistory<history_t<L>> && TangentialForceLaw<L>;

/// A rolling resistance law: torque on body i (j gets minus it) from the geometry, the normal
/// result and its History (NoHistory for CDT; an EPSD spring torque keeps one).
template <class L>
concept RollingLaw = std::semiregular<L> && HasPairParams<L> && ContactHistory<history_t<L>> &&
                     RollingTorqueLaw<L>;

/// A cohesion law (Contact's fourth slot, as LIGGGHTS' `cohesion` model): a force along the
/// normal added to the normal law's, without state. With `bool tangential_reduce` set, the
/// tangential and rolling laws see it in F_n (LIGGGHTS' `tangential_reduce on`).
template <class L>
concept CohesionLaw = std::semiregular<L> && HasPairParams<L> && !has_history_v<L> && CohesionForceLaw<L>;

/// A whole contact model: what Simulation calls per contact.
template <class M>
concept ContactModel =
    std::semiregular<M> && HasPairParams<M> && ContactHistory<typename M::History> &&
    requires(const M& m, const ContactGeometry<double>& g, const typename M::Params& p,
             typename M::History& h) {
      { m.evaluate(g, p, h) } -> std::same_as<ContactResult<double>>;
    };

/// Time integration split around the force evaluation (mesa_pd's Pre/PostForceUpdate).
template <class I>
concept Integrator = std::semiregular<I> && requires(const I& integ, ParticleStore& ps, double dt) {
  integ.before_force(ps, dt);
  integ.after_force(ps, dt);
};

/// Candidate pairs: update() returns true when the pair list was rebuilt; pairs() is a half list
/// (each pair once, ordered so that id(i) < id(j)) containing at least every touching pair.
template <class S>
concept NeighbourSearch = requires(S& s, const S& cs, const ParticleStore& ps) {
  { s.update(ps) } -> std::same_as<bool>;
  { cs.pairs() } -> std::convertible_to<std::span<const PairIndex>>;
  s.invalidate();
};

// ---- diagnostics --------------------------------------------------------------------------------
template <class L>
constexpr bool check_normal_law() {
  static_assert(std::semiregular<L>, "a NormalLaw must be default-constructible and copyable");
  static_assert(HasPairParams<L>,
                "a NormalLaw needs `struct Params` and `Params make_params(const MaterialPair&) const`");
  static_assert(ContactHistory<history_t<L>>,
                "a law's History must be default-constructible and copyable");
  if constexpr (has_history_v<L>)
    static_assert(StatefulNormalForce<L>,
                  "a NormalLaw with a History needs `NormalForce<double> force(const "
                  "ContactGeometry<double>&, const Params&, History&) const`");
  else
    static_assert(StatelessNormalForce<L>,
                  "a NormalLaw needs `NormalForce<double> force(const ContactGeometry<double>&, "
                  "const Params&) const`");
  return true;
}

template <class L>
constexpr bool check_tangential_law() {
  static_assert(std::semiregular<L>, "a TangentialLaw must be default-constructible and copyable");
  static_assert(HasPairParams<L>,
                "a TangentialLaw needs `struct Params` and `Params make_params(const "
                "MaterialPair&) const`");
  static_assert(ContactHistory<history_t<L>>,
                "a law's History must be default-constructible and copyable");
  static_assert(TangentialForceLaw<L>,
                "a TangentialLaw needs `TangentialForce<double> force(const "
                "ContactGeometry<double>&, const Params&, const NormalForce<double>&, History&) "
                "const` (History = NoHistory when it keeps none)");
  return true;
}

template <class L>
constexpr bool check_rolling_law() {
  static_assert(std::semiregular<L>, "a RollingLaw must be default-constructible and copyable");
  static_assert(HasPairParams<L>,
                "a RollingLaw needs `struct Params` and `Params make_params(const MaterialPair&) "
                "const`");
  static_assert(ContactHistory<history_t<L>>,
                "a law's History must be default-constructible and copyable");
  static_assert(RollingTorqueLaw<L>,
                "a RollingLaw needs `Vec3 torque(const ContactGeometry<double>&, const Params&, "
                "const NormalForce<double>&, History&) const` (History = NoHistory when it keeps "
                "none)");
  return true;
}

template <class L>
constexpr bool check_cohesion_law() {
  static_assert(std::semiregular<L>, "a CohesionLaw must be default-constructible and copyable");
  static_assert(HasPairParams<L>,
                "a CohesionLaw needs `struct Params` and `Params make_params(const MaterialPair&) const`");
  static_assert(!has_history_v<L>, "a CohesionLaw keeps no History (a law with state is a normal law)");
  static_assert(CohesionForceLaw<L>,
                "a CohesionLaw needs `double force(const ContactGeometry<double>&, const Params&) const` (the "
                "cohesive force along n on body i, negative when attractive)");
  return true;
}

template <class M>
constexpr bool check_contact_model() {
  static_assert(std::semiregular<M>, "a ContactModel must be default-constructible and copyable");
  static_assert(HasPairParams<M>,
                "a ContactModel needs `struct Params` and `Params make_params(const "
                "MaterialPair&) const`");
  static_assert(ContactModel<M>,
                "a ContactModel needs `struct History` (default-constructible, copyable) and "
                "`ContactResult<double> evaluate(const ContactGeometry<double>&, const Params&, "
                "History&) const`");
  return true;
}

template <class I>
constexpr bool check_integrator() {
  static_assert(Integrator<I>,
                "an Integrator needs `void before_force(ParticleStore&, double dt) const` and "
                "`void after_force(ParticleStore&, double dt) const`");
  return true;
}

// ---- the batched kernel ---------------------------------------------------------------------
namespace detail {
/// Whether a model's State<T> holds nothing but values of T (T, Vec3T<T>, arrays of them): its
/// State<double> is K doubles exactly when State<Batch> is K batches and State<Pack<3>> K
/// packs (a member of another type, an int, a pointer or a std::vector, has another size in
/// one of the three). The batched kernel moves such a state between contacts and lanes as K
/// numbers, and a checkpoint stores State<double> as K doubles.
template <class M>
constexpr bool state_is_numbers() {
  using S1 = typename M::template State<double>;
  using SB = typename M::template State<simd::Batch>;
  using S3 = typename M::template State<simd::Pack<3>>;
  if constexpr (!std::is_standard_layout_v<S1> || !std::is_standard_layout_v<SB>) {
    return false;
  } else if constexpr (std::is_empty_v<S1>) {
    return std::is_empty_v<SB> && std::is_empty_v<S3>;
  } else {
    constexpr std::size_t k = sizeof(S1) / sizeof(double);
    return sizeof(S1) == k * sizeof(double) && sizeof(SB) == k * sizeof(simd::Batch) &&
           sizeof(S3) == k * sizeof(simd::Pack<3>);
  }
}
}  // namespace detail

/// A contact model whose whole evaluation runs with number type B: a `template <class T> struct
/// State` of T values (History = State<double>) and `ContactResult<T> evaluate(const
/// ContactGeometry<T>&, const Params&, State<T>&) const` for T = B.
template <class M, class B>
concept ContactModelFor =
    requires { typename M::template State<B>; } &&
    std::is_same_v<typename M::template State<double>, typename M::History> &&
    requires(const M& m, const ContactGeometry<B>& g, const typename M::Params& p, typename M::template State<B>& h) {
      { m.evaluate(g, p, h) } -> std::same_as<ContactResult<B>>;
    };

/// A contact model the batched kernel runs (KernelPolicy::simd): generic in its number type
/// for simd::Batch, with a state of numbers. Every Contact<N, T, R> of laws written as
/// templates on T (the stock laws and a user's in the same style) is one; check_batched_model
/// says what is missing from one that is not.
template <class M>
concept BatchedContactModel = ContactModelFor<M, simd::Batch> && detail::state_is_numbers<M>();

/// A batched model that also runs with simd::Pack<2> (two batches' dependency chains
/// interleaved; the kernel then evaluates 2 x simd::width contacts at once). A model opts out
/// with `static constexpr bool interleave = false`.
template <class M>
concept InterleavedContactModel = BatchedContactModel<M> && ContactModelFor<M, simd::Pack<2>> &&
                                  !requires { requires !M::interleave; };

namespace detail {
template <class M>
struct contact_laws {
  static constexpr bool is_contact = false;
};
template <template <class, class, class> class C, class N, class T, class R>
  requires requires { typename C<N, T, R>::template State<double>; C<N, T, R>::template laws_for<double>; }
struct contact_laws<C<N, T, R>> {
  static constexpr bool is_contact = true;
  using normal = N;
  using tangential = T;
  using rolling = R;
};
template <template <class, class, class, class> class C, class N, class T, class R, class K>
  requires requires { typename C<N, T, R, K>::template State<double>; C<N, T, R, K>::template laws_for<double>; }
struct contact_laws<C<N, T, R, K>> {
  static constexpr bool is_contact = true;
  using normal = N;
  using tangential = T;
  using rolling = R;
  using cohesion = K;
};
/// A law without a History, or with one declared as `template <class T> struct State`.
template <class L>
constexpr bool history_is_template() {
  return !has_history_v<L> || HasStateTemplate<L>;
}
template <class L>
std::string law_reason(const char* role, bool accepts_batch) {
  std::string who = std::string(role) + " law";
  if constexpr (requires { L::name; }) who += " '" + std::string(L::name) + "'";
  if (!history_is_template<L>())
    return who + " keeps a History that is not a template on the number type: declare `template <class T> "
                 "struct State { ... }; using History = State<double>;` with members of T and Vec3T<T>";
  if (!accepts_batch)
    return who + " is not declared for T = simd::Batch: write its " +
           (std::string(role) == "rolling" ? "torque()" : "force()") +
           " as `template <class T>` over ContactGeometry<T> (and State<T>&)";
  return {};
}
}  // namespace detail

/// Why the batched kernel cannot run model M (empty when it can): which law or member is
/// missing, as a sentence (Simulation prints it once when Config::kernel = simd is asked).
template <class M>
std::string batched_model_reason() {
  if constexpr (BatchedContactModel<M>) {
    return {};
  } else {
    using C = detail::contact_laws<M>;
    if constexpr (C::is_contact) {
      std::string r = detail::law_reason<typename C::normal>("normal", NormalLawFor<typename C::normal, simd::Batch>);
      if (r.empty())
        r = detail::law_reason<typename C::tangential>(
            "tangential", TangentialLawFor<typename C::tangential, simd::Batch>);
      if (r.empty())
        r = detail::law_reason<typename C::rolling>("rolling", RollingLawFor<typename C::rolling, simd::Batch>);
      if constexpr (requires { typename C::cohesion; })
        if (r.empty())
          r = detail::law_reason<typename C::cohesion>("cohesion",
                                                        CohesionLawFor<typename C::cohesion, simd::Batch>);
      if (r.empty()) r = "a law's State<T> holds members that are not numbers of T (T, Vec3T<T>)";
      return r;
    } else if constexpr (!ContactModelFor<M, simd::Batch>) {
      return "the model has no `template <class T> struct State` (History = State<double>) and `template <class "
             "T> ContactResult<T> evaluate(const ContactGeometry<T>&, const Params&, State<T>&) const`";
    } else {
      return "the model's State<T> holds members that are not numbers of T (T, Vec3T<T>)";
    }
  }
}

/// static_assert(check_batched_model<M>()) makes "M runs batched" a compile-time requirement,
/// with a sentence for the first thing missing.
template <class M>
constexpr bool check_batched_model() {
  if constexpr (detail::contact_laws<M>::is_contact) {  // a Contact<N, T, R>: name the law
    using C = detail::contact_laws<M>;
    static_assert(detail::history_is_template<typename C::normal>(),
                  "the normal law keeps a History that is not a template on the number type: declare "
                  "`template <class T> struct State { ... }; using History = State<double>;` with members of T "
                  "and Vec3T<T>");
    static_assert(detail::history_is_template<typename C::tangential>(),
                  "the tangential law keeps a History that is not a template on the number type: declare "
                  "`template <class T> struct State { ... }; using History = State<double>;` with members of T "
                  "and Vec3T<T>");
    static_assert(detail::history_is_template<typename C::rolling>(),
                  "the rolling law keeps a History that is not a template on the number type: declare "
                  "`template <class T> struct State { ... }; using History = State<double>;` with members of T "
                  "and Vec3T<T>");
  }
  static_assert(requires { typename M::template State<simd::Batch>; },
                "a batched model needs `template <class T> struct State` (History = State<double>); for "
                "Contact<N, T, R>: every law that keeps state declares `template <class T> struct State` and "
                "`using History = State<double>`");
  static_assert(ContactModelFor<M, simd::Batch>,
                "a batched model needs its laws (or its evaluate) written as templates on the number type: "
                "`template <class T> ... force(const ContactGeometry<T>&, ...)` accepting T = simd::Batch");
  static_assert(detail::state_is_numbers<M>(),
                "a batched model's State<T> may hold only numbers of T (T, Vec3T<T>, arrays of them)");
  return true;
}

// ---- optional capabilities ----------------------------------------------------------------------
// What a policy may provide beyond its interface, and what Simulation then does with it. Each is
// a named concept; check_capability<Concept>... gives the sentence for a policy that means to
// provide one and got it wrong (tests/compile_fail). The walls' capabilities are in
// geometry/wall_contact.hpp beside the Wall concept (the wall types live above core/).

/// An integrator whose first half (kick and drift) also writes the pair kernels' records, in
/// one pass with the deferred second half kick of the previous step, and reports the drift's
/// extent (VelocityVerlet). Simulation: one pass over memory fewer per step, and the
/// displacement checks of the neighbour lists skipped while the drift bound allows it.
template <class I>
concept FusedDriftIntegrator = requires(const I& integ, ParticleStore& ps, double dt, const FusedDrift& pass) {
  integ.before_force_fused(ps, dt, pass);
};

/// An integrator whose first half writes the pair kernels' records (no extent, no deferral).
template <class I>
concept PackedDriftIntegrator = requires(const I& integ, ParticleStore& ps, double dt, double* kin) {
  integ.before_force_packed(ps, dt, kin);
};

/// An integrator whose loops are OpenMP worksharing loops (`static constexpr bool
/// parallel_loops = true`): Simulation runs its phases inside a parallel region of
/// Config::threads threads.
template <class I>
concept ParallelIntegrator = requires { requires I::parallel_loops; };

/// A neighbour search that takes the integrator's bound of every particle's displacement since
/// the last build (`update(ps, moved)`, moved in [m]) and may then skip its own displacement check.
template <class S>
concept BoundedDisplacementSearch = requires(S& s, const ParticleStore& ps, double& moved) {
  { s.update(ps, moved) } -> std::same_as<bool>;
};

/// A search that measures the largest squared displacement since its last build: the
/// divergence guards then check that no particle moved further than the drift bound (positions
/// edited behind the integrator's back are a clear error instead of missed contacts).
template <class S>
concept DisplacementMeasuringSearch = requires(const S& s, const ParticleStore& ps) {
  { s.max_displacement2(ps) } -> std::convertible_to<double>;
};

/// A search that tells in advance whether its next update rebuilds, and counts its builds:
/// Morton reorders then ride on every reorder_interval-th rebuild (and are restored with the
/// count by a checkpoint) instead of every reorder_interval steps.
template <class S>
concept RebuildCountingSearch =
    requires(const S& s, const ParticleStore& ps, double moved) {
      { s.needs_rebuild(ps, moved) } -> std::same_as<bool>;
      { s.builds() } -> std::convertible_to<std::size_t>;
    } ||
    requires(const S& s, const ParticleStore& ps) {
      { s.needs_rebuild(ps) } -> std::same_as<bool>;
      { s.builds() } -> std::convertible_to<std::size_t>;
    };

/// A search that keeps the positions of its last build (x..., y..., z...): the candidates are
/// split over the threads by work (a candidate touching at the build weighs more), a function of
/// checkpointed state, so a restarted run splits as the uninterrupted one.
template <class S>
concept ReferencePositionSearch = requires(const S& s) {
  { s.reference_positions() } -> std::convertible_to<std::span<const double>>;
};

/// A search with a skin [m] (a Verlet list): Simulation builds near lists of the candidates
/// within r_i + r_j + Config::near_fraction x skin and tests only those for contact.
template <class S>
concept SkinnedSearch = requires(const S& s) {
  { s.skin } -> std::convertible_to<double>;
};

/// A search with a thread count of its own (`int threads`): Simulation sets it to its own.
template <class S>
concept ThreadedSearch = requires(S& s) { s.threads = 1; };

/// A law that acts before touch, up to a gap of range(params) [m] (a cohesive bridge, a JKR
/// neck): `double range(const Params&) const`, >= 0. The model's range (the largest of its
/// laws') widens the narrow phase (contacts are the pairs with gap < range, their overlap
/// negative), the near lists, the searches' cut-off (ReachAwareSearch) and the wall tests.
/// A law whose range grows with the particle size (a JKR neck breaks at a separation that grows
/// as R*^(1/3)) declares `double range(const Params&, double max_radius) const` instead: the
/// largest gap at which it acts for spheres of radius <= max_radius (Simulation passes the
/// largest radius present and takes the range again when particles are added).
template <class L>
concept RangedLaw = requires(const L& law, const typename L::Params& p) {
  { law.range(p) } -> std::convertible_to<double>;
} || requires(const L& law, const typename L::Params& p, double max_radius) {
  { law.range(p, max_radius) } -> std::convertible_to<double>;
};
/// A contact model with a range (Contact<N, T, R, C> has one when any of its laws has), in
/// either form.
template <class M>
concept RangedContactModel = RangedLaw<M>;

/// The range of a RangedLaw or RangedContactModel for spheres of radius <= max_radius [m].
template <class L>
  requires RangedLaw<L>
double range_of(const L& law, const typename L::Params& p, double max_radius) {
  if constexpr (requires { law.range(p, max_radius); })
    return static_cast<double>(law.range(p, max_radius));
  else
    return static_cast<double>(law.range(p));
}
/// A search that finds the pairs up to a gap `reach` [m] beyond touch (`double reach`): Simulation
/// sets it to the model's range. The stock searches have it: BruteForce and CellGrid build their
/// list with it; VerletList rebuilds when a particle has moved (skin - reach)/2.
template <class S>
concept ReachAwareSearch = requires(S& s) { s.reach = 0.0; };

/// A policy (search, wall) that checkpoints its state: `write_state(W&)` / `read_state(R&)`
/// with the checkpoint's writer and reader (put/put_vector, get/get_vector of plain values).
template <class P, class W, class R>
concept CheckpointablePolicy = requires(const P& cp, P& p, W& w, R& r) {
  cp.write_state(w);
  p.read_state(r);
};

/// Optional capability traits of a law, read with false defaults (declare only what is true).
template <class L>
struct law_traits {
  static constexpr bool is_cohesive = requires { requires L::is_cohesive; };
};

}  // namespace granule
