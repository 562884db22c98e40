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
#include <cstring>
#include <stdexcept>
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

TEST_CASE("packed kernel: two batches as one Pack<2> = the two batches one by one, bit for bit") {
  // evaluate_pairs_packed interleaves the two batches' instructions but gives every lane the
  // operations of evaluate_pairs in the same order: forces, torques and the advanced tangential
  // history must be the same bits. Random pairs of overlapping spheres (1:5 radii, some at rest
  // so that the history's tiny-value scaling and the zero-spin branch of CDT are taken, some
  // sliding, some sticking: mu 0.5 with random history), with and without commit.
  static_assert(simd::PackedContactModel<FastModel>);
  static_assert(simd::PackedContactModel<Contact<Hertz, NoFriction, NoRolling>>);
  static_assert(simd::PackedContactModel<Contact<Hooke, Mindlin, Cdt>>);  // every template law
  constexpr std::size_t W = simd::width, L = 2 * W, n = 2 * L;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  aligned_vector<double> kin(simd::kin_stride * n);
  for (std::size_t i = 0; i < n; ++i) {
    double* q = kin.data() + simd::kin_stride * i;
    const double r = (0.2 + 0.8 * std::abs(u(rng))) * 1e-3;
    const bool still = i % 5 == 0;
    q[0] = u(rng) * 1e-3, q[1] = u(rng) * 1e-3, q[2] = u(rng) * 1e-3, q[3] = r;
    for (int c = 0; c < 3; ++c) q[4 + c] = still ? 0.0 : u(rng) * 0.1;
    q[7] = 7980.0 * 4.0 / 3.0 * pi * r * r * r;
    for (int c = 0; c < 3; ++c) q[8 + c] = still ? 0.0 : u(rng) * 50.0;
    q[11] = 0.0;
  }
  // pairs (i, j) that overlap, each particle in one pair (so that placing one pair cannot pull
  // another apart): j at a distance below r_i + r_j from i along a random axis
  Index ii[L], jj[L];
  for (std::size_t l = 0; l < L; ++l) {
    ii[l] = static_cast<Index>(2 * l + 1);
    jj[l] = static_cast<Index>(2 * l);
    double* a = kin.data() + simd::kin_stride * ii[l];
    double* b = kin.data() + simd::kin_stride * jj[l];
    Vec3 e(u(rng), u(rng), u(rng));
    e.normalize();
    const double dist = (a[3] + b[3]) * (0.9 + 0.099 * std::abs(u(rng)));
    for (int c = 0; c < 3; ++c) b[c] = a[c] - dist * e[c];
  }
  FastModel model = settle_box_model();
  const FastModel::Params p = model.make_params(
      {.a = {.young = 1e7, .poisson = 0.267, .density = 7980},
       .b = {.young = 1e7, .poisson = 0.267, .density = 7980},
       .pair = {.restitution = 0.3, .sliding = 0.5, .rolling = 0.5}});
  for (bool commit : {false, true}) {
    CAPTURE(commit);
    std::vector<FastModel::History> h0(L);
    for (std::size_t l = 0; l < L; ++l) {
      const double s = l % 3 == 0 ? 1e-160 : (l % 3 == 1 ? 1e-7 : 1e-4);  // tiny, sticking, sliding
      h0[l].t.displacement = Vec3(u(rng), u(rng), u(rng)) * s;
    }
    std::vector<FastModel::History> h1 = h0, h2 = h0;
    FastModel::History* p1[L];
    FastModel::History* p2[L];
    for (std::size_t l = 0; l < L; ++l) p1[l] = &h1[l], p2[l] = &h2[l];
    simd::BatchResult one[2], two[2];
    if (commit) {
      simd::evaluate_pairs<true>(model, p, kin.data(), ii, jj, p1, W, 5e-6, one[0]);
      simd::evaluate_pairs<true>(model, p, kin.data(), ii + W, jj + W, p1 + W, W, 5e-6, one[1]);
      simd::evaluate_pairs_packed<true, 2>(model, p, kin.data(), ii, jj, p2, 5e-6, two);
    } else {
      simd::evaluate_pairs<false>(model, p, kin.data(), ii, jj, p1, W, 5e-6, one[0]);
      simd::evaluate_pairs<false>(model, p, kin.data(), ii + W, jj + W, p1 + W, W, 5e-6, one[1]);
      simd::evaluate_pairs_packed<false, 2>(model, p, kin.data(), ii, jj, p2, 5e-6, two);
    }
    for (std::size_t q = 0; q < 2; ++q) {
      // the three arrays, not the struct (its alignment padding is not written)
      CHECK(std::memcmp(one[q].force, two[q].force, sizeof(one[q].force)) == 0);
      CHECK(std::memcmp(one[q].torque_i, two[q].torque_i, sizeof(one[q].torque_i)) == 0);
      CHECK(std::memcmp(one[q].torque_j, two[q].torque_j, sizeof(one[q].torque_j)) == 0);
      for (std::size_t l = 0; l < W; ++l) {  // every lane a real contact: a finite push
        const Vec3 f(one[q].force[0][l], one[q].force[1][l], one[q].force[2][l]);
        CHECK(std::isfinite(f.norm()));
        CHECK(f.norm() > 0.0);
      }
    }
    for (std::size_t l = 0; l < L; ++l) {
      CAPTURE(l);
      CHECK(std::memcmp(&h1[l], &h2[l], sizeof(FastModel::History)) == 0);
    }
    // with commit the history moved in every lane (the comparison above is not of untouched
    // copies); without, it was only read
    std::size_t moved = 0;
    for (std::size_t l = 0; l < L; ++l) moved += h2[l].t.displacement != h0[l].t.displacement ? 1 : 0;
    CHECK(moved == (commit ? L : 0));
  }
}

