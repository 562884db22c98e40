// SPDX-License-Identifier: MIT
// Mesh walls in full simulations (geometry/mesh.hpp):
//  1. a sphere dropped on a triangulated plane (on a face, an edge, a vertex) follows exactly
//     the trajectory it follows on the analytic Plane;
//  2. a sphere sliding and rolling with friction across many triangles keeps its tangential
//     history: the same force history as on the Plane (a contact keyed per triangle would
//     restart the spring at every seam);
//  3. a moving plate lifts a resting sphere at the plate's speed; a sphere dropped on a moving
//     belt ends rolling at 2/7 of the belt speed (the wall velocity enters the contact);
//  4. particles shaken in a closed box mesh never leave it.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include "../unit/test_mesh_shapes.hpp"

#include <cmath>
#include <random>
#include <vector>

using namespace granule;

namespace {

using Model = Contact<Hertz, Mindlin, Cdt>;
using Sim = Simulation<Model, VelocityVerlet, BruteForce, MeshWalls>;

// The reference material (the LIGGGHTS 3.8 reference runs, bench/data/README.md): soft steel, e 0.3, mu 0.5.
const Material steel{1.0e7, 0.267, 7980};
constexpr double dt = 5e-6, r = 5e-4, grav = 9.81;

template <class W>
Sim make(const W& wall, double mu, double mu_r, Vec3 gravity = {0, 0, -grav}) {
  Sim sim({.dt = dt, .gravity = gravity});
  const MaterialId m = sim.add_material(steel);
  sim.set_pair(m, m, {.restitution = 0.3, .sliding = mu, .rolling = mu_r});
  sim.add_wall(wall, m);
  return sim;
}

}  // namespace

TEST_CASE("drop on a triangulated plane: the Plane trajectory, on a face, an edge and a vertex") {
  // Reference: the same drop on the analytic Plane. The mesh contact equals the plane contact
  // to round-off (unit test), so the trajectories may differ only by round-off amplified over
  // the run: tolerance 1e-9 m in position and 1e-9 relative in force.
  const test::Soup soup = test::triangulated_square(0.01, 10, 0.0, 0.25);
  const Vec3 face = (soup[37][0] + soup[37][1] + soup[37][2]) / 3.0;
  const Vec3 edge = 0.5 * (soup[40][1] + soup[40][2]);
  const Vec3 vertex = soup[55][0];
  for (const Vec3& at : {face, edge, vertex}) {
    Sim a = make(Plane{{0, 0, 0}, {0, 0, 1}}, 0.5, 0.5);
    Sim b = make(Mesh(soup), 0.5, 0.5);
    const Vec3 x0 = at + Vec3(0, 0, 1.2 * r);
    const Vec3 v0(0.01, -0.02, -0.1), w0(5, 3, 1);
    const ParticleId pa = a.add_particle({.position = x0, .velocity = v0, .angular_velocity = w0, .radius = r});
    const ParticleId pb = b.add_particle({.position = x0, .velocity = v0, .angular_velocity = w0, .radius = r});
    double worst_x = 0, worst_f = 0;
    std::size_t contact_steps = 0;
    for (int k = 0; k < 4000; ++k) {  // 20 ms: impact, rebounds, rest
      a.step();
      b.step();
      worst_x = std::max(worst_x, (a.position(pa) - b.position(pb)).norm());
      worst_f = std::max(worst_f, (a.force(pa) - b.force(pb)).norm() / (a.mass(pa) * grav));
      contact_steps += b.wall_contact_count();
      CHECK(b.wall_contact_count() == a.wall_contact_count());
    }
    MESSAGE("drop at (", at.x(), ", ", at.y(), "): max |dx| ", worst_x, " m, max |dF|/mg ", worst_f);
    CHECK(contact_steps > 1000);
    CHECK(worst_x < 1e-9);
    CHECK(worst_f < 1e-9);
    CHECK(std::abs(b.position(pb).z() - a.position(pa).z()) < 1e-12);
  }
}

