// SPDX-License-Identifier: MIT
// Fast paths against the scalar reference: the batched (xsimd) pair kernel, the vectorised
// narrow phase and the Morton reordering must give the same contacts and the same forces and
// torques as the scalar kernel one contact at a time (Model::evaluate, the LIGGGHTS 3.8
// formulas), on a dense polydisperse cloud (reference powder PSD, 1:5.6 size ratio) with walls.
// Tolerances: both paths run the same double-precision formulas; they may differ only by the
// order of floating-point operations (FMA contraction, summation order after a reorder), i.e. by
// a few ulps per contact: relative 1e-16 per operation, ~100 operations per contact, sums over at
// most ~20 contacts per particle give ~1e-13 of the largest force. 1e-11 leaves margin while a
// formula error (any changed term) would show at 1e-6 or more. After 40 steps the round-off has
// been fed back through the motion; 1e-8 still separates it from any physics difference.
#include "test_fast_paths_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string_view>

using namespace granule;
using namespace granule::test;

TEST_CASE("batched pair kernel = scalar reference: same contacts, forces to round-off") {
  for (int materials : {1, 3}) {
    CAPTURE(materials);
    const CloudOptions o{.n = 3000, .solid_fraction = 0.45, .seed = 11, .materials = materials};
    FastSim scalar(fast_config(1, KernelPolicy::scalar, 0), settle_box_model(), {},
                   VerletList<CellGrid>(0.2e-3));
    FastSim batched(fast_config(1, KernelPolicy::simd, 0), settle_box_model(), {},
                    VerletList<CellGrid>(0.2e-3));
    fill_cloud(scalar, o);
    fill_cloud(batched, o);
    scalar.step();
    batched.step();
    REQUIRE(scalar.pair_contact_count() > o.n);  // a dense cloud: most particles touch
    CHECK(scalar.pair_contact_count() == batched.pair_contact_count());
    CHECK(contact_set(scalar) == contact_set(batched));
    Difference d = difference(scalar, batched);
    CHECK(d.force < 1e-11);
    CHECK(d.torque < 1e-11);
    scalar.run(39);
    batched.run(39);
    CHECK(contact_set(scalar) == contact_set(batched));
    d = difference(scalar, batched);
    CHECK(d.force < 1e-8);
    CHECK(d.torque < 1e-8);
    MESSAGE("simd width " << simd::width << ", materials " << materials << ": contacts "
                          << batched.pair_contact_count() << ", max rel. force difference " << d.force);
  }
}

TEST_CASE("Morton reordering keeps contacts, histories and forces (round-off only)") {
  const CloudOptions o{.n = 3000, .solid_fraction = 0.45, .seed = 5};
  FastSim plain(fast_config(1, KernelPolicy::simd, 0), settle_box_model(), {},
                VerletList<CellGrid>(0.05e-3));
  // reorder at set-up and at every second list build (a small skin: several builds in 40 steps)
  FastSim reordered(fast_config(1, KernelPolicy::simd, 2), settle_box_model(), {},
                    VerletList<CellGrid>(0.05e-3));
  fill_cloud(plain, o);
  fill_cloud(reordered, o);
  reordered.step();
  plain.step();
  // the store really was permuted (index order differs from insertion order)
  std::size_t moved = 0;
  for (std::size_t i = 0; i < reordered.size(); ++i) moved += reordered.particles().id[i] != i;
  CHECK(moved > o.n / 2);
  CHECK(contact_set(plain) == contact_set(reordered));
  CHECK(difference(plain, reordered).force < 1e-11);
  plain.run(39);
  reordered.run(39);
  CHECK(reordered.search().builds() >= 4);  // reorders happened mid-run, with histories alive
  CHECK(contact_set(plain) == contact_set(reordered));
  CHECK(plain.pair_histories().active_entries().size() ==
        reordered.pair_histories().active_entries().size());
  const Difference d = difference(plain, reordered);
  CHECK(d.force < 1e-8);
  CHECK(d.torque < 1e-8);
  CHECK(plain.wall_contact_count() == reordered.wall_contact_count());
}

