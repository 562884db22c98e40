// SPDX-License-Identifier: MIT
#pragma once
// The force buffers: the one route by which contact forces reach the particles. Each thread of
// the force region owns one AoS record per particle (simd::acc_stride doubles: force and torque
// of a particle in one cache line), all zero at the start of a pass. The pair engine adds each
// contact's F to i's record and -F to j's, the wall engine adds each wall contact to the
// record of its particle (a thread's wall contacts are those of its own particle range). After
// a barrier, the sums set F = m g + F_ext + the records in thread order and T = T_ext + the
// records, block by block of 512 particles, and clear what they read.
//
// A thread's records that can be non-zero are known by sub-block of 16 particles: those its
// chunk of pair candidates touches (fixed while the candidate list is, mark_pairs) and those
// its wall contacts touched this pass (marked as they are added, cleared by the sums). The
// sums read only those, so a thread's buffer costs its thin halo, not n records. For a given
// thread count the sums are identical run to run and independent of timing.
#include <granule/core/contact_results.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>
#include <granule/parallel/omp.hpp>
#include <granule/simd/pair_kernel.hpp>
#include <granule/simd/records.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace granule {

class ForceBuffers {
 public:
  static constexpr std::size_t block = 512;       ///< particles per block of the sums
  static constexpr std::size_t sub = block / 32;  ///< particles per mask bit

  /// On the calling thread, before the force region: buffers for nt threads.
  void begin(int nt) {
    if (buffers_.size() < static_cast<std::size_t>(nt)) buffers_.resize(static_cast<std::size_t>(nt));
  }

  /// Thread t: the sub-blocks its pair candidates [lo, hi) of `pairs` touch (call whenever its
  /// chunk changed; n particles).
  void mark_pairs(int t, std::span<const PairIndex> pairs, std::size_t lo, std::size_t hi, std::size_t n) {
    Buffer& b = buffers_[static_cast<std::size_t>(t)];
    b.pair_mask.assign(blocks(n), 0u);
    for (std::size_t k = lo; k < hi; ++k) {
      mark(b.pair_mask, pairs[k].i);
      mark(b.pair_mask, pairs[k].j);
    }
  }

  /// Thread t, at the start of its pass over n particles: its records, all zero. They are
  /// cleared in full only when the last pass's sums did not (first pass, growth, a pass that
  /// was interrupted).
  double* open(int t, std::size_t n) {
    Buffer& b = buffers_[static_cast<std::size_t>(t)];
    if (b.acc.size() < n * simd::acc_stride || b.wall_mask.size() < blocks(n)) {
      b.acc.resize(std::max(b.acc.size(), n * simd::acc_stride));
      b.wall_mask.resize(std::max(b.wall_mask.size(), blocks(n)));
      b.clean = false;
    }
    if (!b.clean) {
      std::fill(b.acc.begin(), b.acc.end(), 0.0);
      std::fill(b.wall_mask.begin(), b.wall_mask.end(), 0u);
    }
    b.clean = false;
    return b.acc.data();
  }

  /// Thread t: one wall contact's result added to particle i's record.
  void add_wall(int t, Index i, const ContactResult<double>& res) {
    Buffer& b = buffers_[static_cast<std::size_t>(t)];
    double* a = b.acc.data() + simd::acc_stride * i;
    for (int c = 0; c < 3; ++c) {
      a[c] += res.force[c];
      a[3 + c] += res.torque_i[c];
    }
    mark(b.wall_mask, i);
  }
  /// Thread t: lanes [0, count) of a wall batch, lane by lane (the order of add_wall).
  void add_wall_batch(int t, const Index* ii, const simd::BatchResult& out, std::size_t count) {
    Buffer& b = buffers_[static_cast<std::size_t>(t)];
    for (std::size_t l = 0; l < count; ++l) {
      double* a = b.acc.data() + simd::acc_stride * ii[l];
      for (int c = 0; c < 3; ++c) {
        a[c] += out.force[c][l];
        a[3 + c] += out.torque_i[c][l];
      }
      mark(b.wall_mask, ii[l]);
    }
  }

