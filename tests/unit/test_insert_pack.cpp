// SPDX-License-Identifier: MIT
// Random sequential placement (insert/pack.hpp, insert/region.hpp, insert/mesh_region.hpp):
// every sphere wholly inside its region (box, tilted cylinder, cone frustum, closed meshes, by
// formulas written out here), no pair closer than gap (r_i + r_j) (all pairs checked), fill
// fractions reached, seeds reproduced bit for bit, largest spheres first, existing particles of a
// Simulation avoided, the failure message, linear cost, and the uniform numbers it draws.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include "test_mesh_shapes.hpp"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

// In a namespace of this file's own: test batches (GRANULE_UNITY_TESTS) compile several files as
// one, and the using-directives must not reach the others (granule::insert::detail would make
// their `detail::` ambiguous).
namespace granule_insert_pack_tests {

using namespace granule;
using namespace granule::insert;

namespace {

/// Every pair at least gap (r_i + r_j) apart (the packer's own test is exact; 1e-14 relative
/// allows for this test's different summation order). Returns the number of violations.
std::size_t ins_close_pairs(const std::vector<Sphere>& s, double gap, std::span<const Sphere> other = {}) {
  std::size_t bad = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      const double rs = gap * (s[i].radius + s[j].radius);
      bad += (s[i].centre - s[j].centre).squaredNorm() < rs * rs * (1 - 1e-14);
    }
    for (const Sphere& o : other) {
      const double rs = gap * (s[i].radius + o.radius);
      bad += (s[i].centre - o.centre).squaredNorm() < rs * rs * (1 - 1e-14);
    }
  }
  return bad;
}

double ins_volume(const std::vector<Sphere>& s) {
  double v = 0;
  for (const Sphere& x : s) v += 4.0 / 3.0 * pi * x.radius * x.radius * x.radius;
  return v;
}

/// Sizes of about 1 mm: log-normal by volume, sigma_g 1.3, cut at volume quantiles 5 % and 95 %.
Truncated<LogNormal> ins_mm_sizes() {
  return Truncated<LogNormal>::by_volume_quantiles(LogNormal::from_median(1e-3, 1.3), 0.05, 0.95);
}

/// A regular octahedron |x| + |y| + |z| <= a as 8 triangles.
std::vector<std::array<Vec3, 3>> ins_octahedron(double a) {
  std::vector<std::array<Vec3, 3>> t;
  for (int sx : {-1, 1})
    for (int sy : {-1, 1})
      for (int sz : {-1, 1}) t.push_back({Vec3(sx * a, 0, 0), Vec3(0, sy * a, 0), Vec3(0, 0, sz * a)});
  return t;
}

}  // namespace

TEST_CASE("insert: packed spheres lie inside a box, a tilted cylinder and a cone frustum, apart") {
  // Reference: containment written out per shape (a sphere in a convex solid: centre at least r
  // from every bounding surface; for the cone rho <= R0 + t tan(a) - r / cos(a)); all pairs
  // checked by brute force. The fill fraction reached is the target within half of the largest
  // sphere's volume (pack_fraction keeps a draw while the total stays half a sphere below).
  const auto sizes = ins_mm_sizes();
  const double vmax = 4.0 / 3.0 * pi * std::pow(0.5 * sizes.d_max(), 3);
  const double gap = 1.001;
  {
    const BoxRegion box{{0, 0, 0}, {0.012, 0.010, 0.014}};
    const auto res = pack_fraction(box, sizes, 0.25, {.seed = 1, .gap = gap});
    REQUIRE(res.spheres.size() > 500);
    for (const Sphere& s : res.spheres)
      for (int k = 0; k < 3; ++k) {
        REQUIRE(s.centre[k] - s.radius >= box.lo[k]);
        REQUIRE(s.centre[k] + s.radius <= box.hi[k]);
      }
    CHECK(ins_close_pairs(res.spheres, gap) == 0);
    CHECK(std::abs(res.volume_fraction - 0.25) <= 0.5 * vmax / box.volume());
    CHECK(res.volume_fraction == doctest::Approx(ins_volume(res.spheres) / box.volume()).epsilon(1e-12));
  }
  {
    const Vec3 axis = Vec3(1, 1, 1).normalized();
    const CylinderRegion cyl{.base = {0.01, -0.02, 0.003}, .axis = {2, 2, 2}, .radius = 0.006, .length = 0.015};
    const auto res = pack_fraction(cyl, sizes, 0.25, {.seed = 2});
    REQUIRE(res.spheres.size() > 500);
    for (const Sphere& s : res.spheres) {
      const Vec3 d = s.centre - cyl.base;
      const double t = d.dot(axis), rho = (d - t * axis).norm();
      REQUIRE(t >= s.radius - 1e-15);
      REQUIRE(t <= cyl.length - s.radius + 1e-15);
      REQUIRE(rho <= cyl.radius - s.radius + 1e-15);
    }
    CHECK(ins_close_pairs(res.spheres, 1.0) == 0);
    CHECK(std::abs(res.volume_fraction - 0.25) <= 0.5 * vmax / cyl.volume());
  }
  {
    const ConeFrustum wall{.apex_side = {0, 0, 0}, .axis = {0, 0, 1}, .small_radius = 0.002,
                           .large_radius = 0.009, .half_angle = pi / 6};
    const auto cone = ConeFrustumRegion::inside(wall);
    CHECK(cone.height() == doctest::Approx(0.007 / std::tan(pi / 6)).epsilon(1e-14));
    CHECK(cone.volume() == doctest::Approx(pi * cone.height() * (4 + 18 + 81) * 1e-6 / 3).epsilon(1e-14));
    const auto res = pack_fraction(cone, sizes, 0.2, {.seed = 3, .gap = gap});
    REQUIRE(res.spheres.size() > 200);
    double lowest = 1;
    for (const Sphere& s : res.spheres) {
      const double t = s.centre.z(), rho = std::hypot(s.centre.x(), s.centre.y());
      REQUIRE(t >= s.radius);
      REQUIRE(t <= cone.height() - s.radius);
      REQUIRE(rho <= 0.002 + t * std::tan(pi / 6) - s.radius / std::cos(pi / 6) + 1e-15);
      lowest = std::min(lowest, t);
    }
    CHECK(lowest < 0.002);  // the narrow end is reached too
    CHECK(ins_close_pairs(res.spheres, gap) == 0);
    CHECK(std::abs(res.volume_fraction - 0.2) <= 0.5 * vmax / cone.volume());
  }
}

