// SPDX-License-Identifier: MIT
#pragma once
// Plane: an infinite half-space wall through `point` with outward unit `normal` (the side the
// particles live on). A sphere touches it when its signed distance is below its radius.
#include <granule/core/types.hpp>
#include <granule/geometry/wall_contact.hpp>

#include <string_view>

namespace granule {

struct Plane {
  static constexpr std::string_view name = "plane";
  /// PlanarWall: contacts are exactly those of the half-space of `point` and `normal`, with the
  /// plane's normal, zero wall velocity and overlap r - signed_distance (the pre-test and the
  /// batched plane kernel rely on it).
  static constexpr bool planar = true;
  static constexpr bool bitwise = true;  ///< checkpointed as its bytes (numbers only)
  Vec3 point = Vec3::Zero();    ///< any point of the plane [m]
  Vec3 normal = Vec3::UnitZ();  ///< unit normal towards the particles' side (normalised on add)

  void prepare() { normal.normalize(); }
  /// Signed distance of a point from the plane (> 0 on the particles' side) [m].
  double signed_distance(const Vec3& x) const { return (x - point).dot(normal); }

  template <class F>
  void for_each_contact(const Vec3& centre, double radius, F&& emit) const {
    const double d = signed_distance(centre);
    if (d >= radius) return;
    emit(WallContact{normal, radius - d, centre - d * normal});
  }
};

}  // namespace granule
