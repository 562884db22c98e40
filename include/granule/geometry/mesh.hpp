// SPDX-License-Identifier: MIT
#pragma once
// Mesh: a triangle-mesh wall (an STL funnel, hopper, blade or plate), two-sided, static in its
// own body frame and moved rigidly by a prescribed pose and velocity.
//
// Contact method ("one contact per patch, by distance to the patch"):
//  1. At build, coincident vertices are welded, the triangles are oriented consistently across
//     manifold edges, and every edge is classified by its dihedral angle as smooth (within
//     smooth_angle of flat: coplanar triangles, tessellation creases of curved walls) or sharp,
//     convex or concave as seen from the front. The two sides of every triangle are nodes of a
//     graph: across a smooth edge front joins front and back joins back; across a sharp edge only
//     the sides that see it as convex join. The connected components ("patches") are the pieces
//     of surface that are flat, convex or smooth as seen from one side; sharp concave edges (the
//     cone-cylinder junction of a funnel, the inside corners of a box) separate patches. This is
//     the convex-connectivity idea of the feature-based sphere-mesh methods, which keep one
//     contact for a flat or convex neighbourhood and separate ones across concave features
//     (Kremmer & Favier 2001, Int. J. Numer. Meth. Eng. 51:1407; Su, Gu & Xu 2011, Chem. Eng.
//     Sci. 66:6069; Hu et al. 2013, Int. J. Numer. Meth. Eng. 94:787; cf. the deactivation of
//     edges between near-coplanar triangles in LIGGGHTS' tri_mesh): a sphere touching a flat or
//     convex patch has ONE contact, whichever triangles, edges or vertices of it it overlaps.
//  2. Per query: every triangle within the sphere (found through a uniform grid built once over
//     the body-frame triangles) gives its closest point (Voronoi-region test, Ericson 2005,
//     Real-Time Collision Detection sec. 5.1.5) and the feature it lies on (vertex, edge, face).
//     The side of the surface the centre is on is decided at the nearest candidate in the star
//     of that feature, by the face normal or by the angle-weighted pseudo-normal of the edge or
//     vertex (Baerentzen & Aanaes 2005, IEEE TVCG 11:243, doi:10.1109/TVCG.2005.49), so a sphere
//     beside a convex ridge is not taken to lie behind the far face.
//  3. Each patch touched gives the contact of its nearest candidate: normal from that point to
//     the centre, overlap r - distance. On a flat triangulated plane this is the analytic plane
//     contact to round-off wherever the foot lies (face, edge or vertex: the face-region distance
//     is computed as the Plane computes it); over a convex edge it is the rounded-edge contact;
//     at a sharp concave edge each patch gives its own contact, exactly like two analytic walls
//     meeting there. The overlap is the distance from the centre to the patch, so forces are
//     continuous as a sphere moves over the mesh (no jump at seams). A further contact on the
//     same patch is reported only at another local minimum of the distance lying more than r
//     from the first (a sphere in a narrow smooth pipe touching both sides), at most
//     max_touches_per_patch.
//  4. The contact key is patch * max_touches_per_patch + ordinal, so tangential and rolling
//     history survive sliding across any number of triangles of one patch; crossing a sharp
//     concave edge starts a new contact, as a sphere meeting a new face does.
// Limits: triangles joined only at a vertex or across non-manifold edges (3+ triangles) are
// separate patches; a sphere wrapping round an open boundary edge (a rim) changes side, and so
// key, where it crosses the plane of the rim face; with several touches on one patch the
// ordinals follow the distance, so two equidistant touches may swap histories.
//
// Motion: body-frame vertices x_b map to world x = R x_b + t. advance(dt) moves the mesh with
// the prescribed linear velocity of its rotation centre and angular velocity about it (exact for
// constant velocities); WallContact::velocity = v + w x (point - centre). Call advance once per
// step (for instance in the run() observer) with the simulation's dt.
//
// Entry point for a Hall funnel from the LIGGGHTS reference case's files (STL in metres):
//   Mesh funnel = Mesh::from_stl("geom/funnel.stl");          // or from_stl(path, 1e-3) for mm
//   WallId w = sim.add_wall(funnel, steel);                    // Simulation<..., MeshWalls>
#include <granule/core/error.hpp>
#include <granule/core/types.hpp>
#include <granule/geometry/wall_contact.hpp>
#include <granule/geometry/wall_set.hpp>
#include <granule/io/stl.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <memory>
#include <numeric>
#include <string>
#include <string_view>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