TEST_CASE("set_and_drain = body force, then drain_accumulators, bit for bit; the records read are cleared") {
  // The force sums give the sub-blocks thread 0 touched m g + F_ext and thread 0's buffer in one
  // pass (simd::set_and_drain); it must equal the two passes it replaces, for any range (the
  // AVX-512 path takes eight at a time, the tail one at a time) and clear exactly [lo, hi).
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  constexpr std::size_t n = 77;
  aligned_vector<double> acc(n * simd::acc_stride), acc_ref(n * simd::acc_stride);
  std::vector<double> base_store(6 * n), m(n), fast(6 * n), ref(6 * n);
  for (auto& v : base_store) v = u(rng);
  for (auto& v : m) v = 1.0 + u(rng);
  const double g[3] = {0.3, -1.7, -9.81};
  for (const auto& [lo, hi] : {std::pair<std::size_t, std::size_t>{0, 77}, {3, 29}, {16, 24}, {5, 6}, {40, 40}}) {
    CAPTURE(lo);
    CAPTURE(hi);
    for (std::size_t q = 0; q < acc.size(); ++q) acc[q] = acc_ref[q] = u(rng) * 1e3;
    for (std::size_t q = 0; q < fast.size(); ++q) fast[q] = ref[q] = -7.0;  // outside [lo, hi): kept
    double* cols[6];
    double* cols_ref[6];
    const double* base[6];
    for (std::size_t k = 0; k < 6; ++k) {
      cols[k] = fast.data() + k * n;
      cols_ref[k] = ref.data() + k * n;
      base[k] = base_store.data() + k * n;
    }
    simd::set_and_drain(acc.data(), lo, hi, cols, base, m.data(), g);
    for (std::size_t i = lo; i < hi; ++i) {  // the loop the sums ran before
      for (std::size_t k = 0; k < 3; ++k) cols_ref[k][i] = m[i] * g[k] + base[k][i];
      for (std::size_t k = 3; k < 6; ++k) cols_ref[k][i] = base[k][i];
    }
    // the body terms alone (the sub-blocks no candidate of thread 0 touches) = that loop too
    std::vector<double> body(6 * n, -7.0);
    double* cols_body[6];
    for (std::size_t k = 0; k < 6; ++k) cols_body[k] = body.data() + k * n;
    simd::sum_columns<simd::SumMode::set>(nullptr, lo, hi, cols_body, base, m.data(), g);
    for (std::size_t q = 0; q < body.size(); ++q) CHECK(body[q] == ref[q]);  // exact
    simd::drain_accumulators(acc_ref.data(), lo, hi, cols_ref);
    for (std::size_t q = 0; q < fast.size(); ++q) CHECK(fast[q] == ref[q]);  // exact
    for (std::size_t q = 0; q < acc.size(); ++q) CHECK(acc[q] == acc_ref[q]);
    for (std::size_t i = lo; i < hi; ++i)
      for (std::size_t k = 0; k < 6; ++k) CHECK(acc[simd::acc_stride * i + k] == 0.0);
  }
}

