// SPDX-License-Identifier: MIT
// Reliability at the API boundary and during a run: bad input is refused with a specific
// InputError, divergence stops the run with a diagnosis, particles leaving the domain are
// reported, never silently dropped.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>

using namespace granule;

namespace {
using Sim = Simulation<Contact<Hertz, Mindlin, Cdt>, VelocityVerlet, VerletList<CellGrid>>;
constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();

/// Runs f, expects an InputError whose field is `field`, and returns its message.
template <class F>
std::string input_error(F&& f, const std::string& field) {
  try {
    f();
  } catch (const InputError& e) {
    CHECK(e.field() == field);
    return e.what();
  }
  FAIL("no InputError for field " << field);
  return {};
}
}  // namespace

TEST_CASE("bad materials and pair properties are refused with the field and value") {
  Sim sim({.dt = 1e-6});
  CHECK(input_error([&] { sim.add_material({.young = 0, .poisson = 0.3, .density = 1000}); }, "young")
            .find("young = 0") != std::string::npos);
  input_error([&] { sim.add_material({.young = -1e9, .poisson = 0.3, .density = 1000}); }, "young");
  input_error([&] { sim.add_material({.young = not_a_number, .poisson = 0.3, .density = 1000}); }, "young");
  input_error([&] { sim.add_material({.young = 1e9, .poisson = 0.5, .density = 1000}); }, "poisson");
  input_error([&] { sim.add_material({.young = 1e9, .poisson = -1.0, .density = 1000}); }, "poisson");
  input_error([&] { sim.add_material({.young = 1e9, .poisson = 0.3, .density = 0}); }, "density");
  const MaterialId m = sim.add_material({.young = 1e9, .poisson = 0.3, .density = 1000});
  input_error([&] { sim.set_pair(m, m, {.restitution = 0.0}); }, "restitution");
  input_error([&] { sim.set_pair(m, m, {.restitution = 1.2}); }, "restitution");
  input_error([&] { sim.set_pair(m, m, {.restitution = 0.5, .sliding = -0.1}); }, "sliding");
  input_error([&] { sim.set_pair(m, m, {.restitution = 0.5, .rolling = -0.1}); }, "rolling");
  input_error([&] { sim.set_pair(m, MaterialId{7}, {.restitution = 0.5}); }, "material");
}

TEST_CASE("bad particles, walls and time steps are refused") {
  input_error([] { Sim sim({.dt = 0.0}); }, "dt");
  input_error([] { Sim sim({.dt = -1e-6}); }, "dt");
  input_error([] { Sim sim({.dt = not_a_number}); }, "dt");
  Sim sim({.dt = 1e-6});
  const MaterialId m = sim.add_material({.young = 1e9, .poisson = 0.3, .density = 1000});
  input_error([&] { sim.add_particle({.radius = 0.0, .material = m}); }, "radius");
  input_error([&] { sim.add_particle({.radius = -1e-3, .material = m}); }, "radius");
  input_error([&] { sim.add_particle({.radius = not_a_number, .material = m}); }, "radius");
  input_error([&] { sim.add_particle({.position = {not_a_number, 0, 0}, .radius = 1e-3, .material = m}); }, "position");
  input_error([&] { sim.add_particle({.velocity = {0, 0, not_a_number}, .radius = 1e-3, .material = m}); }, "velocity");
  input_error([&] { sim.add_particle({.radius = 1e-3, .material = MaterialId{3}}); }, "material");
  input_error([&] { sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, MaterialId{3}); }, "material");
  input_error([&] { sim.set_wall_enabled(WallId{5}, false); }, "wall");
  input_error([&] { (void)sim.position(ParticleId{42}); }, "particle");
  // a centre behind a plane wall is an error; an ordinary overlap with it is not
  sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
  CHECK(input_error([&] { sim.add_particle({.position = {0, 0, -1e-4}, .radius = 1e-3, .material = m}); },
                    "position")
            .find("behind wall 0") != std::string::npos);
  CHECK_NOTHROW(sim.add_particle({.position = {0, 0, 0.5e-3}, .radius = 1e-3, .material = m}));
  // outside the domain
  sim.set_domain({.lo = {-1, -1, -1}, .hi = {1, 1, 1}});
  input_error([&] { sim.add_particle({.position = {0, 0, 2}, .radius = 1e-3, .material = m}); }, "position");
  input_error([&] { sim.set_domain({.lo = {0, 0, 0}, .hi = {1, -1, 1}}); }, "domain");
}