TEST_CASE("sliding across many triangles keeps the tangential history: the Plane force history") {
  // Reference: the same slide on the analytic Plane (Mindlin spring and Coulomb limit, CDT). The
  // sphere slides, then rolls, across ~20 triangles of a 0.4 mm jittered triangulation. A lost
  // history at a seam would reset the spring (a jump of up to mu |F_n| in the tangential
  // force); tolerance 1e-9 of m g, round-off only.
  const test::Soup soup = test::triangulated_square(0.01, 50, 0.0, 0.3);
  Sim a = make(Plane{{0, 0, 0}, {0, 0, 1}}, 0.3, 0.1);
  Sim b = make(Mesh(soup), 0.3, 0.1);
  const double mass = 4.0 / 3.0 * pi * r * r * r * steel.density;
  const double delta = std::pow(mass * grav / (4.0 / 3.0 * effective_young(steel, steel) * std::sqrt(r)), 2.0 / 3.0);
  const Vec3 x0(-0.004, -0.001, r - delta), v0(0.4, 0.1, 0), w0(0, 0, 0);
  const ParticleId pa = a.add_particle({.position = x0, .velocity = v0, .angular_velocity = w0, .radius = r});
  const ParticleId pb = b.add_particle({.position = x0, .velocity = v0, .angular_velocity = w0, .radius = r});
  double worst = 0, max_ft = 0;
  int seams = 0;
  const double cell = 0.02 / 50;
  auto cell_of = [&](const Vec3& x) { return std::pair{std::floor(x.x() / cell), std::floor(x.y() / cell)}; };
  auto last = cell_of(x0);
  for (int k = 0; k < 6000; ++k) {  // 30 ms
    a.step();
    b.step();
    const Vec3 fa = a.force(pa) - a.mass(pa) * Vec3(0, 0, -grav);
    const Vec3 fb = b.force(pb) - b.mass(pb) * Vec3(0, 0, -grav);
    max_ft = std::max(max_ft, Vec3(fa.x(), fa.y(), 0).norm());
    worst = std::max(worst, (fa - fb).norm() / (mass * grav));
    const auto now = cell_of(b.position(pb));
    if (now != last) ++seams;
    last = now;
  }
  MESSAGE("slide: ", seams, " cells crossed, max tangential force ", max_ft / (mass * grav),
          " m g, max force difference ", worst, " m g");
  CHECK(seams >= 15);
  CHECK(max_ft > 0.2 * mass * grav);  // it did slide (mu = 0.3)
  CHECK(worst < 1e-9);
  CHECK((a.angular_velocity(pa) - b.angular_velocity(pb)).norm() < 1e-6);
}

