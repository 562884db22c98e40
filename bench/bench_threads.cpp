// SPDX-License-Identifier: MIT
// Race-free force accumulation with threads, measured both ways on the settled 10k bed's
// contacts (Hertz + Mindlin + CDT, batched kernel, histories read only so that both variants
// do the same arithmetic per evaluation):
//   BM_Accumulate_half/T  the library's scheme: each contact once (half list), thread t evaluates
//                         its chunk and adds f_i += F, f_j -= F into its own buffer; then every
//                         particle sums the buffers in thread order (one more pass over memory).
//   BM_Accumulate_full/T  full list: each contact twice, (i, j) and (j, i); thread t owns a range
//                         of particles and evaluates only the entries whose i it owns, adding to
//                         i alone in one shared buffer (no per-thread buffers, no reduction,
//                         twice the contact evaluations).
// T = threads; items/s = physical contacts per second (the half-list count) for both.
#include "bench_support.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

using namespace granule;
using namespace granule::bench;

namespace {
struct Setup {
  ParticleStore ps;
  std::vector<PairIndex> half, full;       // touching pairs: once / both directions sorted by i
  std::vector<Model::History> hist_half, hist_full;
  std::vector<std::size_t> full_start;      // first entry of each thread's particle range
  aligned_vector<double> kin;
  Model model = settle_box_model();
  Model::Params params{};
};
Setup& setup() {
  static Setup s = [] {
    Setup p;
    bool synthetic = false;
    const Dump d = bed(10000, synthetic);
    Sim sim(config(1), settle_box_model(), {}, search());
    fill(sim, d);
    sim.run(20);
    p.ps = sim.particles();
    p.kin.resize(p.ps.size() * simd::kin_stride);
    simd::pack_kinematics(p.ps, p.kin.data());
    const auto pairs = sim.search().pairs();
    std::vector<std::uint32_t> touching(pairs.size() + 1);
    touching.resize(simd::touching_pairs(pairs.data(), 0, pairs.size(), p.kin.data(), touching.data(),
                                         [](std::size_t) {}));
    for (const std::uint32_t k : touching) {
      const PairIndex q = pairs[k];
      const Model::History h = sim.pair_histories().history(k);
      p.half.push_back(q);
      p.hist_half.push_back(h);
      p.full.push_back(q);
      p.hist_full.push_back(h);
      p.full.push_back({q.j, q.i});
      Model::History r = h;
      r.t.displacement = -h.t.displacement;  // the same spring seen from j
      p.hist_full.push_back(r);
    }
    std::vector<std::size_t> order(p.full.size());
    for (std::size_t q = 0; q < order.size(); ++q) order[q] = q;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.full[a].i < p.full[b].i; });
    std::vector<PairIndex> f2;
    std::vector<Model::History> h2;
    for (const std::size_t q : order) f2.push_back(p.full[q]), h2.push_back(p.hist_full[q]);
    p.full.swap(f2);
    p.hist_full.swap(h2);
    const Material steel{1.0e7, 0.267, 7980};
    p.params = p.model.make_params({steel, steel, {0.3, 0.5, 0.5}});
    return p;
  }();
  return s;
}

/// Evaluates entries [b, e) of `list` (batches, a scalar tail) and hands each batch to add().
template <class Add>
void evaluate_range(const Setup& s, const std::vector<PairIndex>& list, std::vector<Model::History>& hist,
                    std::size_t b, std::size_t e, Add&& add) {
  constexpr std::size_t W = simd::width;
  Index ii[W], jj[W];
  Model::History* hp[W];
  simd::BatchResult out;
  for (std::size_t q = b; q < e; q += W) {
    const std::size_t count = std::min(W, e - q);
    for (std::size_t l = 0; l < W; ++l) {
      const std::size_t k = q + (l < count ? l : 0);
      ii[l] = list[k].i, jj[l] = list[k].j, hp[l] = &hist[k];
    }
    simd::evaluate_pairs<false>(s.model, s.params, s.kin.data(), ii, jj, hp, count, 5e-6, out);
    add(ii, jj, out, count);
  }
}
}  // namespace

static void BM_Accumulate_half(benchmark::State& state) {
  Setup& s = setup();
  const int team = static_cast<int>(state.range(0));
  const std::size_t n = s.ps.size();
  std::vector<aligned_vector<double>> bufs(static_cast<std::size_t>(team), aligned_vector<double>(n * simd::acc_stride));
  std::vector<double> force(6 * n);
  for (auto _ : state) {
    parallel::run(team, [&](int t, int nt) {
      aligned_vector<double>& acc = bufs[static_cast<std::size_t>(t)];
      std::fill(acc.begin(), acc.end(), 0.0);
      const parallel::Range r = parallel::split(s.half.size(), t, nt);
      evaluate_range(s, s.half, s.hist_half, r.begin, r.end,
                     [&](const Index* ii, const Index* jj, const simd::BatchResult& out, std::size_t c) {
                       simd::accumulate_batch(acc.data(), ii, jj, out, c);
                     });
      GRANULE_OMP_BARRIER
      GRANULE_OMP_FOR
      for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 6; ++c) {
          double sum = 0;
          for (int u = 0; u < nt; ++u) sum += bufs[static_cast<std::size_t>(u)][simd::acc_stride * i + c];
          force[6 * i + c] = sum;
        }
    });
    benchmark::DoNotOptimize(force.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.half.size()));
  state.SetLabel("threads=" + std::to_string(parallel::resolve_threads(team)));
}
BENCHMARK(BM_Accumulate_half)->Arg(1)->Arg(2)->UseRealTime();

static void BM_Accumulate_full(benchmark::State& state) {
  Setup& s = setup();
  const int team = static_cast<int>(state.range(0));
  const std::size_t n = s.ps.size();
  aligned_vector<double> acc(n * simd::acc_stride);
  std::vector<double> force(6 * n);
  for (auto _ : state) {
    parallel::run(team, [&](int t, int nt) {
      const parallel::Range owned = parallel::split(n, t, nt);
      // the thread's entries: those whose i lies in its range (the list is sorted by i)
      const auto lo = std::lower_bound(s.full.begin(), s.full.end(), owned.begin,
                                       [](const PairIndex& p, std::size_t v) { return p.i < v; });
      const auto hi = std::lower_bound(s.full.begin(), s.full.end(), owned.end,
                                       [](const PairIndex& p, std::size_t v) { return p.i < v; });
      std::fill(acc.begin() + static_cast<std::ptrdiff_t>(owned.begin * simd::acc_stride),
                acc.begin() + static_cast<std::ptrdiff_t>(owned.end * simd::acc_stride), 0.0);
      evaluate_range(s, s.full, s.hist_full, static_cast<std::size_t>(lo - s.full.begin()),
                     static_cast<std::size_t>(hi - s.full.begin()),
                     [&](const Index* ii, const Index*, const simd::BatchResult& out, std::size_t c) {
                       for (std::size_t l = 0; l < c; ++l) {
                         double* a = acc.data() + simd::acc_stride * ii[l];
                         for (int k = 0; k < 3; ++k) a[k] += out.force[k][l], a[3 + k] += out.torque_i[k][l];
                       }
                     });
      for (std::size_t i = owned.begin; i < owned.end; ++i)
        for (int c = 0; c < 6; ++c) force[6 * i + c] = acc[simd::acc_stride * i + c];
    });
    benchmark::DoNotOptimize(force.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.half.size()));
  state.SetLabel("threads=" + std::to_string(parallel::resolve_threads(team)));
}
BENCHMARK(BM_Accumulate_full)->Arg(1)->Arg(2)->UseRealTime();
