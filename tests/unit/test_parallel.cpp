// SPDX-License-Identifier: MIT
// OpenMP threads: for a given thread count the run is deterministic (byte-identical state run to
// run: checkpoint/restart relies on it), and across thread counts the results agree to
// round-off (the per-particle sums of contact forces are added in another order). Without
// OpenMP, Config::threads is ignored and both runs are single-threaded (the checks still hold).
// Tolerance across thread counts: as in test_fast_paths.cpp, summation-order round-off of
// ~1e-13 of the largest force after one step; 1e-8 after 30 steps of feedback.
#include "test_fast_paths_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>

using namespace granule;
using namespace granule::test;

namespace {
FastSim make(int threads) {
  FastSim sim(fast_config(threads, KernelPolicy::simd, 2), settle_box_model(), {},
              VerletList<CellGrid>(0.05e-3));
  fill_cloud(sim, {.n = 2000, .solid_fraction = 0.45, .seed = 3});
  return sim;
}
}  // namespace

TEST_CASE("threads: deterministic for a thread count, round-off across counts") {
  FastSim one = make(1), two_a = make(2), two_b = make(2);
  one.step();
  two_a.step();
  two_b.step();
  CHECK(contact_set(one) == contact_set(two_a));
  CHECK(difference(one, two_a).force < 1e-11);
  one.run(29);
  two_a.run(29);
  two_b.run(29);
  const auto a = state_bytes(two_a), b = state_bytes(two_b);
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
  CHECK(contact_set(one) == contact_set(two_a));
  CHECK(difference(one, two_a).force < 1e-8);
  CHECK(difference(one, two_a).torque < 1e-8);
  MESSAGE("OpenMP " << std::string(parallel::has_openmp ? "on" : "off") << ", threads resolved for 2: "
                    << parallel::resolve_threads(2));
}

TEST_CASE("threads = 0 means all available threads") {
  CHECK(parallel::resolve_threads(0) >= 1);
  CHECK(parallel::resolve_threads(1) == 1);
  if (!parallel::has_openmp) CHECK(parallel::resolve_threads(4) == 1);
}

TEST_CASE("threads: wall contacts are summed by the thread owning the particle, in slot order") {
  // Particles far apart (no pair contacts) slide on a floor, half of them also against a
  // cylinder shell: only wall forces act, and each particle's are added
  // in the same order whatever the thread count, so 1, 2 and 3 threads give identical bytes and
  // identical wall histories (merged back from the threads' passes in (slot, particle) order).
  auto make = [](int threads) {
    FastSim sim(fast_config(threads, KernelPolicy::simd, 0), settle_box_model(), {},
                VerletList<CellGrid>(0.1e-3));
    const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.267, .density = 7980});
    sim.set_pair(m, m, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.5});
    sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
    sim.add_wall(Cylinder{{0, 0, 0}, {0, 0, 1}, 0.02, 0.01}, m);
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < 120; ++k) {
      const double a = 2 * pi * k / 120.0, rr = k % 2 ? 0.019501 : 0.010 + 0.002 * ((k / 2) % 3);
      sim.add_particle({.position = {rr * std::cos(a), rr * std::sin(a), 0.49998e-3},
                        .velocity = {-0.05 * std::sin(a), 0.05 * std::cos(a), 0.0},  // sliding along the ring
                        .angular_velocity = {10 * u(rng), 10 * u(rng), 10 * u(rng)},
                        .radius = 0.5e-3,
                        .material = m});
    }
    return sim;
  };
  FastSim one = make(1), two = make(2), three = make(3);
  for (FastSim* s : {&one, &two, &three}) s->run(60);
  REQUIRE(one.pair_contact_count() == 0);
  REQUIRE(one.wall_contact_count() > 150);  // 120 on the floor, 60 also on the cylinder
  const auto a = state_bytes(one), b = state_bytes(two), c = state_bytes(three);
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
  CHECK(std::memcmp(a.data(), c.data(), a.size() * sizeof(double)) == 0);
  const auto &ha = one.wall_histories().entries(), &hb = two.wall_histories().entries(),
             &hc = three.wall_histories().entries();
  REQUIRE(ha.size() == hb.size());
  REQUIRE(ha.size() == hc.size());
  bool same = true;
  for (std::size_t q = 0; q < ha.size(); ++q)
    same = same && ha[q].slot == hb[q].slot && ha[q].particle == hb[q].particle &&
           ha[q].history.t.displacement == hb[q].history.t.displacement &&
           ha[q].slot == hc[q].slot && ha[q].particle == hc[q].particle &&
           ha[q].history.t.displacement == hc[q].history.t.displacement;
  CHECK(same);
  MESSAGE("wall contacts " << one.wall_contact_count() << ", histories " << ha.size());
}

TEST_CASE("phase timing: off by default and no effect on the state; on, the phases add up") {
  // Config::phase_timing only reads a clock: the state stays byte-identical to a run without it.
  // The phases inside the force region are measured by each thread within the region the
  // calling thread times, so (up to the clock's resolution, 1e-6 s of slack) they sum to no
  // more than force_region; the pair phase of a dense cloud cannot take zero time over 20 steps.
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    FastSim plain = make(threads);
    Config c = fast_config(threads, KernelPolicy::simd, 2);
    c.phase_timing = true;
    FastSim timed(c, settle_box_model(), {}, VerletList<CellGrid>(0.05e-3));
    fill_cloud(timed, {.n = 2000, .solid_fraction = 0.45, .seed = 3});
    plain.run(20);
    timed.run(20);
    const auto a = state_bytes(plain), b = state_bytes(timed);
    REQUIRE(a.size() == b.size());
    CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
    const PhaseTimes off = plain.phase_times(0);
    CHECK(off.integrate == 0.0);
    CHECK(off.pairs == 0.0);
    CHECK(off.force_region == 0.0);
    const int team = parallel::resolve_threads(threads);
    for (int t = 0; t < team; ++t) {
      CAPTURE(t);
      const PhaseTimes p = timed.phase_times(t);
      CHECK(p.integrate > 0.0);
      CHECK(p.narrow > 0.0);
      CHECK(p.pairs > 0.0);
      CHECK(p.sums > 0.0);
      CHECK(p.walls >= 0.0);
      CHECK(p.pair_wait >= 0.0);
      CHECK(p.near_lists + p.narrow + p.pairs + p.pair_wait + p.sums + p.walls <= p.force_region + 1e-6);
    }
    timed.reset_phase_times();
    CHECK(timed.phase_times(0).pairs == 0.0);
    CHECK(timed.phase_times(0).integrate == 0.0);
  }
}
