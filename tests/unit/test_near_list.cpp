// SPDX-License-Identifier: MIT
// The near list (Config::near_fraction) is an exact shortcut: between near-list builds only the
// candidates that were within r_i + r_j + margin are tested for contact, and no other candidate
// can reach contact before the next build (a build follows any particle moving margin / 2). So a
// run with near lists must equal the run without them byte for byte: same contacts in the same
// order, same histories, same sums. No tolerance: any missed or late contact changes the bytes.
// The particles start on a lattice without overlaps (reference PSD up to r = 0.5 mm, spacing
// 1.05 mm) with random velocities of ~0.5 m/s, in a box: contacts open and close, near lists are
// rebuilt every few steps and the Verlet list every ~10, with Morton reorders in between.
#include "test_fast_paths_support.hpp"

#include <doctest/doctest.h>

#include <cstring>
#include <random>

using namespace granule;
using namespace granule::test;

namespace {
FastSim make(int threads, double near_fraction, KernelPolicy kernel = KernelPolicy::simd) {
  Config cfg = fast_config(threads, kernel, 2);
  cfg.near_fraction = near_fraction;
  FastSim sim(cfg, settle_box_model(), {}, VerletList<CellGrid>(0.1e-3));
  const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.267, .density = 7980});
  sim.set_pair(m, m, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.5});
  constexpr int side = 14;
  constexpr double h = 1.05e-3;
  sim.add_wall(Plane{{0, 0, 0}, {1, 0, 0}}, m);
  sim.add_wall(Plane{{side * h, 0, 0}, {-1, 0, 0}}, m);
  sim.add_wall(Plane{{0, 0, 0}, {0, 1, 0}}, m);
  sim.add_wall(Plane{{0, side * h, 0}, {0, -1, 0}}, m);
  sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> vel(0.0, 0.5);
  for (int a = 0; a < side; ++a)
    for (int b = 0; b < side; ++b)
      for (int c = 0; c < side; ++c) {
        const double q = u(rng);
        const double r = q < psd_share[0] ? psd_radius[0] : q < psd_share[0] + psd_share[1] ? psd_radius[1] : psd_radius[2];
        sim.add_particle({.position = {(a + 0.5) * h, (b + 0.5) * h, (c + 0.5) * h},
                          .velocity = {vel(rng), vel(rng), vel(rng)},
                          .angular_velocity = {0, 0, 0},
                          .radius = r,
                          .material = m});
      }
  return sim;
}
bool same_bytes(const FastSim& a, const FastSim& b) {
  const auto x = state_bytes(a), y = state_bytes(b);
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
}
}  // namespace

TEST_CASE("near list: byte-identical to testing every candidate, 1 and 2 threads") {
  for (int threads : {1, 2}) {
    for (double f : {0.1, 0.25, 0.5}) {
      CAPTURE(threads);
      CAPTURE(f);
      FastSim plain = make(threads, 0.0), near = make(threads, f);
      std::size_t touched = 0;
      for (int s = 0; s < 200; ++s) {
        plain.step();
        near.step();
        touched += near.pair_contact_count();
        if (s % 25 == 24) {
          REQUIRE(same_bytes(plain, near));
          REQUIRE(plain.pair_contact_count() == near.pair_contact_count());
        }
      }
      CHECK(plain.pair_histories().active_entries().size() ==
            near.pair_histories().active_entries().size());
      CHECK(contact_set(plain) == contact_set(near));
      // the shortcut was really taken, and rebuilt as particles moved
      CHECK(plain.near_list_builds() == 0);
      CHECK(near.near_list_builds() > near.search().builds());
      CHECK(near.near_pair_count() < near.search().pairs().size());
      CHECK(near.near_pair_count() >= near.pair_contact_count());
      CHECK(touched > 200 * 20);  // contacts on every step (on average > 20 at a time)
      MESSAGE("threads " << threads << ", near_fraction " << f << ": " << near.near_pair_count()
                         << " near of " << near.search().pairs().size() << " candidates, "
                         << near.near_list_builds() << " near builds, " << near.search().builds()
                         << " list builds in 200 steps, " << touched / 200 << " contacts per step");
    }
  }
}

TEST_CASE("near list: scalar kernel and a change of thread count mid-run") {
  FastSim plain = make(1, 0.0, KernelPolicy::scalar), near = make(1, 0.25, KernelPolicy::scalar);
  plain.run(20);
  near.run(20);
  CHECK(same_bytes(plain, near));
  plain.set_threads(2);
  near.set_threads(2);  // new chunks: the near lists are rebuilt for them
  plain.run(20);
  near.run(20);
  CHECK(same_bytes(plain, near));
  CHECK(contact_set(plain) == contact_set(near));
}

