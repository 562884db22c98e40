// SPDX-License-Identifier: MIT
// Neighbour search: CellGrid, VerletList<CellGrid> and VerletList<BruteForce> must find exactly
// the touching pairs that BruteForce (every pair tested) finds, on random polydisperse packings
// with a 1:6 size ratio (as the reference powder, D10 = 8 um .. D90 = 45 um), at micrometre and
// metre length scales, and again after particles move (with and without a list rebuild).
// Exact set equality is the criterion: the searches use the same floating-point test
// |x_i - x_j| < r_i + r_j (+ skin), so there is no tolerance.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <utility>
#include <vector>

using namespace granule;

namespace {
using IdPair = std::pair<std::uint64_t, std::uint64_t>;

/// n spheres with radii log-uniform in [r_min, 6 r_min], uniformly placed (overlaps allowed) in
/// a cube sized for a solid fraction `phi`: many contacts of every size combination.
ParticleStore random_packing(std::size_t n, double r_min, double phi, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> radii(n);
  double volume = 0;
  for (auto& r : radii) {
    r = r_min * std::exp(std::log(6.0) * u(rng));
    volume += 4.0 / 3.0 * pi * r * r * r;
  }
  const double side = std::cbrt(volume / phi);
  ParticleStore ps;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x(side * u(rng), side * u(rng), side * u(rng));
    // ids deliberately not in index order (scrambled), so id ordering of pairs is exercised
    const ParticleId id{(i * 7919) % n};
    ps.push_back(id, x, Vec3::Zero(), Vec3::Zero(), radii[i], 1.0, 0);
  }
  return ps;
}

/// As random_packing, but without overlaps (random sequential addition, largest first).
ParticleStore separated_packing(std::size_t n, double r_min, double phi, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> radii(n);
  double volume = 0;
  for (auto& r : radii) {
    r = r_min * std::exp(std::log(6.0) * u(rng));
    volume += 4.0 / 3.0 * pi * r * r * r;
  }
  std::sort(radii.rbegin(), radii.rend());
  const double side = std::cbrt(volume / phi);
  ParticleStore ps;
  for (std::size_t i = 0; i < n; ++i) {
    for (;;) {
      const Vec3 x(side * u(rng), side * u(rng), side * u(rng));
      bool free = true;
      for (std::size_t j = 0; j < ps.size() && free; ++j)
        free = (ps.position.get(j) - x).norm() > ps.radius[j] + radii[i];
      if (!free) continue;
      ps.push_back(ParticleId{i}, x, Vec3::Zero(), Vec3::Zero(), radii[i], 1.0, 0);
      break;
    }
  }
  return ps;
}

std::set<IdPair> touching_from(const ParticleStore& ps, std::span<const PairIndex> pairs,
                               bool& well_formed) {
  std::set<IdPair> out;
  for (const PairIndex& p : pairs) {
    well_formed = well_formed && p.i != p.j && ps.id[p.i] < ps.id[p.j];
    const double d = (ps.position.get(p.i) - ps.position.get(p.j)).norm();
    if (d < ps.radius[p.i] + ps.radius[p.j]) out.insert({ps.id[p.i], ps.id[p.j]});
  }
  return out;
}

std::set<IdPair> brute_touching(const ParticleStore& ps) {
  std::set<IdPair> out;
  for (std::size_t i = 0; i < ps.size(); ++i)
    for (std::size_t j = i + 1; j < ps.size(); ++j)
      if ((ps.position.get(i) - ps.position.get(j)).norm() < ps.radius[i] + ps.radius[j])
        out.insert({std::min(ps.id[i], ps.id[j]), std::max(ps.id[i], ps.id[j])});
  return out;
}

std::set<IdPair> as_id_set(const ParticleStore& ps, const std::vector<PairIndex>& pairs) {
  std::set<IdPair> out;
  for (const PairIndex& p : pairs) out.insert({ps.id[p.i], ps.id[p.j]});
  return out;
}

void move_all(ParticleStore& ps, double max_step, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const Vec3 dir = Vec3(g(rng), g(rng), g(rng)).normalized();
    ps.position.set(i, ps.position.get(i) + max_step * dir);
  }
}
}  // namespace

TEST_CASE("CellGrid finds exactly BruteForce's pairs on 1:6 polydisperse packings") {
  for (double scale : {4e-6, 0.1}) {  // micrometre powder and metre-sized boulders
    CAPTURE(scale);
    ParticleStore ps = random_packing(1500, scale, 0.55, 42);
    const std::set<IdPair> truth = brute_touching(ps);
    REQUIRE(truth.size() > 1000);  // a dense packing: many contacts
    for (double skin : {0.0, 0.5 * scale, 3.0 * scale}) {
      CAPTURE(skin);
      std::vector<PairIndex> a, b;
      BruteForce{}.build(ps, skin, a);
      CellGrid grid;
      grid.build(ps, skin, b);
      CHECK(a.size() == b.size());               // no duplicates, nothing missing
      CHECK(as_id_set(ps, a) == as_id_set(ps, b));  // same candidates within cutoff + skin
      bool ok = true;
      CHECK(touching_from(ps, b, ok) == truth);
      CHECK(ok);
    }
  }
}