namespace granule {

/// Build options of a Mesh.
struct MeshOptions {
  /// Vertices closer than this are one vertex [m]; < 0: 1e-9 times the bounding-box diagonal.
  double weld_tolerance = -1.0;
  /// Edges whose dihedral angle deviates from flat by at most this are smooth [rad]: both sides
  /// of the two triangles belong to the same patches. Sharper edges join only their convex side.
  /// The default (10 deg) makes the tessellation creases of curved walls (5 deg for a 72-gon)
  /// smooth and keeps real corners (the 30 deg cone-cylinder junction of a Hall funnel, a box)
  /// sharp. 0 gives a purely faceted wall (every concave crease gives separate contacts).
  double smooth_angle = 10.0 * pi / 180.0;
  /// Edge of the acceleration grid's cubic cells [m]; <= 0: the mean triangle extent, enlarged
  /// if needed to keep the cell count below 4 per triangle (+4096).
  double cell_size = 0.0;
};

namespace detail {

/// Closest point of triangle (a, b, c) to p and the feature it lies on:
/// 0, 1, 2 vertex a, b, c; 3 edge ab; 4 edge bc; 5 edge ca; 6 face interior.
/// Voronoi-region classification, Ericson (2005) Real-Time Collision Detection, sec. 5.1.5.
inline int closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                                     Vec3& q) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) {
    q = a;
    return 0;
  }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) {
    q = b;
    return 1;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    q = a + (d1 / (d1 - d3)) * ab;
    return 3;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) {
    q = c;
    return 2;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    q = a + (d2 / (d2 - d6)) * ac;
    return 5;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {
    q = b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    return 4;
  }
  const double inv = 1.0 / (va + vb + vc);
  q = a + (vb * inv) * ab + (vc * inv) * ac;
  return 6;
}

/// The immutable, shared part of a Mesh: topology, patches and the grid (body frame).
struct MeshGeometry {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> tris;    // oriented consistently where possible
  std::vector<Vec3> tri_normal;                      // unit, from the (oriented) vertex order
  std::vector<std::array<std::uint32_t, 3>> tri_edge;  // edge ids of v0v1, v1v2, v2v0
  std::vector<std::array<std::uint32_t, 2>> patch;   // patch id of the front and back side
  std::vector<Vec3> edge_pseudo_normal;              // sum of the incident oriented normals
  std::vector<std::uint8_t> edge_manifold;           // 2 consistently oriented triangles
  std::vector<Vec3> vertex_pseudo_normal;            // angle-weighted
  std::vector<std::uint32_t> edge_start, edge_tris;  // edge -> triangles (CSR)
  std::vector<std::uint32_t> vertex_start, vertex_tris;  // vertex -> triangles (CSR)
  std::uint32_t patch_count = 0;
  std::size_t smooth_edges = 0, convex_edges = 0, concave_edges = 0, boundary_edges = 0,
              nonmanifold_edges = 0, duplicates_removed = 0;
  // uniform grid over the triangles' boxes
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
  double cell = 1.0;
  std::array<int, 3> dims{1, 1, 1};
  std::vector<std::uint32_t> cell_start, cell_tris;
  std::vector<std::array<int, 3>> tri_cell_lo;  // first cell of each triangle's box

  std::array<int, 3> cell_of(const Vec3& x) const {
    std::array<int, 3> c;
    for (int k = 0; k < 3; ++k)
      c[k] = std::clamp(static_cast<int>(std::floor((x[k] - lo[k]) / cell)), 0, dims[k] - 1);
    return c;
  }
  std::size_t flat_index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * dims[1] + j) * dims[0] + i;
  }
};

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : p_(n) { std::iota(p_.begin(), p_.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (p_[x] != x) x = p_[x] = p_[p_[x]];
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) p_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::uint32_t> p_;
};

