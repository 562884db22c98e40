// SPDX-License-Identifier: MIT
#pragma once
// The wall engine: sphere-wall forces of one force evaluation, and its caches (the particles
// near each plane and revolved wall). Each thread takes its own contiguous range of particles
// and visits the walls in slot order, each wall's contacts in particle order (for planes and
// revolved walls, after a vectorised pre-test: PlanarWall, RevolvedWall); with the batched
// kernel they are collected and evaluated simd::width at a time, else one at a time through
// Model::evaluate. A particle's wall forces are added, in slot, then key order, to the record of
// the one thread owning it in the force buffers (sim/force_buffers.hpp), after that thread's
// pair contacts: pairs and walls reach the particles through the same sums. The history store
// merges the threads' passes back into (slot, particle, key) order.
#include <granule/core/concepts.hpp>
#include <granule/core/contact_geometry.hpp>
#include <granule/core/contact_store.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>
#include <granule/geometry/revolved_segment.hpp>
#include <granule/geometry/wall_contact.hpp>
#include <granule/parallel/omp.hpp>
#include <granule/sim/config.hpp>
#include <granule/sim/force_buffers.hpp>
#include <granule/sim/state.hpp>
#include <granule/simd/pair_kernel.hpp>
#include <granule/simd/records.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

namespace granule {

template <class Model, class Walls>
class WallEngine {
 public:
  using History = typename Model::History;

  /// Before the force region, on the calling thread: binds the pass (particles, records,
  /// model, parameters), the walls and their history store until end(), the near lists'
  /// state (margin 0: no near lists; stale: they are rebuilt this step, so are the wall lists),
  /// the model's reach (RangedContactModel: contacts up to that gap; 0 otherwise) and the force
  /// buffers the contacts are added to.
  void begin(const ForcePass<Model>& p, const Walls& walls, WallContactStore<History>& hist, ForceBuffers& buffers,
             int nt, double near_margin, bool near_stale, double reach) {
    p_ = &p, walls_ = &walls, hist_ = &hist, buffers_ = &buffers;
    near_margin_ = near_margin, near_stale_ = near_stale, reach_ = reach;
    if (scratch_.size() < static_cast<std::size_t>(nt)) scratch_.resize(static_cast<std::size_t>(nt));
    near_wall_.resize(p.ps.size());
    near_revolved_.resize(p.ps.size());
  }
  /// After the force region: returns the wall contacts found.
  std::size_t end(int nt) {
    p_ = nullptr, walls_ = nullptr, hist_ = nullptr, buffers_ = nullptr;
    std::size_t contacts = 0;
    for (int t = 0; t < nt; ++t) contacts += scratch_[static_cast<std::size_t>(t)].wall_contacts;
    return contacts;
  }