TEST_CASE("batched kernel falls back to the scalar kernel for a law without batch form") {
  // Hooke is opted out of the batched path (simd::batch_disabled): same results either policy.
  using M = Contact<Hooke, Mindlin, Cdt>;
  static_assert(!simd::SimdContactModel<M>);
  static_assert(simd::SimdContactModel<FastModel>);
  static_assert(simd::SimdContactModel<Contact<Hertz, NoFriction, NoRolling>>);
  auto run = [](KernelPolicy k) {
    Simulation<M, VelocityVerlet, VerletList<CellGrid>> sim(fast_config(1, k, 0));
    const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 2500});
    sim.set_pair(m, m, {.restitution = 0.5, .sliding = 0.3, .rolling = 0.1});
    const ParticleId a = sim.add_particle({.position = {0, 0, 0}, .radius = 1e-3, .material = m});
    sim.add_particle({.position = {1.9e-3, 0, 0}, .velocity = {-0.1, 0.05, 0}, .radius = 1e-3, .material = m});
    sim.run(10);
    return sim.force(a);
  };
  CHECK((run(KernelPolicy::scalar) - run(KernelPolicy::simd)).norm() == 0.0);
}

TEST_CASE("size-aware CellGrid finds exactly BruteForce's pairs (1:5.6 PSD, with skin)") {
  // Exact set equality: both apply the same test |x_i - x_j| < r_i + r_j + skin.
  FastSim sim(fast_config(1, KernelPolicy::simd, 0));
  fill_cloud(sim, {.n = 2500, .solid_fraction = 0.3, .seed = 21});
  const ParticleStore& ps = sim.particles();
  for (double skin : {0.0, 0.2e-3, 1e-3}) {
    CAPTURE(skin);
    std::vector<PairIndex> a, b;
    CellGrid g;
    g.size_aware = true;
    g.build(ps, skin, a);
    BruteForce().build(ps, skin, b);
    auto key = [&](const std::vector<PairIndex>& v) {
      std::set<std::pair<std::uint64_t, std::uint64_t>> s;
      for (const PairIndex& p : v) {
        CHECK(ps.id[p.i] < ps.id[p.j]);  // the half-list order of the NeighbourSearch contract
        s.insert({ps.id[p.i], ps.id[p.j]});
      }
      CHECK(s.size() == v.size());  // no duplicates
      return s;
    };
    CHECK(key(a) == key(b));
    CHECK(a.size() > 1000);
  }
}

TEST_CASE("plane pre-test keeps every sphere-plane contact") {
  // The vectorised pre-test only skips particles; each contact is still decided by
  // Plane::for_each_contact. Count them directly (exact integer equality) for the same state.
  FastSim sim(fast_config(1, KernelPolicy::simd, 0));
  const double side = fill_cloud(sim, {.n = 3000, .solid_fraction = 0.45, .seed = 17, .lid = true});
  sim.run(200);  // the overlapping cloud expands against the six walls
  const ParticleStore& ps = sim.particles();
  const Plane planes[6] = {{{0, 0, 0}, {1, 0, 0}}, {{side, 0, 0}, {-1, 0, 0}}, {{0, 0, 0}, {0, 1, 0}},
                           {{0, side, 0}, {0, -1, 0}}, {{0, 0, 0}, {0, 0, 1}}, {{0, 0, side}, {0, 0, -1}}};
  std::size_t expected = 0;
  for (const Plane& p : planes)
    for (std::size_t i = 0; i < ps.size(); ++i)
      p.for_each_contact(ps.position.get(i), ps.radius[i], [&](const WallContact&) { ++expected; });
  // the last force pass saw the positions before the last drift: take one more step with a
  // negligible dt (x += 1e-30 v leaves these positions unchanged) and compare its count
  sim.set_dt(1e-30);
  sim.step();
  CHECK(expected > 100);
  CHECK(sim.wall_contact_count() == expected);
}

