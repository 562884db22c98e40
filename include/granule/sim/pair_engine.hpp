// SPDX-License-Identifier: MIT
#pragma once
// The pair engine: sphere-sphere forces of one force evaluation, and its caches (thread chunks,
// near lists). Each step the particles' kinematics are packed into one AoS record per particle
// (simd/records.hpp; written by the integrator's drift pass when it has before_force_packed,
// else here) and the candidate list is split into one contiguous chunk per thread. Each
// thread, slice by slice of its chunk (or of the chunk's near list),
//   1. keeps the touching candidates (the others lose their history),
//   2. evaluates them, simd::width at a time with the batched kernel (KernelPolicy::simd and a
//      BatchedContactModel) or one at a time through Model::evaluate (the scalar reference),
//   3. adds f_i += F, f_j -= F (Newton's third law written out) to its own records in the
//      force buffers (sim/force_buffers.hpp), which the host's sums drain after the walls'
//      contacts were added to the same records.
// Why each of these choices (bench/README.md, "Design decisions").
#include <granule/core/concepts.hpp>
#include <granule/core/contact_geometry.hpp>
#include <granule/core/contact_store.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>
#include <granule/parallel/omp.hpp>
#include <granule/sim/config.hpp>
#include <granule/sim/force_buffers.hpp>
#include <granule/sim/state.hpp>
#include <granule/simd/narrow_phase.hpp>
#include <granule/simd/pair_kernel.hpp>
#include <granule/simd/records.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace granule {

template <class Model>
class PairEngine {
 public:
  using History = typename Model::History;
  using Params = typename Model::Params;

  /// One thread's buffers (own cache lines: no false sharing between threads).
  struct alignas(64) Scratch {
    std::vector<std::uint32_t> contacts;  // touching candidates of this thread's chunk
    std::vector<std::uint32_t> near_k;    // near candidates of the chunk (candidate numbers)
    std::vector<PairIndex> near_pairs;    // and their particle pairs, packed
    std::size_t near_count = 0;
    std::size_t count = 0;                // contacts found
    PhaseTimes phase;                     // this thread's phases (Config::phase_timing)
  };

  // ---- the host's view ------------------------------------------------------------------------
  /// The candidate list changed (rebuilt, reordered, restored): re-split it over the threads.
  void list_changed() { chunks_stale_ = true; }
  /// Forgets every cache (after a restore): chunks and near lists are rebuilt, the
  /// displacement since the last near-list build is measured.
  void invalidate() {
    chunks_stale_ = near_stale_ = true;
    near_moved_ = unbounded;
  }
  /// The integrator's drift moved every particle by at most d since the last call.
  void moved(double d) { near_moved_ += d; }
  bool near_stale() const { return near_stale_; }
  /// Margin of the current near lists [m] (0: no near lists).
  double near_margin() const { return near_margin_; }
  std::size_t near_builds() const { return near_builds_; }
  std::size_t near_pair_count(int nt, std::size_t candidates) const {
    std::size_t c = 0;
    for (std::size_t t = 0; t < scratch_.size() && t < static_cast<std::size_t>(nt); ++t) c += scratch_[t].near_count;
    return near_margin_ > 0.0 ? c : candidates;
  }
  std::span<const std::size_t> thread_chunks() const { return chunk_bounds_; }
  PhaseTimes phase(int t) const {
    return static_cast<std::size_t>(t) < scratch_.size() ? scratch_[static_cast<std::size_t>(t)].phase : PhaseTimes{};
  }
  PhaseTimes& phase(int t) { return scratch_[static_cast<std::size_t>(t)].phase; }
  void reset_phase_times() {
    for (auto& sc : scratch_) sc.phase = {};
  }

  /// Before the force region, on the calling thread: the thread chunks (x0: the search's
  /// reference positions, empty without), the model's reach (RangedContactModel: contacts are
  /// the pairs with gap < reach; 0 otherwise), and on a step (Commit) whether the near lists of
  /// margin `margin` (beyond the reach) are rebuilt.
  template <bool Commit>
  void begin(const ParticleStore& ps, std::span<const PairIndex> pairs, std::span<const double> x0, int nt,
             double margin, double reach) {
    reach_ = reach;
    if (scratch_.size() < static_cast<std::size_t>(nt)) scratch_.resize(static_cast<std::size_t>(nt));
    if (nt != chunk_threads_) chunks_stale_ = true;
    if (chunks_stale_) split(ps, pairs, x0, nt);
    if constexpr (Commit) update_near_state(ps, margin, nt);
  }

