// SPDX-License-Identifier: MIT
// Neighbour-list builds (CellGrid, skin 0.2 mm) on the settle-box beds (Morton-ordered, as in a
// Simulation), items/s = particles/s; the same bed with every radius set to the mean radius
// shows what the 1:6 size ratio costs; BruteForce for scale at small N.
#include "bench_support.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <numeric>
#include <random>
#include <string>

using namespace granule;
using namespace granule::bench;

namespace {
ParticleStore store(std::size_t n, bool mono) {
  bool synthetic = false;
  Dump d = bed(n, synthetic);
  if (mono) {
    double mean = 0;
    for (const auto& a : d.atoms) mean += a.r;
    mean /= static_cast<double>(d.atoms.size());
    for (auto& a : d.atoms) a.r = mean;
  }
  ParticleStore ps;
  for (std::size_t i = 0; i < d.atoms.size(); ++i) {
    const Atom& a = d.atoms[i];
    ps.push_back(ParticleId{i}, {a.x, a.y, a.z}, {a.vx, a.vy, a.vz}, Vec3::Zero(), a.r, 1.0, 0);
  }
  SpatialOrder order;  // as the Simulation stores them
  const auto perm = order.compute(ps);
  const std::vector<Index> copy(perm.begin(), perm.end());
  ps.permute(copy);
  return ps;
}
}  // namespace

static void BM_CellGridBuild(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const bool mono = state.range(1) == 1;
  const bool aware = state.range(2) != 0;
  const ParticleStore ps = store(n, mono);
  CellGrid grid;
  grid.size_aware = aware;
  std::vector<PairIndex> out;
  for (auto _ : state) {
    grid.build(ps, 0.2e-3, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(ps.size()));
  state.counters["pairs"] = static_cast<double>(out.size());
  state.SetLabel(std::string(mono ? "monodisperse (mean radius)" : "PSD 1:5.6") +
                 (aware ? ", size-aware cells" : ", uniform cells"));
}
// args: N, monodisperse?, size-aware?
BENCHMARK(BM_CellGridBuild)
    ->ArgsProduct({{10000, 50000, 200000}, {0}, {0, 1}})
    ->Args({10000, 1, 0})
    ->Args({10000, 1, 1})
    ->Unit(benchmark::kMillisecond);

// One large sphere among many small ones: n spheres of radius 0.5 mm on a jittered cubic
// lattice (spacing 1.02 mm: each touches its six neighbours within the skin) with one sphere of
// radius 25 mm (5 cm across) at its centre, the small ones inside it left out (the lattice is
// widened so that n remain); against the same n spheres without the large one. The default grid
// switches to size-aware cells (CellGrid::size_aware_above); the forced uniform grid (above = 0)
// shows the cost without (at 20k only: it grows with N^2).
static void BM_CellGridOneLarge(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const bool large = state.range(1) != 0, uniform = state.range(2) != 0;
  const double a = 1.02e-3, r = 0.5e-3, big = 25e-3;
  const double hole = large ? 4.0 / 3.0 * pi * (big + r) * (big + r) * (big + r) / (a * a * a) : 0.0;
  const auto side = static_cast<std::size_t>(std::ceil(std::cbrt(static_cast<double>(n) + hole))) + 1;
  const Vec3 centre = Vec3::Constant(0.5 * a * static_cast<double>(side));
  ParticleStore ps;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> jitter(-0.01e-3, 0.01e-3);
  if (large) ps.push_back(ParticleId{0}, centre, Vec3::Zero(), Vec3::Zero(), big, 1.0, 0);
  for (std::size_t k = 0; ps.size() < n + (large ? 1 : 0) && k < side * side * side; ++k) {
    const Vec3 x(a * static_cast<double>(k % side) + jitter(rng), a * static_cast<double>(k / side % side) + jitter(rng),
                 a * static_cast<double>(k / (side * side)) + jitter(rng));
    if (large && (x - centre).norm() < big + r) continue;
    ps.push_back(ParticleId{ps.size()}, x, Vec3::Zero(), Vec3::Zero(), r, 1.0, 0);
  }
  CellGrid grid;
  if (uniform) grid.size_aware_above = 0.0;
  std::vector<PairIndex> out;
  for (auto _ : state) {
    grid.build(ps, 0.05e-3, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(ps.size()));
  state.counters["pairs"] = static_cast<double>(out.size());
  state.SetLabel(std::string(large ? "one 5 cm sphere among 1 mm ones" : "1 mm spheres only") +
                 (grid.last_size_aware() ? ", size-aware cells" : ", uniform cells"));
}
// args: N, the large sphere?, uniform cells forced?
BENCHMARK(BM_CellGridOneLarge)
    ->Args({100000, 0, 0})
    ->Args({100000, 1, 0})
    ->Args({20000, 0, 0})
    ->Args({20000, 1, 0})
    ->Args({20000, 1, 1})
    ->Unit(benchmark::kMillisecond);

static void BM_BruteForceBuild(benchmark::State& state) {
  ParticleStore ps = store(10000, false);
  ps.resize(static_cast<std::size_t>(state.range(0)));
  BruteForce bf;
  std::vector<PairIndex> out;
  for (auto _ : state) {
    bf.build(ps, 0.2e-3, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_BruteForceBuild)->Arg(1024)->Arg(4096)->Unit(benchmark::kMillisecond);

// The history transfer of a list rebuild (PairContactStore::remap): the bed after a few steps,
// its contacts' histories carried to the same list again (every contact found again; a rebuild
// transfers them to a new list the same way). items/s = candidates/s.
static void BM_HistoryTransfer(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  bool synthetic = false;
  const Dump d = bed(n, synthetic);
  Sim sim(config(1), settle_box_model(), {}, search());
  fill(sim, d);
  sim.run(5);
  const auto pairs = sim.search().pairs();
  PairContactStore<Sim::History> hist;
  hist.remap(pairs, sim.particles());
  std::size_t contacts = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k)
    if (sim.pair_histories().active(k)) hist.touch(k), ++contacts;
  for (auto _ : state) {
    hist.remap(pairs, sim.particles());
    benchmark::DoNotOptimize(hist.history(0));
  }
  state.counters["contacts"] = static_cast<double>(contacts);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pairs.size()));
  state.SetLabel(synthetic ? "synthetic" : "settle-box");
}
BENCHMARK(BM_HistoryTransfer)->Arg(10000)->Arg(50000)->Arg(200000)->Unit(benchmark::kMillisecond);
