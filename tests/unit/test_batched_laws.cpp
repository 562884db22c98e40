// SPDX-License-Identifier: MIT
// The batched kernel runs every law written once as a template on its number type: the stock
// laws (Hertz, Hooke, Mindlin, Cdt, Epsd) in any composition, through the same bodies the scalar
// reference runs with T = double. Checked here, per model:
//   - the model is a BatchedContactModel and an InterleavedContactModel (Pack<2>);
//   - simd::evaluate_pairs (simd::width lanes) = Contact::evaluate per lane (double), forces,
//     torques and advanced states, to 1e-11 relative: the only differences are the batched
//     reciprocal roots (a few ulps, simd/fast_math.hpp) propagated through a few dozen
//     operations (~1e-14); a wrong formula or a lane mix-up is off by O(1);
//   - simd::evaluate_pairs_packed (two batches as one Pack<2>) = the two batches: bit for bit
//     for the stock Hertz + Mindlin + Cdt (the arithmetic per lane is the same), to 1e-13
//     relative otherwise (the compiler may contract a multiply and an add into one FMA in one
//     instruction stream and not in the other: one rounding per contraction);
//   - sphere-wall batches with a padded last batch: only the real lanes' states change.
// And the state transposes for any state size K (1..12 doubles), the kernel reporting
// (Simulation::kernel_in_use) and the reason given for a law that cannot run batched.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

using namespace granule;