  /// After the force region: the caches are current; returns the contacts found.
  template <bool Commit>
  std::size_t end(int nt) {
    chunks_stale_ = false;
    if constexpr (Commit) {
      if (near_stale_ && near_margin_ > 0.0) ++near_builds_;
      near_stale_ = false;
    } else {
      near_stale_ = true;  // a set-up pass does not build near lists (it must not end histories)
    }
    chunk_threads_ = nt;
    std::size_t contacts = 0;
    for (int t = 0; t < nt; ++t) contacts += scratch_[static_cast<std::size_t>(t)].count;
    return contacts;
  }

  /// Thread t: its chunk's contacts, added to its records in the force buffers (opened here;
  /// the host drains them with the sums after the walls' contacts).
  template <bool Commit>
  void forces(const ForcePass<Model>& p, PairContactStore<History>& hist, std::span<const PairIndex> pairs,
              ForceBuffers& buffers, int t) {
    constexpr std::size_t AS = simd::acc_stride;
    ParticleStore& ps = p.ps;
    const std::size_t n = ps.size();
    double* kin = p.kin;
    if (!p.kin_packed) simd::pack_kinematics(ps, kin);  // a worksharing loop
    Scratch& sc = scratch_[static_cast<std::size_t>(t)];
    const parallel::Range range{chunk_bounds_[static_cast<std::size_t>(t)],
                                chunk_bounds_[static_cast<std::size_t>(t) + 1]};
    // the records this chunk's candidates can touch (recomputed when the list changed)
    if (chunks_stale_) buffers.mark_pairs(t, pairs, range.begin, range.end, n);
    double* acc = buffers.open(t, n);

    // 1. touching candidates (a contact that ended loses its history: the pass touches the
    // ones that go on, PairContactStore::begin_pass); with near lists, only the near
    // candidates are tested: the others cannot touch before the next near-list build, and lose
    // their history when that list is built
    sc.contacts.resize(range.end - range.begin + 1);
    const auto end_contact = [](std::uint32_t) {};
    const bool timing = Commit && p.cfg.phase_timing;  // (a set-up pass is not a step)
    double clk = timing ? detail::phase_clock() : 0.0;
    const PairIndex* list = pairs.data();  // what is tested: the chunk, or its near list
    const std::uint32_t* numbers = nullptr;
    std::size_t first = range.begin, last = range.end;
    if (Commit && near_margin_ > 0.0) {
      if (near_stale_) {
        sc.near_k.resize(range.end - range.begin + 1);
        sc.near_pairs.resize(range.end - range.begin + 1);
        sc.near_count = simd::close_pairs(pairs.data(), nullptr, range.begin, range.end, kin,
                                          near_margin_ + reach_, sc.near_k.data(), end_contact);
        for (std::size_t q = 0; q < sc.near_count; ++q) sc.near_pairs[q] = pairs[sc.near_k[q]];
        if (timing) clk = detail::lap(sc.phase.near_lists, clk);
      }
      list = sc.near_pairs.data(), numbers = sc.near_k.data(), first = 0, last = sc.near_count;
    }
    // 2. + 3. evaluate and accumulate, in slices of the tested list: a slice's contacts are
    // evaluated (whole batches; a batch may span slices) while their records are still in L1.
    // The contacts, their batches and the order of the sums are those of one pass.
    const bool batched = BatchedContactModel<Model> && p.batched;
    constexpr std::size_t slice = 256;
    std::size_t cnt = 0, b = 0;
    for (std::size_t s0 = first; s0 < last; s0 += slice) {
      const std::size_t found = cnt;
      cnt += simd::close_pairs(list, numbers, s0, std::min(last, s0 + slice), kin, reach_,
                               sc.contacts.data() + cnt, end_contact);
      // the slice's contacts' histories and their two accumulation records, ahead of their
      // evaluation: in list order but sparse, and the hardware prefetchers do not keep up
      if constexpr (Commit)
        for (std::size_t q = found; q < cnt; ++q) {
          const std::uint32_t k = sc.contacts[q];
          hist.prefetch(k);
          __builtin_prefetch(acc + AS * pairs[k].i, 1);
          __builtin_prefetch(acc + AS * pairs[k].j, 1);
        }
      if (timing) clk = detail::lap(sc.phase.narrow, clk);
      if constexpr (BatchedContactModel<Model>)
        if (batched) b = batches<Commit>(p, hist, pairs, sc, acc, b, cnt, false);
      if (timing) clk = detail::lap(sc.phase.pairs, clk);
    }
    if constexpr (BatchedContactModel<Model>)
      if (batched) b = batches<Commit>(p, hist, pairs, sc, acc, b, cnt, true);
    sc.count = cnt;
    for (; b < cnt; ++b) scalar<Commit>(p, hist, pairs, sc.contacts[b], acc);
    if (timing) detail::lap(sc.phase.pairs, clk);
  }