TEST_CASE("near list: the planes' candidate list keeps every wall contact, planes moved mid-run") {
  // With near lists the planes' pre-test runs only on the particles listed at the near-list
  // build (within r + margin/2 of a plane); a moved plane lists them anew. Same wall contacts
  // every step and the same bytes as the full pre-test (no near lists), 1 and 2 threads.
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    FastSim plain = make(threads, 0.0), near = make(threads, 0.25);
    std::size_t wall_touches = 0;
    for (int s = 0; s < 200; ++s) {
      if (s == 80 || s == 140) {  // the floor and the x = L wall move towards the particles
        for (FastSim* sim : {&plain, &near}) {
          sim->walls().get<Plane>(WallId{4}).point += Vec3(0, 0, 0.15e-3);
          sim->walls().get<Plane>(WallId{1}).point -= Vec3(0.15e-3, 0, 0);
        }
      }
      plain.step();
      near.step();
      REQUIRE(plain.wall_contact_count() == near.wall_contact_count());
      wall_touches += near.wall_contact_count();
    }
    CHECK(same_bytes(plain, near));
    CHECK(wall_touches > 200 * 30);  // the walls are touched on every step
  }
}

namespace {
/// Particles on a lattice in a funnel-like vessel of revolved walls only: an outer cylinder, a
/// disk floor, a cone frustum above (narrow end down, so particles flying up hit its inside)
/// and a thin post on the axis.
FastSim make_revolved(int threads, double near_fraction) {
  Config cfg = fast_config(threads, KernelPolicy::simd, 2);
  cfg.near_fraction = near_fraction;
  cfg.gravity = {0, 0, -1000};  // presses the particles onto the floor within the 200 steps
  FastSim sim(cfg, settle_box_model(), {}, VerletList<CellGrid>(0.4e-3));
  const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.267, .density = 7980});
  sim.set_pair(m, m, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.5});
  constexpr double R = 7e-3, L = 10e-3, h = 1.05e-3, post = 1e-3;
  sim.add_wall(Cylinder{{0, 0, 0}, {0, 0, 1}, R, L}, m);
  sim.add_wall(Disk{{0, 0, 0}, {0, 0, 1}, R}, m);
  sim.add_wall(ConeFrustum{{0, 0, L}, {0, 0, 1}, 0.5 * R, 2 * R, pi / 4}, m);
  sim.add_wall(Cylinder{{0, 0, 0}, {0, 0, 1}, post, L}, m);
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> vel(0.0, 0.05);
  for (double x = -R; x < R; x += h)
    for (double y = -R; y < R; y += h)
      for (double z = 0.5 * h; z < L; z += h) {
        const double rho = std::hypot(x, y), q = u(rng);
        const double r = q < psd_share[0] ? psd_radius[0] : q < psd_share[0] + psd_share[1] ? psd_radius[1] : psd_radius[2];
        if (rho + r >= R || rho - r <= post || z - r <= 0.0 || z + r >= L) continue;  // no initial overlap
        // the lowest layer 1 um above the floor; all moving down and outwards (towards the floor
        // and the vessel wall), with some scatter
        sim.add_particle({.position = {x, y, z < h ? r + 1e-6 : z},
                          .velocity = {0.1 * x / rho + vel(rng), 0.1 * y / rho + vel(rng), -0.2 + vel(rng)},
                          .angular_velocity = {0, 0, 0},
                          .radius = r,
                          .material = m});
      }
  return sim;
}
}  // namespace

TEST_CASE("near list: the revolved walls' candidate lists keep every wall contact, walls moved and switched") {
  // With near lists the disks, cylinders and cone frusta test only the particles listed at the
  // near-list build (within r + margin/2 of the surface); a wall whose segment changed, or a
  // change in the set of enabled walls, lists them anew. Same wall contacts every step and the
  // same bytes as the full pre-test every step (no near lists), 1 and 2 threads.
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    FastSim plain = make_revolved(threads, 0.0), near = make_revolved(threads, 0.25);
    REQUIRE(near.size() > 1000);
    std::size_t wall_touches = 0;
    for (int s = 0; s < 200; ++s) {
      for (FastSim* sim : {&plain, &near}) {
        if (s == 60) sim->walls().get<Cylinder>(WallId{0}).radius -= 10e-6;  // the vessel narrows
        if (s == 90) sim->walls().get<Cylinder>(WallId{3}).base += Vec3(20e-6, 0, 0);  // the post moves
        if (s == 120) sim->set_wall_enabled(WallId{1}, false);  // the floor opens (walls 2, 3 shift up)
        if (s == 130) sim->set_wall_enabled(WallId{1}, true);
      }
      plain.step();
      near.step();
      REQUIRE(plain.wall_contact_count() == near.wall_contact_count());
      wall_touches += near.wall_contact_count();
    }
    CHECK(same_bytes(plain, near));
    CHECK(wall_touches > 200 * 100);  // ~130 wall contacts per step (5 while the floor is open)
    CHECK(near.near_list_builds() < 40);  // the lists were reused between builds
    MESSAGE("threads " << threads << ": wall contacts per step " << wall_touches / 200 << ", near-list builds "
                       << near.near_list_builds());
  }
}
