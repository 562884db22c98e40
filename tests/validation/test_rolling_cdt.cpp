// SPDX-License-Identifier: MIT
// Constant directional torque (CDT) rolling resistance, LIGGGHTS 3.8 src/rolling_model_cdt.h
// (Zhou et al. 1999 Physica A 269:536; Ai et al. 2011 Powder Technol. 206:269, model A).
//  1. A solid sphere rolling without slip on a plane under gravity, resisted by
//     tau_r = mu_r r |F_n| (the CDT radius against a wall is the particle radius r, LIGGGHTS
//     reff = radi), decelerates uniformly. With the friction lever arm a = r - delta/2, rolling
//     without slip at the contact point (v = a w) and I = 2/5 m r^2:
//        m dv/dt = -F_f,  I dw/dt = a F_f - mu_r r m g
//        =>   dv/dt = -mu_r g (r/a) / (1 + I/(m a^2))
//     which is 5/7 mu_r g for a = r (Ai et al. 2011 eq. 14). Started at the static Hertz overlap,
//     so F_n = m g from the first step. A soft sphere (delta/r = 2.3 %) makes r/a - 1 = 1.2 %,
//     six times the tolerance: a CDT radius r - delta/2 would fail it.
//  2. Against a wall, the CDT radius is the particle radius r (LIGGGHTS 3.8
//     src/rolling_model_cdt.h: reff = radi for a wall); for a pair it is R* = r_i r_j / (r_i + r_j).
//     |F_n| is the elastic part kn delta_n, and the torsional (normal) component is removed.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cmath>

using namespace granule;

TEST_CASE("CDT: a sphere rolling on a plane decelerates at mu_r g (r/a) / (1 + 2/5 r^2/a^2)") {
  using Model = Contact<Hertz, Mindlin, Cdt>;
  const double g = 9.81, r = 5e-3, mu_r = 0.1, v0 = 0.5;
  const Material mat{2e5, 0.3, 2500};
  Simulation<Model, VelocityVerlet, BruteForce> sim({.dt = 2e-6, .gravity = {0, 0, -g}});
  const MaterialId m = sim.add_material(mat);
  sim.set_pair(m, m, {.restitution = 0.5, .sliding = 0.5, .rolling = mu_r});
  sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
  const double mass = 4.0 / 3.0 * pi * r * r * r * mat.density;
  const double e_eff = effective_young(mat, mat);
  // static Hertz overlap: m g = 4/3 E* sqrt(r) delta^(3/2)
  const double delta = std::pow(mass * g / (4.0 / 3.0 * e_eff * std::sqrt(r)), 2.0 / 3.0);
  const double a = r - 0.5 * delta;
  const ParticleId p = sim.add_particle({.position = {0, 0, r - delta}, .velocity = {v0, 0, 0},
                                         .angular_velocity = {0, v0 / a, 0}, .radius = r,
                                         .material = m});
  // decelerations from v(t) at t1 = 0.05 s and t2 = 0.5 s (sphere stops at ~0.71 s)
  sim.run(25000);
  const double t1 = sim.time(), v1 = sim.velocity(p).x();
  sim.run(225000);
  const double t2 = sim.time(), v2 = sim.velocity(p).x();
  const double decel = (v1 - v2) / (t2 - t1);
  const double theory = mu_r * g * (r / a) / (1.0 + 0.4 * r * r / (a * a));
  const double with_arm = mu_r * g / (1.0 + 0.4 * r * r / (a * a));  // CDT radius r - delta/2
  MESSAGE("CDT deceleration ", decel, " m/s^2, theory ", theory, " (with the radius a: ", with_arm,
          "), rel err ", decel / theory - 1, ", delta/r = ", delta / r);
  // Tolerance 0.2%: the only departures from the uniform-deceleration solution are the small
  // elastic tangential and normal oscillations excited at the start (damped, e = 0.5) and
  // O(dt^2) integration error; the radius r - delta/2 would be 1.2 % off.
  CHECK(decel == doctest::Approx(theory).epsilon(2e-3));
  CHECK(std::abs(decel / with_arm - 1) > 6e-3);
  // still rolling without slip: v = a w
  CHECK(sim.velocity(p).x() == doctest::Approx(a * sim.angular_velocity(p).y()).epsilon(1e-3));
  // stays on the plane, no lateral motion
  CHECK(std::abs(sim.position(p).z() - (r - delta)) < 0.01 * delta);
  CHECK(std::abs(sim.velocity(p).y()) < 1e-9);
}

