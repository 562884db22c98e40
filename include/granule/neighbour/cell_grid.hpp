// SPDX-License-Identifier: MIT
#pragma once
// CellGrid: linked cells over the particles' current bounding box (no domain box needed).
// Uniform cubic cells of edge 2 r_max + skin (27 cells searched around each particle), or, with
// size_aware (wide size distributions), cubic cells of edge 2 r_mean + skin (not the largest
// cutoff 2 r_max + skin, which for the 1:6 reference powder would put ~30x more small particles
// into each searched volume); each pair is found from its larger particle, which searches the
// cells within its own reach 2 r_i + skin (one cell around for the many small particles, a few
// for the rare large ones). Any length scale works (the cell edge follows the radii); the number
// of cells is capped at a few per particle, so a stray particle far away coarsens the grid
// instead of exhausting memory. Built by a counting sort (no allocation once buffers have grown).
// Correct for any size ratio (tested against BruteForce, tests/unit/test_neighbour.cpp).
#include <granule/core/error.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>
#include <granule/neighbour/brute_force.hpp>
#include <granule/parallel/omp.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#endif

namespace granule {

class CellGrid {
 public:
  static constexpr std::string_view name = "cell_grid";
  /// Upper bound of cells per particle (the grid coarsens beyond it).
  double max_cells_per_particle = 4.0;
  /// Size-aware cells (edge 2 r_mean + skin, reach per particle) instead of uniform cells of
  /// edge 2 r_max + skin. Same pairs; a different order (so round-off-different runs).
  bool size_aware = false;
  /// Uniform cells are taken only while their edge 2 r_max + skin is at most this multiple of
  /// the size-aware edge 2 r_mean + skin; beyond, the build is size-aware (a few large spheres
  /// among many small ones would otherwise put thousands of particles into each searched cell,
  /// and the search would grow with N^2). 0: never switch. At 8 the uniform cells hold up to
  /// 512x as many particles as size-aware ones; powders up to a 1:10 radius ratio stay below it.
  double size_aware_above = 8.0;
  /// Whether the last build was size-aware (size_aware, or switched by size_aware_above).
  bool last_size_aware() const { return last_size_aware_; }
  /// Threads for the search (VerletList passes on its own); the list does not depend on it.
  int threads = 1;
  /// Pairs up to this gap beyond touch [m] when used alone (update()): a Simulation sets it to
  /// its contact model's range (ReachAwareSearch; 0 for laws that act only in contact).
  double reach = 0.0;