TEST_CASE("force buffers: every pair and wall contact reaches the sums once; the records and marks are cleared") {
  // sim/force_buffers.hpp is the one route of contact forces to the particles: each thread adds
  // its pair contacts and its own particles' wall contacts to its records, and the sums read
  // only the sub-blocks marked for a thread (its pair chunk's, and this pass's wall contacts).
  // Here two buffers are filled as two threads of a team would (the sums then run on this one
  // thread), with wall contacts also on particles no pair of their thread touches: the sums
  // must equal m g + F_ext + every contribution (a lost or doubled one is a whole force off),
  // and a following pass with no contacts must give m g + F_ext exactly (nothing left behind).
  // Tolerance: the reference adds the same values in another order; 1e-12 of the largest force.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  constexpr std::size_t n = 1300;  // two full blocks of 512 and a partial one
  ParticleStore ps;
  for (std::size_t i = 0; i < n; ++i) {
    ps.push_back(ParticleId{i}, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 1e-3, 1.0 + u(rng), 0u);
    ps.external_force.set(i, Vec3(u(rng), u(rng), u(rng)));
    ps.external_torque.set(i, Vec3(u(rng), u(rng), u(rng)));
  }
  const Vec3 g(0.0, 0.0, -9.81);
  std::vector<PairIndex> pairs;  // thread 0's chunk: pairs inside [0, 400); thread 1's: [700, 900)
  for (int k = 0; k < 300; ++k) pairs.push_back({static_cast<Index>(rng() % 400), static_cast<Index>(rng() % 400)});
  const std::size_t split = pairs.size();
  for (int k = 0; k < 300; ++k)
    pairs.push_back({static_cast<Index>(700 + rng() % 200), static_cast<Index>(700 + rng() % 200)});
  for (auto& p : pairs)
    if (p.i == p.j) p.j = p.i + 1;
  std::vector<Vec3> want_f(n), want_t(n);
  for (std::size_t i = 0; i < n; ++i) {
    want_f[i] = ps.mass[i] * g + ps.external_force.get(i);
    want_t[i] = ps.external_torque.get(i);
  }
  ForceBuffers fb;
  fb.begin(2);
  const auto random_result = [&] {
    return ContactResult<double>{Vec3(u(rng), u(rng), u(rng)), Vec3(u(rng), u(rng), u(rng)),
                                 Vec3(u(rng), u(rng), u(rng))};
  };
  for (int t = 0; t < 2; ++t) {
    const std::size_t lo = t == 0 ? 0 : split, hi = t == 0 ? split : pairs.size();
    fb.mark_pairs(t, pairs, lo, hi, n);
    double* acc = fb.open(t, n);
    for (std::size_t k = lo; k < hi; ++k) {
      const ContactResult<double> res = random_result();
      simd::accumulate_pair(acc, pairs[k].i, pairs[k].j, res);
      want_f[pairs[k].i] += res.force;
      want_f[pairs[k].j] -= res.force;
      want_t[pairs[k].i] += res.torque_i;
      want_t[pairs[k].j] += res.torque_j;
    }
    // wall contacts on every 7th particle of the thread's own range (a team of two splits the
    // particles in halves): thread 1's include [650, 700) and [900, 1300), which no pair marks
    const parallel::Range own = parallel::split(n, t, 2);
    for (std::size_t i = own.begin; i < own.end; i += 7) {
      const ContactResult<double> res = random_result();
      fb.add_wall(t, static_cast<Index>(i), res);
      want_f[i] += res.force;
      want_t[i] += res.torque_i;
    }
  }
  fb.sums(ps, g, 0, 2);
  double worst = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    worst = std::max({worst, (ps.force.get(i) - want_f[i]).norm(), (ps.torque.get(i) - want_t[i]).norm()});
  CHECK(worst < 1e-12 * 20.0);  // |F| < ~20 (m g with m < 2, a few unit contributions)
  // a pass without contacts: the sums are the body terms alone, exactly
  for (int t = 0; t < 2; ++t) fb.open(t, n);
  fb.sums(ps, g, 0, 2);
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 f = ps.force.get(i), body = ps.external_force.get(i);
    for (int k = 0; k < 3; ++k)
      wrong += f[k] != std::fma(ps.mass[i], g[k], body[k]) && f[k] != ps.mass[i] * g[k] + body[k];
    wrong += ps.torque.get(i) != ps.external_torque.get(i);
  }
  CHECK(wrong == 0);
  // and a wall contact in a sub-block that only this pass marks reaches its particle
  fb.open(0, n);
  fb.open(1, n);
  fb.add_wall(1, 1299, {Vec3(1.0, 2.0, 3.0), Vec3(4.0, 5.0, 6.0), Vec3::Zero()});
  fb.sums(ps, g, 0, 2);
  CHECK((ps.force.get(1299) - (ps.mass[1299] * g + ps.external_force.get(1299) + Vec3(1.0, 2.0, 3.0))).norm() < 1e-14);
  CHECK((ps.torque.get(1299) - (ps.external_torque.get(1299) + Vec3(4.0, 5.0, 6.0))).norm() < 1e-14);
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

