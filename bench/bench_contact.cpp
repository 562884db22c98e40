// SPDX-License-Identifier: MIT
// Pair-force kernels on the settled 10k bed (settle-box parameters), per contact model:
//   BM_PairForces_scalar  one contact at a time: pair_geometry + Model::evaluate (the reference)
//   BM_PairForces_simd    simd::width contacts at a time: simd::evaluate_pairs
//   BM_PairForces_packed  2 x simd::width at a time as one simd::Pack<2>: simd::evaluate_pairs_packed
//                         (what Simulation runs for packable laws)
// for the settle-box model Hertz + Mindlin + Cdt (the plain names, comparable with earlier
// results) and, as BM_PairForces_<kernel><Name>, Hertz + Mindlin + Epsd, Hooke + Mindlin + Cdt
// and Hertz + Mindlin + a user rolling law (examples/custom_laws.hpp, outside the library), each model with
// its own History per contact (normal laws with limitForce on, as the settle box).
//   BM_NarrowPhase/...    which candidates touch: simd::touching_pairs vs a plain scalar loop
// items/s = contacts/s (pair forces) or candidate pairs/s (narrow phase). Both accumulate into
// the packed per-particle buffer, as the Simulation does.
#include "bench_support.hpp"
#include "../examples/custom_laws.hpp"

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

using namespace granule;
using namespace granule::bench;

namespace {

using HertzMindlinEpsd = Contact<Hertz, Mindlin, Epsd>;
using HookeMindlinCdt = Contact<Hooke, Mindlin, Cdt>;
// a user law written outside include/, as an application would: the rolling spring-slider with a
// history of its own of examples/custom_laws.hpp (the custom_contact example's)
using HertzMindlinUserRolling = Contact<Hertz, Mindlin, user::SpringRolling>;
static_assert(simd::PackedContactModel<Model> && simd::PackedContactModel<HertzMindlinEpsd> &&
              simd::PackedContactModel<HookeMindlinCdt> && simd::PackedContactModel<HertzMindlinUserRolling>);

/// The settled bed's contacts, shared by every model.
struct PairSetup {
  ParticleStore ps;
  std::vector<PairIndex> pairs;
  std::vector<std::uint32_t> contacts;
  aligned_vector<double> kin, acc;
  bool synthetic = false;
};
PairSetup& setup() {
  static PairSetup s = [] {
    PairSetup p;
    const Dump d = bed(10000, p.synthetic);
    Sim sim(config(1), settle_box_model(), {}, search());
    fill(sim, d);
    sim.step();
    p.ps = sim.particles();
    const auto pr = sim.search().pairs();
    p.pairs.assign(pr.begin(), pr.end());
    p.kin.resize(p.ps.size() * simd::kin_stride);
    p.acc.assign(p.ps.size() * simd::acc_stride, 0.0);
    simd::pack_kinematics(p.ps, p.kin.data());
    p.contacts.resize(p.pairs.size() + 1);
    p.contacts.resize(simd::touching_pairs(p.pairs.data(), 0, p.pairs.size(), p.kin.data(),
                                           p.contacts.data(), [](std::size_t) {}));
    return p;
  }();
  return s;
}

/// Model M with the settle-box's pair parameters and one M::History per candidate pair.
template <class M>
struct ModelSetup {
  M model;
  typename M::Params params;
  std::vector<typename M::History> hist;
};
template <class M>
ModelSetup<M>& model_setup() {
  static ModelSetup<M> s = [] {
    ModelSetup<M> m;
    m.model.normal.limit_force = true;  // limitForce on
    const Material steel{1.0e7, 0.267, 7980};
    m.params = m.model.make_params({steel, steel, {0.3, 0.5, 0.5}});
    m.hist.resize(setup().pairs.size());
    return m;
  }();
  return s;
}

void add(double* acc, Index i, Index j, const double* f, const double* ti, const double* tj) {
  double* a = acc + simd::acc_stride * i;
  double* b = acc + simd::acc_stride * j;
  for (int c = 0; c < 3; ++c) {
    a[c] += f[c], b[c] -= f[c], a[3 + c] += ti[c], b[3 + c] += tj[c];
  }
}
}  // namespace

template <class M>
static void BM_PairForces_scalar(benchmark::State& state) {
  PairSetup& s = setup();
  ModelSetup<M>& m = model_setup<M>();
  const ParticleStore& ps = s.ps;
  for (auto _ : state) {
    for (const std::uint32_t k : s.contacts) {
      const Index i = s.pairs[k].i, j = s.pairs[k].j;
      const ContactGeometry<double> g = pair_geometry(
          ps.position.get(i), ps.position.get(j), ps.velocity.get(i), ps.velocity.get(j),
          ps.angular_velocity.get(i), ps.angular_velocity.get(j), ps.radius[i], ps.radius[j],
          ps.mass[i], ps.mass[j], 5e-6);
      const ContactResult<double> r = m.model.evaluate(g, m.params, m.hist[k]);
      add(s.acc.data(), i, j, r.force.data(), r.torque_i.data(), r.torque_j.data());
    }
    benchmark::DoNotOptimize(s.acc.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.contacts.size()));
  state.SetLabel(s.synthetic ? "synthetic bed" : "settle-box 10k bed");
}