TEST_CASE("batched wall kernel = scalar reference on planes, a cylinder and a cone, mixed materials") {
  // Every wall contact goes through simd::wall_geometry + the batched laws (padded last batch,
  // mixed-material batches one at a time) or through Model::evaluate; same contacts, same wall
  // histories, forces and torques to round-off (tolerances as above). The cloud expands against
  // six planes, a cylinder shell and a cone frustum standing in the box, so contacts slide and
  // carry tangential history across steps.
  auto make = [](KernelPolicy k) {
    FastSim sim(fast_config(1, k, 0), settle_box_model(), {}, VerletList<CellGrid>(0.2e-3));
    const double side = fill_cloud(sim, {.n = 3000, .solid_fraction = 0.45, .seed = 23, .materials = 3, .lid = true});
    const MaterialId m0{0};
    sim.add_wall(Cylinder{{0.5 * side, 0.5 * side, 0}, {0, 0, 1}, 0.3 * side, side}, m0);
    sim.add_wall(ConeFrustum{{0.5 * side, 0.5 * side, 0.2 * side}, {0, 0, 1}, 0.1 * side, 0.45 * side, pi / 6}, m0);
    return sim;
  };
  FastSim scalar = make(KernelPolicy::scalar), batched = make(KernelPolicy::simd);
  for (int s = 0; s < 40; ++s) {
    scalar.step();
    batched.step();
    if (s == 0) {
      CHECK(difference(scalar, batched).force < 1e-11);
      CHECK(difference(scalar, batched).torque < 1e-11);
    }
  }
  REQUIRE(scalar.wall_contact_count() > 200);
  CHECK(scalar.wall_contact_count() == batched.wall_contact_count());
  const auto& ha = scalar.wall_histories().entries();
  const auto& hb = batched.wall_histories().entries();
  REQUIRE(ha.size() == hb.size());
  double worst = 0, largest = 0;
  for (std::size_t q = 0; q < ha.size(); ++q) {
    CHECK(ha[q].slot == hb[q].slot);
    CHECK(ha[q].particle == hb[q].particle);
    const Vec3 a = ha[q].history.t.displacement, b = hb[q].history.t.displacement;
    worst = std::max(worst, (a - b).norm());
    largest = std::max(largest, a.norm());
  }
  REQUIRE(largest > 0);
  CHECK(worst < 1e-8 * largest);
  const Difference d = difference(scalar, batched);
  CHECK(d.force < 1e-8);
  CHECK(d.torque < 1e-8);
  MESSAGE("wall contacts " << batched.wall_contact_count() << ", max rel. history difference "
                           << worst / largest << ", force " << d.force);
}

TEST_CASE("accumulate_batch adds a batch's results exactly as one contact at a time") {
  // The AVX-512 path transposes the lanes' results and adds one record per lane; the sums must
  // equal the scalar a += F, b -= F, a += T_i, b += T_j bit for bit, also when a particle
  // appears in several lanes of one batch (here: particles 0..5 for 8 lanes, both sides).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  constexpr std::size_t W = simd::width, n = 6;
  aligned_vector<double> fast(n * simd::acc_stride), ref(n * simd::acc_stride);
  for (std::size_t q = 0; q < fast.size(); ++q) fast[q] = ref[q] = u(rng);
  for (int round = 0; round < 50; ++round) {
    simd::BatchResult out;
    Index ii[W], jj[W];
    for (std::size_t l = 0; l < W; ++l) {
      ii[l] = static_cast<Index>(rng() % n);
      jj[l] = static_cast<Index>((ii[l] + 1 + rng() % (n - 1)) % n);
      for (int c = 0; c < 3; ++c) {
        out.force[c][l] = u(rng) * 1e3;
        out.torque_i[c][l] = u(rng) * 1e-3;
        out.torque_j[c][l] = u(rng) * 1e-3;
      }
    }
    const std::size_t count = round % 5 == 4 ? W / 2 : W;  // a partial batch too
    simd::accumulate_batch(fast.data(), ii, jj, out, count);
    for (std::size_t l = 0; l < count; ++l)
      for (int c = 0; c < 3; ++c) {
        ref[simd::acc_stride * ii[l] + c] += out.force[c][l];
        ref[simd::acc_stride * jj[l] + c] -= out.force[c][l];
        ref[simd::acc_stride * ii[l] + 3 + c] += out.torque_i[c][l];
        ref[simd::acc_stride * jj[l] + 3 + c] += out.torque_j[c][l];
      }
  }
  for (std::size_t p = 0; p < n; ++p)
    for (std::size_t c = 0; c < 6; ++c) {
      CAPTURE(p);
      CAPTURE(c);
      CHECK(fast[simd::acc_stride * p + c] == ref[simd::acc_stride * p + c]);  // exact
    }
}

namespace {
/// VelocityVerlet without its fused pass (before_force_packed): Simulation then packs the pair
/// kernels' records in a pass of its own.
struct PlainVerlet {
  static constexpr std::string_view name = "plain_velocity_verlet";
  static constexpr bool parallel_loops = true;
  void before_force(ParticleStore& ps, double dt) const { VelocityVerlet{}.before_force(ps, dt); }
  void after_force(ParticleStore& ps, double dt) const { VelocityVerlet{}.after_force(ps, dt); }
};
}  // namespace