TEST_CASE("a material pair without set_pair is an error at the first step that needs it") {
  Sim sim({.dt = 1e-6});
  const MaterialId a = sim.add_material({.young = 1e9, .poisson = 0.3, .density = 1000});
  const MaterialId b = sim.add_material({.young = 2e9, .poisson = 0.3, .density = 1000});
  sim.set_pair(a, a, {.restitution = 0.5});
  sim.add_particle({.position = {0, 0, 0}, .radius = 1e-3, .material = a});
  CHECK_NOTHROW(sim.step());  // only (a, a) is needed so far
  sim.add_wall(Plane{{0, 0, -1}, {0, 0, 1}}, b);
  CHECK_THROWS_AS(sim.step(), ConfigError);  // (a, b) is needed for the wall
  sim.set_pair(a, b, {.restitution = 0.5});
  CHECK_NOTHROW(sim.step());
}

TEST_CASE("a time step above 20% of the Rayleigh time is an error in strict mode") {
  // t_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766); r = 1 mm, rho = 1000, E = 1e9, nu = 0.3:
  // G = 3.846e8 Pa, t_R = pi 1e-3 sqrt(2.6e-6) / 0.92553 = 5.473e-6 s.
  Sim sim({.dt = 2e-6, .strict_timestep = true});
  const MaterialId m = sim.add_material({.young = 1e9, .poisson = 0.3, .density = 1000});
  sim.set_pair(m, m, {.restitution = 0.5});
  sim.add_particle({.radius = 1e-3, .material = m});
  CHECK(sim.rayleigh_time() == doctest::Approx(5.4733e-6).epsilon(1e-3));
  CHECK(input_error([&] { sim.step(); }, "dt").find("Rayleigh") != std::string::npos);
  sim.set_dt(1e-6);  // 0.18 t_R passes
  CHECK_NOTHROW(sim.step());
}

TEST_CASE("divergence guards stop the run with step, particle and values") {
  Sim sim({.dt = 1e-6, .guard_every = 1, .max_speed = 100.0});
  const MaterialId m = sim.add_material({.young = 1e9, .poisson = 0.3, .density = 1000});
  sim.set_pair(m, m, {.restitution = 0.5});
  const ParticleId p = sim.add_particle({.radius = 1e-3, .material = m});
  sim.step();
  sim.set_velocity(p, {0, 0, not_a_number});
  try {
    sim.step();
    FAIL("no DivergenceError");
  } catch (const DivergenceError& e) {
    const std::string msg = e.what();
    CHECK(msg.find("step 2") != std::string::npos);
    CHECK(msg.find("particle 0") != std::string::npos);
    CHECK(msg.find("non-finite") != std::string::npos);
  }
  sim.set_velocity(p, {0, 0, 200.0});
  CHECK_THROWS_AS(sim.step(), DivergenceError);
  // overlap: two spheres placed almost on top of each other
  Sim s2({.dt = 1e-9, .guard_every = 1});
  const MaterialId m2 = s2.add_material({.young = 1e9, .poisson = 0.3, .density = 1000});
  s2.set_pair(m2, m2, {.restitution = 0.5});
  s2.add_particle({.position = {0, 0, 0}, .radius = 1e-3, .material = m2});
  s2.add_particle({.position = {0, 0, 0.8e-3}, .radius = 1e-3, .material = m2});
  try {
    s2.step();
    FAIL("no DivergenceError for the overlap");
  } catch (const DivergenceError& e) {
    CHECK(std::string(e.what()).find("overlap") != std::string::npos);
  }
}

TEST_CASE("positions edited through particles() without invalidate() are an error at the next guard step") {
  // The neighbour lists skip their displacement checks while the integrator's drifts bound the
  // motion since the last build; an edit the drifts do not see would let contacts be missed
  // silently. The guard step measures the real displacement and names the remedy; with
  // invalidate() the same edit is fine.
  for (const bool invalidate : {false, true}) {
    CAPTURE(invalidate);
    Sim sim({.dt = 1e-6, .gravity = {0, 0, -9.81}, .guard_every = 10}, {}, {}, VerletList<CellGrid>(0.2e-3));
    const MaterialId m = sim.add_material({.young = 1e9, .poisson = 0.3, .density = 1000});
    sim.set_pair(m, m, {.restitution = 0.5});
    for (int k = 0; k < 20; ++k)
      sim.add_particle({.position = {3e-3 * k, 0, 0}, .radius = 1e-3, .material = m});
    sim.run(15);  // lists built, the bound in use
    ParticleStore& ps = sim.particles();
    ps.position.set(5, ps.position.get(5) + Vec3(0.5e-3, 0, 0));  // 0.5 mm > skin / 2
    if (invalidate) sim.invalidate();
    if (invalidate) {
      CHECK_NOTHROW(sim.run(10));
    } else {
      try {
        sim.run(10);
        FAIL("no ConfigError for the edited position");
      } catch (const ConfigError& e) {
        CHECK(std::string(e.what()).find("invalidate()") != std::string::npos);
        CHECK(sim.steps() == 20);  // the guard step
      }
    }
  }
}

