// SPDX-License-Identifier: MIT
// A short Hall-funnel discharge through the LIGGGHTS reference case's STL funnel and plug
// (examples/hall_flow/data/geom/funnel.stl, plug.stl: the LIGGGHTS 3.8 hall-small reference case's) against the same discharge through
// the analytic ConeFrustum + Cylinder + Disk of hall-small/README.md: the flow rates agree
// within their run-to-run spread. Reduced case: a few hundred 1 mm spheres, the LIGGGHTS reference case's
// material and contact model (Hertz limitForce on, Mindlin, CDT; mu 0.5, mu_r 0.5, e 0.3),
// plug removed after settling with the wall histories reset (as LIGGGHTS does in the LIGGGHTS reference case).
// Acceptance (longer, more particles): GRANULE_FUNNEL_N=1500 GRANULE_FUNNEL_SEEDS=4
//   build/tests/granule_validation -tc="*STL funnel*"
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numeric>
#include <random>
#include <string>
#include <vector>

using namespace granule;

namespace {

// the hall-small LIGGGHTS reference case's STL files, shipped with the Hall example (examples/hall_flow/data/geom)
const std::string geom = std::string(GRANULE_TEST_DATA_DIR) + "/geom/";
constexpr double R_orifice = 0.0045, R_top = 0.014, H_cone = 0.016454482671904337,
                 H_cyl = 0.008, R_plug = 0.0055, alpha = 30.0 * pi / 180.0;

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

/// Steady flow rate [kg/s] of one discharge: slope of the mass below z = -2 mm (the LIGGGHTS reference case's
/// counting plane) against time between 20 % and 80 % of the discharged mass.
double discharge(bool stl, unsigned seed, int n_particles) {
  using Model = Contact<Hertz, Mindlin, Cdt>;
  Model model;
  model.normal.limit_force = true;
  Simulation<Model, VelocityVerlet, VerletList<CellGrid>, MeshWalls> sim({.dt = 5e-6, .gravity = {0, 0, -9.81}}, model);
  const MaterialId m = sim.add_material({1.0e7, 0.267, 7980});
  sim.set_pair(m, m, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.5});
  WallId plug;
  if (stl) {
    sim.add_wall(Mesh::from_stl(geom + "funnel.stl"), m);
    plug = sim.add_wall(Mesh::from_stl(geom + "plug.stl"), m);
  } else {
    sim.add_wall(ConeFrustum{{0, 0, 0}, {0, 0, 1}, R_orifice, R_top, alpha}, m);
    sim.add_wall(Cylinder{{0, 0, H_cone}, {0, 0, 1}, R_top, H_cyl}, m);
    plug = sim.add_wall(Disk{{0, 0, 0}, {0, 0, 1}, R_plug}, m);
  }
  // lattice fill of the cone, radii 0.5 mm +- 10 %, jittered (the seed)
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r0 = 5e-4, s = 2.3 * r0;
  int n = 0;
  for (double z = 1.2 * r0; n < n_particles; z += s)
    for (double x = -R_top; x < R_top && n < n_particles; x += s)
      for (double y = -R_top; y < R_top && n < n_particles; y += s) {
        const double rho_wall = std::min(R_orifice + z * std::tan(alpha), R_top);
        if (std::hypot(x, y) > rho_wall - 1.3 * r0 / std::cos(alpha)) continue;
        sim.add_particle({.position = {x + 0.1 * r0 * u(rng), y + 0.1 * r0 * u(rng), z},
                          .radius = r0 * (1 + 0.1 * u(rng)), .material = m});
        ++n;
      }
  sim.run(10000);  // 0.05 s: settle on the plug
  sim.set_wall_enabled(plug, false);
  sim.reset_wall_histories();
  std::vector<double> t, mass;
  double out = 0, total = 0;
  for (std::size_t i = 0; i < sim.size(); ++i) total += sim.particles().mass[i];
  for (int k = 0; k < 400 && out < 0.999 * total; ++k) {  // records every 1 ms, at most 0.4 s
    sim.run(200);
    // count and remove what passed the counting plane (each particle counted once)
    for (std::size_t i = sim.size(); i-- > 0;)
      if (sim.particles().position.get(i).z() < -0.002) {
        out += sim.particles().mass[i];
        sim.remove_particle(ParticleId{sim.particles().id[i]});
      }
    t.push_back(sim.time());
    mass.push_back(out);
  }
  // least-squares slope over 20-80 % of the mass that came out
  std::vector<double> ts, ms;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (mass[k] >= 0.2 * out && mass[k] <= 0.8 * out) {
      ts.push_back(t[k]);
      ms.push_back(mass[k]);
    }
  REQUIRE(ts.size() >= 5);
  const double tm = std::accumulate(ts.begin(), ts.end(), 0.0) / ts.size();
  const double mm = std::accumulate(ms.begin(), ms.end(), 0.0) / ms.size();
  double sxy = 0, sxx = 0;
  for (std::size_t k = 0; k < ts.size(); ++k) {
    sxy += (ts[k] - tm) * (ms[k] - mm);
    sxx += (ts[k] - tm) * (ts[k] - tm);
  }
  CHECK(out > 0.95 * total);  // the funnel emptied
  return sxy / sxx;
}

