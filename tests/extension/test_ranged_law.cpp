// SPDX-License-Identifier: MIT
// A user law that acts before touch (examples/custom_laws.hpp: CohesiveHooke, a constant JKR
// pull-off force F_c = 3/2 pi w R* from a separation s_c on), with its constants given per
// material pair through set_pair's named pair properties. Checked: the force across a gap, for
// pairs and walls (plane, cylinder), with the scalar and the batched kernel, with and without
// near lists; that nothing acts beyond the range; that a Verlet list does not miss a pair
// closing in on the range (its rebuild distance is (skin - reach)/2); the errors for a skin
// below the range, a search without a reach, bad or missing named properties; and that the
// named properties are checkpointed and checked on restore.
#include "../../examples/custom_laws.hpp"

#include <granule/io/checkpoint.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <vector>

using namespace granule;
using user::CohesiveModel;

namespace {
constexpr double r_p = 1e-3, w = 5.0, gap_c = 2e-5;  // [m], [J/m^2], s_c [m]

PairProperties cohesive_pair() {
  return PairProperties{.restitution = 0.3, .sliding = 0.3, .rolling = 0.01}
      .set("surface_energy", w)
      .set("cohesion_gap", gap_c);
}

template <class Search>
struct Setup {
  Simulation<CohesiveModel, VelocityVerlet, Search> sim;
  MaterialId glass;
  explicit Setup(KernelPolicy kernel, Search search = {})
      : sim({.dt = 1e-7, .timestep_warning = false, .kernel = kernel}, CohesiveModel{}, VelocityVerlet{},
            std::move(search)) {
    glass = sim.add_material({.young = 63e9, .poisson = 0.2, .density = 2500});
    sim.set_pair(glass, glass, cohesive_pair());
  }
  ParticleId add(const Vec3& x, const Vec3& v = Vec3::Zero()) {
    return sim.add_particle({.position = x, .velocity = v, .radius = r_p, .material = glass});
  }
};

/// A search that knows nothing of ranges (no `reach`): all pairs, within touch only.
struct TouchingPairs {
  std::vector<PairIndex> list;
  bool update(const ParticleStore& ps) {
    list.clear();
    for (Index i = 0; i < ps.size(); ++i)
      for (Index j = i + 1; j < ps.size(); ++j) {
        const bool order = ps.id[i] < ps.id[j];
        list.push_back(order ? PairIndex{i, j} : PairIndex{j, i});
      }
    return true;
  }
  std::span<const PairIndex> pairs() const { return list; }
  void invalidate() {}
};
}  // namespace

TEST_CASE("a ranged user law: pull-off force across a gap between two spheres, batched and scalar") {
  static_assert(RangedContactModel<CohesiveModel> && BatchedContactModel<CohesiveModel>);
  // equal spheres: R* = r/2, so F_c = 3/2 pi w r/2 (Johnson, Kendall, Roberts 1971). Apart, the
  // law's force is exactly -F_c (no spring, no damping), so the kernels must give it to round-off
  // of the product 3/2 pi w R* (1e-12 relative).
  const double f_c = 1.5 * pi * w * 0.5 * r_p;
  for (const KernelPolicy kernel : {KernelPolicy::scalar, KernelPolicy::simd}) {
    for (const double gap : {0.5 * gap_c, 1.5 * gap_c}) {
      CAPTURE(static_cast<int>(kernel));
      CAPTURE(gap);
      Setup<VerletList<CellGrid>> s(kernel);
      const ParticleId a = s.add({0, 0, 0}), b = s.add({2 * r_p + gap, 0, 0});
      s.sim.step();
      CHECK(s.sim.kernel_in_use() == kernel);
      if (gap < gap_c) {
        CHECK(s.sim.pair_contact_count() == 1);
        CHECK(s.sim.force(a).x() == doctest::Approx(f_c).epsilon(1e-12));  // drawn toward b (+x)
        CHECK(s.sim.force(b).x() == doctest::Approx(-f_c).epsilon(1e-12));
        CHECK(std::abs(s.sim.force(a).y()) + std::abs(s.sim.force(a).z()) < 1e-12 * f_c);
      } else {
        CHECK(s.sim.pair_contact_count() == 0);
        CHECK(s.sim.force(a).norm() == 0.0);
        CHECK(s.sim.force(b).norm() == 0.0);
      }
    }
  }
}

TEST_CASE("a ranged user law against walls: plane and cylinder, with and without near lists") {
  // sphere-wall: R* = r, F_c = 3/2 pi w r, toward the wall
  const double f_c = 1.5 * pi * w * r_p;
  const auto run = [&](auto search, KernelPolicy kernel, double gap) {
    Setup<decltype(search)> s(kernel, search);
    s.sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, s.glass);
    s.sim.add_wall(Cylinder{.base = {0, 0, -1}, .axis = {0, 0, 1}, .radius = 0.02, .length = 2}, s.glass);
    const ParticleId floor = s.add({0, 0, r_p + gap});                 // above the plane
    const ParticleId side = s.add({0.02 - r_p - gap, 0, 0.01});        // inside the cylinder
    s.sim.run(3);
    return std::pair{s.sim.force(floor), s.sim.force(side)};
  };
  for (const KernelPolicy kernel : {KernelPolicy::scalar, KernelPolicy::simd}) {
    CAPTURE(static_cast<int>(kernel));
    for (const double gap : {0.5 * gap_c, 1.5 * gap_c}) {
      CAPTURE(gap);
      const double expect = gap < gap_c ? f_c : 0.0;
      // near lists (a Verlet list: the walls' particle lists) and none (brute force: pre-tests)
      const auto [f1, s1] = run(VerletList<CellGrid>{}, kernel, gap);
      const auto [f2, s2] = run(BruteForce{}, kernel, gap);
      for (const auto& [floor, side] : {std::pair{f1, s1}, std::pair{f2, s2}}) {
        CHECK(-floor.z() == doctest::Approx(expect).epsilon(1e-12));
        CHECK(side.x() == doctest::Approx(expect).epsilon(1e-12));
      }
    }
  }
}