  /// Thread t of a team: the contacts of its particles with every enabled wall, added to its
  /// records in the force buffers (opened by the pair engine's pass of this thread).
  template <bool Commit>
  void forces(int t, int team) {
    const std::size_t n = ps().size();
    const double* r = ps().radius.data();
    const bool batched = this->batched();
    Scratch& sc = scratch_[static_cast<std::size_t>(t)];
    const parallel::Range range = parallel::split(n, t, team);
    std::size_t wcontacts = 0;
    // Plane pre-tests in one pass over this thread's particles for the first 8 enabled planes:
    // bit p of near_wall_[i] = particle i may touch the p-th plane (one read of the positions
    // instead of one per plane: at large N that pass is a stream from memory).
    PlaneTest planes[8];
    int nplanes = 0;
    walls_->for_each_enabled([&](const auto& wall, std::uint32_t, std::uint32_t) {
      if constexpr (PlanarWall<std::remove_cvref_t<decltype(wall)>>)
        if (nplanes < 8) planes[nplanes++] = {wall.point, wall.normal};
    });
    const bool listed = plane_pretest_step<Commit>(sc, planes, nplanes, range.begin, range.end);
    int plane_no = 0;
    // revolved walls: lists as for planes, made at near-list builds and whenever a wall's
    // segment or the set of revolved walls changed (compared wall by wall, in slot order)
    const bool rev_listed = Commit && near_margin_ > 0.0;
    int rev_no = 0;
    if (rev_listed) {
      sc.rev_valid = !near_stale_ && sc.rev_lo == range.begin && sc.rev_hi == range.end;
      sc.rev_lo = range.begin, sc.rev_hi = range.end;
    }
    walls_->for_each_enabled([&](const auto& wall, std::uint32_t slot, std::uint32_t wmat) {
      hist_->begin_slot(t, slot, static_cast<Index>(range.begin));
      std::size_t hits = 0;
      auto visit = [&](std::size_t i) {
        const Vec3 xi = ps().position.get(i);
        // (a ranged model: the wall's test with the radius widened by the reach, the overlap
        // then made the sphere's own again; both exact for reach 0)
        wall.for_each_contact(xi, r[i] + reach_, [&](const WallContact& c) {
          ++wcontacts;
          const WallHit hit{static_cast<Index>(i), hist_->find_index(t, slot, static_cast<Index>(i), c.key),
                            c.normal, c.overlap - reach_, c.velocity};
          if (!batched) {
            wall_scalar<Commit>(t, hit, wmat);
            return;
          }
          if (hits == sc.wall_hits.size()) sc.wall_hits.emplace_back();
          sc.wall_hits[hits++] = hit;
        });
      };
      // the particles whose flag has `bit`, then the wall's own exact test (visit)
      const auto visit_flagged = [&](const std::uint8_t* flag, std::uint8_t bit, auto&& visit) {
        const std::uint64_t bits = 0x0101010101010101ull * bit;
        const std::size_t lo = range.begin, hi = range.end;
        std::size_t i = lo;
        for (; i + 8 <= hi; i += 8) {  // skip eight clear flags at a time (most particles)
          std::uint64_t word;
          std::memcpy(&word, flag + i, 8);
          if ((word & bits) == 0) continue;
          for (std::size_t l = i; l < i + 8; ++l)
            if (flag[l] & bit) visit(l);
        }
        for (; i < hi; ++i)
          if (flag[i] & bit) visit(i);
      };
      bool tested = false, plane_hits = false;
      using WallType = std::remove_cvref_t<decltype(wall)>;
      if constexpr (PlanarWall<WallType>) {
        const int p = plane_no++;
        if (p < 8) {
          tested = true;
          const auto bit = static_cast<std::uint8_t>(1u << p);
          // batched: Plane::for_each_contact's test and overlap, each contact kept as (particle,
          // history, overlap); the plane's normal and (zero) velocity are the same for all
          plane_hits = batched;
          const auto plane_visit = [&](std::size_t i) {
            wall.for_each_contact(ps().position.get(i), r[i] + reach_, [&](const WallContact& c) {
              ++wcontacts;
              if (hits == sc.plane_hits.size()) sc.plane_hits.emplace_back();
              sc.plane_hits[hits++] = {static_cast<Index>(i),
                                       hist_->find_index(t, slot, static_cast<Index>(i), c.key), c.overlap - reach_};
            });
          };
          const auto each = [&](auto&& f) {
            if (listed) {  // the plane's listed particles only (increasing index: the same visit order)
              for (std::size_t q = sc.plane_start[p]; q < sc.plane_start[p + 1]; ++q) f(sc.plane_near[q]);
            } else {
              visit_flagged(near_wall_.data(), bit, f);
            }
          };
          if (plane_hits) each(plane_visit);
          else each(visit);
        }
      } else if constexpr (RevolvedWall<WallType>) {
        tested = true;  // disks, cylinders, cone frusta
        const int q = rev_no++;
        if (q < 8 && rev_listed) {  // the wall's listed particles (increasing index, as flagged)
          const Index* near = revolved_list(sc, q, wall.meridian_segment(), range.begin, range.end);
          for (std::size_t k = sc.rev_start[q]; k < sc.rev_start[q + 1]; ++k) visit(near[k]);
        } else {
          revolved_pretest(wall.meridian_segment(), range.begin, range.end, reach_);
          visit_flagged(near_revolved_.data(), 1, visit);
        }
      }
      if (!tested) {  // walls without a pre-test (and planes beyond the eighth)
        for (std::size_t i = range.begin; i < range.end; ++i) visit(i);
      }
      if constexpr (BatchedContactModel<Model>) {
        if constexpr (PlanarWall<WallType>)
          if (plane_hits) {
            if (hits > 0) plane_batches<Commit>(t, sc, hits, wmat, wall.normal);
            return;
          }
        if (hits > 0) wall_batches<Commit>(t, sc, hits, wmat);
      }
    });
    sc.wall_contacts = wcontacts;
    }