TEST_CASE("insert: a mesh region agrees with an analytic octahedron and a box with a cavity") {
  // Reference: the octahedron |x|+|y|+|z| <= a: volume 4 a^3 / 3; from inside, the distance to
  // its surface is (a - |x|-|y|-|z|) / sqrt(3) (nearest face plane of a convex solid). Points
  // within 1e-9 a of the surface or of equality are skipped (ray parity and the closest-point
  // distance are exact up to round-off). The box [-1, 1]^3 with the cavity [-0.4, 0.4]^3 (two
  // nested closed surfaces): volume 8 - 0.512, a ray from the cavity crosses twice.
  const double a = 0.01;
  const MeshRegion oct{Mesh(ins_octahedron(a))};
  CHECK(oct.volume() == doctest::Approx(4 * a * a * a / 3).epsilon(1e-12));
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> u(-a, a);
  int inside = 0, tested = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 p(u(g), u(g), u(g));
    const double l1 = std::abs(p.x()) + std::abs(p.y()) + std::abs(p.z());
    if (std::abs(l1 - a) < 1e-9 * a) continue;
    REQUIRE(oct.inside(p) == (l1 < a));
    inside += l1 < a;
    const double r = 0.1 * a, dist = (a - l1) / std::sqrt(3.0);
    if (std::abs(dist - r) < 1e-9 * a) continue;
    REQUIRE(oct.contains(p, r) == (l1 < a && dist >= r));
    ++tested;
  }
  CHECK(inside > 2000);
  CHECK(tested > 19000);
  const auto sizes = DiscreteSizes({1e-3}, {1.0}, Basis::number);
  const auto res = pack_fraction(oct, sizes, 0.15, {.seed = 4});
  REQUIRE(res.spheres.size() > 100);
  for (const Sphere& s : res.spheres) {
    const double l1 = s.centre.cwiseAbs().sum();
    REQUIRE((a - l1) / std::sqrt(3.0) >= s.radius * (1 - 1e-12));
  }
  CHECK(ins_close_pairs(res.spheres, 1.0) == 0);

  auto soup = test::box({-1, -1, -1}, {1, 1, 1}, 2);
  const auto cavity = test::box({-0.4, -0.4, -0.4}, {0.4, 0.4, 0.4}, 1);
  soup.insert(soup.end(), cavity.begin(), cavity.end());
  const MeshRegion shell{Mesh(soup)};
  CHECK(shell.volume() == doctest::Approx(8 - 0.512).epsilon(1e-12));
  CHECK(!shell.inside({0.05, 0.03, 0.01}));   // in the cavity
  CHECK(shell.inside({0.71, 0.33, -0.2}));    // in the wall
  CHECK(!shell.inside({1.3, 0.1, 0.2}));      // outside
  const auto s2 = pack_fraction(shell, DiscreteSizes({0.1}, {1.0}, Basis::number), 0.2, {.seed = 9});
  REQUIRE(s2.spheres.size() > 500);
  for (const Sphere& s : s2.spheres) {
    REQUIRE((s.centre.cwiseAbs().array() + s.radius <= 1.0).all());  // in the outer box
    const Vec3 out = (s.centre.cwiseAbs().array() - 0.4).cwiseMax(0.0).matrix();
    REQUIRE(out.norm() >= s.radius * (1 - 1e-12));  // clear of the cavity
  }
  CHECK(ins_close_pairs(s2.spheres, 1.0) == 0);
  // an open surface has no inside
  CHECK_THROWS_AS(MeshRegion{Mesh(test::triangulated_square(0.01, 2))}, InputError);
}