TEST_CASE("particles leaving the domain are removed and reported") {
  Sim sim({.dt = 1e-4, .gravity = {0, 0, -9.81}, .timestep_warning = false});
  const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 1000});
  sim.set_pair(m, m, {.restitution = 0.5});
  sim.set_domain({.lo = {-1, -1, -0.01}, .hi = {1, 1, 1}});
  const ParticleId falls = sim.add_particle({.position = {0, 0, 0}, .radius = 1e-3, .material = m});
  const ParticleId stays = sim.add_particle({.position = {0.5, 0, 0.5}, .velocity = {0, 0, 5}, .radius = 1e-3, .material = m});
  // free fall to z = -0.01 takes sqrt(2 * 0.01 / 9.81) = 45.2 ms
  sim.run(400);
  REQUIRE(sim.size() == 2);
  sim.run(100);
  REQUIRE(sim.size() == 1);
  REQUIRE(sim.lost_particles().size() == 1);
  const LostParticle& lost = sim.lost_particles()[0];
  CHECK(lost.id == falls);
  CHECK(lost.position.z() < -0.01);
  CHECK(lost.time == doctest::Approx(0.0452).epsilon(0.01));
  CHECK_THROWS_AS((void)sim.position(falls), InputError);
  CHECK(sim.position(stays).z() > 0.5);
}

TEST_CASE("a particle flung absurdly far does not break the cell grid (fuzzer regression)") {
  // The checkpoint fuzzer found that an extent of 1e44 m overflowed the cell-count cast in
  // CellGrid (undefined behaviour). The grid now coarsens instead; contacts stay exact.
  Simulation<Contact<Hertz>, VelocityVerlet, CellGrid> sim({.dt = 1e-6, .guard_every = 0});
  const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 1000});
  sim.set_pair(m, m, {.restitution = 0.5});
  sim.add_particle({.position = {0, 0, 0}, .radius = 1e-3, .material = m});
  sim.add_particle({.position = {1.5e-3, 0, 0}, .radius = 1e-3, .material = m});
  sim.add_particle({.position = {1e44, -1e44, 3e43}, .radius = 1e-3, .material = m});
  CHECK_NOTHROW(sim.step());
  CHECK(sim.pair_contact_count() == 1);
}

TEST_CASE("a time step 30x the Rayleigh time is stopped by the derived speed bound within the first steps") {
  // A 1 mm sphere falls onto a floor at 1 m/s with dt = 30 t_R (the time-step warning off, as a
  // careless user would): the first contact step overlaps it deeply and it leaves at about
  // 1100 m/s (at 10 t_R about 5 m/s, at 100 t_R 34 km/s). With the default Config (guard_every
  // 100, max_speed 0: derived) the guards run at steps 1, 2, 4, 8, ... after the set-up and the
  // bound is 10 (v0 + v_el + sqrt(2 g L)) + 1 m/s with v_el = 0 (no contact at the set-up): about
  // 13.6 m/s here. The run stops within a few steps of the blow-up instead of finishing with
  // nonsense; with an explicit infinite max_speed it runs on (no bound asked).
  for (const bool bounded : {true, false}) {
    CAPTURE(bounded);
    Config cfg{.dt = 1e-6, .gravity = {0, 0, -9.81}};  // (set below from the Rayleigh time)
    cfg.timestep_warning = false;
    if (!bounded) cfg.max_speed = std::numeric_limits<double>::infinity();
    Sim sim(cfg);
    const MaterialId m = sim.add_material({.young = 1e9, .poisson = 0.3, .density = 1000});
    sim.set_pair(m, m, {.restitution = 0.5});
    sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
    const ParticleId p = sim.add_particle({.position = {0, 0, 1.05e-3}, .velocity = {0, 0, -1.0}, .radius = 1e-3,
                                           .material = m});
    sim.set_dt(30.0 * sim.rayleigh_time());
    std::uint64_t stopped = 0;
    std::string msg;
    try {
      for (int k = 0; k < 60; ++k) sim.step();
    } catch (const DivergenceError& e) {
      stopped = sim.steps();
      msg = e.what();
    }
    if (bounded) {
      REQUIRE(stopped > 0);
      CHECK(stopped <= 8);  // the blow-up happens at the first contact step
      CHECK(msg.find("speed bound") != std::string::npos);
      CHECK(sim.speed_bound() == doctest::Approx(10.0 * (1.0 + std::sqrt(2 * 9.81 * std::sqrt(3.0) * 2e-3)) + 1.0)
                                     .epsilon(1e-9));
    } else {
      CHECK(stopped == 0);
      CHECK(sim.velocity(p).norm() > 100.0);  // what the bound is there to catch
    }
  }
}

