// SPDX-License-Identifier: MIT
#pragma once
// Disk: a flat circular plate of zero thickness (centre, unit normal, radius), touched on either
// face and on its rim. A plug closing an orifice, a base plate.
#include <granule/core/types.hpp>
#include <granule/geometry/revolved_segment.hpp>
#include <granule/geometry/wall_contact.hpp>

#include <string_view>

namespace granule {

struct Disk {
  static constexpr std::string_view name = "disk";
  static constexpr bool bitwise = true;  ///< checkpointed as its bytes (numbers only)
  Vec3 centre = Vec3::Zero();   ///< [m]
  Vec3 normal = Vec3::UnitZ();  ///< unit normal (normalised on add)
  double radius = 0.0;          ///< [m]

  void prepare() { normal.normalize(); }
  detail::MeridianSegment meridian_segment() const { return {centre, normal, 0.0, 0.0, radius, 0.0}; }
  template <class F>
  void for_each_contact(const Vec3& c, double r, F&& emit) const {
    if (auto k = detail::revolved_segment_contact(meridian_segment(), c, r))
      emit(*k);
  }
};

}  // namespace granule