namespace {

constexpr std::size_t W = simd::width;
constexpr std::size_t L = 2 * W;

const MaterialPair steel_pair{.a = {.young = 1e7, .poisson = 0.267, .density = 7980},
                              .b = {.young = 1e7, .poisson = 0.267, .density = 7980},
                              .pair = {.restitution = 0.3, .sliding = 0.5, .rolling = 0.5}};

/// kin records of 2 L particles forming L overlapping pairs (ii[l], jj[l]), some at rest.
struct Pairs {
  aligned_vector<double> kin = aligned_vector<double>(simd::kin_stride * 2 * L);
  Index ii[L], jj[L];
  explicit Pairs(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (std::size_t i = 0; i < 2 * L; ++i) {
      double* q = kin.data() + simd::kin_stride * i;
      const double r = (0.2 + 0.8 * std::abs(u(rng))) * 1e-3;
      const bool still = i % 5 == 0;
      q[0] = u(rng) * 1e-3, q[1] = u(rng) * 1e-3, q[2] = u(rng) * 1e-3, q[3] = r;
      for (int c = 0; c < 3; ++c) q[4 + c] = still ? 0.0 : u(rng) * 0.1;
      q[7] = 7980.0 * 4.0 / 3.0 * pi * r * r * r;
      for (int c = 0; c < 3; ++c) q[8 + c] = still ? 0.0 : u(rng) * 50.0;
      q[11] = 0.0;
    }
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
  }
  PairInputs<double> inputs(std::size_t l) const {
    const double* a = kin.data() + simd::kin_stride * ii[l];
    const double* b = kin.data() + simd::kin_stride * jj[l];
    return {Vec3(a[0] - b[0], a[1] - b[1], a[2] - b[2]), Vec3(a[4] - b[4], a[5] - b[5], a[6] - b[6]),
            Vec3(a[8], a[9], a[10]), Vec3(b[8], b[9], b[10]), a[3], b[3], a[7], b[7]};
  }
};

/// Random contact states: every number of State<double> set at one of three scales (tiny,
/// small, large: the sliding / capped and the sticking branches both taken).
template <class H>
void randomise(H& h, std::mt19937_64& rng, std::size_t l) {
  constexpr std::size_t k = simd::state_doubles<H>;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double v[k > 0 ? k : 1];
  const double s = l % 3 == 0 ? 1e-160 : (l % 3 == 1 ? 1e-9 : 1e-4);
  for (std::size_t c = 0; c < k; ++c) v[c] = u(rng) * s;
  if constexpr (k > 0) std::memcpy(static_cast<void*>(&h), v, sizeof v);
}

template <class H>
double state_difference(const H& a, const H& b) {
  constexpr std::size_t k = simd::state_doubles<H>;
  double x[k > 0 ? k : 1] = {}, y[k > 0 ? k : 1] = {};
  if constexpr (k > 0) {
    std::memcpy(x, static_cast<const void*>(&a), sizeof x);
    std::memcpy(y, static_cast<const void*>(&b), sizeof y);
  }
  double d = 0.0, m = 0.0;
  for (std::size_t c = 0; c < k; ++c) d = std::max(d, std::abs(x[c] - y[c])), m = std::max(m, std::abs(x[c]));
  return m > 0.0 ? d / m : d;
}

Vec3 lane(const double (&v)[3][W], std::size_t l) { return {v[0][l], v[1][l], v[2][l]}; }

template <class M>
void check_model(const M& model, bool exact_pack) {
  static_assert(BatchedContactModel<M>);
  static_assert(InterleavedContactModel<M>);
  static_assert(check_batched_model<M>());
  CHECK(batched_model_reason<M>().empty());
  using H = typename M::History;
  const Pairs pr(11);
  const typename M::Params p = model.make_params(steel_pair);
  std::mt19937_64 rng(5);
  for (bool commit : {false, true}) {
    CAPTURE(commit);
    std::vector<H> h0(L);
    for (std::size_t l = 0; l < L; ++l) randomise(h0[l], rng, l);
    std::vector<H> ref = h0, h1 = h0, h2 = h0;
    H* p1[L];
    H* p2[L];
    for (std::size_t l = 0; l < L; ++l) p1[l] = &h1[l], p2[l] = &h2[l];
    simd::BatchResult one[2], two[2];
    if (commit) {
      simd::evaluate_pairs<true>(model, p, pr.kin.data(), pr.ii, pr.jj, p1, W, 5e-6, one[0]);
      simd::evaluate_pairs<true>(model, p, pr.kin.data(), pr.ii + W, pr.jj + W, p1 + W, W, 5e-6, one[1]);
      simd::evaluate_pairs_packed<true, 2>(model, p, pr.kin.data(), pr.ii, pr.jj, p2, 5e-6, two);
    } else {
      simd::evaluate_pairs<false>(model, p, pr.kin.data(), pr.ii, pr.jj, p1, W, 5e-6, one[0]);
      simd::evaluate_pairs<false>(model, p, pr.kin.data(), pr.ii + W, pr.jj + W, p1 + W, W, 5e-6, one[1]);
      simd::evaluate_pairs_packed<false, 2>(model, p, pr.kin.data(), pr.ii, pr.jj, p2, 5e-6, two);
    }
    double fmax = 0.0, tmax = 0.0, df = 0.0, dt = 0.0, dh = 0.0;
    std::size_t moved = 0;
    for (std::size_t l = 0; l < L; ++l) {
      CAPTURE(l);
      ContactGeometry<double> gs = pair_geometry(pr.inputs(l), 5e-6);
      gs.update_history = commit;  // without commit: the set-up pass, states not advanced
      const ContactResult<double> r = model.evaluate(gs, p, ref[l]);
      const simd::BatchResult& b = one[l / W];
      const std::size_t q = l % W;
      fmax = std::max(fmax, r.force.norm());
      tmax = std::max({tmax, r.torque_i.norm(), r.torque_j.norm()});
      df = std::max(df, (lane(b.force, q) - r.force).norm());
      dt = std::max({dt, (lane(b.torque_i, q) - r.torque_i).norm(), (lane(b.torque_j, q) - r.torque_j).norm()});
      // packed = batched, results and states (bit for bit where exact_pack)
      const simd::BatchResult& t = two[l / W];
      if (exact_pack) {
        for (int c = 0; c < 3; ++c) {
          CHECK(t.force[c][q] == b.force[c][q]);
          CHECK(t.torque_i[c][q] == b.torque_i[c][q]);
          CHECK(t.torque_j[c][q] == b.torque_j[c][q]);
        }
        CHECK(std::memcmp(static_cast<const void*>(&h1[l]), static_cast<const void*>(&h2[l]), sizeof(H)) == 0);
      } else {
        CHECK((lane(t.force, q) - lane(b.force, q)).norm() <= 1e-13 * lane(b.force, q).norm());
        CHECK((lane(t.torque_i, q) - lane(b.torque_i, q)).norm() <= 1e-13 * lane(b.torque_i, q).norm() + 1e-300);
        CHECK((lane(t.torque_j, q) - lane(b.torque_j, q)).norm() <= 1e-13 * lane(b.torque_j, q).norm() + 1e-300);
        CHECK(state_difference(h1[l], h2[l]) <= 1e-13);
      }
      if (commit) dh = std::max(dh, state_difference(ref[l], h1[l]));
      moved += std::memcmp(static_cast<const void*>(&h1[l]), static_cast<const void*>(&h0[l]), sizeof(H)) != 0;
    }
    CHECK(fmax > 0.0);
    CHECK(df <= 1e-11 * fmax);
    CHECK(dt <= 1e-11 * tmax);
    CHECK(dh <= 1e-11);
    if constexpr (simd::state_doubles<H> > 0) CHECK(moved == (commit ? L : 0));
  }

  // sphere-wall: a plane z = 0 under the i particles, 3 contacts (a padded batch)
  const std::size_t count = W > 3 ? 3 : W - 1;
  std::vector<H> wh(W), wref(W);
  for (std::size_t l = 0; l < W; ++l) randomise(wh[l], rng, l + 1), wref[l] = wh[l];
  const std::vector<H> w0 = wh;
  H* wp[W];
  for (std::size_t l = 0; l < W; ++l) wp[l] = &wh[l];
  alignas(64) double normal[3][W], overlap[W], velocity[3][W];
  for (std::size_t l = 0; l < W; ++l) {
    const double* a = pr.kin.data() + simd::kin_stride * pr.ii[l < count ? l : 0];
    overlap[l] = 0.05 * a[3] * (1.0 + 0.1 * static_cast<double>(l));
    normal[0][l] = 0.0, normal[1][l] = 0.6, normal[2][l] = 0.8;
    velocity[0][l] = 0.01, velocity[1][l] = 0.0, velocity[2][l] = -0.02;
  }
  simd::BatchResult out;
  const ContactGeometry<simd::Batch> g = simd::wall_geometry(pr.kin.data(), pr.ii, normal, overlap, velocity, 5e-6);
  simd::evaluate_geometry<true>(model, p, g, wp, count, out);
  for (std::size_t l = 0; l < W; ++l) {
    CAPTURE(l);
    if (l >= count) {  // padding lanes: their stores untouched
      CHECK(std::memcmp(static_cast<const void*>(&wh[l]), static_cast<const void*>(&w0[l]), sizeof(H)) == 0);
      continue;
    }
    const double* a = pr.kin.data() + simd::kin_stride * pr.ii[l];
    const ContactGeometry<double> gs =
        wall_geometry(Vec3(0.0, 0.6, 0.8), overlap[l], Vec3(a[4], a[5], a[6]), Vec3(a[8], a[9], a[10]),
                      Vec3(0.01, 0.0, -0.02), a[3], a[7], 5e-6);
    const ContactResult<double> r = model.evaluate(gs, p, wref[l]);
    CHECK((lane(out.force, l) - r.force).norm() <= 1e-11 * r.force.norm());
    CHECK((lane(out.torque_i, l) - r.torque_i).norm() <= 1e-11 * std::max(r.torque_i.norm(), 1e-300));
    CHECK(state_difference(wref[l], wh[l]) <= 1e-11);
  }
}

/// A state of K doubles, for the transposes.
template <std::size_t K>
struct Numbers {
  double v[K];
};

template <std::size_t K>
void check_transposes() {
  CAPTURE(K);
  std::vector<Numbers<K>> a(W), b(W);
  for (std::size_t l = 0; l < W; ++l)
    for (std::size_t k = 0; k < K; ++k) a[l].v[k] = 100.0 * static_cast<double>(l) + static_cast<double>(k), b[l].v[k] = -1.0;
  const std::size_t count = W - 1;
  const double* src[W];
  double* dst[W];
  for (std::size_t l = 0; l < W; ++l) src[l] = a[l].v, dst[l] = b[l].v;
  simd::Batch x[K];
  simd::load_states<K>(src, count, x);
  for (std::size_t k = 0; k < K; ++k) {
    alignas(64) double c[W];
    x[k].store_aligned(c);
    for (std::size_t l = 0; l < W; ++l) CHECK(c[l] == a[l < count ? l : 0].v[k]);  // padding = lane 0
  }
  simd::store_states<K>(x, dst, count);
  for (std::size_t l = 0; l < W; ++l)
    for (std::size_t k = 0; k < K; ++k) CHECK(b[l].v[k] == (l < count ? a[l].v[k] : -1.0));
}

/// A normal law written for double only (no template on T): runs, but scalar.
struct ScalarOnlySpring {
  static constexpr std::string_view name = "scalar_only_spring";
  struct Params {
    double k;
  };
  Params make_params(const MaterialPair&) const { return {1e3}; }
  NormalForce<double> force(const ContactGeometry<double>& g, const Params& p) const {
    return {p.k * g.overlap, p.k * g.overlap, p.k, p.k, 0.0, 0.0};
  }
};

/// A tangential law whose History is a plain struct (not a State<T> template).
struct PlainHistoryFriction {
  static constexpr std::string_view name = "plain_history_friction";
  struct Params {};
  struct History {
    double slip = 0.0;
  };
  Params make_params(const MaterialPair&) const { return {}; }
  template <class T>
  TangentialForce<T> force(const ContactGeometry<T>&, const Params&, const NormalForce<T>&, History& h) const {
    h.slip += 1.0;
    return {Vec3T<T>::Zero()};
  }
};

}  // namespace