inline std::shared_ptr<const MeshGeometry> build_mesh_geometry(
    const std::vector<std::array<Vec3, 3>>& soup, const MeshOptions& opt) {
  using detail::to_text;
  if (soup.empty()) throw InputError("mesh", "0 triangles", "a Mesh needs at least one triangle");
  auto g = std::make_shared<MeshGeometry>();
  Vec3 blo = Vec3::Constant(std::numeric_limits<double>::infinity()), bhi = -blo;
  for (const auto& t : soup)
    for (const Vec3& v : t) {
      if (!v.allFinite()) throw InputError("mesh", to_text(v.transpose()), "non-finite vertex");
      blo = blo.cwiseMin(v);
      bhi = bhi.cwiseMax(v);
    }
  const double diag = (bhi - blo).norm();
  const double tol = opt.weld_tolerance >= 0.0 ? opt.weld_tolerance : 1e-9 * diag;
  if (!(std::isfinite(opt.smooth_angle) && opt.smooth_angle >= 0.0 && opt.smooth_angle < pi / 2))
    throw InputError("smooth_angle", to_text(opt.smooth_angle), "must lie in [0, pi/2) [rad]");

  // ---- weld vertices (hash on cells of the tolerance; neighbours checked)
  const double wcell = tol > 0.0 ? 2.0 * tol : 1.0;
  auto cell_key = [&](const Vec3& v, int dx, int dy, int dz) {
    const auto q = [&](int k, int d) {
      return static_cast<std::int64_t>(std::floor((v[k] - blo[k]) / wcell)) + d;
    };
    return static_cast<std::uint64_t>(q(0, dx)) * 73856093ull ^
           static_cast<std::uint64_t>(q(1, dy)) * 19349663ull ^
           static_cast<std::uint64_t>(q(2, dz)) * 83492791ull;
  };
  std::unordered_multimap<std::uint64_t, std::uint32_t> where;
  where.reserve(3 * soup.size());
  auto weld = [&](const Vec3& v) -> std::uint32_t {
    if (tol > 0.0) {
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            auto [b, e] = where.equal_range(cell_key(v, dx, dy, dz));
            for (auto it = b; it != e; ++it)
              if ((g->vertices[it->second] - v).norm() <= tol) return it->second;
          }
    } else {
      auto [b, e] = where.equal_range(cell_key(v, 0, 0, 0));
      for (auto it = b; it != e; ++it)
        if (g->vertices[it->second] == v) return it->second;
    }
    const auto id = static_cast<std::uint32_t>(g->vertices.size());
    g->vertices.push_back(v);
    where.emplace(cell_key(v, 0, 0, 0), id);
    return id;
  };
  {
    std::vector<std::array<std::uint32_t, 3>> sorted_seen;
    for (std::size_t f = 0; f < soup.size(); ++f) {
      std::array<std::uint32_t, 3> t{weld(soup[f][0]), weld(soup[f][1]), weld(soup[f][2])};
      if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0] ||
          (g->vertices[t[1]] - g->vertices[t[0]])
                  .cross(g->vertices[t[2]] - g->vertices[t[0]])
                  .squaredNorm() == 0.0)
        throw InputError("mesh", "triangle " + std::to_string(f),
                         "degenerate after welding vertices closer than " + to_text(tol) + " m");
      g->tris.push_back(t);
    }
    // drop exact duplicates (same three vertices): they would double the force
    std::vector<std::pair<std::array<std::uint32_t, 3>, std::uint32_t>> keyed;
    for (std::uint32_t f = 0; f < g->tris.size(); ++f) {
      auto k = g->tris[f];
      std::sort(k.begin(), k.end());
      keyed.push_back({k, f});
    }
    std::sort(keyed.begin(), keyed.end());
    std::vector<std::uint8_t> keep(g->tris.size(), 1);
    for (std::size_t k = 1; k < keyed.size(); ++k)
      if (keyed[k].first == keyed[k - 1].first) keep[keyed[k].second] = 0;
    std::vector<std::array<std::uint32_t, 3>> kept;
    for (std::size_t f = 0; f < g->tris.size(); ++f)
      if (keep[f]) kept.push_back(g->tris[f]);
    g->duplicates_removed = g->tris.size() - kept.size();
    g->tris.swap(kept);
  }
  const std::size_t nt = g->tris.size();
  const std::size_t nv = g->vertices.size();

  // ---- edges: (min vertex, max vertex) -> triangles
  struct HalfEdge {
    std::uint32_t lo, hi, tri, local;
  };
  auto build_edges = [&] {
    std::vector<HalfEdge> he;
    he.reserve(3 * nt);
    for (std::uint32_t f = 0; f < nt; ++f)
      for (std::uint32_t k = 0; k < 3; ++k) {
        const std::uint32_t a = g->tris[f][k], b = g->tris[f][(k + 1) % 3];
        he.push_back({std::min(a, b), std::max(a, b), f, k});
      }
    std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) {
      return std::tie(x.lo, x.hi, x.tri) < std::tie(y.lo, y.hi, y.tri);
    });
    g->tri_edge.assign(nt, {0, 0, 0});
    g->edge_start.clear();
    g->edge_tris.clear();
    std::uint32_t e = 0;
    for (std::size_t k = 0; k < he.size(); ++e) {
      g->edge_start.push_back(static_cast<std::uint32_t>(g->edge_tris.size()));
      std::size_t m = k;
      while (m < he.size() && he[m].lo == he[k].lo && he[m].hi == he[k].hi) {
        g->tri_edge[he[m].tri][he[m].local] = e;
        g->edge_tris.push_back(he[m].tri);
        ++m;
      }
      k = m;
    }
    g->edge_start.push_back(static_cast<std::uint32_t>(g->edge_tris.size()));
  };
  build_edges();
  const std::size_t ne = g->edge_start.size() - 1;
  // does triangle f run along edge (a -> b)?
  auto runs = [&](std::uint32_t f, std::uint32_t a, std::uint32_t b) {
    const auto& t = g->tris[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] == a && t[(k + 1) % 3] == b) return true;
    return false;
  };
  auto edge_vertices = [&](std::uint32_t e, std::uint32_t f) {
    for (int k = 0; k < 3; ++k)
      if (g->tri_edge[f][k] == e)
        return std::pair{g->tris[f][k], g->tris[f][(k + 1) % 3]};
    return std::pair{0u, 0u};
  };

  // ---- consistent orientation: flood fill over manifold edges, flipping as needed
  {
    std::vector<std::int8_t> flip(nt, -1);
    std::vector<std::uint32_t> stack;
    for (std::uint32_t seed = 0; seed < nt; ++seed) {
      if (flip[seed] >= 0) continue;
      flip[seed] = 0;
      stack.push_back(seed);
      while (!stack.empty()) {
        const std::uint32_t f = stack.back();
        stack.pop_back();
        for (int k = 0; k < 3; ++k) {
          const std::uint32_t e = g->tri_edge[f][k];
          if (g->edge_start[e + 1] - g->edge_start[e] != 2) continue;
          const std::uint32_t o = g->edge_tris[g->edge_start[e]] == f
                                      ? g->edge_tris[g->edge_start[e] + 1]
                                      : g->edge_tris[g->edge_start[e]];
          auto [a, b] = edge_vertices(e, f);
          if (flip[f]) std::swap(a, b);
          // consistent neighbours run along the shared edge in opposite directions
          const std::int8_t want = runs(o, a, b) ? 1 : 0;
          if (flip[o] < 0) {
            flip[o] = want;
            stack.push_back(o);
          }
        }
      }
    }
    for (std::size_t f = 0; f < nt; ++f)
      if (flip[f] == 1) std::swap(g->tris[f][1], g->tris[f][2]);
    build_edges();  // local edge numbering changed with the flips
  }

  g->tri_normal.resize(nt);
  for (std::size_t f = 0; f < nt; ++f) {
    const auto& t = g->tris[f];
    g->tri_normal[f] = (g->vertices[t[1]] - g->vertices[t[0]])
                           .cross(g->vertices[t[2]] - g->vertices[t[0]])
                           .normalized();
  }

  // ---- classify edges; join triangle sides into patches; pseudo-normals
  UnionFind uf(2 * nt);
  g->edge_pseudo_normal.assign(ne, Vec3::Zero());
  g->edge_manifold.assign(ne, 0);
  
  for (std::uint32_t e = 0; e < ne; ++e) {
    const std::uint32_t cnt = g->edge_start[e + 1] - g->edge_start[e];
    for (std::uint32_t k = g->edge_start[e]; k < g->edge_start[e + 1]; ++k)
      g->edge_pseudo_normal[e] += g->tri_normal[g->edge_tris[k]];
    if (cnt == 1) {
      ++g->boundary_edges;
      continue;
    }
    const std::uint32_t fa = g->edge_tris[g->edge_start[e]], fb = g->edge_tris[g->edge_start[e] + 1];
    const auto [a, b] = edge_vertices(e, fa);
    if (cnt > 2 || !runs(fb, b, a)) {  // non-manifold, or orientation conflict (non-orientable)
      ++g->nonmanifold_edges;
      continue;
    }
    g->edge_manifold[e] = 1;
    // fold angle of fb relative to fa's plane, seen from fa's front
    const Vec3& pa = g->vertices[a];
    const Vec3 dir = (g->vertices[b] - pa).normalized();
    std::uint32_t ob = 0;
    for (auto v : g->tris[fb])
      if (v != a && v != b) ob = v;
    std::uint32_t oa = 0;
    for (auto v : g->tris[fa])
      if (v != a && v != b) oa = v;
    Vec3 wb = g->vertices[ob] - pa;
    wb -= wb.dot(dir) * dir;
    Vec3 ua = g->vertices[oa] - pa;
    ua -= ua.dot(dir) * dir;
    ua.normalize();
    const double h = wb.dot(g->tri_normal[fa]);     // height of fb's far vertex over fa
    const double along = -wb.dot(ua);               // > 0: fb continues away from fa
    const double ang = std::atan2(h, along);        // 0 flat, < 0 convex, > 0 concave (front)
    const std::uint32_t fa_front = 2 * fa, fa_back = 2 * fa + 1;
    const std::uint32_t fb_front = 2 * fb, fb_back = 2 * fb + 1;
    if (std::abs(ang) <= opt.smooth_angle) {
      ++g->smooth_edges;
      uf.unite(fa_front, fb_front);
      uf.unite(fa_back, fb_back);
    } else if (ang < 0) {
      ++g->convex_edges;
      uf.unite(fa_front, fb_front);
    } else {
      ++g->concave_edges;
      uf.unite(fa_back, fb_back);
    }
  }
  g->patch.resize(nt);
  {
    std::vector<std::uint32_t> id(2 * nt, std::numeric_limits<std::uint32_t>::max());
    std::uint32_t next = 0;
    for (std::uint32_t s = 0; s < 2 * nt; ++s) {
      const std::uint32_t r = uf.find(s);
      if (id[r] == std::numeric_limits<std::uint32_t>::max()) id[r] = next++;
      g->patch[s / 2][s % 2] = id[r];
    }
    g->patch_count = next;
  }
  // vertex -> triangles, angle-weighted pseudo-normals
  g->vertex_start.assign(nv + 1, 0);
  for (const auto& t : g->tris)
    for (auto v : t) ++g->vertex_start[v + 1];
  for (std::size_t v = 0; v < nv; ++v) g->vertex_start[v + 1] += g->vertex_start[v];
  g->vertex_tris.resize(3 * nt);
  {
    std::vector<std::uint32_t> fill(g->vertex_start.begin(), g->vertex_start.end() - 1);
    for (std::uint32_t f = 0; f < nt; ++f)
      for (auto v : g->tris[f]) g->vertex_tris[fill[v]++] = f;
  }
  g->vertex_pseudo_normal.assign(nv, Vec3::Zero());
  for (std::uint32_t f = 0; f < nt; ++f)
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = g->vertices[g->tris[f][k]];
      const Vec3 u = (g->vertices[g->tris[f][(k + 1) % 3]] - p).normalized();
      const Vec3 w = (g->vertices[g->tris[f][(k + 2) % 3]] - p).normalized();
      const double angle = std::acos(std::clamp(u.dot(w), -1.0, 1.0));
      g->vertex_pseudo_normal[g->tris[f][k]] += angle * g->tri_normal[f];
    }

  // ---- grid
  g->lo = blo;
  g->hi = bhi;
  double mean_extent = 0.0;
  for (const auto& t : g->tris) {
    Vec3 a = g->vertices[t[0]], b = a;
    for (auto v : t) {
      a = a.cwiseMin(g->vertices[v]);
      b = b.cwiseMax(g->vertices[v]);
    }
    mean_extent += (b - a).maxCoeff();
  }
  mean_extent /= static_cast<double>(nt);
  double cell = opt.cell_size > 0.0 ? opt.cell_size : mean_extent;
  if (!(cell > 0.0)) cell = std::max(diag, 1e-300);
  const Vec3 span = bhi - blo;
  const double max_cells = 4.0 * static_cast<double>(nt) + 4096.0;
  auto count = [&](double h) {
    double c = 1.0;
    for (int k = 0; k < 3; ++k) c *= std::floor(span[k] / h) + 1.0;
    return c;
  };
  if (opt.cell_size <= 0.0)
    while (count(cell) > max_cells) cell *= 1.25;
  g->cell = cell;
  for (int k = 0; k < 3; ++k) g->dims[k] = static_cast<int>(std::floor(span[k] / cell)) + 1;
  const std::size_t ncell = static_cast<std::size_t>(g->dims[0]) * g->dims[1] * g->dims[2];
  g->cell_start.assign(ncell + 1, 0);
  g->tri_cell_lo.resize(nt);
  std::vector<std::array<int, 3>> chi(nt);
  for (std::uint32_t f = 0; f < nt; ++f) {
    Vec3 a = g->vertices[g->tris[f][0]], b = a;
    for (auto v : g->tris[f]) {
      a = a.cwiseMin(g->vertices[v]);
      b = b.cwiseMax(g->vertices[v]);
    }
    g->tri_cell_lo[f] = g->cell_of(a);
    chi[f] = g->cell_of(b);
    for (int k = g->tri_cell_lo[f][2]; k <= chi[f][2]; ++k)
      for (int j = g->tri_cell_lo[f][1]; j <= chi[f][1]; ++j)
        for (int i = g->tri_cell_lo[f][0]; i <= chi[f][0]; ++i) ++g->cell_start[g->flat_index(i, j, k) + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) g->cell_start[c + 1] += g->cell_start[c];
  g->cell_tris.resize(g->cell_start[ncell]);
  {
    std::vector<std::uint32_t> fill(g->cell_start.begin(), g->cell_start.end() - 1);
    for (std::uint32_t f = 0; f < nt; ++f)
      for (int k = g->tri_cell_lo[f][2]; k <= chi[f][2]; ++k)
        for (int j = g->tri_cell_lo[f][1]; j <= chi[f][1]; ++j)
          for (int i = g->tri_cell_lo[f][0]; i <= chi[f][0]; ++i)
            g->cell_tris[fill[g->flat_index(i, j, k)]++] = f;
  }
  return g;
}

