// SPDX-License-Identifier: MIT
#pragma once
// Cylinder: a cylindrical shell of zero thickness around an axis, from `base` (a point on the
// axis) over `length` along the unit `axis`, open at both ends (rims are edges). Particles live
// inside it (an inner cylinder); the shell also repels from outside.
#include <granule/core/types.hpp>
#include <granule/geometry/revolved_segment.hpp>
#include <granule/geometry/wall_contact.hpp>

#include <string_view>

namespace granule {

struct Cylinder {
  static constexpr std::string_view name = "cylinder";
  static constexpr bool bitwise = true;  ///< checkpointed as its bytes (numbers only)
  Vec3 base = Vec3::Zero();   ///< point on the axis at the lower end [m]
  Vec3 axis = Vec3::UnitZ();  ///< unit axis (normalised on add)
  double radius = 0.0;        ///< [m]
  double length = 0.0;        ///< [m]

  void prepare() { axis.normalize(); }
  detail::MeridianSegment meridian_segment() const { return {base, axis, radius, 0.0, radius, length}; }
  template <class F>
  void for_each_contact(const Vec3& c, double r, F&& emit) const {
    if (auto k = detail::revolved_segment_contact(meridian_segment(), c, r))
      emit(*k);
  }
};

}  // namespace granule