TEST_CASE("deferred kick and drift bound: run(n) = n x step() = exact displacement checks, byte for byte") {
  // run(n) leaves the second half kick of its inner steps to the next step's fused pass, and
  // the fused pass's drift extent lets the Verlet list and the near lists skip their
  // displacement checks while the bound is below the threshold. Neither may change anything:
  // the same state, bit for bit, and the same list builds as step() by step() with an
  // integrator that has no fused pass (every check measured). A small skin (several Verlet and
  // near-list builds in 150 steps) and reorders make the bound decide many steps.
  using PlainSim = Simulation<FastModel, PlainVerlet, VerletList<CellGrid>>;
  const CloudOptions o{.n = 3000, .solid_fraction = 0.45, .seed = 5};
  for (const int threads : {1, 2}) {
    for (const std::uint32_t guard : {0u, 7u}) {  // guard steps are observed: not deferred
      CAPTURE(threads);
      CAPTURE(guard);
      Config c = fast_config(threads, KernelPolicy::simd, 2);
      c.guard_every = guard;
      c.max_overlap_fraction = 10.0;  // an overlapping start: the guard runs but must not trip
      FastSim chunked(c, settle_box_model(), {}, VerletList<CellGrid>(0.05e-3));
      FastSim stepped(c, settle_box_model(), {}, VerletList<CellGrid>(0.05e-3));
      PlainSim plain(c, settle_box_model(), {}, VerletList<CellGrid>(0.05e-3));
      fill_cloud(chunked, o);
      fill_cloud(stepped, o);
      fill_cloud(plain, o);
      for (const std::uint64_t n : {37u, 1u, 50u, 62u}) chunked.run(n);
      for (int k = 0; k < 150; ++k) stepped.step();
      for (int k = 0; k < 150; ++k) plain.step();
      CHECK(plain.search().builds() >= 5);
      CHECK(plain.near_list_builds() >= 10);
      CHECK(chunked.search().builds() == plain.search().builds());
      CHECK(stepped.search().builds() == plain.search().builds());
      CHECK(chunked.near_list_builds() == plain.near_list_builds());
      CHECK(stepped.near_list_builds() == plain.near_list_builds());
      CHECK(state_bytes(stepped) == state_bytes(plain));
      CHECK(state_bytes(chunked) == state_bytes(plain));
    }
  }
}