/// One triangle within the sphere, during a query.
struct MeshCandidate {
  std::uint32_t tri;
  std::int32_t feature;  // see closest_point_on_triangle
  double dist2;
  Vec3 point;            // body frame
  std::uint32_t patch;
  bool accepted;
};

}  // namespace detail

class Mesh {
 public:
  static constexpr std::string_view name = "mesh";
  /// Contact keys are patch * max_touches_per_patch + ordinal (0 for the nearest touch).
  static constexpr std::uint32_t max_touches_per_patch = 4;

  /// An empty mesh (touches nothing).
  Mesh() = default;
  /// Builds the mesh from triangles given in its body frame [m] (the initial pose is identity).
  explicit Mesh(const std::vector<std::array<Vec3, 3>>& triangles, const MeshOptions& opt = {})
      : geo_(detail::build_mesh_geometry(triangles, opt)) {}
  explicit Mesh(const TriangleSoup& soup, const MeshOptions& opt = {}) : Mesh(soup.triangles, opt) {}

  /// Reads an STL file (ASCII or binary); `scale` converts file units to metres.
  static Mesh from_stl(const std::string& path, double scale = 1.0, const MeshOptions& opt = {}) {
    StlOptions so;
    so.scale = scale;
    return Mesh(read_stl(path, so), opt);
  }

