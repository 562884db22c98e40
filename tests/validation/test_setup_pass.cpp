// SPDX-License-Identifier: MIT
// The set-up force pass before the first step evaluates the contacts without advancing their
// tangential springs, as LIGGGHTS 3.8 does (Verlet::setup sets update->setupflag, and
// pair_gran.cpp / fix_wall_gran.cpp then pass shearupdate = 0, so tangential_model_history.h
// neither increments nor projects the shear). Velocity Verlet's first half kick uses those
// forces: v_1 = v_0 + dt/(2m) (F_setup + F_1), so F_setup = 2 m (v_1 - v_0)/dt - F_1 is
// measured from the state after one step. With e = 1 (no tangential damping) and a fresh
// contact (zero spring), LIGGGHTS' set-up tangential force is exactly zero, while a pass that
// advanced the spring would give -kt v_t dt, the same size as the first step's F_1.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cmath>

using namespace granule;

namespace {
using SetupModel = Contact<Hertz, Mindlin, NoRolling>;
const Material mat{1e7, 0.3, 2500};
}  // namespace

TEST_CASE("set-up pass: no tangential spring increment (LIGGGHTS shearupdate = 0)") {
  const double r = 1e-3, dt = 1e-6, v0 = 0.1;
  SUBCASE("sphere on a plane") {
    Simulation<SetupModel, VelocityVerlet, BruteForce> sim({.dt = dt});
    const MaterialId m = sim.add_material(mat);
    sim.set_pair(m, m, {.restitution = 1.0, .sliding = 0.9, .rolling = 0.0});
    sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
    const ParticleId p = sim.add_particle(
        {.position = {0, 0, r - 1e-5}, .velocity = {v0, 0, 0}, .radius = r, .material = m});
    sim.step();
    const double f1 = sim.force(p).x();
    const double f_setup = 2.0 * sim.mass(p) * (sim.velocity(p).x() - v0) / dt - f1;
    MESSAGE("tangential force: set-up ", f_setup, " N, first step ", f1, " N");
    // F_1 = -kt v_t dt (one increment) is ~1e-4 N here; the measurement's round-off ~1e-14 N
    CHECK(std::abs(f1) > 1e-5);
    CHECK(std::abs(f_setup) < 1e-8 * std::abs(f1));
  }
  SUBCASE("two spheres") {
    Simulation<SetupModel, VelocityVerlet, BruteForce> sim({.dt = dt});
    const MaterialId m = sim.add_material(mat);
    sim.set_pair(m, m, {.restitution = 1.0, .sliding = 0.9, .rolling = 0.0});
    const ParticleId a = sim.add_particle({.position = {0, 0, 0}, .velocity = {v0, 0, 0}, .radius = r, .material = m});
    const ParticleId b = sim.add_particle({.position = {0, 0, 2 * r - 2e-5}, .radius = r, .material = m});
    sim.step();
    const double f1 = sim.force(a).x();
    const double f_setup = 2.0 * sim.mass(a) * (sim.velocity(a).x() - v0) / dt - f1;
    MESSAGE("tangential force: set-up ", f_setup, " N, first step ", f1, " N");
    CHECK(std::abs(f1) > 1e-5);
    CHECK(std::abs(f_setup) < 1e-8 * std::abs(f1));
    CHECK(sim.force(b).x() == doctest::Approx(-f1).epsilon(1e-12));
  }
}
