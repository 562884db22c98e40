// SPDX-License-Identifier: MIT
// Insertion at a rate (insert/rate.hpp): the inserted mass (or count) follows the rate within
// one insertion packet, no particle overlaps another at insertion (all pairs checked, particles
// moving under gravity), a seed reproduces the particles, a region too small reports its deficit
// and carries it forward, and a saved state continues exactly as the uninterrupted inserter.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

// In a namespace of this file's own: test batches (GRANULE_UNITY_TESTS) compile several files as
// one, and the using-directives must not reach the others (granule::insert::detail would make
// their `detail::` ambiguous).
namespace granule_insert_rate_tests {

using namespace granule;
using namespace granule::insert;

namespace {

using InsRateSim = Simulation<Contact<Hertz, Mindlin, NoRolling>, VelocityVerlet, VerletList<CellGrid>>;

struct InsRateCase {
  InsRateSim sim;
  MaterialId mat;
  explicit InsRateCase(double dt, const Vec3& gravity = Vec3::Zero())
      : sim(Config{.dt = dt, .gravity = gravity}), mat(sim.add_material({.young = 1e7, .poisson = 0.3, .density = 2500})) {
    sim.set_pair(mat, mat, {.restitution = 0.5, .sliding = 0.5, .rolling = 0.0});
  }
};

/// About 1 mm: log-normal by volume, sigma_g 1.3, cut at volume quantiles 5 % and 95 %.
Truncated<LogNormal> ins_rate_sizes() {
  return Truncated<LogNormal>::by_volume_quantiles(LogNormal::from_median(1e-3, 1.3), 0.05, 0.95);
}

double ins_rate_mass(double d) { return 2500 * pi * d * d * d / 6; }

/// Particles as (x, y, z, r) in storage order.
std::vector<double> ins_rate_state(const InsRateSim& sim) {
  std::vector<double> v;
  const auto& ps = sim.particles();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const Vec3 x = ps.position.get(i);
    v.insert(v.end(), {x.x(), x.y(), x.z(), ps.radius[i]});
  }
  return v;
}

}  // namespace

TEST_CASE("insert: the inserted mass follows the mass rate within one insertion packet") {
  // Reference: the bookkeeping of rate.hpp. Packet k, inserted at step s0 + k every, brings the
  // mass due to (k + 1) P, P = rate x every x dt, and the mass drawn stays within half a
  // particle of it; so at any later time t, inserted - rate (t - t0) lies in
  // [-m_max / 2, P + m_max / 2] (one packet plus half the largest particle), with no deficit in
  // a region far from full (fill < 1e-3).
  const auto sizes = ins_rate_sizes();
  const double m_max = ins_rate_mass(sizes.d_max()), rate = 1e-3, dt = 1e-5;
  for (bool by_count : {false, true}) {
    InsRateCase c(dt);
    const BoxRegion box{{0, 0, 0}, {0.05, 0.05, 0.05}};
    RateOptions opt{.every = 500, .velocity = {0, 0, 0.01}, .material = c.mat, .seed = 5};
    (by_count ? opt.particle_rate : opt.mass_rate) = by_count ? 800.0 : rate;
    RateInserter ins(box, sizes, opt);
    const double packet = (by_count ? 800.0 : rate) * 500 * dt;
    const double half = by_count ? 0.5 : 0.5 * m_max;
    int insertions = 0;
    double t0 = -1, lo = 1e300, hi = -1e300;
    c.sim.run(20000, [&](InsRateSim& s) {
      const auto rep = ins(s);
      if (t0 < 0) t0 = s.time();
      if (rep) {
        ++insertions;
        CHECK(rep->deficit == 0);
        CHECK((by_count ? rep->due_count : rep->due_mass) == doctest::Approx(insertions * packet).epsilon(1e-12));
      }
      const double done = by_count ? static_cast<double>(ins.inserted_count()) : ins.inserted_mass();
      const double dev = done - (by_count ? 800.0 : rate) * (s.time() - t0);
      lo = std::min(lo, dev), hi = std::max(hi, dev);
    });
    CHECK(insertions == 40);
    CHECK(lo >= -half - 1e-12 * packet);
    CHECK(hi <= packet + half + 1e-12 * packet);
    CHECK(hi - lo > 0.5 * packet);  // the band is used: the check is not vacuous
    CHECK(c.sim.size() == ins.inserted_count());
    double mass = 0;
    for (std::size_t i = 0; i < c.sim.size(); ++i) mass += c.sim.particles().mass[i];
    CHECK(mass == doctest::Approx(ins.inserted_mass()).epsilon(1e-12));
  }
}