  // ---- the Wall interface ----------------------------------------------------------------
  /// Reports one contact per touched patch, in ascending key (patch id) order.
  template <class F>
  void for_each_contact(const Vec3& centre, double radius, F&& emit) const {
    if (!geo_) return;
    const detail::MeshGeometry& g = *geo_;
    const Vec3 c = rotation_.transpose() * (centre - translation_);  // body frame
    for (int k = 0; k < 3; ++k)
      if (c[k] + radius < g.lo[k] || c[k] - radius > g.hi[k]) return;
    auto& cand = scratch();
    cand.clear();
    const auto clo = g.cell_of(c - Vec3::Constant(radius));
    const auto chi = g.cell_of(c + Vec3::Constant(radius));
    const double r2 = radius * radius;
    for (int k = clo[2]; k <= chi[2]; ++k)
      for (int j = clo[1]; j <= chi[1]; ++j)
        for (int i = clo[0]; i <= chi[0]; ++i) {
          const std::size_t cell = g.flat_index(i, j, k);
          for (std::uint32_t m = g.cell_start[cell]; m < g.cell_start[cell + 1]; ++m) {
            const std::uint32_t f = g.cell_tris[m];
            // visit a triangle once: in the first cell shared by its box and the query box
            const auto& tl = g.tri_cell_lo[f];
            if (std::max(tl[0], clo[0]) != i || std::max(tl[1], clo[1]) != j ||
                std::max(tl[2], clo[2]) != k)
              continue;
            const auto& t = g.tris[f];
            const Vec3& a = g.vertices[t[0]];
            Vec3 q;
            const int feature =
                detail::closest_point_on_triangle(c, a, g.vertices[t[1]], g.vertices[t[2]], q);
            double d2;
            if (feature == 6) {  // the plane distance, as an analytic Plane computes it
              const double h = (c - a).dot(g.tri_normal[f]);
              d2 = h * h;
              q = c - h * g.tri_normal[f];
            } else {
              d2 = (c - q).squaredNorm();
            }
            if (d2 < r2) cand.push_back({f, feature, d2, q, 0, false});
          }
        }
    if (cand.empty()) return;
    // side of each candidate from the nearest candidate in the star of its feature (the star's
    // triangles all lie within the sphere too; candidates sorted by triangle for the look-up)
    std::sort(cand.begin(), cand.end(), [](const auto& x, const auto& y) { return x.tri < y.tri; });
    auto& near = nearest_scratch();
    near.clear();
    for (const auto& k : cand) near.push_back({k.tri, k.dist2});
    for (auto& k : cand) {
      const detail::MeshCandidate* best = &k;
      if (k.feature != 6) {
        for_each_star_triangle(g, k, [&](std::uint32_t f) {
          const auto it = std::lower_bound(cand.begin(), cand.end(), f,
                                           [](const auto& o, std::uint32_t q) { return o.tri < q; });
          if (it != cand.end() && it->tri == f &&
              (it->dist2 < best->dist2 || (it->dist2 == best->dist2 && it->tri < best->tri)))
            best = &*it;
        });
      }
      const bool front = side_value(g, *best, c) >= 0.0;
      k.patch = g.patch[k.tri][front ? 0 : 1];
    }
    // per patch: the nearest candidate, plus any further local minimum of the distance lying
    // farther than r from those already taken (a sphere touching a concave patch twice)
    std::sort(cand.begin(), cand.end(), [](const auto& x, const auto& y) {
      return std::tie(x.patch, x.dist2, x.tri) < std::tie(y.patch, y.dist2, y.tri);
    });
    std::size_t first = 0;
    std::uint32_t ordinal = 0;
    for (std::size_t m = 0; m < cand.size(); ++m) {
      const auto& k = cand[m];
      if (m == 0 || k.patch != cand[m - 1].patch) {
        first = m;
        ordinal = 0;
      } else {
        if (ordinal >= max_touches_per_patch) continue;
        bool apart = true;
        for (std::size_t o = first; o < m && apart; ++o)
          apart = !cand[o].accepted || (cand[o].point - k.point).squaredNorm() > r2;
        if (!apart || !is_local_minimum(g, near, k)) continue;
      }
      cand[m].accepted = true;
      const double dist = std::sqrt(k.dist2);
      Vec3 n;
      if (k.feature == 6) {
        n = (c - g.vertices[g.tris[k.tri][0]]).dot(g.tri_normal[k.tri]) >= 0.0
                ? g.tri_normal[k.tri]
                : Vec3(-g.tri_normal[k.tri]);
      } else if (dist > 1e-12 * radius) {
        n = (c - k.point) / dist;
      } else {  // centre on an edge or vertex: the side's face normal
        n = k.patch == g.patch[k.tri][0] ? g.tri_normal[k.tri] : Vec3(-g.tri_normal[k.tri]);
      }
      WallContact wc;
      wc.normal = rotation_ * n;
      wc.overlap = radius - dist;
      wc.point = rotation_ * k.point + translation_;
      wc.velocity = velocity_ + angular_velocity_.cross(wc.point - rotation_centre_);
      wc.key = k.patch * max_touches_per_patch + ordinal++;
      emit(wc);
    }
  }