TEST_CASE("fused drift and packing: before_force_packed = before_force then pack_kinematics, byte for byte") {
  // 1000 + 3 particles: whole blocks of the fused loop and a ragged end
  ParticleStore a;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::uint64_t p = 0; p < 1003; ++p)
    a.push_back(ParticleId{p}, Vec3(u(rng), u(rng), u(rng)), Vec3(u(rng), u(rng), u(rng)),
                Vec3(u(rng), u(rng), u(rng)), 0.1 + 0.05 * u(rng), 1.0 + 0.5 * u(rng), 0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    a.force.set(i, Vec3(u(rng), u(rng), u(rng)));
    a.torque.set(i, Vec3(u(rng), u(rng), u(rng)));
  }
  ParticleStore b = a;
  std::vector<double> ka(a.size() * simd::kin_stride, -1.0), kb(ka);
  const double dt = 1e-3;
  VelocityVerlet{}.before_force(a, dt);
  simd::pack_kinematics(a, ka.data());
  VelocityVerlet{}.before_force_packed(b, dt, kb.data());
  CHECK(ka == kb);
  for (const auto f : {&ParticleStore::position, &ParticleStore::velocity, &ParticleStore::angular_velocity})
    for (int k = 0; k < 3; ++k)
      CHECK(std::equal((a.*f).col(k), (a.*f).col(k) + a.size(), (b.*f).col(k)));
  // the record layout: x y z r | v m | w 0
  const std::size_t i = 1002;
  const double* q = kb.data() + simd::kin_stride * i;
  CHECK(q[0] == b.position.col(0)[i]);
  CHECK(q[3] == b.radius[i]);
  CHECK(q[6] == b.velocity.col(2)[i]);
  CHECK(q[7] == b.mass[i]);
  CHECK(q[10] == b.angular_velocity.col(2)[i]);
  CHECK(q[11] == 0.0);
}

TEST_CASE("fused step: byte-identical to an integrator without the fused pass, with reorders, 1 and 2 threads") {
  // Reorders at every second list build (a small skin: several builds in 60 steps) permute the
  // store after the fused pass has packed the records: the records must then be packed again.
  // The per-thread accumulation buffers are zeroed by the force sums instead of a pass of their
  // own; any record left over would add a previous step's force.
  using PlainSim = Simulation<FastModel, PlainVerlet, VerletList<CellGrid>>;
  const CloudOptions o{.n = 3000, .solid_fraction = 0.45, .seed = 3};
  for (const int threads : {1, 2}) {
    CAPTURE(threads);
    FastSim fused(fast_config(threads, KernelPolicy::simd, 2), settle_box_model(), {},
                  VerletList<CellGrid>(0.05e-3));
    PlainSim plain(fast_config(threads, KernelPolicy::simd, 2), settle_box_model(), {},
                   VerletList<CellGrid>(0.05e-3));
    fill_cloud(fused, o);
    fill_cloud(plain, o);
    fused.run(60);
    plain.run(60);
    CHECK(fused.search().builds() >= 4);
    CHECK(fused.pair_contact_count() == plain.pair_contact_count());
    CHECK(state_bytes(fused) == state_bytes(plain));
  }
}

TEST_CASE("max_squared_displacement: the largest over the store, any index, NaN skipped") {
  ParticleStore ps;
  for (std::uint64_t p = 0; p < 37; ++p)  // not a multiple of any SIMD width
    ps.push_back(ParticleId{p}, Vec3(0.1 * static_cast<double>(p), 0, 0), Vec3::Zero(), Vec3::Zero(), 0.01, 1.0, 0);
  std::vector<double> x0;
  save_positions(ps, x0);
  CHECK(max_squared_displacement(ps, x0) == 0.0);
  for (const std::size_t i : {std::size_t{0}, std::size_t{5}, std::size_t{31}, std::size_t{36}}) {
    CAPTURE(i);
    save_positions(ps, x0);
    ps.position.set(3, ps.position.get(3) + Vec3(0, 1e-4, 0));  // a smaller move elsewhere
    ps.position.set(i, ps.position.get(i) + Vec3(3e-4, 0, -4e-4));
    CHECK(max_squared_displacement(ps, x0) == doctest::Approx(25e-8).epsilon(1e-12));
  }
  save_positions(ps, x0);
  ps.position.set(7, Vec3(std::nan(""), 0, 0));
  ps.position.set(20, ps.position.get(20) + Vec3(0, 0, 2e-3));
  CHECK(max_squared_displacement(ps, x0) == doctest::Approx(4e-6).epsilon(1e-12));
}

