// SPDX-License-Identifier: MIT
#pragma once
// MeshRegion: the inside of a closed triangle mesh (granule::Mesh in its current pose) as an
// insertion region (insert/region.hpp). A sphere (c, r) is inside when
//  1. c is inside the surface by ray parity: a ray from c along +z crosses the surface an odd
//     number of times (Jordan curve theorem; the crossing-number test, O'Rourke 1998,
//     Computational Geometry in C, sec. 7.4; Haines 1994, Graphics Gems IV, "Point in polygon
//     strategies"). The triangles are binned by their xy-box in a 2-D grid, so a ray meets only
//     the triangles of its column. A ray passing within round-off of a projected edge or vertex,
//     or a centre on the surface, is ambiguous: the point is then taken as outside (the attempt
//     fails and another point is drawn; such points have measure zero);
//  2. the distance from c to the surface is at least r: no triangle within r, found through the
//     mesh's own grid (Mesh::for_each_contact, Ericson 2005 sec. 5.1.5 closest points).
// Centres are drawn uniformly in the bounding box shrunk by r and kept when inside (rejection),
// so they are uniform where a sphere fits. volume() is the divergence-theorem sum of the signed
// tetrahedra (origin, triangle) with each triangle oriented outwards by a parity test just in
// front of it, so several components and cavities count right. The mesh must be closed: every
// edge shared by exactly two triangles (Mesh::edge_stats: no boundary, no non-manifold edge).
#include <granule/core/error.hpp>
#include <granule/core/types.hpp>
#include <granule/geometry/mesh.hpp>
#include <granule/insert/random.hpp>
#include <granule/insert/region.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace granule::insert {

class MeshRegion {
 public:
  /// The inside of `mesh` (closed) in its current pose.
  explicit MeshRegion(Mesh mesh) : mesh_(std::move(mesh)) {
    const auto st = mesh_.edge_stats();
    if (mesh_.triangle_count() == 0)
      throw InputError("mesh region", "0 triangles", "an insertion region needs a closed mesh");
    if (st.boundary != 0 || st.nonmanifold != 0)
      throw InputError("mesh region",
                       std::to_string(st.boundary) + " open and " + std::to_string(st.nonmanifold) + " non-manifold edges",
                       "an insertion region needs a closed mesh (every edge shared by two triangles)");
    tris_.reserve(mesh_.triangle_count());
    for (std::size_t f = 0; f < mesh_.triangle_count(); ++f) tris_.push_back(mesh_.triangle(f));
    std::tie(lo_, hi_) = mesh_.bounds();
    scale_ = (hi_ - lo_).norm();
    build_columns();
    volume_ = oriented_volume();
  }

  std::string name() const { return "mesh"; }
  double volume() const { return volume_; }
  std::pair<Vec3, Vec3> bounds() const { return {lo_, hi_}; }
  const Mesh& mesh() const { return mesh_; }

  /// Ray-parity test of a point (false when the ray is ambiguous or the point on the surface).
  bool inside(const Vec3& p) const { return parity(p) == 1; }
  /// The sphere (c, r) lies wholly inside: c inside and no triangle closer than r.
  bool contains(const Vec3& c, double r) const {
    if (!inside(c)) return false;
    bool hit = false;
    mesh_.for_each_contact(c, r, [&](const WallContact&) { hit = true; });
    return !hit;
  }
  std::optional<Vec3> sample(double r, Engine& g) const {
    Vec3 c;
    for (int k = 0; k < 3; ++k) {
      const double span = hi_[k] - lo_[k] - 2 * r;
      if (span < 0) return std::nullopt;
      c[k] = lo_[k] + r + uniform01(g) * span;
    }
    if (!contains(c, r)) return std::nullopt;
    return c;
  }