  void build(const ParticleStore& ps, double skin, std::vector<PairIndex>& out) {
    out.clear();
    const std::size_t n = ps.size();
    if (n < 2) return;
    const double* x[3] = {ps.position.col(0), ps.position.col(1), ps.position.col(2)};
    const double* r = ps.radius.data();
    double lo[3], hi[3], rmax = 0.0;
    for (int k = 0; k < 3; ++k) {
      lo[k] = *std::min_element(x[k], x[k] + n);
      hi[k] = *std::max_element(x[k], x[k] + n);
    }
    rmax = *std::max_element(r, r + n);
    double rsum = 0.0;
    for (std::size_t i = 0; i < n; ++i) rsum += r[i];
    // size-aware cells: edge 2 r_mean + skin (not 2 r_max + skin), each particle searching as
    // many cells as its own reach needs (below)
    double h = 2.0 * rmax + skin;
    const double h_aware = 2.0 * rsum / static_cast<double>(n) + skin;
    const bool aware = size_aware || (size_aware_above > 0.0 && h > size_aware_above * h_aware);
    last_size_aware_ = aware;
    if (aware) h = std::min(h, h_aware);
    if (!(h > 0.0)) h = 2.0 * rmax + skin;
    const double max_cells =
        std::clamp(max_cells_per_particle * static_cast<double>(n), 64.0, 1e12);  // NaN-safe below
    // no axis may need more cells than the cap (also keeps the integer casts below in range when
    // a particle has flown far away)
    for (int k = 0; k < 3; ++k) h = std::max(h, (hi[k] - lo[k]) / max_cells);
    std::int64_t dims[3];
    for (;;) {
      double total = 1.0;
      for (int k = 0; k < 3; ++k) {
        const double q = std::floor((hi[k] - lo[k]) / h);
        dims[k] = q >= 0.0 && q < max_cells ? static_cast<std::int64_t>(q) + 1 : 1;  // NaN -> 1
        total *= static_cast<double>(dims[k]);
      }
      if (total <= max_cells) break;
      h *= std::cbrt(total / max_cells) * 1.01;
    }
    const std::int64_t ncell = dims[0] * dims[1] * dims[2];
    const double inv_h = 1.0 / h;
    cell_of_.resize(n);
    grow(cell_start_, static_cast<std::size_t>(ncell) + 1);
    cell_start_.assign(static_cast<std::size_t>(ncell) + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      std::int64_t c[3];
      for (int k = 0; k < 3; ++k)
      {
        const double q = (x[k][i] - lo[k]) * inv_h;  // in range unless positions are absurd
        c[k] = q >= 0.0 && q < static_cast<double>(dims[k] - 1) ? static_cast<std::int64_t>(q)
               : q >= 0.0                                      ? dims[k] - 1
                                                               : 0;
      }
      const auto cell = static_cast<std::uint32_t>((c[2] * dims[1] + c[1]) * dims[0] + c[0]);
      cell_of_[i] = cell;
      ++cell_start_[cell + 1];
    }
    for (std::int64_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
    sorted_.resize(n);
    grow(fill_, static_cast<std::size_t>(ncell));
    fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) sorted_[fill_[cell_of_[i]]++] = static_cast<Index>(i);
    // the candidates' coordinates and radii in cell order: a row of cells is one contiguous run
    // that the search reads with vector loads
    for (auto* v : {&sx_, &sy_, &sz_, &sr_}) {
      grow(*v, n);
      v->resize(n);
    }
    for (std::size_t q = 0; q < n; ++q) {
      const Index j = sorted_[q];
      sx_[q] = x[0][j], sy_[q] = x[1][j], sz_[q] = x[2][j], sr_[q] = r[j];
    }

    // Each pair is found once, from the side of the larger particle (equal radii: the lower
    // index): i looks at every j with r_j <= r_i, all within r_i + r_j + skin <= 2 r_i + skin,
    // i.e. within m = ceil((2 r_i + skin) / h) cells along each axis. Either search: with
    // threads > 1 each thread takes a contiguous part of the particles and the parts are joined
    // in order (the same list as one thread's).
    const auto search = [&](std::size_t b, std::size_t e, std::vector<PairIndex>& o) {
      if (aware)
        size_aware_pairs(ps, skin, inv_h, dims, b, e, o);
      else
        uniform_pairs(ps, skin, dims, b, e, o);
    };
    const int nt = std::max(1, threads);
    if (nt == 1 || n < 4096) {
      search(0, n, out);
      return;
    }
    if (parts_.size() < static_cast<std::size_t>(nt)) parts_.resize(static_cast<std::size_t>(nt));
    parallel::run(nt, [&](int t, int team) {
      const parallel::Range rg = parallel::split(n, t, team);
      auto& part = parts_[static_cast<std::size_t>(t)];
      part.clear();
      search(rg.begin, rg.end, part);
    });
    for (int t = 0; t < nt; ++t) {
      const auto& part = parts_[static_cast<std::size_t>(t)];
      out.insert(out.end(), part.begin(), part.end());
    }
  }