  // ---- motion -------------------------------------------------------------------------------
  /// Prescribed velocity of the rotation centre [m/s].
  void set_velocity(const Vec3& v) { velocity_ = v; }
  /// Prescribed angular velocity [rad/s] about `centre` (world frame, moves with the velocity).
  void set_angular_velocity(const Vec3& w, const Vec3& centre) {
    angular_velocity_ = w;
    rotation_centre_ = centre;
  }
  /// Moves the mesh over dt with the prescribed velocities (exact for constant ones).
  void advance(double dt) {
    const double angle = angular_velocity_.norm() * dt;
    if (angle > 0.0) {
      const Eigen::Matrix3d q =
          Eigen::AngleAxisd(angle, angular_velocity_.normalized()).toRotationMatrix();
      rotation_ = q * rotation_;
      translation_ = q * (translation_ - rotation_centre_) + rotation_centre_;
    }
    translation_ += velocity_ * dt;
    rotation_centre_ += velocity_ * dt;
  }
  /// Sets the pose: world = rotation * body + translation (rotation must be orthonormal).
  void set_pose(const Eigen::Matrix3d& rotation, const Vec3& translation) {
    rotation_ = rotation;
    translation_ = translation;
  }
  /// Shifts the mesh (and its rotation centre) by d [m].
  void translate(const Vec3& d) {
    translation_ += d;
    rotation_centre_ += d;
  }
  const Eigen::Matrix3d& rotation() const { return rotation_; }
  const Vec3& translation() const { return translation_; }
  const Vec3& velocity() const { return velocity_; }
  const Vec3& angular_velocity() const { return angular_velocity_; }