TEST_CASE("guards run at the 1st, 2nd, 4th, 8th ... step after a set-up, then every guard_every") {
  // A speed above max_speed set between steps 4 and 5 is found at step 8 (the next of 1, 2, 4,
  // 8, 16, ...), not at 100; after step 100 the guards are back to every 100 steps, and adding a
  // particle (a new set-up) restarts the early checks.
  Sim sim({.dt = 1e-7, .max_speed = 50.0});
  const MaterialId m = sim.add_material({.young = 1e9, .poisson = 0.3, .density = 1000});
  sim.set_pair(m, m, {.restitution = 0.5});
  const ParticleId p = sim.add_particle({.radius = 1e-3, .material = m});
  sim.run(4);
  sim.set_velocity(p, {0, 0, 60.0});
  const auto stop_step = [&] {
    try {
      for (int k = 0; k < 200; ++k) sim.step();
    } catch (const DivergenceError& e) {
      CHECK(std::string(e.what()).find("step " + std::to_string(sim.steps())) != std::string::npos);
      return sim.steps();
    }
    return std::uint64_t{0};
  };
  CHECK(stop_step() == 8);
  sim.set_velocity(p, {0, 0, 0});
  sim.run(100 - sim.steps() + 3);  // to step 103
  sim.set_velocity(p, {0, 0, 60.0});
  CHECK(stop_step() == 200);  // 103 + 64 would be an early check: none after the first 100
  sim.set_velocity(p, {0, 0, 0});
  sim.add_particle({.position = {0, 0, 0.01}, .radius = 1e-3, .material = m});
  sim.step();  // the set-up at step 200, then step 201
  sim.set_velocity(p, {0, 0, 60.0});
  CHECK(stop_step() == 202);
}

TEST_CASE("overlapping spheres at a set-up: counted, warned, or refused by Config::initial_overlap") {
  // Two spheres placed 90 % into each other and one 20 % into the floor: a placement error that
  // would explode on the first step. Above initial_overlap_fraction (5 %) both count; `error`
  // refuses the first step with an InputError naming the worst, `ignore` only counts. A touching
  // pair at 1 % overlap (a settled bed) counts as nothing.
  for (const OverlapCheck mode : {OverlapCheck::ignore, OverlapCheck::warn, OverlapCheck::error}) {
    CAPTURE(static_cast<int>(mode));
    Config cfg{.dt = 1e-8};
    cfg.initial_overlap = mode;
    cfg.guard_every = 0;  // (else the 90 % overlap stops step 1: above max_overlap_fraction)
    Sim sim(cfg);
    const MaterialId m = sim.add_material({.young = 1e9, .poisson = 0.3, .density = 1000});
    sim.set_pair(m, m, {.restitution = 0.5});
    sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
    sim.add_particle({.position = {0, 0, 5e-3}, .radius = 1e-3, .material = m});
    sim.add_particle({.position = {0, 0, 6.1e-3}, .radius = 1e-3, .material = m});     // 90 %
    sim.add_particle({.position = {0.01, 0, 0.8e-3}, .radius = 1e-3, .material = m});  // 20 % into the floor
    sim.add_particle({.position = {0.02, 0, 5e-3}, .radius = 1e-3, .material = m});
    sim.add_particle({.position = {0.02, 0, 6.99e-3}, .radius = 1e-3, .material = m});  // 1 %: fine
    if (mode == OverlapCheck::error) {
      const std::string msg = input_error([&] { sim.step(); }, "initial overlap");
      CHECK(msg.find("2 overlap(s)") != std::string::npos);
      CHECK(msg.find("particles 0 and 1") != std::string::npos);
    } else {
      sim.step();
      CHECK(sim.initial_overlaps() == 2);
    }
  }
}