  /// The size-aware search of particles [begin, end), pairs appended to out in i, cell, then
  /// candidate order.
  void size_aware_pairs(const ParticleStore& ps, double skin, double inv_h, const std::int64_t* dims,
                        std::size_t begin, std::size_t end, std::vector<PairIndex>& out) const {
    const double* x[3] = {ps.position.col(0), ps.position.col(1), ps.position.col(2)};
    const double* r = ps.radius.data();
    for (std::size_t i = begin; i < end; ++i) {
      const std::int64_t c = cell_of_[i];
      const std::int64_t cx = c % dims[0], cy = (c / dims[0]) % dims[1], cz = c / (dims[0] * dims[1]);
      const double reach = (2.0 * r[i] + skin) * inv_h;
      const std::int64_t m = reach < 1.0 ? 1 : static_cast<std::int64_t>(std::ceil(std::min(reach, 1e6)));
      const std::int64_t z0 = std::max<std::int64_t>(0, cz - m), z1 = std::min(dims[2] - 1, cz + m);
      const std::int64_t y0 = std::max<std::int64_t>(0, cy - m), y1 = std::min(dims[1] - 1, cy + m);
      const std::int64_t x0 = std::max<std::int64_t>(0, cx - m), x1 = std::min(dims[0] - 1, cx + m);
      for (std::int64_t zz = z0; zz <= z1; ++zz)
        for (std::int64_t yy = y0; yy <= y1; ++yy) {
          const std::int64_t row = (zz * dims[1] + yy) * dims[0];
          scan<true>(ps, static_cast<Index>(i), x[0][i], x[1][i], x[2][i], r[i], skin, cell_start_[row + x0],
                     cell_start_[row + x1 + 1], out);
        }
    }
  }

  /// Uniform cells (edge >= the largest cutoff): the 27 cells around each particle, j > i.
  void uniform_pairs(const ParticleStore& ps, double skin, const std::int64_t* dims, std::size_t begin,
                     std::size_t end, std::vector<PairIndex>& out) const {
    const double* x[3] = {ps.position.col(0), ps.position.col(1), ps.position.col(2)};
    const double* r = ps.radius.data();
    for (std::size_t i = begin; i < end; ++i) {
      const std::int64_t c = cell_of_[i];
      const std::int64_t cx = c % dims[0], cy = (c / dims[0]) % dims[1], cz = c / (dims[0] * dims[1]);
      // the three cells dx = -1, 0, 1 of a row are one run of the sorted order (the same
      // candidates in the same order as cell by cell)
      const std::int64_t x0 = std::max<std::int64_t>(0, cx - 1), x1 = std::min(dims[0] - 1, cx + 1);
      for (std::int64_t dz = -1; dz <= 1; ++dz) {
        const std::int64_t zz = cz + dz;
        if (zz < 0 || zz >= dims[2]) continue;
        for (std::int64_t dy = -1; dy <= 1; ++dy) {
          const std::int64_t yy = cy + dy;
          if (yy < 0 || yy >= dims[1]) continue;
          const std::int64_t row = (zz * dims[1] + yy) * dims[0];
          scan<false>(ps, static_cast<Index>(i), x[0][i], x[1][i], x[2][i], r[i], skin, cell_start_[row + x0],
                      cell_start_[row + x1 + 1], out);
        }
      }
    }
  }