TEST_CASE("CDT torque against a wall uses the particle radius r and kn delta") {
  using Model = Contact<Hertz, NoFriction, Cdt>;
  const double r = 1e-3, mu_r = 0.4;
  const Material soft{1e6, 0.3, 1000};
  Simulation<Model, VelocityVerlet, BruteForce> sim({.dt = 1e-9});
  const MaterialId m = sim.add_material(soft);
  sim.set_pair(m, m, {.restitution = 0.5, .sliding = 0.0, .rolling = mu_r});
  sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
  // a 4% overlap, so that r and r - delta/2 differ by 2%; spin about y plus a torsional part z
  const Vec3 w0(0.0, 30.0, 20.0);
  const ParticleId p = sim.add_particle(
      {.position = {0, 0, 0.96 * r}, .angular_velocity = w0, .radius = r, .material = m});
  sim.step();
  const double delta = r - sim.position(p).z();
  const double e_eff = effective_young(soft, soft);
  const double kn = 4.0 / 3.0 * e_eff * std::sqrt(r * delta);
  // velocity Verlet evaluated the torque with w after the first half kick
  const double inertia = 0.4 * sim.mass(p) * r * r;
  const Vec3 w = sim.angular_velocity(p) - 0.5 * sim.dt() * sim.torque(p) / inertia;
  Vec3 expect = -mu_r * r * kn * delta * w.normalized();
  expect.z() = 0.0;  // torsion removed (torsion_torque off)
  CHECK((sim.torque(p) - expect).norm() < 1e-10 * expect.norm());
  // r - delta/2 instead of r would be 2% off: far outside the tolerance above
  CHECK((sim.torque(p) - expect * (r - 0.5 * delta) / r).norm() > 1e-2 * expect.norm());
}

TEST_CASE("CDT torque between two spheres uses R* and acts oppositely on the two bodies") {
  using Model = Contact<Hertz, NoFriction, Cdt>;
  const double ri = 1e-3, rj = 3e-3, mu_r = 0.25;
  const Material soft{1e6, 0.3, 1000};
  Simulation<Model, VelocityVerlet, BruteForce> sim({.dt = 1e-9});
  const MaterialId m = sim.add_material(soft);
  sim.set_pair(m, m, {.restitution = 0.5, .sliding = 0.0, .rolling = mu_r});
  const ParticleId i = sim.add_particle({.position = {0, 0, 0}, .angular_velocity = {10, 0, 5},
                                         .radius = ri, .material = m});
  const ParticleId j = sim.add_particle({.position = {0, 0, 0.97 * (ri + rj)},
                                         .angular_velocity = {0, -4, 0}, .radius = rj,
                                         .material = m});
  sim.step();
  const Vec3 d = sim.position(i) - sim.position(j);
  const double delta = ri + rj - d.norm();
  const Vec3 n = d.normalized();
  const double r_eff = ri * rj / (ri + rj);
  const double kn = 4.0 / 3.0 * effective_young(soft, soft) * std::sqrt(r_eff * delta);
  const Vec3 wi = sim.angular_velocity(i) - 0.5 * sim.dt() * sim.torque(i) / (0.4 * sim.mass(i) * ri * ri);
  const Vec3 wj = sim.angular_velocity(j) - 0.5 * sim.dt() * sim.torque(j) / (0.4 * sim.mass(j) * rj * rj);
  const Vec3 wrel = wi - wj;  // as used in the force evaluation (after the first half kick)
  Vec3 expect = -mu_r * r_eff * kn * delta * wrel.normalized();
  expect -= expect.dot(n) * n;
  CHECK((sim.torque(i) - expect).norm() < 1e-10 * expect.norm());
  CHECK((sim.torque(j) + expect).norm() < 1e-10 * expect.norm());
}
