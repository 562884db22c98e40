// SPDX-License-Identifier: MIT
// User policies written outside include/ plug into Simulation and are demonstrably used:
//  1. an integrator (forward Euler), told apart from the stock velocity Verlet by free fall:
//     forward Euler gives z_n = z_0 - g dt^2 n (n - 1)/2 exactly (x advanced with the old
//     velocity), velocity Verlet z_0 - g (n dt)^2 / 2 exactly (it is exact for a constant
//     force); after n = 1000 steps the two differ by g dt^2 n / 2 = 4.9e-7 m against round-off
//     ~1e-15 m;
//  2. a neighbour search (every pair, rebuilt each step) that counts its updates: a head-on
//     collision of two spheres rebounds with it, and passes straight through with a search that
//     returns no pairs (the pairs the search gives are the only ones evaluated);
//  3. a wall (the inside of a spherical bowl): a sphere dropped into it comes to rest at the
//     bottom, at the static Hertz overlap (m g = 4/3 E* sqrt(R*) delta^(3/2), with the
//     concave contact's R* taken as the sphere's radius, as for every wall), instead of falling
//     through.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <span>
#include <vector>

using namespace granule;

namespace {

/// Forward (explicit) Euler: x += dt v, v += dt F/m, w += dt T/I, all from the state at the start
/// of the step (the forces of the last evaluation are those of that state).
struct ForwardEuler {
  int* calls = nullptr;
  void before_force(ParticleStore& ps, double dt) const {
    if (calls) ++*calls;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const Vec3 v = ps.velocity.get(i);
      const double inertia = 0.4 * ps.mass[i] * ps.radius[i] * ps.radius[i];
      ps.position.set(i, ps.position.get(i) + dt * v);
      ps.velocity.set(i, v + dt / ps.mass[i] * ps.force.get(i));
      ps.angular_velocity.set(i, ps.angular_velocity.get(i) + dt / inertia * ps.torque.get(i));
    }
  }
  void after_force(ParticleStore&, double) const {}
};
static_assert(check_integrator<ForwardEuler>());

/// Every pair (id order), rebuilt each update; or none at all (to show that the pairs it gives
/// are the ones evaluated).
struct AllPairs {
  bool none = false;
  int* updates = nullptr;
  std::vector<PairIndex> list;
  bool update(const ParticleStore& ps) {
    if (updates) ++*updates;
    list.clear();
    if (none) return true;
    for (std::size_t i = 0; i < ps.size(); ++i)
      for (std::size_t j = i + 1; j < ps.size(); ++j) {
        const bool keep = ps.id[i] < ps.id[j];
        const auto a = static_cast<Index>(i), b = static_cast<Index>(j);
        list.push_back({keep ? a : b, keep ? b : a});
      }
    return true;
  }
  std::span<const PairIndex> pairs() const { return list; }
  void invalidate() {}
};
static_assert(NeighbourSearch<AllPairs>);

/// The inside of a sphere (centre c, radius R): a particle of radius r touches it when
/// |x - c| > R - r; the normal points from the shell towards the centre.
struct Bowl {
  static constexpr std::string_view name = "bowl";
  static constexpr bool bitwise = true;
  Vec3 centre = Vec3::Zero();
  double radius = 1.0;
  template <class F>
  void for_each_contact(const Vec3& x, double r, F&& emit) const {
    const Vec3 d = x - centre;
    const double dist = d.norm();
    const double overlap = dist + r - radius;
    if (overlap <= 0.0 || dist == 0.0) return;
    const Vec3 n = -d / dist;
    emit(WallContact{.normal = n, .overlap = overlap, .point = centre - radius * n});
  }
};
static_assert(check_wall<Bowl>());
static_assert(!PlanarWall<Bowl> && !RevolvedWall<Bowl> && !MovingWall<Bowl>);

const Material steel{2e9, 0.3, 7800};

}  // namespace

