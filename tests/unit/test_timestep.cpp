// SPDX-License-Identifier: MIT
// Time-step checks as LIGGGHTS `fix check/timestep/gran`: the Rayleigh time
//   t_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766),  G = E / (2 (1 + nu))
// against values computed by hand (python3, double precision) from that formula, the Hertz time
// 2.87 (m*^2/(R* E*^2 v))^(1/5), and the once-only warning on stderr when dt > 0.2 t_R.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cstdio>
#include <string>
#include <unistd.h>

using namespace granule;

namespace {
/// Runs f with stderr redirected to a temporary file; returns what was written.
template <class F>
std::string capture_stderr(F&& f) {
  std::fflush(stderr);
  std::FILE* tmp = std::tmpfile();
  REQUIRE(tmp != nullptr);
  const int saved = dup(fileno(stderr));
  dup2(fileno(tmp), fileno(stderr));
  f();
  std::fflush(stderr);
  dup2(saved, fileno(stderr));
  close(saved);
  std::rewind(tmp);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, tmp)) out += buf;
  std::fclose(tmp);
  return out;
}
using TimestepSim = Simulation<Contact<Hertz, Mindlin, Cdt>, VelocityVerlet, BruteForce>;
}  // namespace

TEST_CASE("rayleigh_time equals the LIGGGHTS formula evaluated by hand") {
  // steel, r = 1 mm: G = 208e9 / 2.534 = 8.2084e10 Pa; t_R = 1.0645483993104224e-06 s
  CHECK(rayleigh_time(1e-3, {208e9, 0.267, 7980}) == doctest::Approx(1.0645483993104224e-06).epsilon(1e-12));
  // the hall-small reference material (E = 1e7) for the smallest class d = 0.36364 mm:
  // t_R = 2.7915070703747127e-05 s; that case's dt = 5e-6 s (LIGGGHTS input, examples/hall_flow) is 0.18 of it
  const Material ref{1e7, 0.267, 7980};
  CHECK(rayleigh_time(0.36364e-3 / 2, ref) == doctest::Approx(2.7915070703747127e-05).epsilon(1e-12));
  CHECK(5e-6 / rayleigh_time(0.36364e-3 / 2, ref) == doctest::Approx(0.179).epsilon(2e-3));
  // Simulation takes the smallest over its particles
  TimestepSim sim({.dt = 1e-9});
  const MaterialId m = sim.add_material(ref);
  sim.add_particle({.position = {0, 0, 0}, .radius = 1e-3, .material = m});
  sim.add_particle({.position = {1, 0, 0}, .radius = 0.36364e-3 / 2, .material = m});
  CHECK(sim.rayleigh_time() == doctest::Approx(2.7915070703747127e-05).epsilon(1e-12));
}

TEST_CASE("hertz_time: 2.87 (m*^2 / (R* E*^2 v))^(1/5)") {
  // m* = 1e-4 kg, R* = 1e-3 m, E* = 1e10 Pa, v = 1 m/s: (1e-8 / (1e-3 1e20))^0.2 = 1e-5 -> 2.87e-5 s
  CHECK(hertz_time(1e-4, 1e-3, 1e10, 1.0) == doctest::Approx(2.87e-5).epsilon(1e-12));
  // Simulation: the shortest over particle-particle (m/2, r/2) and particle-wall (m, r) contacts
  TimestepSim sim({.dt = 1e-9});
  const Material mat{1e9, 0.3, 1000};
  const MaterialId m = sim.add_material(mat);
  const ParticleId p = sim.add_particle({.position = {0, 0, 1}, .radius = 1e-3, .material = m});
  const double e_eff = effective_young(mat, mat);
  const double pair = hertz_time(0.5 * sim.mass(p), 0.5e-3, e_eff, 2.0);
  CHECK(sim.hertz_time(2.0) == doctest::Approx(pair).epsilon(1e-12));
  sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
  const double wall = hertz_time(sim.mass(p), 1e-3, e_eff, 2.0);
  CHECK(sim.hertz_time(2.0) == doctest::Approx(std::min(pair, wall)).epsilon(1e-12));
}

TEST_CASE("dt above 20% of the Rayleigh time warns once on stderr, below it is silent") {
  const Material mat{1e9, 0.3, 1000};  // r = 1 mm: t_R = 5.4733e-6 s
  {
    TimestepSim sim({.dt = 2e-6});  // 0.37 t_R
    const MaterialId m = sim.add_material(mat);
    sim.set_pair(m, m, {.restitution = 0.5});
    sim.add_particle({.radius = 1e-3, .material = m});
    const std::string first = capture_stderr([&] { sim.run(3); });
    CHECK(first.find("warning") != std::string::npos);
    CHECK(first.find("Rayleigh") != std::string::npos);
    // once: neither later steps nor a set-up pass after adding a particle repeat it
    sim.add_particle({.position = {0.1, 0, 0}, .radius = 1e-3, .material = m});
    const std::string later = capture_stderr([&] { sim.run(3); });
    CHECK(later.empty());
  }
  {
    TimestepSim sim({.dt = 1e-6});  // 0.18 t_R
    const MaterialId m = sim.add_material(mat);
    sim.set_pair(m, m, {.restitution = 0.5});
    sim.add_particle({.radius = 1e-3, .material = m});
    CHECK(capture_stderr([&] { sim.run(3); }).empty());
  }
  {
    TimestepSim sim({.dt = 2e-6, .timestep_warning = false});  // warning switched off
    const MaterialId m = sim.add_material(mat);
    sim.set_pair(m, m, {.restitution = 0.5});
    sim.add_particle({.radius = 1e-3, .material = m});
    CHECK(capture_stderr([&] { sim.run(3); }).empty());
  }
}

TEST_CASE("two particle materials without their cross pair: ConfigError at the first step") {
  TimestepSim sim({.dt = 1e-9});
  const MaterialId a = sim.add_material({1e9, 0.3, 1000});
  const MaterialId b = sim.add_material({2e9, 0.3, 1000});
  sim.set_pair(a, a, {.restitution = 0.5});
  sim.set_pair(b, b, {.restitution = 0.5});
  sim.add_particle({.position = {0, 0, 0}, .radius = 1e-3, .material = a});
  CHECK_NOTHROW(sim.add_particle({.position = {1, 0, 0}, .radius = 1e-3, .material = b}));
  CHECK_THROWS_AS(sim.step(), ConfigError);
  sim.set_pair(a, b, {.restitution = 0.5});
  CHECK_NOTHROW(sim.step());
}