TEST_CASE("moving mesh: a rising plate lifts a resting sphere, a belt drives it to 2/7 of its speed") {
  const test::Soup soup = test::triangulated_square(0.05, 20);
  {
    // Reference: a sphere resting on a plate moving up at U follows it (rest in the plate frame).
    // Tolerance 1 %: the start of the motion excites a damped normal oscillation (e = 0.3).
    Sim sim = make(Mesh(soup), 0.5, 0.0);
    const ParticleId p = sim.add_particle({.position = {0.001, 0.002, 0.99 * r}, .radius = r});
    sim.run(4000);  // settle on the plate
    const double U = 0.02;
    Mesh& plate = sim.walls().get<Mesh>(WallId{0});
    plate.set_velocity({0, 0, U});
    double vz = 0;
    const int n = 8000;
    for (int k = 0; k < n; ++k) {
      sim.step();  // the Simulation advances moving walls by dt each step
      if (k >= n / 2) vz += sim.velocity(p).z() / (n / 2);
    }
    const double gap = sim.position(p).z() - sim.walls().get<Mesh>(WallId{0}).translation().z();
    MESSAGE("lift: mean vz ", vz, " m/s (plate ", U, "), gap ", gap, " m");
    CHECK(vz == doctest::Approx(U).epsilon(0.01));
    CHECK(gap == doctest::Approx(r).epsilon(0.01));
  }
  {
    // Reference: rigid-body impulse balance (a ball launched onto a moving belt): sliding
    // friction accelerates v and spins the ball until its contact point moves with the belt,
    // m v = J, (2/5) m r^2 w = J r, v + w r = U  =>  v = 2/7 U. No rolling resistance here.
    // Tolerance 1 %: the contact radius r - delta/2 (delta/r ~ 1e-3) and the tangential spring.
    Sim sim = make(Mesh(soup), 0.5, 0.0);
    const double mass = 4.0 / 3.0 * pi * r * r * r * steel.density;
    const double delta = std::pow(mass * grav / (4.0 / 3.0 * effective_young(steel, steel) * std::sqrt(r)), 2.0 / 3.0);
    const ParticleId p = sim.add_particle({.position = {-0.02, 0, r - delta}, .radius = r});
    const double U = 0.1;
    sim.walls().get<Mesh>(WallId{0}).set_velocity({U, 0, 0});
    for (int k = 0; k < 6000; ++k) {  // 30 ms: slips for ~6 ms, then rolls
      sim.step();  // the Simulation advances moving walls by dt each step
    }
    MESSAGE("belt: v = ", sim.velocity(p).x(), " m/s, 2/7 U = ", 2.0 / 7.0 * U);
    CHECK(sim.velocity(p).x() == doctest::Approx(2.0 / 7.0 * U).epsilon(0.01));
    CHECK(sim.angular_velocity(p).y() * r == doctest::Approx(-5.0 / 7.0 * U).epsilon(0.01));
  }
}

TEST_CASE("shaking a closed box mesh: no particle escapes") {
  // 60 spheres in a closed 8 mm box (each face a 3x3 grid: seams, edges and corners
  // everywhere), shaken at 10 g peak, 60 Hz vertically and 40 Hz sideways, while the box
  // rocks about a horizontal axis. Every centre must stay inside the box at all times: a
  // mesh wall that lost a contact at a seam, an edge or a corner would let one through.
  const double L = 0.008;
  const test::Soup soup = test::box({0, 0, 0}, {L, L, L}, 3);
  Simulation<Model, VelocityVerlet, VerletList<CellGrid>, MeshWalls> sim({.dt = dt, .gravity = {0, 0, -grav}});
  const MaterialId m = sim.add_material(steel);
  sim.set_pair(m, m, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.1});
  const WallId w = sim.add_wall(Mesh(soup), m);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(1.2 * r, L - 1.2 * r);
  std::vector<Vec3> placed;
  while (placed.size() < 60) {
    const Vec3 x(u(rng), u(rng), u(rng));
    bool ok = true;
    for (const Vec3& y : placed) ok = ok && (x - y).norm() > 2.05 * r;
    if (ok) placed.push_back(x);
  }
  std::vector<ParticleId> ids;
  for (const Vec3& x : placed) ids.push_back(sim.add_particle({.position = x, .radius = r, .material = m}));
  const double A = 10 * grav;
  double min_inside = L;
  int escaped = 0;
  const int steps = 40000;  // 0.2 s
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    const double wz = 2 * pi * 60, wx = 2 * pi * 40;
    Mesh& box = sim.walls().get<Mesh>(w);
    box.set_velocity({A / wx * std::sin(wx * t), 0, A / wz * std::sin(wz * t)});
    box.set_angular_velocity({0, 3.0 * std::sin(wx * t), 0},
                            box.rotation() * Vec3(L / 2, L / 2, L / 2) + box.translation());
    sim.step();  // moves the box by dt, then computes forces
    if (k % 20 == 0) {
      for (ParticleId id : ids) {
        const Vec3 xb = box.rotation().transpose() * (sim.position(id) - box.translation());
        const double inside = std::min(xb.minCoeff(), L - xb.maxCoeff());
        min_inside = std::min(min_inside, inside);
        if (inside < 0) ++escaped;
      }
    }
  }
  MESSAGE("box: smallest distance of a centre from the walls ", min_inside / r, " r");
  CHECK(escaped == 0);
  CHECK(min_inside > 0.5 * r);
}
