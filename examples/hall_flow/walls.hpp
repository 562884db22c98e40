// SPDX-License-Identifier: MIT
#pragma once
// The walls of the Hall example: RectPlate, a user wall type (the square base plate the heap
// forms on), and Walls, the simulation's wall set (the analytic funnel pieces, the plate, and
// triangle meshes for geometry = stl).
#include <algorithm>
#include <cmath>
#include <granule/granule.hpp>
#include <string_view>

namespace hall {

/// A horizontal rectangular plate of zero thickness (the anchor's square base plate), touched on
/// either face and on its edges.
struct RectPlate {
  static constexpr std::string_view name = "rect_plate";
  static constexpr bool bitwise = true;  // checkpointed as its bytes (numbers only)
  granule::Vec3 centre = granule::Vec3::Zero();  ///< [m]
  double half_x = 0.0, half_y = 0.0;             ///< [m]
  template <class F>
  void for_each_contact(const granule::Vec3& c, double r, F&& emit) const {
    const double dz = c.z() - centre.z();
    if (std::abs(dz) >= r) return;
    const granule::Vec3 q{std::clamp(c.x(), centre.x() - half_x, centre.x() + half_x),
                          std::clamp(c.y(), centre.y() - half_y, centre.y() + half_y), centre.z()};
    const granule::Vec3 d = c - q;
    const double dist = d.norm();
    if (dist >= r || dist <= 1e-300) return;
    emit(granule::WallContact{d / dist, r - dist, q});
  }
};

using Walls = granule::WallSet<granule::Plane, granule::Disk, granule::Cylinder,
                               granule::ConeFrustum, RectPlate, granule::Mesh>;

}  // namespace hall