TEST_CASE("deferred kick: domain removals and observers see whole steps") {
  // With a domain, every step's end is observed (a removed particle's velocity is recorded):
  // run(n) then kicks every step, and lost_particles() holds the same records as step() by
  // step(). Without one, an observer of run(n, f) sees whole steps, and a run(n) between
  // observations leaves none deferred.
  const CloudOptions o{.n = 1200, .solid_fraction = 0.3, .seed = 9};
  FastSim a(fast_config(1, KernelPolicy::simd, 0), settle_box_model(), {}, VerletList<CellGrid>(0.1e-3));
  FastSim b(fast_config(1, KernelPolicy::simd, 0), settle_box_model(), {}, VerletList<CellGrid>(0.1e-3));
  const double side = fill_cloud(a, o);
  fill_cloud(b, o);
  for (FastSim* s : {&a, &b}) {
    for (std::uint64_t p = 0; p < 40; ++p)  // fired upwards out of the domain's top
      s->set_velocity(ParticleId{p}, Vec3(0.0, 0.0, 40.0));
    s->set_domain({.lo = Vec3(-side, -side, -side), .hi = Vec3(2 * side, 2 * side, 1.02 * side)});
  }
  a.run(30);
  for (int k = 0; k < 30; ++k) b.step();
  REQUIRE(a.lost_particles().size() == b.lost_particles().size());
  CHECK(a.lost_particles().size() >= 5);
  for (std::size_t k = 0; k < a.lost_particles().size(); ++k) {
    CHECK(a.lost_particles()[k].id == b.lost_particles()[k].id);
    CHECK(a.lost_particles()[k].velocity == b.lost_particles()[k].velocity);
  }
  CHECK(state_bytes(a) == state_bytes(b));
  FastSim c(fast_config(1, KernelPolicy::simd, 0), settle_box_model(), {}, VerletList<CellGrid>(0.1e-3));
  FastSim d(fast_config(1, KernelPolicy::simd, 0), settle_box_model(), {}, VerletList<CellGrid>(0.1e-3));
  fill_cloud(c, o);
  fill_cloud(d, o);
  std::vector<Vec3> vc, vd;
  c.run(10, [&](const FastSim& s) { vc.push_back(s.velocity(ParticleId{3})); });
  c.run(15);
  vc.push_back(c.velocity(ParticleId{3}));
  for (int k = 0; k < 25; ++k) {
    d.step();
    if (k < 10 || k == 24) vd.push_back(d.velocity(ParticleId{3}));
  }
  CHECK(vc == vd);
  CHECK(state_bytes(c) == state_bytes(d));
}

TEST_CASE("VerletList::update with a motion bound rebuilds exactly when the measured check does") {
  ParticleStore ps;
  for (std::uint64_t p = 0; p < 50; ++p)
    ps.push_back(ParticleId{p}, Vec3(0.01 * static_cast<double>(p % 10), 0.01 * static_cast<double>(p / 10), 0),
                 Vec3::Zero(), Vec3::Zero(), 0.004, 1.0, 0);
  const double skin = 1e-3;
  VerletList<BruteForce> v(skin);
  double moved = 123.0;
  CHECK(v.update(ps, moved));  // the first build
  CHECK(moved == 0.0);
  // a bound below skin/2: no check, no rebuild, bound kept (the caller vouches for it)
  ps.position.set(7, ps.position.get(7) + Vec3(0.3e-3, 0, 0));
  moved = 0.3e-3;
  CHECK_FALSE(v.needs_rebuild(ps, moved));
  CHECK_FALSE(v.update(ps, moved));
  CHECK(moved == 0.3e-3);
  // a bound above it: measured (0.3 mm < 0.5 mm), kept, and the bound becomes the measurement
  moved = 0.8e-3;
  CHECK_FALSE(v.needs_rebuild(ps, moved));
  CHECK_FALSE(v.update(ps, moved));
  CHECK(moved == doctest::Approx(0.3e-3).epsilon(1e-12));
  // a bound within 0.1 % of skin/2 is measured too
  moved = 0.4996e-3;
  ps.position.set(7, ps.position.get(7) + Vec3(0.25e-3, 0, 0));  // now 0.55 mm from the build
  CHECK(v.needs_rebuild(ps, moved));
  CHECK(v.update(ps, moved));
  CHECK(moved == 0.0);
  CHECK(v.builds() == 2);
  // a size change rebuilds whatever the bound
  ps.push_back(ParticleId{99}, Vec3(0.2, 0.2, 0), Vec3::Zero(), Vec3::Zero(), 0.004, 1.0, 0);
  CHECK(v.update(ps, moved));
  CHECK(v.builds() == 3);
}