  /// Thread t of a team, after the barrier that ends every thread's contacts: its share of
  /// the blocks, each set to m g + F_ext plus thread 0's records, then the other threads'
  /// records in thread order over their marked sub-blocks (the others are zero: skipping them
  /// changes no sum); the records read are cleared, and so are the wall marks.
  void sums(ParticleStore& ps, const Vec3& gravity, int t, int team) {
    const std::size_t n = ps.size();
    double* const cols[6] = {ps.force.col(0), ps.force.col(1), ps.force.col(2),
                             ps.torque.col(0), ps.torque.col(1), ps.torque.col(2)};
    const double* const base[6] = {ps.external_force.col(0),  ps.external_force.col(1),  ps.external_force.col(2),
                                   ps.external_torque.col(0), ps.external_torque.col(1), ps.external_torque.col(2)};
    const double* m = ps.mass.data();
    const double g[3] = {gravity.x(), gravity.y(), gravity.z()};
    GRANULE_OMP_FOR
    for (std::size_t b0 = 0; b0 < n; b0 += block) {
      const std::size_t b1 = std::min(n, b0 + block), w = b0 / block;
      // runs of sub-blocks: those thread 0 marked get m g + F_ext and thread 0's records in
      // one pass, the others m g + F_ext alone
      const std::uint32_t m0 = take_mask(buffers_[0], w);
      for (std::size_t s0 = 0; b0 + sub * s0 < b1;) {
        const bool on = (m0 >> s0) & 1u;
        std::size_t s1 = s0 + 1;
        while (s1 < 32 && ((m0 >> s1) & 1u) == on) ++s1;
        const std::size_t lo = b0 + sub * s0, hi = std::min(b1, b0 + sub * s1);
        if (on) {
          simd::set_and_drain(buffers_[0].acc.data(), lo, hi, cols, base, m, g);
        } else {
          simd::sum_columns<simd::SumMode::set>(nullptr, lo, hi, cols, base, m, g);
        }
        s0 = s1;
      }
      for (int u = 1; u < team; ++u) {
        Buffer& o = buffers_[static_cast<std::size_t>(u)];
        std::uint32_t bits = take_mask(o, w);
        while (bits != 0) {  // each run of marked sub-blocks in one call
          const int s0 = __builtin_ctz(bits);
          const int s1 = s0 + __builtin_ctzll(~(static_cast<std::uint64_t>(bits) >> s0));
          bits = s1 >= 32 ? 0u : bits & ~((1u << s1) - 1u);
          const std::size_t lo = b0 + sub * static_cast<std::size_t>(s0);
          const std::size_t hi = std::min(b1, b0 + sub * static_cast<std::size_t>(s1));
          simd::drain_accumulators(o.acc.data(), lo, hi, cols);
        }
      }
    }
    // (after the loop's barrier every record of every buffer is zero again)
    buffers_[static_cast<std::size_t>(t)].clean = true;
  }

 private:
  struct alignas(64) Buffer {  // (own cache lines: no false sharing between threads)
    aligned_vector<double> acc;           // simd::acc_stride doubles per particle
    std::vector<std::uint32_t> pair_mask;  // per block: bit s = the chunk's candidates touch [16 s, 16 s + 16)
    std::vector<std::uint32_t> wall_mask;  // the same for this pass's wall contacts
    bool clean = false;                    // acc and wall_mask are all zeros
  };
  static std::size_t blocks(std::size_t n) { return (n + block - 1) / block; }
  static void mark(std::vector<std::uint32_t>& mask, std::size_t i) { mask[i / block] |= 1u << (i % block / sub); }
  /// The sub-blocks of block w a buffer may hold non-zero records in; its wall marks cleared.
  static std::uint32_t take_mask(Buffer& b, std::size_t w) {
    std::uint32_t bits = w < b.pair_mask.size() ? b.pair_mask[w] : 0u;
    bits |= b.wall_mask[w];
    b.wall_mask[w] = 0u;
    return bits;
  }

  std::vector<Buffer> buffers_;
};

}  // namespace granule