  /// Candidates sorted_[s0, s1) of particle i: appends (i, j) for each j within r_i + r_j + skin
  /// that i is the one to find (SizeAware: r_j < r_i, or r_j = r_i and j > i; else j > i), in
  /// sorted order. With AVX-512, eight candidates at a time from the cell-ordered coordinates
  /// (the same comparison; a candidate within an ulp of the cutoff may be decided the other way
  /// than by a contracted scalar expression, which cannot matter: it lies a skin beyond contact).
  template <bool SizeAware>
  void scan(const ParticleStore& ps, Index i, double xi, double yi, double zi, double ri, double skin,
            std::uint32_t s0, std::uint32_t s1, std::vector<PairIndex>& out) const {
    std::uint32_t s = s0;
#if defined(__AVX512F__) && defined(__AVX512VL__)
    static_assert(sizeof(Index) == 4);
    const __m512d vx = _mm512_set1_pd(xi), vy = _mm512_set1_pd(yi), vz = _mm512_set1_pd(zi);
    const __m512d vr = _mm512_set1_pd(ri), vskin = _mm512_set1_pd(skin);
    const __m256i vi = _mm256_set1_epi32(static_cast<int>(i));
    // whole groups of eight, then the row's last 1-7 candidates as one masked group (a row of
    // three small cells holds a few dozen candidates, and testing the tail one by one, with a
    // mispredicted branch or two each, took half of the size-aware build: BM_CellGridBuild)
    for (; s < s1; s += 8) {
      const __mmask8 live =
          s + 8 <= s1 ? __mmask8{0xff} : static_cast<__mmask8>((1u << (s1 - s)) - 1u);
      const __m256i js = _mm256_maskz_loadu_epi32(live, sorted_.data() + s);
      const __m512d rj = _mm512_maskz_loadu_pd(live, sr_.data() + s);
      __mmask8 mine = _mm256_cmpgt_epu32_mask(js, vi);
      if constexpr (SizeAware)
        mine = _mm512_cmp_pd_mask(rj, vr, _CMP_LT_OQ) | (_mm512_cmp_pd_mask(rj, vr, _CMP_EQ_OQ) & mine);
      const __m512d dx = _mm512_sub_pd(vx, _mm512_maskz_loadu_pd(live, sx_.data() + s));
      const __m512d dy = _mm512_sub_pd(vy, _mm512_maskz_loadu_pd(live, sy_.data() + s));
      const __m512d dz = _mm512_sub_pd(vz, _mm512_maskz_loadu_pd(live, sz_.data() + s));
      const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                       _mm512_mul_pd(dz, dz));
      const __m512d cut = _mm512_add_pd(_mm512_add_pd(vr, rj), vskin);
      unsigned hit = live & mine & _mm512_cmp_pd_mask(d2, _mm512_mul_pd(cut, cut), _CMP_LT_OQ);
      for (; hit != 0; hit &= hit - 1) detail::push_pair(ps, i, sorted_[s + static_cast<unsigned>(__builtin_ctz(hit))], out);
    }
#endif
    for (; s < s1; ++s) {  // (with AVX-512 nothing is left here; without it, the whole row)
      const Index j = sorted_[s];
      const double rj = sr_[s];
      if (SizeAware ? !(rj < ri || (rj == ri && j > i)) : j <= i) continue;
      const double ddx = xi - sx_[s], ddy = yi - sy_[s], ddz = zi - sz_[s];
      const double cut = ri + rj + skin;
      if (ddx * ddx + ddy * ddy + ddz * ddz < cut * cut) detail::push_pair(ps, i, j, out);
    }
  }

  bool update(const ParticleStore& ps) {
    build(ps, reach, pairs_);
    return true;
  }
  std::span<const PairIndex> pairs() const { return pairs_; }
  void invalidate() {}

  /// Checkpoint support: the last list and max_cells_per_particle (the cell arrays are scratch;
  /// size_aware is configuration, set as when the checkpoint was written).
  template <class W>
  void write_state(W& w) const {
    w.put(max_cells_per_particle);
    w.put_vector(pairs_);
  }
  template <class R>
  void read_state(R& r) {
    r.get(max_cells_per_particle);
    if (!(max_cells_per_particle > 0.0 && max_cells_per_particle <= 1e3))
      throw Error("checkpoint: invalid cell grid state (max_cells_per_particle)");
    r.get_vector(pairs_);
  }

 private:
  bool last_size_aware_ = false;
  /// Geometric growth (assign() would reallocate to the exact size each time the grid grows).
  template <class V>
  static void grow(V& v, std::size_t n) {
    if (n > v.capacity()) v.reserve(std::max(n, 2 * v.capacity()));
  }

  std::vector<std::uint32_t> cell_of_, cell_start_, fill_;
  std::vector<Index> sorted_;
  std::vector<double> sx_, sy_, sz_, sr_;  // coordinates and radii in sorted_ order
  std::vector<std::vector<PairIndex>> parts_;  // per-thread parts of the list
  std::vector<PairIndex> pairs_;
};

}  // namespace granule