 private:
  static constexpr double unbounded = std::numeric_limits<double>::infinity();

  /// Splits the candidate list into nt contiguous chunks, one per thread, of about equal work.
  /// A candidate costs its contact test each step, a contact about ten times more (the pair
  /// kernel and the accumulation), so with a Verlet list each candidate weighs
  /// 1 + 10 x [touching at the list's build] (its reference positions x0: the split is a
  /// function of checkpointed state, and a restarted run splits as the uninterrupted one did);
  /// other searches split the candidates evenly.
  void split(const ParticleStore& ps, std::span<const PairIndex> pairs, std::span<const double> x0, int nt) {
    const std::size_t m = pairs.size(), team = static_cast<std::size_t>(nt);
    chunk_bounds_.resize(team + 1);
    chunk_bounds_[0] = 0;
    for (std::size_t t = 1; t <= team; ++t) chunk_bounds_[t] = parallel::split(m, static_cast<int>(t) - 1, nt).end;
    const std::size_t n = ps.size();
    if (team < 2 || x0.size() != 3 * n) return;
    const double *x = x0.data(), *y = x + n, *z = y + n, *r = ps.radius.data();
    const auto weight = [&](std::size_t k) -> std::uint64_t {
      const Index i = pairs[k].i, j = pairs[k].j;
      const double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j], rs = r[i] + r[j];
      return dx * dx + dy * dy + dz * dz < rs * rs ? 11u : 1u;
    };
    std::uint64_t total = 0;
    for (std::size_t k = 0; k < m; ++k) total += weight(k);
    std::uint64_t acc = 0;
    std::size_t t = 1;
    for (std::size_t k = 0; k < m && t < team; ++k) {
      acc += weight(k);
      while (t < team && acc * team >= total * t) chunk_bounds_[t++] = k + 1;
    }
    for (; t < team; ++t) chunk_bounds_[t] = m;
  }

  /// Decides whether the near lists are rebuilt this step (before the force region): with every
  /// Verlet-list build or thread-count change, and when a particle has moved more than half
  /// the margin since the last near-list build (so no candidate outside a near list can have
  /// closed the margin: each of the two particles moved less than half of it).
  void update_near_state(const ParticleStore& ps, double margin, int nt) {
    const std::size_t n = ps.size();
    if (!(margin > 0.0 && std::isfinite(margin))) {
      near_margin_ = 0.0;
      return;
    }
    if (!near_stale_ && !chunks_stale_ && margin == near_margin_ && near_x0_.size() == 3 * n) {
      // the drift's bound first (no pass over the positions), then the measured displacement
      if (near_moved_ <= displacement_bound_fraction * 0.5 * margin) return;
      const double d2 = max_squared_displacement(ps, near_x0_, nt);
      if (d2 <= 0.25 * margin * margin) {
        near_moved_ = std::sqrt(d2);
        return;
      }
    }
    near_stale_ = true;
    near_margin_ = margin;
    save_positions(ps, near_x0_);
    near_moved_ = 0.0;
  }

  /// The scalar reference kernel for candidate k (known to touch).
  template <bool Commit>
  static void scalar(const ForcePass<Model>& p, PairContactStore<History>& hist, std::span<const PairIndex> pairs,
                     std::uint32_t k, double* acc) {
    const ParticleStore& ps = p.ps;
    const Index i = pairs[k].i, j = pairs[k].j;
    const double* r = ps.radius.data();
    const double* m = ps.mass.data();
    ContactGeometry<double> g =
        pair_geometry(ps.position.get(i), ps.position.get(j), ps.velocity.get(i), ps.velocity.get(j),
                      ps.angular_velocity.get(i), ps.angular_velocity.get(j), r[i], r[j], m[i], m[j], p.cfg.dt);
    g.update_history = Commit;  // the set-up pass: LIGGGHTS shearupdate = 0
    const Params& prm = p.params(ps.material[i], ps.material[j]);
    ContactResult<double> res;
    if constexpr (Commit) {
      res = p.model.evaluate(g, prm, hist.touch(k));
    } else {
      History h = hist.active(k) ? hist.history(k) : History{};
      res = p.model.evaluate(g, prm, h);
    }
    simd::accumulate_pair(acc, i, j, res);
  }

  /// The batched kernel over this thread's contacts [from, to), P batches of simd::width at a
  /// time where the laws allow it (simd::Pack: the P batches' dependency chains interleaved),
  /// else one; a batch whose lanes mix material pairs runs through the scalar kernel. Returns
  /// the end of the contacts done: the rest, fewer than P batches (`last`: fewer than one),
  /// waits for the next slice or the scalar kernel. The batches, their lanes and the order of
  /// the sums do not depend on P.
  template <bool Commit>
  static std::size_t batches(const ForcePass<Model>& p, PairContactStore<History>& hist,
                             std::span<const PairIndex> pairs, Scratch& sc, double* acc, std::size_t from,
                             std::size_t to, bool last)
    requires BatchedContactModel<Model>
  {
    constexpr std::size_t W = simd::width;
    constexpr std::size_t P = InterleavedContactModel<Model> ? 2 : 1;
    const std::uint32_t* mat = p.ps.material.data();
    const std::size_t full = from + (to - from) / (last ? W : P * W) * (last ? W : P * W);
    Index ii[P * W], jj[P * W];
    History* hp[P * W];
    History copies[P * W];
    simd::BatchResult out[P];
    // lanes [0, n) from contacts ks: indices, and whether they share one material pair
    const auto lanes = [&](const std::uint32_t* ks, std::size_t n) {
      bool uniform = true;
      for (std::size_t l = 0; l < n; ++l) {
        ii[l] = pairs[ks[l]].i;
        jj[l] = pairs[ks[l]].j;
        uniform = uniform && mat[ii[l]] == mat[ii[0]] && mat[jj[l]] == mat[jj[0]];
      }
      for (std::size_t l = 0; uniform && l < n; ++l) {
        if constexpr (Commit) {
          hp[l] = &hist.touch(ks[l]);
        } else {
          copies[l] = hist.active(ks[l]) ? hist.history(ks[l]) : History{};
          hp[l] = &copies[l];
        }
      }
      return uniform;
    };
    std::size_t b = from;
    if constexpr (P > 1) {
      for (; b + P * W <= full; b += P * W) {
        const std::uint32_t* ks = sc.contacts.data() + b;
        if (!lanes(ks, P * W)) break;  // mixed materials: batch by batch from here
        simd::evaluate_pairs_packed<Commit, P>(p.model, p.params(mat[ii[0]], mat[jj[0]]), p.kin, ii, jj, hp, p.cfg.dt,
                                               out);
        for (std::size_t q = 0; q < P; ++q) simd::accumulate_batch(acc, ii + W * q, jj + W * q, out[q], W);
      }
    }
    for (; b < full; b += W) {
      const std::uint32_t* ks = sc.contacts.data() + b;
      if (!lanes(ks, W)) {
        for (std::size_t l = 0; l < W; ++l) scalar<Commit>(p, hist, pairs, ks[l], acc);
        continue;
      }
      simd::evaluate_pairs<Commit>(p.model, p.params(mat[ii[0]], mat[jj[0]]), p.kin, ii, jj, hp, W, p.cfg.dt, out[0]);
      simd::accumulate_batch(acc, ii, jj, out[0], W);
    }
    return full;
  }

  std::vector<Scratch> scratch_;
  int chunk_threads_ = 0;
  bool chunks_stale_ = true;
  std::vector<std::size_t> chunk_bounds_;  // thread t's candidates: [bounds[t], bounds[t + 1])
  bool near_stale_ = true;                 // the near lists must be rebuilt before the next contact test
  double near_margin_ = 0.0;               // margin of the current near lists [m] (0: no near lists)
  std::size_t near_builds_ = 0;
  std::vector<double> near_x0_;  // positions at the last near-list build (x..., y..., z...)
  double reach_ = 0.0;             // the model's reach this pass [m]
  double near_moved_ = unbounded;  // bound of any particle's displacement since the last near-list build [m]
};

}  // namespace granule