double mean(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }
double stdev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / (v.size() - 1));
}

}  // namespace

TEST_CASE("STL funnel vs analytic funnel: the same discharge rate within run-to-run spread") {
  REQUIRE(std::filesystem::exists(geom + "funnel.stl"));
  const int n = env_int("GRANULE_FUNNEL_N", 300);
  const int seeds = std::max(2, env_int("GRANULE_FUNNEL_SEEDS", 6));
  std::vector<double> q_stl, q_ana;
  for (int s = 0; s < seeds; ++s) {
    q_stl.push_back(discharge(true, 100 + s, n));
    q_ana.push_back(discharge(false, 100 + s, n));
  }
  MESSAGE(n, " particles, ", seeds, " seeds: Q(stl) = ", 1e3 * mean(q_stl), " +- ", 1e3 * stdev(q_stl),
          " g/s, Q(analytic) = ", 1e3 * mean(q_ana), " +- ", 1e3 * stdev(q_ana), " g/s");
  for (int s = 0; s < seeds; ++s) MESSAGE("seed ", s, ": stl ", 1e3 * q_stl[s], " analytic ", 1e3 * q_ana[s], " g/s");
  // Same flow within the run-to-run spread: a two-sample t test of the means (Welch's statistic
  // with the pooled variance of equal-size samples, df = 2 (seeds - 1)) at a 0.1 % false-alarm
  // rate. The discharge of a few hundred spheres is chaotic: any change of round-off gives
  // another realisation, and with 300 particles seed-to-seed scatter is 5-7 % of Q (measured: 8
  // seeds, sd 1.6 and 2.3 g/s at Q = 32.5 g/s). A 2-seed version of this test with a 3-sigma
  // bound on the small-sample spread failed on such a reshuffle (both means 34.5 vs 33.2, spread
  // 0.35 from two seeds), hence the t quantile and 6 seeds. With 6 seeds the bound is ~13 % of
  // Q: a wrong orifice (radius off by 5 %: Q ~ (D - k d)^2.5 with D = 9 mm, d = 1 mm, k = 1.5
  // moves by ~15 %) still fails it; GRANULE_FUNNEL_N=1500 GRANULE_FUNNEL_SEEDS=4 is the tighter
  // acceptance run.
  const int df = 2 * (seeds - 1);
  // two-sided 99.9 % quantiles of Student's t for df = 2, 4, ..., 20; 3.65 up to 30, 3.29 beyond
  constexpr double t999[] = {31.60, 8.610, 5.959, 5.041, 4.587, 4.318, 4.140, 4.015, 3.922, 3.850};
  const double t = df <= 20 ? t999[df / 2 - 1] : df <= 30 ? 3.85 : 3.65;
  const double pooled = std::sqrt(0.5 * (stdev(q_stl) * stdev(q_stl) + stdev(q_ana) * stdev(q_ana)));
  const double tol = std::max(t * std::sqrt(2.0 / seeds) * pooled, 0.03 * mean(q_ana));
  MESSAGE("difference ", 1e3 * std::abs(mean(q_stl) - mean(q_ana)), " g/s, bound ", 1e3 * tol, " g/s");
  CHECK(std::abs(mean(q_stl) - mean(q_ana)) < tol);
}
