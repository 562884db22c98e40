// SPDX-License-Identifier: MIT
// A polydisperse pile (radii 0.25 .. 1.5 mm, a 1:6 ratio as the reference powder) poured into a
// Cylinder standing on a floor Plane settles: no particle ends up outside the walls, and the
// kinetic energy decays by orders of magnitude. Contact model and material as the LIGGGHTS
// reference cases (the LIGGGHTS 3.8 reference runs, bench/data/README.md: Hertz + history + CDT, limitForce on,
// E = 1e7 Pa, nu = 0.267, rho = 7980, e = 0.3, mu_s = 0.5, mu_r = 0.5, dt = 5e-6 s).
// Criteria: containment is checked for every particle against the analytic wall positions with
// an allowance of 10% of its radius for elastic overlap (the settled overlap under this load is
// ~1% of r; a particle through a wall would be off by O(r)). Energy: a dissipative bed at rest
// keeps only CDT/elastic jitter, so the bulk's KE must fall below 1e-4 of its peak during the
// fall. The bulk is the pile without its 1% fastest particles: a few surface particles of a
// heap still roll now and then (rattlers; which ones, and when, changes with round-off, e.g.
// between the batched and the scalar kernel), and one of them carries most of the total KE at
// the end. Measured: bulk KE 2e-6 (batched) and 7e-9 (scalar) of the peak, 95th-percentile
// speed 0.8 and 0.1 mm/s, fastest 38 and 4 mm/s; a bed still settling would show a 95th
// percentile of 0.1-1 m/s, a particle falling out of the cylinder ~1 m/s.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace granule;

TEST_CASE("a polydisperse 1:6 pile settles in a cylinder on a floor") {
  using Model = Contact<Hertz, Mindlin, Cdt>;
  Simulation<Model, VelocityVerlet, VerletList<CellGrid>> sim(
      {.dt = 5e-6, .gravity = {0, 0, -9.81}}, Model{Hertz{.limit_force = true}, {}, {}});
  const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.267, .density = 7980});
  sim.set_pair(m, m, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.5});
  const double rc = 10e-3, rmin = 0.25e-3, rmax = 1.5e-3;
  sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
  sim.add_wall(Cylinder{{0, 0, 0}, {0, 0, 1}, rc, 0.1}, m);
  // a loose lattice inside the cylinder, radii log-uniform in [rmin, rmax], small random kicks
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double pitch = 2 * rmax + 0.2e-3;
  std::vector<ParticleId> ids;
  for (int layer = 0; ids.size() < 300; ++layer)
    for (int ix = -4; ix <= 4 && ids.size() < 300; ++ix)
      for (int iy = -4; iy <= 4 && ids.size() < 300; ++iy) {
        const double x = ix * pitch, y = iy * pitch;
        if (std::hypot(x, y) > rc - rmax - 0.1e-3) continue;
        const double r = rmin * std::exp(std::log(rmax / rmin) * u(rng));
        ids.push_back(sim.add_particle({.position = {x, y, rmax + 0.1e-3 + layer * pitch},
                                        .velocity = {0.05 * (u(rng) - 0.5), 0.05 * (u(rng) - 0.5), 0},
                                        .radius = r, .material = m}));
      }
  double ke_peak = 0, ke = 0;
  for (int k = 0; k < 80000; ++k) {  // 0.4 s: fall (~0.1 s) and settling
    sim.step();
    if (k % 100 == 0) {
      ke = kinetic_energy(sim.particles());
      ke_peak = std::max(ke_peak, ke);
    }
  }
  ke = kinetic_energy(sim.particles());
  int outside = 0;
  double top = 0, max_speed = 0;
  std::vector<double> speed, kes;
  for (ParticleId p : ids) {
    const double v = sim.velocity(p).norm();
    speed.push_back(v);
    kes.push_back(0.5 * sim.particles().mass[sim.index(p)] * v * v);
    const Vec3 x = sim.position(p);
    const double r = sim.radius(p);
    if (std::hypot(x.x(), x.y()) + r > rc + 0.1 * r || x.z() - r < -0.1 * r) ++outside;
    top = std::max(top, x.z() + r);
    max_speed = std::max(max_speed, sim.velocity(p).norm());
  }
  std::sort(speed.begin(), speed.end());
  std::sort(kes.begin(), kes.end());
  double ke_bulk = 0;
  for (std::size_t q = 0; q + 3 < kes.size(); ++q) ke_bulk += kes[q];  // all but the 3 fastest
  const double p95 = speed[speed.size() * 95 / 100];
  MESSAGE("pile: bulk KE final/peak ", ke_bulk / ke_peak, ", 95th percentile speed ", p95,
          " m/s, KE final/peak ", ke / ke_peak, ", peak ", ke_peak, " J, bed top ", top * 1e3,
          " mm, max speed ", max_speed, " m/s, wall contacts ", sim.wall_contact_count(),
          ", pair contacts ", sim.pair_contact_count(), ", list builds ", sim.search().builds());
  CHECK(sim.size() == 300);
  CHECK(outside == 0);
  CHECK(ke_bulk < 1e-4 * ke_peak);
  CHECK(p95 < 5e-3);
  CHECK(max_speed < 0.1);
  // it is a pile: resting on the floor and on the cylinder, many contacts, well below the start
  CHECK(sim.wall_contact_count() > 30);
  CHECK(sim.pair_contact_count() > 300);
  CHECK(top < 0.03);
}
