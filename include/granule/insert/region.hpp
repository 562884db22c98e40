// SPDX-License-Identifier: MIT
#pragma once
// Insertion regions: where insert/pack.hpp and insert/rate.hpp may put sphere centres. A region
// (concept InsertionRegion) draws a candidate centre for a sphere of radius r lying wholly inside
// it, or reports that the attempt found none (std::nullopt; the attempt counts as failed):
//     std::optional<Vec3> sample(double r, Engine& g) const
//     double volume() const;                    // [m^3], for fill fractions
//     std::pair<Vec3, Vec3> bounds() const;     // an axis-aligned box holding the region [m]
//     std::string name() const;                 // named in error messages
// and optionally `void validate() const` (throws InputError for a malformed region; called once
// by the packers). The stock regions draw centres uniformly in the volume where a sphere of
// radius r fits (the region shrunk by r), which random sequential addition assumes (Widom 1966,
// J. Chem. Phys. 44:3888; Feder 1980, J. Theor. Biol. 87:237):
//  - BoxRegion            an axis-aligned box [lo, hi];
//  - CylinderRegion       a solid cylinder (as the wall granule::Cylinder: base, axis, radius,
//                         length), drawn directly (axial uniform, radial sqrt(u));
//  - ConeFrustumRegion    a solid cone frustum (as the wall granule::ConeFrustum), drawn by
//                         rejection from the cylinder around it; a sphere is inside when its
//                         centre is at least r from both end planes and r from the cone,
//                         rho <= R0 + t tan(alpha) - r / cos(alpha);
//  - MeshRegion           the inside of a closed triangle mesh (insert/mesh_region.hpp).
// A user's type with these members is a region too (the Hall example's funnel fill).
#include <granule/core/error.hpp>
#include <granule/core/types.hpp>
#include <granule/geometry/cone_frustum.hpp>
#include <granule/geometry/cylinder.hpp>
#include <granule/insert/random.hpp>

#include <cmath>
#include <concepts>
#include <optional>
#include <string>
#include <utility>

namespace granule::insert {

template <class R>
concept InsertionRegion = requires(const R& region, double r, Engine& g) {
  { region.sample(r, g) } -> std::same_as<std::optional<Vec3>>;
  { region.volume() } -> std::convertible_to<double>;
  { region.bounds() } -> std::convertible_to<std::pair<Vec3, Vec3>>;
  { region.name() } -> std::convertible_to<std::string>;
};

namespace detail {

/// Two unit vectors completing the unit axis a to a right-handed orthonormal basis.
inline std::pair<Vec3, Vec3> perpendicular_basis(const Vec3& a) {
  const Vec3 helper = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 e1 = a.cross(helper).normalized();
  return {e1, a.cross(e1)};
}

/// Half extents of the box around a disk of radius rho with unit normal a.
inline Vec3 disk_half_extent(const Vec3& a, double rho) {
  Vec3 h;
  for (int k = 0; k < 3; ++k) h[k] = rho * std::sqrt(std::max(0.0, 1.0 - a[k] * a[k]));
  return h;
}

inline void check_axis(const char* region, const Vec3& axis) {
  if (!(axis.allFinite() && axis.norm() > 0))
    throw InputError(std::string(region) + " axis", granule::detail::to_text(axis.transpose()),
                     "must be a finite non-zero vector");
}

}  // namespace detail

/// An axis-aligned box [lo, hi] [m].
struct BoxRegion {
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();

  std::string name() const { return "box"; }
  void validate() const {
    if (!(lo.allFinite() && hi.allFinite() && (lo.array() < hi.array()).all()))
      throw InputError("box", granule::detail::to_text(lo.transpose()) + " .. " + granule::detail::to_text(hi.transpose()),
                       "a box region needs finite lo < hi in every direction");
  }
  double volume() const { return (hi - lo).prod(); }
  std::pair<Vec3, Vec3> bounds() const { return {lo, hi}; }
  /// The sphere (centre c, radius r) lies wholly inside.
  bool contains(const Vec3& c, double r) const {
    return ((c.array() - r) >= lo.array()).all() && ((c.array() + r) <= hi.array()).all();
  }
  std::optional<Vec3> sample(double r, Engine& g) const {
    Vec3 c;
    for (int k = 0; k < 3; ++k) {
      const double span = hi[k] - lo[k] - 2 * r;
      if (span < 0) return std::nullopt;
      c[k] = lo[k] + r + uniform01(g) * span;
    }
    return c;
  }
};

/// A solid cylinder: from `base` (on the axis) over `length` along `axis` (normalised here),
/// of `radius` [m].
struct CylinderRegion {
  Vec3 base = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();
  double radius = 0.0, length = 0.0;

