// SPDX-License-Identifier: MIT
// Whole steps of the settle-box case (Hertz limitForce + Mindlin + CDT, five plane walls,
// VerletList<CellGrid> skin 0.2 mm, dt 5e-6 s) on settled polydisperse beds of N = 10k, 50k and
// 200k particles, 1 thread and all threads. Counters: us_per_particle_step (wall time / (N x
// steps): the cost growth with N), contacts per particle, mem_mib (resident memory the
// simulation added), peak_mib (process VmHWM so far). One iteration = `run(10)`, ten steps (how
// a program runs many steps; run(n) defers each inner step's second half kick into the next
// step's pass, which a loop of step() calls cannot).
// BM_StepPhases: the same steps with Config::phase_timing, each phase's wall time per
// particle-step as a counter (thread 0's view; us_pair_wait = its wait for the team before the
// sums, us_region_rest = the force region's fork and join and the set-up outside the phases;
// us_last_* = the last thread's own pair work, wait and sums; near_builds = near-list builds
// since the start, set-up included): which part of the step grows with N, and which does not
// scale with threads.
#include "bench_support.hpp"

#include <benchmark/benchmark.h>

using namespace granule;
using namespace granule::bench;

// Every N runs the same window: 100 iterations of run(10), 1000 steps (5 ms of simulated time)
// from the same start, so the costs per particle-step compare the same stretch of the beds'
// motion. (With a minimum time instead, 10k ran ~5000 steps and 200k ~130, all of them in the
// first steps after the start, where the beds -- restarted without contact history -- move most
// and the lists are rebuilt most often.) The synthetic cloud that stands in without the anchor
// beds (CI) is not at rest -- it overlaps and flies apart -- and runs one iteration, to show that
// the benchmark runs.
static const benchmark::IterationCount window = anchor_beds() ? 100 : 1;

static void BM_Step(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  bool synthetic = false;
  const Dump d = bed(n, synthetic);
  const double rss0 = proc_mib("VmRSS:");
  Sim sim(config(threads), settle_box_model(), {}, search());
  fill(sim, d);
  sim.run(5);  // set-up and warm-up outside the timing
  const std::size_t builds0 = sim.search().builds();
  constexpr std::uint64_t steps_per_iteration = 10;
  for (auto _ : state) sim.run(steps_per_iteration);
  const double steps = static_cast<double>(state.iterations() * steps_per_iteration);
  state.counters["builds_per_1000_steps"] =
      1000.0 * static_cast<double>(sim.search().builds() - builds0) / steps;
  state.counters["candidates_per_particle"] =
      static_cast<double>(sim.search().pairs().size()) / static_cast<double>(sim.size());
  const double np = static_cast<double>(sim.size());
  state.counters["us_per_particle_step"] = benchmark::Counter(
      np * steps * 1e-6,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["contacts_per_particle"] = 2.0 * static_cast<double>(sim.pair_contact_count()) / np;
  state.counters["mem_mib"] = proc_mib("VmRSS:") - rss0;
  state.counters["peak_mib"] = proc_mib("VmHWM:");
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(steps_per_iteration * sim.size()));
  state.SetLabel(std::string(synthetic ? "synthetic" : "settle-box") + " threads=" +
                 std::to_string(parallel::resolve_threads(threads)));
}
BENCHMARK(BM_Step)
    ->ArgsProduct({{10000, 50000, 200000}, {1, 0}})
    ->Iterations(window)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

static void BM_StepPhases(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  bool synthetic = false;
  const Dump d = bed(n, synthetic);
  Config c = config(threads);
  c.phase_timing = true;
  Sim sim(c, settle_box_model(), {}, search());
  fill(sim, d);
  sim.run(5);
  sim.reset_phase_times();
  const std::size_t builds0 = sim.search().builds();
  constexpr std::uint64_t steps_per_iteration = 10;
  for (auto _ : state) sim.run(steps_per_iteration);
  state.counters["builds_per_1000_steps"] =
      1000.0 * static_cast<double>(sim.search().builds() - builds0) /
      static_cast<double>(state.iterations() * steps_per_iteration);
  state.counters["near_builds"] = static_cast<double>(sim.near_list_builds());
  const double per = 1e6 / (static_cast<double>(state.iterations() * steps_per_iteration) *
                            static_cast<double>(sim.size()));
  const PhaseTimes p = sim.phase_times(0);
  state.counters["us_integrate"] = p.integrate * per;
  state.counters["us_search"] = p.search * per;
  state.counters["us_near_lists"] = p.near_lists * per;
  state.counters["us_narrow"] = p.narrow * per;
  state.counters["us_pairs"] = p.pairs * per;
  state.counters["us_pair_wait"] = p.pair_wait * per;
  state.counters["us_sums"] = p.sums * per;
  state.counters["us_walls"] = p.walls * per;
  state.counters["us_region_rest"] =
      (p.force_region - p.near_lists - p.narrow - p.pairs - p.pair_wait - p.sums - p.walls) * per;
  if (parallel::resolve_threads(threads) > 1) {  // the last thread's own view of the region
    const PhaseTimes q = sim.phase_times(parallel::resolve_threads(threads) - 1);
    state.counters["us_last_narrow_pairs"] = (q.narrow + q.pairs) * per;
    state.counters["us_last_pair_wait"] = q.pair_wait * per;
    state.counters["us_last_sums"] = q.sums * per;
  }
  state.counters["us_timed"] = (p.integrate + p.search + p.force_region) * per;  // the phases above
  state.SetLabel(std::string(synthetic ? "synthetic" : "settle-box") + " threads=" +
                 std::to_string(parallel::resolve_threads(threads)));
}
BENCHMARK(BM_StepPhases)
    ->ArgsProduct({{10000, 50000, 200000}, {1, 0}})
    ->Iterations(window)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