 private:
  static double cross2(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

  void build_columns() {
    const std::size_t nt = tris_.size();
    const double wx = std::max(hi_.x() - lo_.x(), 1e-300), wy = std::max(hi_.y() - lo_.y(), 1e-300);
    // about one column per triangle, square columns
    const double cell = std::sqrt(wx * wy / static_cast<double>(std::max<std::size_t>(nt, 1)));
    nx_ = std::clamp(static_cast<int>(std::ceil(wx / cell)), 1, 4096);
    ny_ = std::clamp(static_cast<int>(std::ceil(wy / cell)), 1, 4096);
    cx_ = wx / nx_, cy_ = wy / ny_;
    std::vector<std::uint32_t> count(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
    auto for_cells = [&](std::size_t f, auto&& fn) {
      const auto& t = tris_[f];
      const double x0 = std::min({t[0].x(), t[1].x(), t[2].x()}), x1 = std::max({t[0].x(), t[1].x(), t[2].x()});
      const double y0 = std::min({t[0].y(), t[1].y(), t[2].y()}), y1 = std::max({t[0].y(), t[1].y(), t[2].y()});
      const int i0 = column_x(x0), i1 = column_x(x1), j0 = column_y(y0), j1 = column_y(y1);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) fn(static_cast<std::size_t>(j) * nx_ + i);
    };
    for (std::size_t f = 0; f < nt; ++f) for_cells(f, [&](std::size_t c) { ++count[c + 1]; });
    for (std::size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
    start_ = count;
    items_.assign(start_.back(), 0);
    for (std::size_t f = 0; f < nt; ++f)
      for_cells(f, [&](std::size_t c) { items_[count[c]++] = static_cast<std::uint32_t>(f); });
  }
  int column_x(double x) const { return std::clamp(static_cast<int>(std::floor((x - lo_.x()) / cx_)), 0, nx_ - 1); }
  int column_y(double y) const { return std::clamp(static_cast<int>(std::floor((y - lo_.y()) / cy_)), 0, ny_ - 1); }

  /// 1 inside, 0 outside, -1 ambiguous (ray within round-off of an edge, or p on the surface).
  int parity(const Vec3& p) const {
    if ((p.array() <= lo_.array()).any() || (p.array() >= hi_.array()).any()) return 0;
    const std::size_t col = static_cast<std::size_t>(column_y(p.y())) * nx_ + column_x(p.x());
    const double tol = 1e-12 * scale_ * scale_;
    int crossings = 0;
    for (std::uint32_t m = start_[col]; m < start_[col + 1]; ++m) {
      const auto& t = tris_[items_[m]];
      const Vec3 &a = t[0], &b = t[1], &c = t[2];
      const double area = cross2(b.x() - a.x(), b.y() - a.y(), c.x() - a.x(), c.y() - a.y());
      if (std::abs(area) <= tol) continue;  // vertical: met by the ray only along edges
      const double s = area > 0 ? 1.0 : -1.0;
      const double e0 = s * cross2(b.x() - a.x(), b.y() - a.y(), p.x() - a.x(), p.y() - a.y());  // weight of c
      const double e1 = s * cross2(c.x() - b.x(), c.y() - b.y(), p.x() - b.x(), p.y() - b.y());  // of a
      const double e2 = s * cross2(a.x() - c.x(), a.y() - c.y(), p.x() - c.x(), p.y() - c.y());  // of b
      if (e0 < -tol || e1 < -tol || e2 < -tol) continue;  // clearly outside the projection
      if (e0 <= tol || e1 <= tol || e2 <= tol) return -1;  // on a projected edge or vertex
      const double z = (e1 * a.z() + e2 * b.z() + e0 * c.z()) / (s * area);
      if (std::abs(z - p.z()) <= 1e-12 * scale_) return -1;  // on the surface
      if (z > p.z()) ++crossings;
    }
    return crossings % 2;
  }

  double oriented_volume() const {
    double v = 0;
    const double eps = 1e-7 * scale_;
    for (const auto& t : tris_) {
      const Vec3 n = (t[1] - t[0]).cross(t[2] - t[0]);
      if (!(n.norm() > 0)) continue;
      const Vec3 g = (t[0] + t[1] + t[2]) / 3.0, u = n.normalized();
      int sign = 1;  // +1: n points outwards
      const int front = parity(g + eps * u);
      if (front >= 0) {
        sign = front == 1 ? -1 : 1;
      } else {
        const int back = parity(g - eps * u);
        if (back >= 0) sign = back == 1 ? 1 : -1;
      }
      v += sign * t[0].dot(t[1].cross(t[2])) / 6.0;
    }
    return std::abs(v);
  }

  Mesh mesh_;
  std::vector<std::array<Vec3, 3>> tris_;
  Vec3 lo_ = Vec3::Zero(), hi_ = Vec3::Zero();
  double scale_ = 1.0, cx_ = 1.0, cy_ = 1.0, volume_ = 0.0;
  int nx_ = 1, ny_ = 1;
  std::vector<std::uint32_t> start_, items_;
};

static_assert(InsertionRegion<MeshRegion>);

}  // namespace granule::insert
