// SPDX-License-Identifier: MIT
// The public Simulation API that users' programs rely on: totals reported by force()/torque(),
// gravity, the external force/torque arrays an embedding code writes (CFD coupling), time and
// step counting.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

using namespace granule;

TEST_CASE("force() and torque() are the totals: gravity + external (+ contacts)") {
  Simulation<Contact<Hertz, Mindlin, Cdt>, VelocityVerlet, VerletList<CellGrid>> sim(
      {.dt = 1e-5, .gravity = {0, 0, -9.81}});
  const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 1000});
  sim.set_pair(m, m, {.restitution = 0.5, .sliding = 0.5, .rolling = 0.1});
  const ParticleId p = sim.add_particle({.position = {0, 0, 1}, .radius = 1e-3, .material = m});
  const double mass = sim.mass(p);
  CHECK(mass == doctest::Approx(4.0 / 3.0 * pi * 1e-9 * 1000).epsilon(1e-14));
  sim.set_external_force(p, {0.001, 0, 0});
  sim.set_external_torque(p, {0, 0, 2e-9});
  sim.run(100);
  CHECK(sim.steps() == 100);
  CHECK(sim.time() == doctest::Approx(1e-3).epsilon(1e-12));
  // exact: no contact, so the totals are m g + F_ext and T_ext
  CHECK(sim.force(p).x() == doctest::Approx(0.001).epsilon(1e-14));
  CHECK(sim.force(p).z() == doctest::Approx(-9.81 * mass).epsilon(1e-14));
  CHECK(sim.torque(p).z() == doctest::Approx(2e-9).epsilon(1e-14));
  // velocity Verlet integrates constant forces exactly: v = a t, w = T/I t (I = 2/5 m r^2)
  const double t = sim.time();
  CHECK(sim.velocity(p).x() == doctest::Approx(0.001 / mass * t).epsilon(1e-10));
  CHECK(sim.angular_velocity(p).z() == doctest::Approx(2e-9 / (0.4 * mass * 1e-6) * t).epsilon(1e-10));
  // an embedding code may write the arrays directly
  sim.particles().external_force.set(sim.index(p), Vec3(0, 0, 9.81 * mass));  // cancel gravity
  const Vec3 v0 = sim.velocity(p);
  sim.run(10);
  // the first half kick still uses the force of the last evaluation (gravity), then the
  // weight is cancelled: v = v0 - g dt/2 (velocity Verlet applies a new force from the next
  // force evaluation on)
  CHECK(sim.velocity(p).z() == doctest::Approx(v0.z() - 9.81 * 0.5e-5).epsilon(1e-12));
  CHECK(sim.force(p).z() == doctest::Approx(0.0).scale(1e-12));
}