 private:
  /// One sphere-wall contact found in the current wall's pass, for the batched wall kernel.
  struct WallHit {
    Index i;
    std::size_t hist;  // WallContactStore::find_index
    Vec3 normal;
    double overlap;
    Vec3 velocity;
  };
  /// One sphere-plane contact (the plane's normal and zero velocity are common to all).
  struct PlaneHit {
    Index i;
    std::size_t hist;  // WallContactStore::find_index
    double overlap;
  };
  struct PlaneTest {  // a plane wall's point and normal, for the pre-test
    Vec3 point, normal;
  };
  struct alignas(64) Scratch {  // (own cache lines: no false sharing between threads)
    std::vector<WallHit> wall_hits;          // the current wall's contacts in this thread's range
    std::vector<PlaneHit> plane_hits;        // the same for a plane (batched kernel)
    std::vector<Index> plane_near;           // particles of the range near a plane, plane by plane:
    std::size_t plane_start[9] = {};         // plane p's at [plane_start[p], plane_start[p + 1])
    PlaneTest planes[8];                     // the planes plane_near was listed for
    int planes_cached = -1;                  // their count (-1: no list)
    std::size_t plane_lo = 0, plane_hi = 0;  // and the range
    std::vector<Index> rev_near;             // the same for the first 8 revolved walls (disks,
    std::size_t rev_start[9] = {};           // cylinders, cone frusta): wall q's particles at
    detail::MeridianSegment rev_seg[8];      // [rev_start[q], rev_start[q + 1]), listed for these
    int rev_cached = 0;                      // segments (the first rev_cached walls)
    bool rev_valid = false;                  // the lists hold for the walls compared so far
    std::size_t rev_lo = 0, rev_hi = 0;
    std::size_t wall_contacts = 0;
  };

  ParticleStore& ps() const { return p_->ps; }
  bool batched() const { return BatchedContactModel<Model> && p_->batched; }