TEST_CASE("insert: no particle overlaps another at its insertion") {
  // All pairs (new particle, any particle) checked right after each insertion, with the old
  // particles falling through the region under gravity onto a floor (their current positions
  // are what the inserter must avoid). gap = 1: centre distances >= r_i + r_j (1e-14 relative
  // for this test's summation order).
  InsRateCase c(5e-6, {0, 0, -9.81});
  c.sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, c.mat);
  const BoxRegion box{{0, 0, 0.002}, {0.02, 0.02, 0.022}};
  const auto start = pack_fraction(box, ins_rate_sizes(), 0.2, {.seed = 1});
  const auto ids = add_to(c.sim, start.spheres, c.mat);
  RateInserter ins(box, ins_rate_sizes(),
                   {.mass_rate = 0.05, .every = 200, .velocity = {0, 0, -0.5}, .material = c.mat, .seed = 2, .warn = false});
  std::size_t inserted = 0, checked = 0, bad = 0;
  c.sim.run(4000, [&](InsRateSim& s) {
    const auto rep = ins(s);
    if (!rep || rep->inserted == 0) return;
    inserted += rep->inserted;
    const auto& ps = s.particles();
    for (std::size_t i = ps.size() - rep->inserted; i < ps.size(); ++i)
      for (std::size_t j = 0; j < ps.size(); ++j) {
        if (j == i) continue;
        const double rs = ps.radius[i] + ps.radius[j];
        bad += (ps.position.get(i) - ps.position.get(j)).squaredNorm() < rs * rs * (1 - 1e-14);
        ++checked;
      }
  });
  CHECK(inserted > 400);
  CHECK(checked > 500000);
  CHECK(bad == 0);
  // the old particles moved: the inserter saw current positions, not the start
  CHECK(c.sim.position(ids[0]).z() < start.spheres[0].centre.z() - 1e-3);
}

TEST_CASE("insert: a seed reproduces the inserted particles bit for bit, another seed differs") {
  auto run = [](std::uint64_t seed) {
    InsRateCase c(1e-5);
    RateInserter ins(BoxRegion{{0, 0, 0}, {0.01, 0.01, 0.01}}, ins_rate_sizes(),
                     {.mass_rate = 2e-3, .every = 100, .velocity = {0.2, 0, 0}, .material = c.mat, .seed = seed});
    c.sim.run(3000, ins);
    return ins_rate_state(c.sim);
  };
  const auto a = run(11), b = run(11), d = run(12);
  REQUIRE(a.size() > 100);
  CHECK(a == b);
  CHECK(a != d);
}

