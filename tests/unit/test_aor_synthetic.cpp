// SPDX-License-Identifier: MIT
// Angle of repose (analysis/angle_of_repose.hpp) on synthetic heaps of known angle: the method of
// the hall-small reference case, examples/hall_flow/README.md must return the cone angle to 0.5 deg (the acceptance
// tolerance asked of the method), and min/max must bracket the sectors of an asymmetric heap.
#include <doctest/doctest.h>

#include <cmath>
#include <granule/analysis/angle_of_repose.hpp>
#include <random>
#include <vector>

using namespace granule;

namespace {
struct Heap {
  std::vector<double> x, y, z, r;
};
// A heap of spheres (radii 0.18-1.0 mm, as the LIGGGHTS reference case's classes, d50 1 mm) whose top surface is
// the cone z = H - rho tan(angle(phi)) above the plate at z = 0; spheres fill a 3 mm deep layer
// under the surface, at random, dense enough that every 1 mm x 45 deg cell holds ~30 of them.
Heap make_heap(double height, double deg_a, double deg_b, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double radii[] = {0.18e-3, 0.33e-3, 0.5e-3, 0.67e-3, 1.0e-3};
  Heap h;
  const double rfoot = height / std::tan(std::min(deg_a, deg_b) * pi / 180.0);
  for (int k = 0; k < 200000; ++k) {
    const double rho = rfoot * std::sqrt(u(rng)), phi = 2 * pi * u(rng);
    // deg_a in the quadrants x*y > 0, deg_b in the others: point-symmetric, so the median (x, y)
    // stays on the apex
    const double deg = std::sin(2 * phi) > 0 ? deg_a : deg_b;
    const double surface = height - rho * std::tan(deg * pi / 180.0);
    if (surface <= 0) continue;
    const double r = radii[k % 5];
    const double top = surface - 3e-3 * u(rng);  // z + r of this sphere
    if (top - 2 * r < 0) continue;
    h.x.push_back(rho * std::cos(phi));
    h.y.push_back(rho * std::sin(phi));
    h.z.push_back(top - r);
    h.r.push_back(r);
  }
  return h;
}
}  // namespace

TEST_CASE("angle of repose of synthetic cones is recovered to 0.5 deg") {
  // Reference: the cone angle the heap was built with. Tolerance 0.5 deg (what the method is asked to resolve). The method
  // fits bin-centre radius against the highest top in each bin; the highest top sits at the bin's
  // inner edge for a cone, which shifts the line but not its slope.
  for (double deg : {15.0, 20.0, 25.8, 32.0, 40.0}) {
    const Heap h = make_heap(12e-3, deg, deg, 17);
    const ReposeResult res = angle_of_repose(h.x, h.y, h.z, h.r, 0.0, {});
    CAPTURE(deg);
    REQUIRE(res.valid);
    CHECK(std::abs(res.mean_deg - deg) < 0.5);
    // each sector alone fits ~8 bins of a random surface: noisier than the mean (1 deg)
    CHECK(std::abs(res.min_deg - deg) < 1.0);
    CHECK(std::abs(res.max_deg - deg) < 1.0);
    CHECK(res.sector_deg.size() == 8u);
  }
}

TEST_CASE("min and max of the angle of repose show an asymmetric heap") {
  // Quadrants x*y > 0 at 24 deg, the others at 34 deg. The 8 sectors (45 deg each, from +x)
  // lie wholly in one quadrant, so each must give its quadrant's angle: min ~ 24, max ~ 34
  // (1 deg: one sector alone has ~8 bins in its fit).
  const Heap h = make_heap(10e-3, 24.0, 34.0, 5);
  ReposeOptions o;
  o.max_radius = 0.0;
  const ReposeResult res = angle_of_repose(h.x, h.y, h.z, h.r, 0.0, o);
  REQUIRE(res.valid);
  CHECK(std::abs(res.min_deg - 24.0) < 1.0);
  CHECK(std::abs(res.max_deg - 34.0) < 1.0);
  CHECK(res.mean_deg > res.min_deg);  // the mean is not exactly 29: the foot radius is shared
  CHECK(res.mean_deg < res.max_deg);  // by all sectors, so the steep sectors fit into their foot
}

TEST_CASE("angle of repose rejects too few particles") {
  std::vector<double> v(5, 0.0);
  CHECK_FALSE(angle_of_repose(v, v, v, v, 0.0).valid);
}

TEST_CASE("a low flat mound with a sparse centre still gives its angle") {
  // A 10 deg heap only 3 d50 high (as the LIGGGHTS reference case's mu 0.3 / mu_r 0.2 "flat mound"), with no
  // sphere within 1 mm of the axis: the foot search must start where all sectors are filled, and
  // the angle must come out within 1 deg (the fit window holds ~10 bins of a shallow surface).
  Heap h = make_heap(3e-3, 10.0, 10.0, 11);
  Heap cut;
  for (std::size_t i = 0; i < h.x.size(); ++i)
    if (std::hypot(h.x[i], h.y[i]) > 1.1e-3 || i % 400 == 0)
      cut.x.push_back(h.x[i]), cut.y.push_back(h.y[i]), cut.z.push_back(h.z[i]),
          cut.r.push_back(h.r[i]);
  const ReposeResult res = angle_of_repose(cut.x, cut.y, cut.z, cut.r, 0.0, {});
  REQUIRE(res.valid);
  CHECK(std::abs(res.mean_deg - 10.0) < 1.0);
}