  /// NP planes' points and normals, hoisted into arrays (so the particle loop vectorises), and
  /// the one pre-test formula: bit p set when the signed distance to plane p is below r + extra
  /// plus a margin far above the round-off of the two ways of computing it (the planes' own
  /// test decides).
  template <int NP>
  struct PlaneMasks {
    double px[NP], py[NP], pz[NP], nx[NP], ny[NP], nz[NP];
    explicit PlaneMasks(const PlaneTest* pl) {
      for (int p = 0; p < NP; ++p) {
        px[p] = pl[p].point.x(), py[p] = pl[p].point.y(), pz[p] = pl[p].point.z();
        nx[p] = pl[p].normal.x(), ny[p] = pl[p].normal.y(), nz[p] = pl[p].normal.z();
      }
    }
    std::uint8_t operator()(double x, double y, double z, double r, double extra) const {
      unsigned mask = 0;
      for (int p = 0; p < NP; ++p) {
        const double ax = x - px[p], ay = y - py[p], az = z - pz[p];
        const double d = ax * nx[p] + ay * ny[p] + az * nz[p];
        const double margin = 1e-12 * (std::abs(ax) + std::abs(ay) + std::abs(az) + r);
        mask |= (d < r + margin + extra ? 1u : 0u) << p;
      }
      return static_cast<std::uint8_t>(mask);
    }
  };
  /// Calls f.template operator()<NP>() with NP = np (1..8; more planes than 8: 8).
  template <class F>
  static void with_plane_count(int np, F&& f) {
    switch (np) {
      case 0: return;
      case 1: return f.template operator()<1>();
      case 2: return f.template operator()<2>();
      case 3: return f.template operator()<3>();
      case 4: return f.template operator()<4>();
      case 5: return f.template operator()<5>();
      case 6: return f.template operator()<6>();
      case 7: return f.template operator()<7>();
      default: return f.template operator()<8>();
    }
  }
  /// near_wall_[i] for particles [lo, hi): the pre-test bits of the first np planes.
  void plane_pretest(const PlaneTest* pl, int np, std::size_t lo, std::size_t hi, double extra = 0.0) {
    with_plane_count(np, [&]<int NP>() {
      // local restrict pointers: the byte stores may otherwise alias everything (a scalar loop)
      const double* __restrict x = ps().position.col(0);
      const double* __restrict y = ps().position.col(1);
      const double* __restrict z = ps().position.col(2);
      const double* __restrict rad = ps().radius.data();
      std::uint8_t* __restrict flag = near_wall_.data();
      const PlaneMasks<NP> m(pl);
      for (std::size_t i = lo; i < hi; ++i) flag[i] = m(x[i], y[i], z[i], rad[i], extra);
    });
  }
  /// The planes' pre-test of this thread's particles [lo, hi) for a step. With near lists
  /// (Commit steps), the particles within r + margin/2 of plane p are listed in sc.plane_near
  /// (plane p's part: plane_start) when the near lists are built (or the planes changed):
  /// until the next build no particle moves more than margin/2, so no other can touch the
  /// plane, and only the listed ones go to its exact test. Returns whether the lists apply
  /// (else every particle of the range was pre-tested into near_wall_).
  template <bool Commit>
  bool plane_pretest_step(Scratch& sc, const PlaneTest* pl, int np, std::size_t lo, std::size_t hi) {
    if (!Commit || !(near_margin_ > 0.0) || np == 0) {
      sc.planes_cached = -1;
      plane_pretest(pl, np, lo, hi, reach_);
      return false;
    }
    bool same = near_stale_ ? false : sc.planes_cached == np && sc.plane_lo == lo && sc.plane_hi == hi;
    for (int p = 0; same && p < np; ++p)
      same = pl[p].point == sc.planes[p].point && pl[p].normal == sc.planes[p].normal;
    if (!same) {  // list the particles within r + margin/2 (+ 0.1 % for the rounding of both tests)
      plane_pretest(pl, np, lo, hi, 0.5005 * near_margin_ + reach_);
      std::size_t count[8] = {};  // one buffer for all planes (grows like one list, not eight)
      for (std::size_t i = lo; i < hi; ++i)
        for (unsigned m = near_wall_[i]; m != 0; m &= m - 1) ++count[__builtin_ctz(m)];
      sc.plane_start[0] = 0;
      for (int p = 0; p < np; ++p) sc.plane_start[p + 1] = sc.plane_start[p] + count[p];
      sc.plane_near.resize(sc.plane_start[np]);
      std::size_t at[8];
      for (int p = 0; p < np; ++p) at[p] = sc.plane_start[p];
      for (std::size_t i = lo; i < hi; ++i)
        for (unsigned m = near_wall_[i]; m != 0; m &= m - 1)
          sc.plane_near[at[__builtin_ctz(m)]++] = static_cast<Index>(i);
      for (int p = 0; p < np; ++p) sc.planes[p] = pl[p];
      sc.planes_cached = np, sc.plane_lo = lo, sc.plane_hi = hi;
    }
    // the listed particles go straight to each plane's exact test (no second pre-test of these
    // few: bench/README.md, "Design decisions, measured")
    return true;
  }
  /// The particles of [lo, hi) within r + margin/2 of the q-th revolved wall (segment sg), in
  /// increasing index: the list of the previous pass if it holds (no near-list build since, the
  /// same range, the same segments of walls 0..q), else listed now (walls q.. of the pass are
  /// then listed again). Until the next near-list build no particle moves more than margin/2,
  /// so no other can touch the wall.
  const Index* revolved_list(Scratch& sc, int q, const detail::MeridianSegment& sg, std::size_t lo,
                             std::size_t hi) {
    const auto same = [](const detail::MeridianSegment& a, const detail::MeridianSegment& b) {
      return a.origin == b.origin && a.axis == b.axis && a.rho0 == b.rho0 && a.h0 == b.h0 && a.rho1 == b.rho1 &&
             a.h1 == b.h1;
    };
    const auto uq = static_cast<std::size_t>(q);
    if (sc.rev_valid && q < sc.rev_cached && same(sc.rev_seg[uq], sg)) return sc.rev_near.data();
    sc.rev_valid = false;  // this wall and the ones after it are listed again
    revolved_pretest(sg, lo, hi, 0.5005 * near_margin_ + reach_);  // + 0.1 %: the rounding of both tests
    std::size_t count = 0;
    for (std::size_t i = lo; i < hi; ++i) count += near_revolved_[i];
    const std::size_t at = sc.rev_start[uq];
    sc.rev_near.resize(at + count);  // one buffer for all walls (grows like one list)
    std::size_t k = at;
    for (std::size_t i = lo; i < hi; ++i)
      if (near_revolved_[i] != 0) sc.rev_near[k++] = static_cast<Index>(i);
    sc.rev_start[uq + 1] = k;
    sc.rev_seg[uq] = sg;
    sc.rev_cached = q + 1;
    return sc.rev_near.data();
  }
  /// near_revolved_[i] = 1 for particles [lo, hi) that may touch the surface swept by the
  /// meridian segment sg: the point-segment distance of detail::revolved_segment_contact,
  /// vectorised (a multiplication by 1/|segment|^2 instead of the division), compared with
  /// r_i plus a margin far above the round-off of the two ways of computing it.
  void revolved_pretest(const detail::MeridianSegment& sg, std::size_t lo, std::size_t hi, double extra = 0.0) {
    using B = simd::Batch;
    constexpr std::size_t W = simd::width;
    const double *x = ps().position.col(0), *y = ps().position.col(1), *z = ps().position.col(2);
    const double* rad = ps().radius.data();
    std::uint8_t* flag = near_revolved_.data();
    const double sr = sg.rho1 - sg.rho0, sh = sg.h1 - sg.h0, len2 = sr * sr + sh * sh;
    const double inv_len2 = len2 > 0.0 ? 1.0 / len2 : 0.0;
    const double scale = std::abs(sg.rho0) + std::abs(sg.rho1) + std::abs(sg.h0) + std::abs(sg.h1);
    const double hmin = std::min(sg.h0, sg.h1), hmax = std::max(sg.h0, sg.h1);
    const auto test = [&](auto xi, auto yi, auto zi, auto ri) {
      using std::sqrt, xsimd::sqrt, std::abs, xsimd::abs, std::min, xsimd::min, std::max, xsimd::max;
      using T = decltype(xi);
      const T dx = xi - sg.origin.x(), dy = yi - sg.origin.y(), dz = zi - sg.origin.z();
      const T hp = dx * sg.axis.x() + dy * sg.axis.y() + dz * sg.axis.z();
      const T rx = dx - hp * sg.axis.x(), ry = dy - hp * sg.axis.y(), rz = dz - hp * sg.axis.z();
      const T rho = sqrt(rx * rx + ry * ry + rz * rz);
      const T t = min(max(((rho - sg.rho0) * sr + (hp - sg.h0) * sh) * inv_len2, T(0.0)), T(1.0));
      const T er = rho - (sg.rho0 + t * sr), eh = hp - (sg.h0 + t * sh);
      const T reach = ri + extra + 1e-9 * (abs(dx) + abs(dy) + abs(dz) + ri + scale);
      return (er * er + eh * eh < reach * reach) && (hp + reach >= hmin) && (hp - reach <= hmax);
    };
    std::size_t i = lo;
    for (; i + W <= hi; i += W) {
      const auto hit = test(B::load_unaligned(x + i), B::load_unaligned(y + i), B::load_unaligned(z + i),
                            B::load_unaligned(rad + i));
      alignas(64) double f[W];
      xsimd::select(hit, B(1.0), B(0.0)).store_aligned(f);
      for (std::size_t l = 0; l < W; ++l) flag[i + l] = f[l] != 0.0 ? 1 : 0;
    }
    for (; i < hi; ++i) flag[i] = test(x[i], y[i], z[i], rad[i]) ? 1 : 0;
  }