TEST_CASE("threads: CellGrid search and displacement check on 2 and 3 threads = one thread's, exactly") {
  // The threaded search joins the threads' parts in order: the same list, element by element
  // (the pair order decides the order of the force sums, so a mere set equality is not enough).
  FastSim sim(fast_config(1, KernelPolicy::simd, 0));
  fill_cloud(sim, {.n = 20000, .solid_fraction = 0.3, .seed = 4});
  const ParticleStore& ps = sim.particles();
  for (const bool size_aware : {false, true}) {
    CAPTURE(size_aware);
    std::vector<PairIndex> one;
    CellGrid g1;
    g1.size_aware = size_aware;
    g1.build(ps, 0.2e-3, one);
    CHECK(one.size() > 10000);
    for (const int threads : {2, 3}) {
      CAPTURE(threads);
      CellGrid g;
      g.size_aware = size_aware;
      g.threads = threads;
      std::vector<PairIndex> many;
      g.build(ps, 0.2e-3, many);
      REQUIRE(many.size() == one.size());
      CHECK(std::equal(many.begin(), many.end(), one.begin(),
                       [](const PairIndex& a, const PairIndex& b) { return a.i == b.i && a.j == b.j; }));
    }
  }
  // the threaded maximum (20000 particles: above the size where threads are used)
  std::vector<double> x0;
  save_positions(ps, x0);
  ParticleStore moved = ps;
  moved.position.set(19999, moved.position.get(19999) + Vec3(0, 3e-4, 0));
  moved.position.set(12345, moved.position.get(12345) + Vec3(1e-4, 0, 0));
  for (const int threads : {1, 2, 3})
    CHECK(max_squared_displacement(moved, x0, threads) == doctest::Approx(9e-8).epsilon(1e-9));
}

TEST_CASE("revolved-wall pre-test keeps every contact of a disk, a cylinder and a cone") {
  // As for planes: the vectorised pre-test (Simulation::revolved_pretest) may only skip
  // particles; each contact is decided by the wall's own for_each_contact. Particles are strewn
  // over and around the three surfaces (touching, grazing, clear), and the Simulation's wall
  // contact count must equal the direct count exactly.
  const Disk disk{{0, 0, 0}, {0, 0, 1}, 4e-3};
  const Cylinder cyl{{0, 0, 0.02}, {0, 0, 1}, 6e-3, 8e-3};
  const ConeFrustum cone{{0, 0, 0.01}, {0, 0, 1}, 2e-3, 6e-3, pi / 6};
  for (const int threads : {1, 2}) {
    CAPTURE(threads);
    FastSim sim(fast_config(threads, KernelPolicy::simd, 0));
    const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.267, .density = 7980});
    sim.set_pair(m, m, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.5});
    sim.add_wall(disk, m);
    sim.add_wall(cyl, m);
    sim.add_wall(cone, m);
    std::mt19937_64 rng(13);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int p = 0; p < 6000; ++p) {  // sparse: no pair contacts needed
      const double phi = 2 * pi * u(rng), rho = 8e-3 * u(rng), h = -1e-3 + 3e-2 * u(rng);
      sim.add_particle({.position = {rho * std::cos(phi), rho * std::sin(phi), h},
                        .radius = 2e-4 + 3e-4 * u(rng),
                        .material = m});
    }
    sim.step();
    // the count of the step's force pass: positions before its drift (v = 0, g dt^2 ~ 1e-10 m:
    // compare after a second step with dt = 1e-30, which leaves the positions unchanged)
    sim.set_dt(1e-30);
    sim.step();
    const ParticleStore& ps = sim.particles();
    std::size_t expected = 0;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const auto count = [&](const WallContact&) { ++expected; };
      disk.for_each_contact(ps.position.get(i), ps.radius[i], count);
      cyl.for_each_contact(ps.position.get(i), ps.radius[i], count);
      ConeFrustum c = cone;
      c.prepare();
      c.for_each_contact(ps.position.get(i), ps.radius[i], count);
    }
    CHECK(expected > 200);
    CHECK(sim.wall_contact_count() == expected);
  }
}