  /// The inside of a Cylinder wall.
  static CylinderRegion inside(const Cylinder& c) { return {c.base, c.axis, c.radius, c.length}; }
  std::string name() const { return "cylinder"; }
  void validate() const {
    detail::check_axis("cylinder", axis);
    if (!(std::isfinite(radius) && radius > 0 && std::isfinite(length) && length > 0))
      throw InputError("cylinder", "radius " + granule::detail::to_text(radius) + ", length " + granule::detail::to_text(length),
                       "a cylinder region needs radius > 0 and length > 0 [m]");
  }
  double volume() const { return pi * radius * radius * length; }
  std::pair<Vec3, Vec3> bounds() const {
    const Vec3 a = axis.normalized(), h = detail::disk_half_extent(a, radius);
    const Vec3 top = base + length * a;
    return {base.cwiseMin(top) - h, base.cwiseMax(top) + h};
  }
  bool contains(const Vec3& c, double r) const {
    const Vec3 a = axis.normalized(), d = c - base;
    const double t = d.dot(a);
    return t >= r && t <= length - r && (d - t * a).norm() <= radius - r;
  }
  std::optional<Vec3> sample(double r, Engine& g) const {
    if (!(radius > r && length >= 2 * r)) return std::nullopt;
    const Vec3 a = axis.normalized();
    const auto [e1, e2] = detail::perpendicular_basis(a);
    const double t = r + uniform01(g) * (length - 2 * r);
    const double rho = (radius - r) * std::sqrt(uniform01(g)), phi = 2 * pi * uniform01(g);
    return Vec3(base + t * a + rho * (std::cos(phi) * e1 + std::sin(phi) * e2));
  }
};

/// A solid cone frustum: the small end (radius small_radius) centred at apex_side, the axis
/// towards the large end (radius large_radius), half_angle between surface and axis, height
/// (large_radius - small_radius) / tan(half_angle) [m, rad].
struct ConeFrustumRegion {
  Vec3 apex_side = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();
  double small_radius = 0.0, large_radius = 0.0, half_angle = 0.0;

  /// The inside of a ConeFrustum wall (closed by its two end planes).
  static ConeFrustumRegion inside(const ConeFrustum& f) {
    return {f.apex_side, f.axis, f.small_radius, f.large_radius, f.half_angle};
  }
  std::string name() const { return "cone frustum"; }
  void validate() const {
    detail::check_axis("cone frustum", axis);
    if (!(half_angle > 0 && half_angle < pi / 2))
      throw InputError("half_angle", granule::detail::to_text(half_angle), "a cone frustum region needs 0 < half_angle < pi/2 [rad]");
    if (!(small_radius >= 0 && large_radius > small_radius && std::isfinite(large_radius)))
      throw InputError("large_radius", granule::detail::to_text(large_radius),
                       "a cone frustum region needs 0 <= small_radius < large_radius [m]");
  }
  double height() const { return (large_radius - small_radius) / std::tan(half_angle); }
  double volume() const {
    const double a = small_radius, b = large_radius;
    return pi * height() * (a * a + a * b + b * b) / 3.0;
  }
  std::pair<Vec3, Vec3> bounds() const {
    const Vec3 a = axis.normalized(), top = apex_side + height() * a;
    const Vec3 h0 = detail::disk_half_extent(a, small_radius), h1 = detail::disk_half_extent(a, large_radius);
    return {(apex_side - h0).cwiseMin(top - h1), (apex_side + h0).cwiseMax(top + h1)};
  }
  /// Largest distance from the axis of the centre of a sphere of radius r at axial position t.
  double inner_radius(double t, double r) const {
    return small_radius + t * std::tan(half_angle) - r / std::cos(half_angle);
  }
  bool contains(const Vec3& c, double r) const {
    const Vec3 a = axis.normalized(), d = c - apex_side;
    const double t = d.dot(a);
    return t >= r && t <= height() - r && (d - t * a).norm() <= inner_radius(t, r);
  }
  std::optional<Vec3> sample(double r, Engine& g) const {
    const double h = height(), rho_big = inner_radius(h - r, r);
    if (!(h >= 2 * r && rho_big > 0)) return std::nullopt;
    const Vec3 a = axis.normalized();
    const auto [e1, e2] = detail::perpendicular_basis(a);
    const double t = r + uniform01(g) * (h - 2 * r);
    const double rho = rho_big * std::sqrt(uniform01(g)), phi = 2 * pi * uniform01(g);
    if (rho > inner_radius(t, r)) return std::nullopt;  // outside the cone: rejected
    return Vec3(apex_side + t * a + rho * (std::cos(phi) * e1 + std::sin(phi) * e2));
  }
};

static_assert(InsertionRegion<BoxRegion> && InsertionRegion<CylinderRegion> &&
              InsertionRegion<ConeFrustumRegion>);

}  // namespace granule::insert