TEST_CASE("fused pass: drift extent = the largest |dt v|^2 and |x|, NaN skipped; kick deferred = two kicks") {
  ParticleStore a;
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::uint64_t p = 0; p < 777; ++p)
    a.push_back(ParticleId{p}, Vec3(u(rng), u(rng), u(rng)), Vec3(u(rng), u(rng), u(rng)),
                Vec3(u(rng), u(rng), u(rng)), 0.1 + 0.05 * u(rng), 1.0 + 0.5 * u(rng), 0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    a.force.set(i, Vec3(u(rng), u(rng), u(rng)));
    a.torque.set(i, Vec3(u(rng), u(rng), u(rng)));
  }
  a.velocity.set(613, Vec3(3.0, -4.0, 12.0));  // |v| = 13 before the kick
  a.position.set(100, Vec3(0.5, -7.5, 0.0));
  a.velocity.set(42, Vec3(std::nan(""), 0.0, 0.0));
  ParticleStore b = a;
  const double dt = 1e-3;
  std::vector<double> ka(a.size() * simd::kin_stride), kb(ka);
  VelocityVerlet{}.after_force(a, dt);
  VelocityVerlet{}.before_force(a, dt);
  simd::pack_kinematics(a, ka.data());
  DriftExtent ext[1];
  VelocityVerlet{}.before_force_fused(b, dt, FusedDrift{.kin = kb.data(), .finish_previous = true, .extent = ext});
  for (const auto f : {&ParticleStore::position, &ParticleStore::velocity, &ParticleStore::angular_velocity})
    for (int k = 0; k < 3; ++k)
      CHECK(std::equal((a.*f).col(k), (a.*f).col(k) + a.size(), (b.*f).col(k), [](double p, double q) {
        return std::memcmp(&p, &q, sizeof p) == 0;  // NaN = NaN here: bit for bit
      }));
  CHECK(std::memcmp(ka.data(), kb.data(), ka.size() * sizeof(double)) == 0);
  double s2 = 0.0, c = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Vec3 v = a.velocity.get(i), x = a.position.get(i);
    if (!std::isnan(v.squaredNorm())) s2 = std::max(s2, dt * dt * v.squaredNorm());
    c = std::max(c, x.cwiseAbs().maxCoeff());
  }
  CHECK(ext[0].step2 == doctest::Approx(s2).epsilon(1e-14));
  CHECK(s2 > dt * dt * 150.0);  // particle 613 (|v| ~ 13) is the longest drift
  CHECK(ext[0].coord == c);
  CHECK(c >= 7.5);
  // the bound covers every particle's computed displacement
  const double bound = drift_bound(ext, 1);
  ParticleStore before = b;
  VelocityVerlet::drift_range(b, dt, 0, b.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i)
    if (i != 42) worst = std::max(worst, (b.position.get(i) - before.position.get(i)).norm());
  CHECK(worst > 0.0);
  CHECK(worst <= drift_bound(ext, 1) * 2.0);  // (a second drift with the same v: same extent)
  CHECK(bound >= std::sqrt(s2));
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
