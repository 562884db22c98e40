// SPDX-License-Identifier: MIT
#pragma once
// What laws return. Values pass explicitly from the normal law to the others (no shared state).
#include <granule/core/types.hpp>

#include <type_traits>

namespace granule {

/// Marker for a law without per-contact state.
struct NoHistory {};

/// Result of a normal law. `total` is the force along n on body i (the damped, possibly clipped
/// force: it enters the equations of motion and the Coulomb limit); `elastic` is the spring part
/// kn*delta (CDT rolling uses it, as LIGGGHTS src/rolling_model_cdt.h). The normal law also
/// supplies the tangential stiffness and damping, as in LIGGGHTS.
template <class T>
struct NormalForce {
  T total;    ///< F_n [N]
  T elastic;  ///< kn delta_n [N]
  T kn;       ///< normal stiffness [N/m]
  T kt;       ///< tangential stiffness [N/m]
  T gamma_n;  ///< normal damping coefficient [kg/s]
  T gamma_t;  ///< tangential damping coefficient [kg/s]
};

template <class T>
struct TangentialForce {
  Vec3T<T> force;  ///< tangential force on body i [N]
};

/// Result of a whole contact model: force on i (j gets -force), torques on i and j.
template <class T>
struct ContactResult {
  Vec3T<T> force;
  Vec3T<T> torque_i;
  Vec3T<T> torque_j;
};

namespace detail {
template <class L, class = void>
struct history_of {
  using type = NoHistory;
};
template <class L>
struct history_of<L, std::void_t<typename L::History>> {
  using type = typename L::History;
};
}  // namespace detail

/// L::History if the law declares one, else NoHistory.
template <class L>
using history_t = typename detail::history_of<L>::type;
template <class L>
inline constexpr bool has_history_v = !std::is_same_v<history_t<L>, NoHistory>;

/// A law whose per-contact state is a template on the number type: `template <class T> struct
/// State` with `using History = State<double>` (the stored form), so that the batched kernel can
/// hold the state of simd::width contacts as State<simd::Batch>.
template <class L>
concept HasStateTemplate = requires { typename L::template State<double>; } &&
                           std::is_same_v<typename L::template State<double>, history_t<L>>;

namespace detail {
/// Stand-in of a law state that has no form for the number type T (a History that is not a
/// State<T> template): a model holding one cannot run batched.
template <class L>
struct NoBatchedState {};
template <class L, class T>
struct state_of {
  using type = std::conditional_t<!has_history_v<L>, NoHistory,
                                  std::conditional_t<std::is_same_v<T, double>, history_t<L>, NoBatchedState<L>>>;
};
template <class L, class T>
  requires HasStateTemplate<L>
struct state_of<L, T> {
  using type = typename L::template State<T>;
};
}  // namespace detail

/// The law's per-contact state for number type T: L::State<T>, NoHistory for a stateless law,
/// L::History for T = double when the law's History is not a template.
template <class L, class T>
using state_t = typename detail::state_of<L, T>::type;

}  // namespace granule