TEST_CASE("insert: a seed gives the same spheres bit for bit, largest first; another seed others") {
  const auto sizes = DiscreteSizes({1e-3, 3e-3}, {0.9, 0.1}, Basis::number);
  const BoxRegion box{{0, 0, 0}, {0.02, 0.02, 0.02}};
  const auto a = pack_fraction(box, sizes, 0.2, {.seed = 7});
  const auto b = pack_fraction(box, sizes, 0.2, {.seed = 7});
  const auto c = pack_fraction(box, sizes, 0.2, {.seed = 8});
  REQUIRE(a.spheres.size() == b.spheres.size());
  bool same = true;
  for (std::size_t i = 0; i < a.spheres.size(); ++i)
    same = same && a.spheres[i].centre == b.spheres[i].centre && a.spheres[i].radius == b.spheres[i].radius;
  CHECK(same);
  CHECK(a.attempts == b.attempts);
  REQUIRE(!c.spheres.empty());
  CHECK(c.spheres[0].centre != a.spheres[0].centre);
  // largest first: the radii never increase along the placement order
  for (std::size_t i = 1; i < a.spheres.size(); ++i) REQUIRE(a.spheres[i].radius <= a.spheres[i - 1].radius);
  CHECK(a.spheres.front().radius == 1.5e-3);
  CHECK(a.spheres.back().radius == 0.5e-3);
}

TEST_CASE("insert: an unreachable fill fraction is an InputError naming the region, the fraction reached and the target") {
  // Random sequential addition of equal spheres jams near 0.38 (Feder 1980), less in a small box
  // whose walls exclude a shell: 0.55 cannot be reached.
  const BoxRegion box{{0, 0, 0}, {0.01, 0.01, 0.01}};
  try {
    pack_fraction(box, DiscreteSizes({1e-3}, {1.0}, Basis::number), 0.55, {.seed = 1, .max_attempts = 2000});
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.field() == "fill fraction");
    CHECK(e.value() == "0.55");
    const std::string w = e.what();
    CHECK(w.find("region box") != std::string::npos);
    CHECK(w.find("short of the target 0.55") != std::string::npos);
    const auto at = w.find("reached a fill fraction of ");
    REQUIRE(at != std::string::npos);
    const double reached = std::strtod(w.c_str() + at + 27, nullptr);
    CHECK(reached > 0.2);
    CHECK(reached < 0.45);
  }
  // a list of radii larger than the region: the target is their volume over the region's
  CHECK_THROWS_AS(pack(box, std::vector<double>(3000, 0.5e-3), {.max_attempts = 500}), InputError);
  // a sphere that cannot fit at all
  CHECK_THROWS_AS(pack(box, {0.006}, {.max_attempts = 100}), InputError);
}

TEST_CASE("insert: spheres avoid the particles of a Simulation and are added to it") {
  // Cross-check with the core: its set-up refuses any initial overlap (initial_overlap = error,
  // fraction 0), so prepare() passes only if no placed sphere overlaps another or an old one.
  Config cfg{.dt = 1e-6, .gravity = {0, 0, 0}};
  cfg.initial_overlap = OverlapCheck::error;
  cfg.initial_overlap_fraction = 0.0;
  Simulation<Contact<Hertz, Mindlin, NoRolling>, VelocityVerlet, VerletList<CellGrid>> sim(cfg);
  const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 2500});
  sim.set_pair(m, m, {.restitution = 0.5, .sliding = 0.5, .rolling = 0.0});
  const BoxRegion box{{0, 0, 0}, {0.02, 0.02, 0.02}};
  const auto big = pack_fraction(box, DiscreteSizes({3e-3}, {1.0}, Basis::number), 0.15, {.seed = 1});
  const auto ids = add_to(sim, big.spheres, m, Vec3(0, 0, -0.1));
  REQUIRE(ids.size() == big.spheres.size());
  CHECK(sim.velocity(ids[0]).z() == -0.1);
  CHECK(sim.radius(ids.back()) == 1.5e-3);
  const std::vector<Sphere> old = spheres_of(sim);
  REQUIRE(old.size() == big.spheres.size());
  const auto small = pack_fraction(box, ins_mm_sizes(), 0.15, {.seed = 2}, old);
  REQUIRE(small.spheres.size() > 500);
  CHECK(ins_close_pairs(small.spheres, 1.0, old) == 0);
  add_to(sim, small.spheres, m);
  CHECK(sim.size() == big.spheres.size() + small.spheres.size());
  CHECK_NOTHROW(sim.prepare());
  CHECK(sim.initial_overlaps() == 0);
  // the same packing without `avoid` does overlap the old particles (the check can fail)
  const auto blind = pack_fraction(box, ins_mm_sizes(), 0.15, {.seed = 2});
  CHECK(ins_close_pairs(blind.spheres, 1.0, old) > 0);
}

