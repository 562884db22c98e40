// SPDX-License-Identifier: MIT
#pragma once
// Contact of a sphere with the surface swept by a straight segment revolved about an axis:
// disks, cylinders and cone frusta are all such surfaces. The nearest surface point to a centre
// lies in the centre's meridian half-plane, so the 3D problem reduces to point-segment distance
// in (rho, h) = (distance from axis, height along axis). Segment ends give the rim edges (the
// orifice edge of a funnel) with their correct rounded normals. The surface is a thin shell:
// contact on either side.
#include <granule/core/types.hpp>
#include <granule/geometry/wall_contact.hpp>

#include <algorithm>
#include <concepts>
#include <cmath>
#include <optional>

namespace granule::detail {

/// Unit vector perpendicular to a unit vector a.
inline Vec3 any_perpendicular(const Vec3& a) {
  const Vec3 t = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return (t - t.dot(a) * a).normalized();
}

/// The segment a revolved wall sweeps: (rho0, h0)-(rho1, h1) in the meridian plane of the axis
/// through `origin` along the unit `axis` (what Simulation's vectorised pre-test reads).
struct MeridianSegment {
  Vec3 origin, axis;
  double rho0, h0, rho1, h1;
};

/// Segment (rho0, h0)-(rho1, h1) in the meridian plane of the axis through `origin` along the
/// unit vector `axis`. Returns the contact if the sphere overlaps the surface.
inline std::optional<WallContact> revolved_segment_contact(const Vec3& origin, const Vec3& axis,
                                                           double rho0, double h0, double rho1,
                                                           double h1, const Vec3& centre,
                                                           double radius) {
  const Vec3 d = centre - origin;
  const double hp = d.dot(axis);
  // quick rejection on height (before the root below)
  if (hp + radius < std::min(h0, h1) || hp - radius > std::max(h0, h1)) return std::nullopt;
  const Vec3 radial = d - hp * axis;
  const double rhop = radial.norm();
  const Vec3 e_rho = rhop > 1e-300 ? Vec3(radial / rhop) : any_perpendicular(axis);
  const double sr = rho1 - rho0, sh = h1 - h0;
  const double len2 = sr * sr + sh * sh;
  double t = len2 > 0 ? ((rhop - rho0) * sr + (hp - h0) * sh) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const double qr = rho0 + t * sr, qh = h0 + t * sh;
  const double dr = rhop - qr, dh = hp - qh;
  const double dist2 = dr * dr + dh * dh;
  if (dist2 >= radius * radius) return std::nullopt;
  const double dist = std::sqrt(dist2);
  WallContact c;
  if (dist > 1e-300 * radius) {
    c.normal = (dr / dist) * e_rho + (dh / dist) * axis;
  } else {  // centre on the surface: take the segment's normal turned towards the axis
    const double nr = -sh, nh = sr, nl = std::sqrt(len2);
    c.normal = (nr / nl) * e_rho + (nh / nl) * axis;
    if (nr > 0) c.normal = -c.normal;
  }
  c.overlap = radius - dist;
  c.point = origin + qh * axis + qr * e_rho;
  return c;
}

/// The same for a wall's meridian segment.
inline std::optional<WallContact> revolved_segment_contact(const MeridianSegment& s, const Vec3& centre,
                                                           double radius) {
  return revolved_segment_contact(s.origin, s.axis, s.rho0, s.h0, s.rho1, s.h1, centre, radius);
}

}  // namespace granule::detail

namespace granule {

/// A thin wall of revolution described by one meridian segment (disks, cylinders, cone
/// frusta): the particles that may touch it are found by a vectorised pre-test of the distance
/// to the segment, listed at near-list builds and reused while the segment stays the same.
template <class W>
concept RevolvedWall = requires(const W& w) {
  { w.meridian_segment() } -> std::same_as<detail::MeridianSegment>;
};

}  // namespace granule
