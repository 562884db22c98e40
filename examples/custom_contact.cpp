// SPDX-License-Identifier: MIT
// User-defined laws plugged into the library's Contact<> (custom_laws.hpp: a cohesive linear
// spring acting from a small separation, with its constants per material pair, and a rolling
// spring-slider with a history of its own), run batched like the stock laws:
//   drop:    a bead dropped onto a floor, without and with cohesion;
//   capture: a bead at rest just above the floor, within and beyond the cohesion's range;
//   roll:    a bead rolling to a stop under rolling resistance.
#include "custom_laws.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

using Model = user::CohesiveModel;

// A glass bead of radius 1 mm over a glass floor (restitution 0.3, mu_s 0.3, mu_r as given).
struct Bead {
  static constexpr double cohesion_gap = 2e-5;  // s_c [m]
  // The Rayleigh-time check assumes Hertzian stiffness from Young's modulus; these laws' linear
  // springs (contact period 2 pi sqrt(m/kn) = 0.14 ms) are resolved by dt = 1 us, so silence it.
  granule::Simulation<Model, granule::VelocityVerlet, granule::VerletList<granule::CellGrid>> sim;
  granule::ParticleId p;
  Bead(double surface_energy, double rolling, const granule::Vec3& x, const granule::Vec3& v, const granule::Vec3& w,
       double gravity = 9.81)
      : sim({.dt = 1e-6, .gravity = {0, 0, -gravity}, .timestep_warning = false}) {
    const granule::MaterialId glass = sim.add_material({.young = 63e9, .poisson = 0.2, .density = 2500});
    // the stock laws' three constants, and the cohesive law's own two (named pair properties)
    sim.set_pair(glass, glass,
                 granule::PairProperties{.restitution = 0.3, .sliding = 0.3, .rolling = rolling}
                     .set("surface_energy", surface_energy)
                     .set("cohesion_gap", cohesion_gap));
    sim.add_wall(granule::Plane{{0, 0, 0}, {0, 0, 1}}, glass);
    p = sim.add_particle({.position = x, .velocity = v, .angular_velocity = w, .radius = 1e-3, .material = glass});
  }
  const char* kernel() const { return granule::to_string(sim.kernel_in_use()).data(); }
};

// Drops the bead onto the floor at 0.05 m/s and reports whether it rebounds or is caught by the
// cohesive well.
void drop(const char* label, double surface_energy) {
  Bead b(surface_energy, 0.01, {0, 0, 1.0005e-3}, {0, 0, -0.05}, {0, 0, 0});
  double rebound = 0.0;  // largest upward speed while clear of the floor
  for (int k = 0; k < 5000; ++k) {
    b.sim.step();
    if (b.sim.position(b.p).z() > b.sim.radius(b.p)) rebound = std::max(rebound, b.sim.velocity(b.p).z());
  }
  const double gap = b.sim.position(b.p).z() - b.sim.radius(b.p);
  // at rest in contact the overlap is (F_c + m g) / kn
  std::printf("%-24s rebound/impact speed = %.3f; after 5 ms overlap %.3e m, speed %.1e m/s (%s kernel)\n",
              label, rebound / 0.05, -gap, b.sim.velocity(b.p).norm(), b.kernel());
}

// Rolls the bead along the floor at v = 0.02 m/s (w = v / R, no slip) under mu_r = 0.1. At the
// cap the rolling torque is mu_r R |F_n| = mu_r R m g (at rest on the floor |F_n| = m g, the
// pull-off force included in the balance), so the bead decelerates uniformly at a = 5/7 mu_r g
// (I = 2/5 m R^2 rolling without slip) and stops after v^2 / (2 a) = 7 v^2 / (10 mu_r g). The
// spring reaches the cap within mu_r m g / (k R) = 5e-7 rad of rolling.
void roll(double surface_energy) {
  const double v = 0.02, r = 1e-3, mu_r = 0.1, g = 9.81, kn = user::CohesiveHooke{}.stiffness;
  const double m = 2500 * 4.0 / 3.0 * granule::pi * r * r * r;
  const double f_c = 1.5 * granule::pi * surface_energy * r;
  Bead b(surface_energy, mu_r, {0, 0, r - (m * g + f_c) / kn}, {v, 0, 0}, {0, v / r, 0});  // at rest in z
  while (b.sim.velocity(b.p).x() > 0 && b.sim.steps() < 100000) b.sim.step();
  const double a = 5.0 / 7.0 * mu_r * g;
  std::printf("%-24s stops after %.3f mm in %.2f ms (uniform deceleration 5/7 mu_r g: %.3f mm in %.2f ms) "
              "(%s kernel)\n",
              "rolling, mu_r = 0.1:", 1e3 * b.sim.position(b.p).x(), 1e3 * b.sim.time(), 1e3 * v * v / (2 * a),
              1e3 * v / a, b.kernel());
}

// Places the bead at rest a gap above the floor, without gravity, and reports where it is after
// 1 ms: within the cohesion's range the pull-off force F_c draws it to the floor (it arrives
// after sqrt(2 gap m / F_c) = 0.09 ms from half the range), beyond it nothing acts.
void capture(double gap, double surface_energy) {
  Bead b(surface_energy, 0.01, {0, 0, 1e-3 + gap}, {0, 0, 0}, {0, 0, 0}, 0.0);
  b.sim.run(1000);
  std::printf("%-24s gap %.1f um (range %.0f um): after 1 ms gap %.2f um, %zu contact(s) (%s kernel)\n",
              "capture, w = 5 J/m^2:", 1e6 * gap, 1e6 * Bead::cohesion_gap,
              1e6 * (b.sim.position(b.p).z() - b.sim.radius(b.p)), b.sim.wall_contact_count(), b.kernel());
}

int main() {
  drop("linear, no cohesion:", 0.0);
  // With w = 5 J/m^2 the pull-off force (24 mN on R* = 1 mm) makes a well of depth
  // F_c^2 / (2 kn) + F_c s_c = 4.9e-7 J, far above the impact energy (1.3e-8 J): the bead
  // sticks to the floor.
  drop("linear, w = 5 J/m^2:", 5.0);
  capture(0.5 * Bead::cohesion_gap, 5.0);
  capture(1.5 * Bead::cohesion_gap, 5.0);
  roll(5.0);
}