TEST_CASE("insert: placing 1e5 spheres is linear in N (cell grid, not all pairs)") {
  // At a fixed fill fraction (0.2) the attempts and distance tests per sphere do not depend on
  // N (each test visits 27 cells); all-pairs tests would grow 10x from 1e4 to 1e5 spheres.
  // Tolerance 25 % for the wall shell's share (smaller in the larger box) and chance.
  const auto sizes = DiscreteSizes({1e-3}, {1.0}, Basis::number);
  double per_test[2], per_attempt[2];
  for (int k = 0; k < 2; ++k) {
    const std::size_t n = k == 0 ? 10000 : 100000;
    const double side = std::cbrt(static_cast<double>(n) * pi / 6 * 1e-9 / 0.2);
    const BoxRegion box{{0, 0, 0}, {side, side, side}};
    const auto res = pack_count(box, sizes, n, {.seed = 3});
    REQUIRE(res.spheres.size() == n);
    CHECK(res.volume_fraction == doctest::Approx(0.2).epsilon(1e-9));
    per_test[k] = static_cast<double>(res.pair_tests) / n;
    per_attempt[k] = static_cast<double>(res.attempts) / n;
  }
  CHECK(per_test[1] < 1.25 * per_test[0]);
  CHECK(per_attempt[1] < 1.25 * per_attempt[0]);
  CHECK(per_test[1] < 1000);  // all pairs would be N / 2 = 50 000 per sphere
}

TEST_CASE("insert: regions and packing options are checked (InputError)") {
  CHECK_THROWS_AS(pack(BoxRegion{{0, 0, 0}, {0, 1, 1}}, {0.1}), InputError);
  CHECK_THROWS_AS(pack(CylinderRegion{.radius = 0.0, .length = 1.0}, {0.1}), InputError);
  CHECK_THROWS_AS(pack(CylinderRegion{.axis = {0, 0, 0}, .radius = 1.0, .length = 1.0}, {0.1}), InputError);
  CHECK_THROWS_AS(pack(ConeFrustumRegion{.small_radius = 0.1, .large_radius = 1.0, .half_angle = 0.0}, {0.1}), InputError);
  CHECK_THROWS_AS(pack(ConeFrustumRegion{.small_radius = 1.0, .large_radius = 0.5, .half_angle = 0.3}, {0.1}), InputError);
  const BoxRegion box{{0, 0, 0}, {1, 1, 1}};
  CHECK_THROWS_AS(pack(box, {0.1}, {.gap = 0.9}), InputError);
  CHECK_THROWS_AS(pack(box, {-0.1}), InputError);
  CHECK_THROWS_AS(pack(box, {std::nan("")}), InputError);
  CHECK_THROWS_AS(pack_fraction(box, DiscreteSizes({0.1}, {1.0}, Basis::number), 1.5), InputError);
  CHECK(pack(box, {}).spheres.empty());
}

TEST_CASE("insert: uniform01 is libstdc++'s uniform_real_distribution on mt19937_64, the engine the standard's") {
  // Reference: [rand.predef]: the 10000th output of a default-constructed mt19937_64 is
  // 9981545732273789042. libstdc++ (bits/random.tcc): generate_canonical<double, 53> takes one
  // draw x and returns x / 2^64 (1 replaced by the largest double below it).
  Engine e;
  e.discard(9999);
  CHECK(e() == 9981545732273789042ull);
  struct Max {  // an engine stuck at its maximum: x / 2^64 rounds to 1
    using result_type = std::uint64_t;
    static constexpr result_type min() { return 0; }
    static constexpr result_type max() { return std::numeric_limits<std::uint64_t>::max(); }
    result_type operator()() { return max(); }
  } mx;
  CHECK(uniform01(mx) == std::nextafter(1.0, 0.0));
#if defined(__GLIBCXX__)
  Engine g1(42), g2(42);
  std::uniform_real_distribution<double> u01(0.0, 1.0), uab(-0.3, 2.5);
  bool same = true;
  for (int i = 0; i < 100000; ++i) {
    same = same && uniform01(g1) == u01(g2);
    same = same && uniform(g1, -0.3, 2.5) == uab(g2);
  }
  CHECK(same);
#endif
}

}  // namespace granule_insert_pack_tests
