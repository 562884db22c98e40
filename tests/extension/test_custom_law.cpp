// SPDX-License-Identifier: MIT
// User extension outside include/: (1) a custom normal law in Contact<> and (2) a whole custom
// ContactModel plug into Simulation and are demonstrably used, through their signature physics.
//  (1) ConstantPush: F_n = F0 while touching (a "hard" constant-force contact). A sphere hitting a
//      plane at v decelerates uniformly: max overlap m v^2 / (2 F0), duration 2 m v / F0, rebound
//      at v (elementary kinematics). It also counts its calls, so "used" is proven directly.
//  (2) CountedSpring: a linear spring F = k delta with its own History counting the steps of each
//      contact; a head-on pair collision lasts pi sqrt(m*/k) (harmonic half period) and the
//      history must count exactly the contact's steps (history kept from step to step).
// Tolerances: the contact starts and ends between steps; at dt = duration/2000 that costs
// O(dt/duration) = 5e-4 relative, so 2e-3 is asserted (a wrong law would be off by O(1)).
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <cstddef>
#include <string_view>

using namespace granule;

namespace {
struct ConstantPush {
  static constexpr std::string_view name = "constant_push";
  double push = 1.0;                   ///< F0 [N]
  std::size_t* calls = nullptr;        ///< counts force() calls when set
  struct Params {
    double unused;
  };
  Params make_params(const MaterialPair&) const { return {0.0}; }
  NormalForce<double> force(const ContactGeometry<double>& g, const Params&) const {
    if (calls) ++*calls;
    // stiffness handed to a tangential law: the secant push/overlap (not used here)
    return {push, push, push / g.overlap, push / g.overlap, 0.0, 0.0};
  }
};
static_assert(NormalLaw<ConstantPush>);

struct CountedSpring {
  double stiffness = 100.0;  ///< k [N/m]
  struct Params {
    double k;
  };
  struct History {
    int steps = 0;  ///< steps this contact has lasted
  };
  Params make_params(const MaterialPair&) const { return {stiffness}; }
  ContactResult<double> evaluate(const ContactGeometry<double>& g, const Params& p, History& h) const {
    ++h.steps;
    return {p.k * g.overlap * g.normal, Vec3::Zero(), Vec3::Zero()};
  }
};
static_assert(ContactModel<CountedSpring>);
}  // namespace

TEST_CASE("a user-defined normal law in Contact<> is used by Simulation (constant-force impact)") {
  using Model = Contact<ConstantPush, NoFriction, NoRolling>;
  std::size_t calls = 0;
  const double push = 0.2, v = 0.5, r = 1e-3;
  const Material mat{1e9, 0.3, 2000};
  const double m = 4.0 / 3.0 * pi * r * r * r * mat.density;
  const double duration = 2 * m * v / push, dt = duration / 2000;
  Simulation<Model, VelocityVerlet, BruteForce> sim({.dt = dt}, Model{ConstantPush{push, &calls}, {}, {}});
  const MaterialId id = sim.add_material(mat);
  sim.set_pair(id, id, {.restitution = 0.5});
  sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, id);
  const ParticleId p = sim.add_particle({.position = {0, 0, r + 2 * v * dt}, .velocity = {0, 0, -v},
                                         .radius = r, .material = id});
  double max_overlap = 0;
  std::size_t touching = 0;
  while (sim.velocity(p).z() < 0 || sim.position(p).z() < r) {
    sim.step();
    max_overlap = std::max(max_overlap, r - sim.position(p).z());
    if (sim.wall_contact_count() > 0) {
      ++touching;
      CHECK(sim.force(p).z() == doctest::Approx(push).epsilon(1e-12));  // exactly F0 on contact
    }
    REQUIRE(sim.steps() < 10000);
  }
  MESSAGE("custom law: ", calls, " calls, contact ", touching * dt, " s (theory ", duration,
          "), overlap ", max_overlap, " (", m * v * v / (2 * push), ")");
  CHECK(calls >= touching);  // every touching step called the user's law (plus the set-up pass)
  CHECK(touching * dt == doctest::Approx(duration).epsilon(2e-3));
  CHECK(max_overlap == doctest::Approx(m * v * v / (2 * push)).epsilon(2e-3));
  // e = 1 regardless of the pair's restitution 0.5: the law, not Hertz/Hooke, was used
  CHECK(sim.velocity(p).z() == doctest::Approx(v).epsilon(2e-3));
}

TEST_CASE("a whole user ContactModel (not Contact<>) with its own History works in Simulation") {
  const double k = 50.0, r = 1e-3, v = 0.02;
  const Material mat{1e9, 0.3, 2000};
  const double m = 4.0 / 3.0 * pi * r * r * r * mat.density, m_eff = 0.5 * m;
  const double duration = pi * std::sqrt(m_eff / k), dt = duration / 2000;
  Simulation<CountedSpring, VelocityVerlet, VerletList<CellGrid>> sim({.dt = dt},
                                                                     CountedSpring{k});
  const MaterialId id = sim.add_material(mat);
  sim.set_pair(id, id, {});
  const ParticleId a = sim.add_particle({.position = {-r - v * dt, 0, 0}, .velocity = {0.5 * v, 0, 0},
                                         .radius = r, .material = id});
  const ParticleId b = sim.add_particle({.position = {r + v * dt, 0, 0}, .velocity = {-0.5 * v, 0, 0},
                                         .radius = r, .material = id});
  int touching = 0, counted = 0;
  for (int s = 0; s < 4000; ++s) {
    sim.step();
    if (sim.pair_contact_count() == 1) {
      ++touching;
      const auto entries = sim.pair_histories().active_entries();
      REQUIRE(entries.size() == 1);
      counted = entries[0].history.steps;
      CHECK(counted == touching);  // the user's history advances once per contact step
    }
  }
  MESSAGE("custom model: contact ", touching * dt, " s (theory ", duration, "), history count ", counted);
  CHECK(touching * dt == doctest::Approx(duration).epsilon(2e-3));
  // elastic rebound: velocities reversed
  CHECK(sim.velocity(a).x() == doctest::Approx(-0.5 * v).epsilon(1e-3));
  CHECK(sim.velocity(b).x() == doctest::Approx(0.5 * v).epsilon(1e-3));
}
