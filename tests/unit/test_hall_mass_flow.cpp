// SPDX-License-Identifier: MIT
// Orifice counting and the steady-flow rule (analysis/mass_flow.hpp) used by examples/hall_flow.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <granule/analysis/mass_flow.hpp>
#include <granule/core/particles.hpp>
#include <sstream>
#include <string>
#include <vector>

using namespace granule;

namespace {
// Out of line: g++ 12 -O2 otherwise warns (falsely) about the store's growth when four
// constant-sized push_backs are folded together.
[[gnu::noinline]] ParticleStore make_store(const std::vector<Vec3>& x,
                                           const std::vector<double>& m) {
  ParticleStore ps;
  for (std::size_t i = 0; i < x.size(); ++i)
    ps.push_back(ParticleId{i}, x[i], Vec3::Zero(), Vec3::Zero(), 1e-4, m[i], 0);
  return ps;
}
}  // namespace

TEST_CASE("each particle is counted once, downwards, inside the counting disc") {
  // 0: crosses inside the disc; 1: crosses outside it; 2: moves up through the plane;
  // 3: crosses down, comes back up and crosses again (counted once).
  ParticleStore ps =
      make_store({{0.0, 0, 0.001}, {0.02, 0, 0.001}, {0.0, 0, -0.003}, {0.001, 0, 0.001}},
                 {1.0, 2.0, 3.0, 4.0});
  MassFlowCounter c(0.0, 0.0, 0.0, 0.01);
  c.arm(ps);
  ps.position.set(0, {0.0, 0, -0.001});
  ps.position.set(1, {0.02, 0, -0.001});
  ps.position.set(2, {0.0, 0, 0.003});
  ps.position.set(3, {0.001, 0, -0.001});
  c.update(ps);
  ps.position.set(3, {0.001, 0, 0.001});
  c.update(ps);
  ps.position.set(3, {0.001, 0, -0.001});
  c.update(ps);
  CHECK(c.count() == 2);
  CHECK(c.mass() == doctest::Approx(1.0 + 4.0));  // exact sums of the masses of 0 and 3
}

TEST_CASE("steady rate of an exactly linear record is its slope") {
  // A record with a 20 ms start-up, then 40 g/s, then a tail: the 20-80 % window lies in the
  // linear part, so the fit must return 40 g/s to round-off.
  std::vector<FlowSample> rec;
  for (int k = 0; k <= 400; ++k) {
    const double t = 1e-3 * k;
    double m = t < 0.02 ? 0.0 : 0.040 * (t - 0.02);
    m = std::min(m, 0.010);
    rec.push_back({t, m, 0, 0});
  }
  const SteadyFlow s = steady_rate(rec, 0.2, 0.8);
  CHECK(s.rate == doctest::Approx(0.040).epsilon(1e-10));
  CHECK(s.r2 == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(s.t_begin >= 0.02 + 0.2 * 0.010 / 0.040 - 1e-12);
}

TEST_CASE("steady rate of the LIGGGHTS hall-small record matches an independent fit") {
  // the LIGGGHTS 3.8 hall-small reference run's flow record (examples/hall_flow/data/liggghts_flow_mu0.5_mur0.5.txt):
  // numpy.polyfit over the samples with 0.2 M <= m <= 0.8 M gives 36.6688 g/s from 158 samples
  // (computed once with /usr/bin/python3, numpy 1.24). Same data and rule: agreement to 1e-5.
  const std::string dir = std::string(__FILE__).substr(0, std::string(__FILE__).rfind('/'));
  std::ifstream in(dir + "/../../examples/hall_flow/data/liggghts_flow_mu0.5_mur0.5.txt");
  REQUIRE(in.good());
  std::vector<FlowSample> rec;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    FlowSample s;
    ls >> s.time >> s.mass >> s.count >> s.inside;
    rec.push_back(s);
  }
  const SteadyFlow s = steady_rate(rec, 0.2, 0.8);
  CHECK(s.samples == 158u);
  CHECK(s.rate * 1e3 == doctest::Approx(36.668772).epsilon(1e-5));
}