  /// The scalar reference kernel for one sphere-wall contact of thread t (wall material wmat).
  template <bool Commit>
  void wall_scalar(int t, const WallHit& c, std::uint32_t wmat) {
    ContactGeometry<double> g =
        wall_geometry(c.normal, c.overlap, ps().velocity.get(c.i), ps().angular_velocity.get(c.i),
                      c.velocity, ps().radius[c.i], ps().mass[c.i], p_->cfg.dt);
    g.update_history = Commit;  // the set-up pass: LIGGGHTS shearupdate = 0
    const ContactResult<double> res =
        p_->model.evaluate(g, p_->params(ps().material[c.i], wmat), hist_->pending(t, c.hist));
    buffers_->add_wall(t, c.i, res);
  }

  /// The batched wall kernel over the current wall's hits (wall material wmat): simd::width at a
  /// time, the last batch padded; a batch whose particles mix materials runs one at a time.
  template <bool Commit>
  void wall_batches(int t, Scratch& sc, std::size_t hits, std::uint32_t wmat)
    requires BatchedContactModel<Model>
  {
    constexpr std::size_t W = simd::width;
    alignas(64) double normal[3][W], overlap[W], velocity[3][W];
    wall_batch_loop<Commit>(t, sc.wall_hits.data(), hits, wmat, [](const WallHit& c) { return c; },
                            [&](const WallHit* hit, std::size_t count, const Index* ii) {
                              for (std::size_t l = 0; l < W; ++l) {
                                const WallHit& c = hit[l < count ? l : 0];
                                overlap[l] = c.overlap;
                                for (int k = 0; k < 3; ++k) {
                                  normal[k][l] = c.normal[k];
                                  velocity[k][l] = c.velocity[k];
                                }
                              }
                              return simd::wall_geometry(p_->kin, ii, normal, overlap, velocity, p_->cfg.dt);
                            });
  }
  /// The batched kernel over a plane's hits: wall_batches with the normal broadcast and zero
  /// wall velocity (the values Plane::for_each_contact gives every contact).
  template <bool Commit>
  void plane_batches(int t, Scratch& sc, std::size_t hits, std::uint32_t wmat, const Vec3& normal)
    requires BatchedContactModel<Model>
  {
    constexpr std::size_t W = simd::width;
    const Vec3T<simd::Batch> n(simd::Batch(normal.x()), simd::Batch(normal.y()), simd::Batch(normal.z()));
    const Vec3T<simd::Batch> still(simd::Batch(0.0), simd::Batch(0.0), simd::Batch(0.0));
    alignas(64) double overlap[W];
    const PlaneHit* end = sc.plane_hits.data() + hits;
    wall_batch_loop<Commit>(
        t, sc.plane_hits.data(), hits, wmat,
        [&](const PlaneHit& c) { return WallHit{c.i, c.hist, normal, c.overlap, Vec3::Zero()}; },
        [&](const PlaneHit* hit, std::size_t count, const Index* ii) {
          for (std::size_t l = 0; l < W; ++l) overlap[l] = hit[l < count ? l : 0].overlap;
          // a plane's particles lie apart in memory: fetch the next batch's records meanwhile
          for (const PlaneHit* q = hit + W; q < std::min(end, hit + 2 * W); ++q) {
            const double* r = p_->kin + simd::kin_stride * q->i;
            __builtin_prefetch(r);
            __builtin_prefetch(r + 8);
          }
          return simd::wall_geometry(p_->kin, ii, n, simd::Batch::load_aligned(overlap), still, p_->cfg.dt);
        });
  }
  /// The loop of both: batches of hits[0, count) (each with .i and .hist), a batch of mixed
  /// materials through wall_scalar(as_wall_hit(hit)), the others through geometry(hit, count,
  /// ii) and the batched laws.
  template <bool Commit, class Hit, class AsWallHit, class Geometry>
  void wall_batch_loop(int t, const Hit* hits, std::size_t n, std::uint32_t wmat, AsWallHit&& as_wall_hit,
                       Geometry&& geometry) {
    constexpr std::size_t W = simd::width;
    const std::uint32_t* mat = ps().material.data();
    Index ii[W];
    History* hp[W];
    simd::BatchResult out;
    for (std::size_t b = 0; b < n; b += W) {
      const std::size_t count = std::min(W, n - b);
      const Hit* hit = hits + b;
      bool uniform = true;
      for (std::size_t l = 0; l < count; ++l) uniform = uniform && mat[hit[l].i] == mat[hit[0].i];
      if (!uniform) {
        for (std::size_t l = 0; l < count; ++l) wall_scalar<Commit>(t, as_wall_hit(hit[l]), wmat);
        continue;
      }
      for (std::size_t l = 0; l < W; ++l) {
        const Hit& c = hit[l < count ? l : 0];
        ii[l] = c.i;
        hp[l] = &hist_->pending(t, c.hist);
      }
      simd::evaluate_geometry<Commit>(p_->model, p_->params(mat[hit[0].i], wmat), geometry(hit, count, ii), hp, count,
                                      out);
      buffers_->add_wall_batch(t, ii, out, count);
    }
  }
  const ForcePass<Model>* p_ = nullptr;
  const Walls* walls_ = nullptr;
  WallContactStore<History>* hist_ = nullptr;
  ForceBuffers* buffers_ = nullptr;
  double near_margin_ = 0.0;
  bool near_stale_ = true;
  double reach_ = 0.0;
  std::vector<Scratch> scratch_;
  std::vector<std::uint8_t> near_wall_;      // plane pre-test flags (bit p: the p-th plane)
  std::vector<std::uint8_t> near_revolved_;  // the current revolved wall's pre-test flags
};

}  // namespace granule