  /// Checkpoint hooks (io/checkpoint.hpp): the pose and velocities; the geometry itself is
  /// rebuilt by the program, and its triangle count is checked.
  template <class Writer>
  void write_state(Writer& w) const {
    w.template put<std::uint64_t>(triangle_count());
    w.put_array(rotation_.data(), 9);
    for (const Vec3* v : {&translation_, &velocity_, &angular_velocity_, &rotation_centre_})
      w.put_array(v->data(), 3);
  }
  template <class Reader>
  void read_state(Reader& r) {
    if (r.template get<std::uint64_t>() != triangle_count())
      throw Error("checkpoint: mesh wall has another triangle count than in the checkpoint");
    r.get_array(rotation_.data(), 9, "mesh pose");
    for (Vec3* v : {&translation_, &velocity_, &angular_velocity_, &rotation_centre_})
      r.get_array(v->data(), 3, "mesh pose");
  }

  // ---- inspection -----------------------------------------------------------------------------
  std::size_t triangle_count() const { return geo_ ? geo_->tris.size() : 0; }
  std::size_t vertex_count() const { return geo_ ? geo_->vertices.size() : 0; }
  /// Number of patches (flat/convex connected pieces of one side); contact keys are < this.
  std::size_t patch_count() const { return geo_ ? geo_->patch_count : 0; }
  /// Edge counts by class (smooth: within smooth_angle of flat; convex and concave: sharper, as
  /// seen from the front of the first incident triangle; boundary: 1 triangle; non-manifold: 3+
  /// triangles or inconsistently oriented).
  struct EdgeStats {
    std::size_t smooth, convex, concave, boundary, nonmanifold;
  };
  EdgeStats edge_stats() const {
    if (!geo_) return {0, 0, 0, 0, 0};
    return {geo_->smooth_edges, geo_->convex_edges, geo_->concave_edges, geo_->boundary_edges,
            geo_->nonmanifold_edges};
  }
  std::size_t duplicates_removed() const { return geo_ ? geo_->duplicates_removed : 0; }
  /// World-frame vertices of triangle f.
  std::array<Vec3, 3> triangle(std::size_t f) const {
    std::array<Vec3, 3> t;
    for (int k = 0; k < 3; ++k) t[k] = rotation_ * geo_->vertices[geo_->tris[f][k]] + translation_;
    return t;
  }
  /// Axis-aligned box containing the mesh in its current pose [m].
  std::pair<Vec3, Vec3> bounds() const {
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    if (!geo_) return {lo, hi};
    for (const Vec3& v : geo_->vertices) {
      const Vec3 w = rotation_ * v + translation_;
      lo = lo.cwiseMin(w);
      hi = hi.cwiseMax(w);
    }
    return {lo, hi};
  }