template <class M>
static void BM_PairForces_simd(benchmark::State& state) {
  PairSetup& s = setup();
  ModelSetup<M>& m = model_setup<M>();
  constexpr std::size_t W = simd::width;
  const std::size_t full = s.contacts.size() / W * W;
  Index ii[W], jj[W];
  typename M::History* hp[W];
  simd::BatchResult out;
  for (auto _ : state) {
    for (std::size_t b = 0; b < full; b += W) {
      for (std::size_t l = 0; l < W; ++l) {
        const std::uint32_t k = s.contacts[b + l];
        ii[l] = s.pairs[k].i, jj[l] = s.pairs[k].j, hp[l] = &m.hist[k];
      }
      simd::evaluate_pairs<true>(m.model, m.params, s.kin.data(), ii, jj, hp, W, 5e-6, out);
      simd::accumulate_batch(s.acc.data(), ii, jj, out, W);
    }
    benchmark::DoNotOptimize(s.acc.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(full));
  state.SetLabel("width " + std::to_string(W));
}

template <class M>
static void BM_PairForces_packed(benchmark::State& state) {
  PairSetup& s = setup();
  ModelSetup<M>& m = model_setup<M>();
  constexpr std::size_t W = simd::width, L = 2 * W;
  const std::size_t full = s.contacts.size() / L * L;
  Index ii[L], jj[L];
  typename M::History* hp[L];
  simd::BatchResult out[2];
  for (auto _ : state) {
    for (std::size_t b = 0; b < full; b += L) {
      for (std::size_t l = 0; l < L; ++l) {
        const std::uint32_t k = s.contacts[b + l];
        ii[l] = s.pairs[k].i, jj[l] = s.pairs[k].j, hp[l] = &m.hist[k];
      }
      simd::evaluate_pairs_packed<true, 2>(m.model, m.params, s.kin.data(), ii, jj, hp, 5e-6, out);
      simd::accumulate_batch(s.acc.data(), ii, jj, out[0], W);
      simd::accumulate_batch(s.acc.data(), ii + W, jj + W, out[1], W);
    }
    benchmark::DoNotOptimize(s.acc.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(full));
  state.SetLabel("2 x width " + std::to_string(W));
}

// the settle-box model under its earlier names, then the others as BM_PairForces_<kernel><Model>
BENCHMARK(BM_PairForces_scalar<Model>)->Name("BM_PairForces_scalar");
BENCHMARK(BM_PairForces_simd<Model>)->Name("BM_PairForces_simd");
BENCHMARK(BM_PairForces_packed<Model>)->Name("BM_PairForces_packed");
BENCHMARK_TEMPLATE(BM_PairForces_scalar, HertzMindlinEpsd);
BENCHMARK_TEMPLATE(BM_PairForces_simd, HertzMindlinEpsd);
BENCHMARK_TEMPLATE(BM_PairForces_packed, HertzMindlinEpsd);
BENCHMARK_TEMPLATE(BM_PairForces_scalar, HookeMindlinCdt);
BENCHMARK_TEMPLATE(BM_PairForces_simd, HookeMindlinCdt);
BENCHMARK_TEMPLATE(BM_PairForces_packed, HookeMindlinCdt);
BENCHMARK_TEMPLATE(BM_PairForces_scalar, HertzMindlinUserRolling);
BENCHMARK_TEMPLATE(BM_PairForces_simd, HertzMindlinUserRolling);
BENCHMARK_TEMPLATE(BM_PairForces_packed, HertzMindlinUserRolling);

static void BM_NarrowPhase_scalar(benchmark::State& state) {
  PairSetup& s = setup();
  std::vector<std::uint32_t> out(s.pairs.size() + 1);
  const double* kin = s.kin.data();
  for (auto _ : state) {
    std::size_t cnt = 0;
    for (std::size_t k = 0; k < s.pairs.size(); ++k) {
      const double* a = kin + simd::kin_stride * s.pairs[k].i;
      const double* b = kin + simd::kin_stride * s.pairs[k].j;
      const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2], rs = a[3] + b[3];
      out[cnt] = static_cast<std::uint32_t>(k);
      cnt += dx * dx + dy * dy + dz * dz < rs * rs ? 1 : 0;
    }
    benchmark::DoNotOptimize(cnt);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.pairs.size()));
}
BENCHMARK(BM_NarrowPhase_scalar);

static void BM_NarrowPhase_simd(benchmark::State& state) {
  PairSetup& s = setup();
  std::vector<std::uint32_t> out(s.pairs.size() + 1);
  for (auto _ : state) {
    const std::size_t cnt = simd::touching_pairs(s.pairs.data(), 0, s.pairs.size(), s.kin.data(),
                                                 out.data(), [](std::size_t) {});
    benchmark::DoNotOptimize(cnt);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.pairs.size()));
}
BENCHMARK(BM_NarrowPhase_simd);
