// SPDX-License-Identifier: MIT
#pragma once
// ConeFrustum: a conical shell of zero thickness (a funnel). `apex_side` is the centre of the
// small end (the orifice) on the axis, `axis` points towards the wide end; the surface runs from
// radius `small_radius` to `large_radius` with `half_angle` between surface and axis, so its
// height is (large_radius - small_radius) / tan(half_angle). Both rims are edges: the orifice
// edge of a Hall funnel is resolved exactly.
#include <granule/core/error.hpp>
#include <granule/core/types.hpp>
#include <granule/geometry/revolved_segment.hpp>
#include <granule/geometry/wall_contact.hpp>

#include <cmath>
#include <string_view>

namespace granule {

struct ConeFrustum {
  static constexpr std::string_view name = "cone_frustum";
  Vec3 apex_side = Vec3::Zero();  ///< centre of the small (orifice) end [m]
  Vec3 axis = Vec3::UnitZ();      ///< unit axis from the small to the large end
  double small_radius = 0.0;      ///< orifice radius [m]
  double large_radius = 0.0;      ///< top radius [m]
  double half_angle = 0.0;        ///< angle between surface and axis [rad], in (0, pi/2)

  /// The height as prepare() left it (not a tangent per contact test: bench/README.md, "Design
  /// decisions, measured"), recomputed if the shape was changed since or never prepared.
  double height() const {
    if (half_angle == prepared_[0] && small_radius == prepared_[1] && large_radius == prepared_[2])
      return prepared_[3];
    return (large_radius - small_radius) / std::tan(half_angle);
  }
  /// Records the current shape and its height for height().
  void cache_height() {
    prepared_[0] = half_angle, prepared_[1] = small_radius, prepared_[2] = large_radius;
    prepared_[3] = (large_radius - small_radius) / std::tan(half_angle);
  }
  void prepare() {
    axis.normalize();
    if (!(half_angle > 0.0 && half_angle < pi / 2))
      throw InputError("half_angle", detail::to_text(half_angle), "must lie in (0, pi/2) [rad]");
    if (!(small_radius >= 0.0 && large_radius > small_radius))
      throw InputError("large_radius", detail::to_text(large_radius),
                       "a cone frustum needs 0 <= small_radius < large_radius");
    cache_height();
  }
  /// Checkpoints hold the five parameters only (the bytes of the struct before the cache was
  /// added); reading restores the cache from them as prepare() computed it.
  template <class W>
  void write_state(W& w) const {
    for (int k = 0; k < 3; ++k) w.put(apex_side[k]);
    for (int k = 0; k < 3; ++k) w.put(axis[k]);
    w.put(small_radius), w.put(large_radius), w.put(half_angle);
  }
  template <class R>
  void read_state(R& r) {
    for (int k = 0; k < 3; ++k) r.get(apex_side[k]);
    for (int k = 0; k < 3; ++k) r.get(axis[k]);
    r.get(small_radius), r.get(large_radius), r.get(half_angle);
    cache_height();
  }

  /// half_angle, small_radius, large_radius at prepare() and the height then (not a parameter).
  double prepared_[4] = {std::nan(""), std::nan(""), std::nan(""), 0.0};
  detail::MeridianSegment meridian_segment() const {
    return {apex_side, axis, small_radius, 0.0, large_radius, height()};
  }
  template <class F>
  void for_each_contact(const Vec3& c, double r, F&& emit) const {
    if (auto k = detail::revolved_segment_contact(meridian_segment(), c, r))
      emit(*k);
  }
};

}  // namespace granule