 private:
  /// Signed test value of the centre against the candidate's feature: the face normal, or the
  /// pseudo-normal of the edge (manifold) or vertex.
  static double side_value(const detail::MeshGeometry& g, const detail::MeshCandidate& k,
                           const Vec3& c) {
    const auto& t = g.tris[k.tri];
    if (k.feature == 6) return (c - g.vertices[t[0]]).dot(g.tri_normal[k.tri]);
    if (k.feature >= 3) {
      const std::uint32_t e = g.tri_edge[k.tri][k.feature - 3];
      const Vec3& n = g.edge_manifold[e] ? g.edge_pseudo_normal[e] : g.tri_normal[k.tri];
      return (c - k.point).dot(n);
    }
    return (c - k.point).dot(g.vertex_pseudo_normal[t[k.feature]]);
  }
  /// Face feet are local minima of the distance; an edge or vertex point is one unless a
  /// triangle incident to it is nearer.
  static bool is_local_minimum(const detail::MeshGeometry& g,
                               const std::vector<std::pair<std::uint32_t, double>>& near,
                               const detail::MeshCandidate& k) {
    if (k.feature == 6) return true;
    bool minimum = true;
    for_each_star_triangle(g, k, [&](std::uint32_t f) {
      const auto it = std::lower_bound(near.begin(), near.end(), std::pair{f, -1.0});
      if (it != near.end() && it->first == f && it->second < k.dist2) minimum = false;
    });
    return minimum;
  }
  /// Calls f(triangle) for the triangles incident to the candidate's edge or vertex.
  template <class F>
  static void for_each_star_triangle(const detail::MeshGeometry& g, const detail::MeshCandidate& k,
                                     F&& f) {
    const auto& t = g.tris[k.tri];
    const bool is_vertex = k.feature < 3;
    const std::uint32_t id = is_vertex ? t[k.feature] : g.tri_edge[k.tri][k.feature - 3];
    const auto& start = is_vertex ? g.vertex_start : g.edge_start;
    const auto& list = is_vertex ? g.vertex_tris : g.edge_tris;
    for (std::uint32_t s = start[id]; s < start[id + 1]; ++s) f(list[s]);
  }
  static std::vector<std::pair<std::uint32_t, double>>& nearest_scratch() {
    thread_local std::vector<std::pair<std::uint32_t, double>> buf;
    return buf;
  }
  static std::vector<detail::MeshCandidate>& scratch() {
    thread_local std::vector<detail::MeshCandidate> buf;
    return buf;
  }

  std::shared_ptr<const detail::MeshGeometry> geo_;
  Eigen::Matrix3d rotation_ = Eigen::Matrix3d::Identity();
  Vec3 translation_ = Vec3::Zero();
  Vec3 velocity_ = Vec3::Zero();
  Vec3 angular_velocity_ = Vec3::Zero();
  Vec3 rotation_centre_ = Vec3::Zero();
};

/// The analytic walls and triangle meshes (DefaultWalls holds the analytic ones only).
using MeshWalls = WallSet<Plane, Disk, Cylinder, ConeFrustum, Mesh>;

}  // namespace granule
