// SPDX-License-Identifier: MIT
#pragma once
// WallContact: one place where a wall touches a sphere, and the Wall concept. A wall reports its
// contacts through a callback, so one wall may touch one sphere at several places (a concave
// corner of a triangle mesh), each with its own `key` and so its own tangential history.
#include <granule/core/types.hpp>

#include <concepts>

namespace granule {

struct WallContact {
  Vec3 normal;                        ///< unit normal from the wall into the sphere
  double overlap;                     ///< penetration depth r - distance > 0 [m]
  Vec3 point;                         ///< contact point on the wall surface [m]
  Vec3 velocity = Vec3::Zero();       ///< wall velocity at the point [m/s]
  std::uint32_t key = 0;              ///< distinguishes several contacts of one wall and sphere
};

namespace detail {
struct WallContactSink {
  void operator()(const WallContact&) const {}
};
}  // namespace detail

/// A wall: reports every contact with a sphere (centre, radius) through `emit(WallContact)`,
/// in ascending key order; `bounds` gives an axis-aligned box containing the wall (or infinite).
template <class W>
concept Wall = std::copyable<W> && requires(const W& w, const Vec3& centre, double radius,
                                            detail::WallContactSink sink) {
  w.for_each_contact(centre, radius, sink);
};

// ---- optional wall capabilities -------------------------------------------------------------
/// A wall with derived data to set up once it is added (`prepare()`: normalise an axis,
/// precompute a height): WallSet::add calls it.
template <class W>
concept PreparedWall = requires(W& w) { w.prepare(); };

/// A wall with a prescribed motion (`advance(double dt)`): Simulation::step moves it once per
/// step, with the particles' drift, so the forces see both at t + dt.
template <class W>
concept MovingWall = requires(W& w, double dt) { w.advance(dt); };

/// A wall with an inside and an outside (`signed_distance(x)` < 0 behind it): add_particle
/// refuses a centre behind an enabled one.
template <class W>
concept SidedWall = requires(const W& w, const Vec3& x) {
  { w.signed_distance(x) } -> std::convertible_to<double>;
};

/// A half-space wall (`Vec3 point, normal`): its contacts are found by a vectorised pre-test of
/// the signed distances of all particles at once (the first eight such walls), and its
/// contacts are batched with the normal broadcast and zero wall velocity.
template <class W>
concept PlanarWall = requires(const W& w) {
  { w.point } -> std::convertible_to<Vec3>;
  { w.normal } -> std::convertible_to<Vec3>;
  requires W::planar;
};

template <class W>
constexpr bool check_wall() {
  static_assert(std::copyable<W>, "a Wall must be copyable");
  static_assert(Wall<W>,
                "a Wall needs `template <class F> void for_each_contact(const Vec3& centre, "
                "double radius, F&& emit) const` calling emit(WallContact) per contact");
  return true;
}

}  // namespace granule