TEST_CASE("insert: a region too small reports the deficit and carries it forward") {
  // The 1.5 mm cube holds one 1 mm sphere (centres in a 0.5 mm cube, at most 0.87 mm apart).
  // 3 particles are due per packet; each leaves the region within one period (1 m/s upwards,
  // 2 mm per period), so each packet inserts exactly one and the deficit grows by 2, then, once
  // no more are drawn (max_particles = 6), drains by one per packet.
  InsRateCase c(1e-5);
  const double d = 1e-3, m = ins_rate_mass(d);
  RateInserter ins(BoxRegion{{0, 0, 0}, {1.5e-3, 1.5e-3, 1.5e-3}}, DiscreteSizes({d}, {1.0}, Basis::number),
                   {.particle_rate = 1500, .every = 200, .velocity = {0, 0, 1}, .material = c.mat,
                    .max_attempts = 200, .max_particles = 6, .warn = false});
  std::vector<InsertReport> reps;
  c.sim.run(1400, [&](InsRateSim& s) {
    if (const auto r = ins(s)) reps.push_back(*r);
  });
  REQUIRE(reps.size() == 7);
  const std::size_t deficits[] = {2, 4, 3, 2, 1, 0, 0};
  for (std::size_t k = 0; k < reps.size(); ++k) {
    CAPTURE(k);
    CHECK(reps[k].inserted == (k < 6 ? 1u : 0u));
    CHECK(reps[k].deficit == deficits[k]);
    CHECK(reps[k].deficit_mass == doctest::Approx(deficits[k] * m).epsilon(1e-12));
    CHECK(reps[k].total_count == std::min<std::size_t>(k + 1, 6));
  }
  CHECK(ins.inserted_count() == 6);
  CHECK(ins.deficit() == 0);
  CHECK(ins.inserted_mass() == doctest::Approx(6 * m).epsilon(1e-12));
}

TEST_CASE("insert: a saved inserter state continues exactly as the uninterrupted inserter") {
  const RateOptions opt{.mass_rate = 3e-3, .every = 150, .velocity = {0, 0.3, 0}, .seed = 21, .warn = false};
  const BoxRegion box{{0, 0, 0}, {0.008, 0.008, 0.008}};
  InsRateCase a(1e-5), b(1e-5);
  RateOptions oa = opt, ob = opt;
  oa.material = a.mat, ob.material = b.mat;
  RateInserter ia(box, ins_rate_sizes(), oa);
  a.sim.run(3000, ia);
  RateInserter ib(box, ins_rate_sizes(), ob);
  b.sim.run(1500, ib);
  const std::string saved = ib.save_state();
  RateInserter ic(box, ins_rate_sizes(), ob);  // a fresh inserter, as after a restart
  ic.restore_state(saved);
  CHECK(ic.save_state() == saved);
  b.sim.run(1500, ic);
  REQUIRE(a.sim.size() > 50);
  CHECK(ins_rate_state(a.sim) == ins_rate_state(b.sim));
  CHECK(ia.inserted_mass() == ic.inserted_mass());
  CHECK(ia.save_state() == ic.save_state());
  // a fresh inserter without the state does not continue the same way (the check can fail)
  InsRateCase e(1e-5);
  RateOptions oe = opt;
  oe.material = e.mat;
  RateInserter ie(box, ins_rate_sizes(), oe);
  e.sim.run(1500, ie);
  RateInserter fresh(box, ins_rate_sizes(), oe);
  fresh.restore_state(RateInserter(box, ins_rate_sizes(), oe).save_state());
  e.sim.run(1500, fresh);
  CHECK(ins_rate_state(a.sim) != ins_rate_state(e.sim));
  CHECK_THROWS_AS(ic.restore_state("not a state"), InputError);
  CHECK_THROWS_AS(ic.restore_state(saved.substr(0, saved.size() / 2)), InputError);
}

TEST_CASE("insert: rate inserter options are checked (InputError)") {
  const BoxRegion box{{0, 0, 0}, {1, 1, 1}};
  const auto sizes = DiscreteSizes({1e-3}, {1.0}, Basis::number);
  CHECK_THROWS_AS(RateInserter(box, sizes, {}), InputError);  // no rate
  CHECK_THROWS_AS(RateInserter(box, sizes, {.mass_rate = 1, .particle_rate = 1}), InputError);
  CHECK_THROWS_AS(RateInserter(box, sizes, {.mass_rate = -1}), InputError);
  CHECK_THROWS_AS(RateInserter(box, sizes, {.mass_rate = 1, .every = 0}), InputError);
  CHECK_THROWS_AS(RateInserter(box, sizes, {.mass_rate = 1, .gap = 0.5}), InputError);
  CHECK_THROWS_AS(RateInserter(BoxRegion{{0, 0, 0}, {-1, 1, 1}}, sizes, {.mass_rate = 1}), InputError);
}

}  // namespace granule_insert_rate_tests