TEST_CASE("a Verlet list rebuilds in time for a ranged law: (skin - reach)/2, not skin/2") {
  // Two spheres close in at 0.05 m/s each from a gap of 30 um, outside the list's skin of
  // 24 um at its build. The force must start at the first step whose gap is below s_c = 20 um,
  // as with a search that rebuilds every step. With a rebuild only after skin/2 = 12 um of travel
  // each, the pair would enter the list at a gap of 6 um: 3 us of steps late (30 steps).
  const auto onset = [](auto search) {
    Setup<decltype(search)> s(KernelPolicy::simd, search);
    s.add({0, 0, 0}, {0.05, 0, 0});
    s.add({2 * r_p + 3e-5, 0, 0}, {-0.05, 0, 0});
    for (int k = 0; k < 2000; ++k) {
      s.sim.step();
      if (s.sim.pair_contact_count() > 0) return k;
    }
    return -1;
  };
  const int reference = onset(BruteForce{});
  REQUIRE(reference > 0);
  // the gap at the reference's onset step is just below s_c: 30 um - 2 * 0.05 m/s * t
  CHECK(reference == doctest::Approx((3e-5 - gap_c) / (2 * 0.05) / 1e-7).epsilon(0.01));
  CHECK(onset(VerletList<CellGrid>{2.4e-5}) == reference);
  CHECK(onset(VerletList<BruteForce>{2.4e-5}) == reference);
}

TEST_CASE("a ranged law's errors: skin below the range, a search without reach, bad named properties") {
  {
    Setup<VerletList<CellGrid>> s(KernelPolicy::simd, VerletList<CellGrid>{1e-5});  // skin < s_c
    s.add({0, 0, 0});
    s.add({3 * r_p, 0, 0});
    CHECK_THROWS_WITH_AS(s.sim.step(), doctest::Contains("skin"), ConfigError);
  }
  {
    Setup<TouchingPairs> s(KernelPolicy::simd);
    s.add({0, 0, 0});
    s.add({3 * r_p, 0, 0});
    CHECK_THROWS_WITH_AS(s.sim.step(), doctest::Contains("ReachAwareSearch"), ConfigError);
  }
  PairProperties p;
  CHECK_THROWS_AS(p.set("", 1.0), InputError);
  CHECK_THROWS_AS(p.set("a_key_of_twenty_four_chr", 1.0), InputError);  // 24 characters
  CHECK_NOTHROW(p.set("a_key_of_twenty_four_ch", 1.0));                 // 23: fits
  CHECK_THROWS_AS(p.set("nan", std::nan("")), InputError);
  for (int k = 1; k < 8; ++k) {
    const char key[3] = {'k', static_cast<char>('0' + k), '\0'};  // (not "k" + to_string: a g++ 12
    p.set(key, k);                                                // -Wrestrict false positive)
  }
  CHECK(p.get("k7") == 7.0);
  p.set("k7", 70.0);  // replaces, does not take a slot
  CHECK(p.get("k7") == 70.0);
  CHECK_THROWS_WITH_AS(p.set("ninth", 9.0), doctest::Contains("at most 8"), InputError);
  CHECK_THROWS_WITH_AS((void)p.get("missing"), doctest::Contains("missing"), InputError);
  CHECK(p.get_or("missing", 3.0) == 3.0);
  // negative values are the law's to refuse (make_params), at the first step
  Setup<BruteForce> s(KernelPolicy::simd);
  s.sim.set_pair(s.glass, s.glass, PairProperties{.restitution = 0.3}.set("cohesion_gap", -1e-6));
  s.add({0, 0, 0});
  CHECK_THROWS_AS(s.sim.step(), InputError);
}

TEST_CASE("named pair properties are checkpointed and checked on restore") {
  Setup<VerletList<CellGrid>> a(KernelPolicy::simd);
  a.add({0, 0, 0});
  a.add({2 * r_p + 0.5 * gap_c, 0, 0});
  a.sim.run(5);
  const std::vector<std::byte> image = checkpoint_bytes(a.sim);
  {  // the same properties: restored, and the run goes on as the uninterrupted one
    Setup<VerletList<CellGrid>> b(KernelPolicy::simd);
    b.add({0, 0, 0});
    restore_checkpoint_bytes(b.sim, image);
    a.sim.run(5);
    b.sim.run(5);
    CHECK(b.sim.position(ParticleId{1}) == a.sim.position(ParticleId{1}));
  }
  {  // another surface energy: refused
    Setup<VerletList<CellGrid>> c(KernelPolicy::simd);
    c.sim.set_pair(c.glass, c.glass, cohesive_pair().set("surface_energy", 2 * w));
    CHECK_THROWS_WITH_AS(restore_checkpoint_bytes(c.sim, image), doctest::Contains("contact properties"),
                         CheckpointError);
  }
}