TEST_CASE("a user integrator (forward Euler) is the one Simulation runs") {
  using Model = Contact<Hertz, NoFriction, NoRolling>;
  const double g = 9.81, dt = 1e-5, z0 = 1.0;
  const int n = 1000;
  int calls = 0;
  const Config cfg{.dt = dt, .gravity = {0, 0, -g}, .timestep_warning = false};
  Simulation<Model, ForwardEuler, BruteForce> euler(cfg, {}, {&calls});
  Simulation<Model, VelocityVerlet, BruteForce> verlet(cfg);
  const MaterialId me = euler.add_material(steel), mv = verlet.add_material(steel);
  euler.set_pair(me, me, {.restitution = 0.5});
  verlet.set_pair(mv, mv, {.restitution = 0.5});
  const ParticleId pe = euler.add_particle({.position = {0, 0, z0}, .radius = 1e-3, .material = me});
  const ParticleId pv = verlet.add_particle({.position = {0, 0, z0}, .radius = 1e-3, .material = mv});
  euler.run(n);
  verlet.run(n);
  const double t = n * dt;
  CHECK(calls == n);
  // round-off of 1000 position updates ~1e-13 m; the two schemes differ by 4.9e-7 m
  CHECK(std::abs(euler.position(pe).z() - (z0 - g * dt * dt * n * (n - 1) / 2)) < 1e-12);
  CHECK(std::abs(verlet.position(pv).z() - (z0 - g * t * t / 2)) < 1e-12);
  CHECK(std::abs(euler.position(pe).z() - verlet.position(pv).z()) ==
        doctest::Approx(g * dt * dt * n / 2).epsilon(1e-4));
}

TEST_CASE("a user neighbour search gives the pairs Simulation evaluates") {
  using Model = Contact<Hertz, NoFriction, NoRolling>;
  const double r = 1e-3, v = 0.1;
  auto collide = [&](bool none, int& updates) {
    Simulation<Model, VelocityVerlet, AllPairs> sim({.dt = 1e-7}, {}, {}, AllPairs{none, &updates, {}});
    const MaterialId m = sim.add_material(steel);
    sim.set_pair(m, m, {.restitution = 0.9});
    const ParticleId a = sim.add_particle({.position = {-1.1 * r, 0, 0}, .velocity = {v, 0, 0}, .radius = r, .material = m});
    sim.add_particle({.position = {1.1 * r, 0, 0}, .velocity = {-v, 0, 0}, .radius = r, .material = m});
    sim.run(20000);  // 2 ms: they meet after 1 ms; a contact lasts ~10 us
    return sim.velocity(a).x();
  };
  int with = 0, without = 0;
  const double va = collide(false, with), vb = collide(true, without);
  MESSAGE("velocity of the left sphere after 2 ms: with pairs ", va, " m/s, with none ", vb, " m/s");
  CHECK(with >= 20000);  // every step (and the set-up pass) asked the user's search
  CHECK(va == doctest::Approx(-0.9 * v).epsilon(0.05));  // rebounded at about e v
  CHECK(vb == doctest::Approx(v).epsilon(1e-12));        // no pairs: passed through untouched
}

TEST_CASE("a user wall (a spherical bowl) holds a sphere at the static Hertz overlap") {
  using Model = Contact<Hertz, Mindlin, Cdt>;
  const double g = 9.81, r = 1e-3, big = 0.02;
  Simulation<Model, VelocityVerlet, BruteForce, WallSet<Bowl>> sim({.dt = 1e-6, .gravity = {0, 0, -g}});
  const Material soft{1e7, 0.3, 7800};
  const MaterialId m = sim.add_material(soft);
  sim.set_pair(m, m, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.3});
  sim.add_wall(Bowl{.centre = {0, 0, big}, .radius = big}, m);
  // dropped 3 mm onto the bottom of the bowl, it bounces (e = 0.3) and settles there
  const ParticleId p = sim.add_particle({.position = {0, 0, 0.004}, .radius = r, .material = m});
  sim.run(400000);  // 0.4 s
  const double mass = sim.mass(p);
  const double delta = std::pow(mass * g / (4.0 / 3.0 * effective_young(soft, soft) * std::sqrt(r)), 2.0 / 3.0);
  const double dist = (sim.position(p) - Vec3(0, 0, big)).norm();
  MESSAGE("distance from the bowl's centre ", dist, " m, expected R - r + delta = ", big - r + delta,
          "; speed ", sim.velocity(p).norm(), " m/s");
  CHECK(sim.wall_contact_count() == 1);
  // at rest at the static overlap (damped: e = 0.3; 5 % of delta covers the residual rocking)
  CHECK(dist == doctest::Approx(big - r + delta).epsilon(0.05 * delta / big));
}