TEST_CASE("CellGrid stays exact when one particle is far away (coarsened grid)") {
  ParticleStore ps = random_packing(800, 1e-5, 0.5, 7);
  ps.position.set(3, Vec3(1.0, -2.0, 5.0));  // 1e5 particle sizes away
  CellGrid grid;
  std::vector<PairIndex> b;
  grid.build(ps, 0.0, b);
  bool ok = true;
  CHECK(touching_from(ps, b, ok) == brute_touching(ps));
  CHECK(ok);
}

TEST_CASE("CellGrid: one large sphere among many small ones switches to size-aware cells, same pairs") {
  // Uniform cells of edge 2 r_max + skin would put every small particle near the large one into
  // one of a handful of cells (a search quadratic in N); above size_aware_above (8x the
  // size-aware edge) the build is size-aware. The 1:6 packings above stay uniform (2 r_max /
  // 2 r_mean ~ 3.3), and either way the pairs are BruteForce's (exact set equality).
  ParticleStore ps = random_packing(1500, 1e-5, 0.4, 11);
  ps.radius[0] = 100 * 1e-5;  // a sphere 100x the smallest, overlapping many small ones
  const std::set<IdPair> truth = brute_touching(ps);
  REQUIRE(truth.size() > 100);
  for (double above : {8.0, 0.0}) {
    CAPTURE(above);
    CellGrid grid;
    grid.size_aware_above = above;
    std::vector<PairIndex> b;
    grid.build(ps, 2e-6, b);
    CHECK(grid.last_size_aware() == (above > 0.0));
    bool ok = true;
    CHECK(touching_from(ps, b, ok) == truth);
    CHECK(ok);
  }
  ParticleStore narrow = random_packing(1500, 1e-5, 0.4, 12);
  CellGrid grid;
  std::vector<PairIndex> b;
  grid.build(narrow, 2e-6, b);
  CHECK_FALSE(grid.last_size_aware());
}

TEST_CASE_TEMPLATE("VerletList finds BruteForce's contacts, before and after moves and rebuilds",
                   Inner, CellGrid, BruteForce) {
  for (double scale : {4e-6, 0.1}) {
    CAPTURE(scale);
    ParticleStore ps = random_packing(1200, scale, 0.5, 99);
    const double skin = 0.8 * scale;
    VerletList<Inner> vl(skin);
    CHECK(vl.update(ps));
    bool ok = true;
    CHECK(touching_from(ps, vl.pairs(), ok) == brute_touching(ps));
    // every particle moves by 0.45 skin (< skin/2): no rebuild, and still no contact missed
    // (new contacts appear, since moves are random)
    const auto before = brute_touching(ps);
    move_all(ps, 0.45 * skin, 1);
    CHECK_FALSE(vl.update(ps));
    const auto after = brute_touching(ps);
    CHECK(after != before);
    CHECK(touching_from(ps, vl.pairs(), ok) == after);
    // one more move: now displacements since the build can reach 0.9 skin > skin/2 -> rebuild
    move_all(ps, 0.45 * skin, 2);
    CHECK(vl.update(ps));
    CHECK(vl.builds() == 2);
    CHECK(touching_from(ps, vl.pairs(), ok) == brute_touching(ps));
    // a single particle moving just over skin/2 triggers a rebuild too
    ps.position.set(10, ps.position.get(10) + Vec3(0.51 * skin, 0, 0));
    CHECK(vl.update(ps));
    CHECK(touching_from(ps, vl.pairs(), ok) == brute_touching(ps));
    CHECK(ok);
  }
}

TEST_CASE("Simulation with VerletList<CellGrid> reports exactly the touching pairs while moving") {
  // A random non-overlapping packing (solid fraction 0.25) of spheres at ~1 m/s colliding
  // (Hooke + Mindlin, no gravity): the contact set changes every few steps and the list is
  // rebuilt many times. After each step the
  // contacts the simulation evaluated (for_each_pair_contact, pair_contact_count) must be the
  // touching pairs of the current positions.
  using Model = Contact<Hooke, Mindlin, NoRolling>;
  const double rmin = 10e-6;
  Simulation<Model, VelocityVerlet, VerletList<CellGrid>> sim(
      {.dt = 2e-8}, Model{}, VelocityVerlet{}, VerletList<CellGrid>(0.4 * rmin));
  const MaterialId m = sim.add_material({.young = 1e8, .poisson = 0.3, .density = 2500});
  sim.set_pair(m, m, {.restitution = 0.5, .sliding = 0.5, .rolling = 0.0});
  const ParticleStore seed = separated_packing(400, rmin, 0.25, 5);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 0.6);
  for (std::size_t i = 0; i < seed.size(); ++i)
    sim.add_particle({.position = seed.position.get(i), .velocity = Vec3(g(rng), g(rng), g(rng)),
                      .radius = seed.radius[i], .material = m});
  std::size_t mismatches = 0, changes = 0;
  std::set<IdPair> last;
  for (int k = 0; k < 400; ++k) {
    sim.step();
    const ParticleStore& ps = sim.particles();
    std::set<IdPair> seen;
    sim.for_each_pair_contact([&](Index i, Index j) {
      seen.insert({std::min(ps.id[i], ps.id[j]), std::max(ps.id[i], ps.id[j])});
    });
    const auto truth = brute_touching(ps);
    if (seen != truth || sim.pair_contact_count() != truth.size()) ++mismatches;
    if (truth != last) ++changes;
    last = truth;
  }
  MESSAGE("list builds ", sim.search().builds(), ", contact-set changes ", changes);
  CHECK(mismatches == 0);
  CHECK(sim.search().builds() > 5);
  CHECK(changes > 40);  // measured 74
}