TEST_CASE("batched kernel = the laws' own bodies for every stock composition") {
  SUBCASE("Hertz + Mindlin + Cdt") { check_model(Contact<Hertz, Mindlin, Cdt>{}, true); }
  SUBCASE("Hertz + Mindlin + Epsd") { check_model(Contact<Hertz, Mindlin, Epsd>{}, false); }
  SUBCASE("Hooke + Mindlin + Cdt") { check_model(Contact<Hooke, Mindlin, Cdt>{}, false); }
  SUBCASE("Hooke + NoFriction + Epsd") { check_model(Contact<Hooke, NoFriction, Epsd>{}, false); }
  SUBCASE("Hertz (limit_force, no tangential damping) + Mindlin + Cdt (torsion)") {
    Contact<Hertz, Mindlin, Cdt> m;
    m.normal.limit_force = true;
    m.normal.tangential_damping = false;
    m.rolling.torsion_torque = true;
    check_model(m, true);
  }
}

TEST_CASE("state transposes: K doubles per contact to K batches and back, any K, padded lanes") {
  check_transposes<1>();
  check_transposes<3>();
  check_transposes<4>();
  check_transposes<5>();
  check_transposes<8>();
  check_transposes<9>();
  check_transposes<12>();
}

TEST_CASE("kernel_in_use reports the kernel that runs; the reason names the law") {
  Config c{.dt = 1e-6};
  c.kernel_warning = false;
  {
    Simulation<Contact<Hertz, Mindlin, Epsd>, VelocityVerlet, VerletList<CellGrid>> s(c);
    CHECK(s.kernel_in_use() == KernelPolicy::simd);
  }
  {
    Simulation<Contact<Hooke, Mindlin, Cdt>, VelocityVerlet, VerletList<CellGrid>> s(c);
    CHECK(s.kernel_in_use() == KernelPolicy::simd);
    Config sc = c;
    sc.kernel = KernelPolicy::scalar;
    Simulation<Contact<Hooke, Mindlin, Cdt>, VelocityVerlet, VerletList<CellGrid>> scalar(sc);
    CHECK(scalar.kernel_in_use() == KernelPolicy::scalar);
  }
  {
    using M = Contact<ScalarOnlySpring, NoFriction, NoRolling>;
    static_assert(!BatchedContactModel<M>);
    Simulation<M, VelocityVerlet, VerletList<CellGrid>> s(c);
    CHECK(s.kernel_in_use() == KernelPolicy::scalar);
    const std::string why = batched_model_reason<M>();
    CHECK(why.find("scalar_only_spring") != std::string::npos);
    CHECK(why.find("template") != std::string::npos);
  }
  {
    using M = Contact<Hertz, PlainHistoryFriction, NoRolling>;
    static_assert(!BatchedContactModel<M>);
    const std::string why = batched_model_reason<M>();
    CHECK(why.find("plain_history_friction") != std::string::npos);
    CHECK(why.find("State") != std::string::npos);
  }
}

TEST_CASE("a law without a batched form gives the scalar kernel's results under either policy") {
  using M = Contact<ScalarOnlySpring, NoFriction, NoRolling>;
  auto run = [](KernelPolicy k) {
    Config c{.dt = 1e-6};
    c.kernel = k;
    c.kernel_warning = false;
    Simulation<M, VelocityVerlet, VerletList<CellGrid>> sim(c);
    const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 2500});
    sim.set_pair(m, m, {.restitution = 0.5, .sliding = 0.3, .rolling = 0.1});
    const ParticleId a = sim.add_particle({.position = {0, 0, 0}, .radius = 1e-3, .material = m});
    sim.add_particle({.position = {1.9e-3, 0, 0}, .velocity = {-0.1, 0.05, 0}, .radius = 1e-3, .material = m});
    sim.run(10);
    CHECK(sim.force(a).norm() > 0.0);
    return sim.force(a);
  };
  CHECK((run(KernelPolicy::scalar) - run(KernelPolicy::simd)).norm() == 0.0);
}
