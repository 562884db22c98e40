// SPDX-License-Identifier: MIT
// User laws written outside include/ in the style of the stock laws (templates on the number
// type T, per-contact state as `template <class T> struct State`) run in the batched kernel, are
// used there with predictable physics, and give the scalar reference's trajectory:
//  (1) AngleRolling, a rolling law in Contact<Hooke, NoFriction, AngleRolling>: a rolling
//      spring-slider on the accumulated relative rolling angle theta (Iwashita & Oda 1998,
//      J. Eng. Mech. 124:285), M = k_r theta with k_r = kappa kt R*^2, the slider at
//      mu_r R* |F_n|. Head-on collisions of equal spheres counter-spinning about an axis normal
//      to the line of centres: without friction the spins change only through the rolling torque
//      (no tangential force, the normal stays fixed), and Hooke with e = 1 is a linear spring of
//      contact time t_c = pi sqrt(m*/kn).
//       - elastic regime (|M| below the cap): w_rel'' = -Omega^2 w_rel with
//         Omega^2 = 2 k_r / I (I = 2/5 m r^2); kappa = 1.6 gives Omega^2 = kn/m*, Omega t_c = pi,
//         so the collision reverses the relative spin: w_rel -> -w_rel.
//       - slider regime (at the cap throughout, the spin never reversing): the angular impulse
//         is mu_r R* times the normal impulse J_n = 2 m* v, so |w_rel| drops by
//         (2/I) mu_r R* 2 m* v = 2.5 mu_r v / r.
//  (2) CountingSpring, a whole ContactModel: F = k delta n with a State<T> counting the steps
//      of each contact; a head-on collision lasts pi sqrt(m*/k) (harmonic half period), the
//      history counts exactly the contact's steps, the rebound is elastic.
// Each runs a row of 40 pairs colliding at once (spaced apart, each pair its own speed and
// spins), so that the kernel evaluates full batches of simd::width contacts; the laws count
// their evaluations per number type, which shows every contact-step ran in batched lanes.
// The same run with Config::kernel = KernelPolicy::scalar gives the same trajectory to
// round-off: the batched reciprocal roots are within a few ulps (core/math.hpp) and the
// collisions are not chaotic (linear springs), so positions (to the distance travelled),
// velocities and spins agree to ~1e-12 relative; 1e-10 is asserted, where a lane mix-up or a
// lost state is off by O(1).
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

using namespace granule;

namespace {

/// Contacts evaluated by a law, by the lanes' number type: one contact (double) or a batch
/// (simd::Batch, simd::Pack<N>) of simd::width contacts per batch.
struct Lanes {
  std::size_t scalar = 0, batched = 0;
  template <class T>
  void add() {
    if constexpr (std::is_same_v<T, double>)
      ++scalar;
    else
      batched += simd::parts<T> * simd::width;
  }
};

struct AngleRolling {
  static constexpr std::string_view name = "angle_rolling";
  double stiffness_ratio = 1.6;  ///< kappa: k_r = kappa kt R*^2 [-]
  Lanes* lanes = nullptr;        ///< counts evaluations when set

  struct Params {
    double rolling;  ///< mu_r [-]
  };
  template <class T>
  struct State {
    Vec3T<T> angle = Vec3T<T>::Zero();  ///< theta, elastic relative rolling angle [rad]
  };
  using History = State<double>;
  Params make_params(const MaterialPair& mp) const { return {mp.pair.rolling}; }

  /// theta += w_t dt (not in the set-up pass); M = k_r theta; above the cap both M and theta
  /// are scaled down to it (the slider). Torque on i = -M.
  template <class T>
  Vec3T<T> torque(const ContactGeometry<T>& g, const Params& p, const NormalForce<T>& fn, State<T>& h) const {
    using granule::abs, granule::rsqrt, granule::select;
    if (lanes) lanes->add<T>();
    const Vec3T<T>& w = g.relative_angular_velocity;
    if (g.update_history) h.angle += g.dt * (w - w.dot(g.normal) * g.normal);
    const T k_r = stiffness_ratio * fn.kt * g.r_eff * g.r_eff;
    const T spring2 = k_r * k_r * h.angle.squaredNorm();
    const T cap = p.rolling * g.r_eff * abs(fn.total);
    const auto slides = spring2 > cap * cap;  // then spring2 > 0
    h.angle *= select(slides, cap * rsqrt(select(slides, spring2, T(1.0))), T(1.0));
    return -k_r * h.angle;
  }
};
static_assert(RollingLaw<AngleRolling>);
using RollingModel = Contact<Hooke, NoFriction, AngleRolling>;
static_assert(BatchedContactModel<RollingModel>);
static_assert(InterleavedContactModel<RollingModel>);

struct CountingSpring {
  double stiffness = 100.0;  ///< k [N/m]
  Lanes* lanes = nullptr;    ///< counts evaluations when set
  struct Params {
    double k;
  };
  template <class T>
  struct State {
    T steps = T(0.0);  ///< steps this contact has lasted (a number of T: batched as a lane)
  };
  using History = State<double>;
  Params make_params(const MaterialPair&) const { return {stiffness}; }
  template <class T>
  ContactResult<T> evaluate(const ContactGeometry<T>& g, const Params& p, State<T>& h) const {
    if (lanes) lanes->add<T>();
    if (g.update_history) h.steps += T(1.0);
    return {(p.k * g.overlap) * g.normal, Vec3T<T>::Zero(), Vec3T<T>::Zero()};
  }
};
static_assert(ContactModel<CountingSpring>);
static_assert(BatchedContactModel<CountingSpring>);

constexpr int pairs = 40;  // five full batches of 8 (AVX-512), ten of 4 (AVX2)
constexpr double radius = 1e-3;
const Material glassy{.young = 1e9, .poisson = 0.3, .density = 2000};

/// The row: pair k at y = 4 r k, spheres a (x < 0) and b (x > 0) approaching along x at
/// relative speed v_k = v (1 + k/40), a spinning at +w_k/2 about z and b at -w_k/2, each pair
/// touching 1.5 steps in (the same step for all).
template <class S>
struct Row {
  S sim;
  std::vector<ParticleId> a, b;
  std::vector<double> v, w;
  std::vector<Vec3> start;  ///< initial positions of a[k] (2 k) and b[k] (2 k + 1)
  Row(Config cfg, typename S::model_type model, const PairProperties& pair, double speed,
      double (*spin)(int)) : sim(cfg, std::move(model)) {
    const MaterialId id = sim.add_material(glassy);
    sim.set_pair(id, id, pair);
    for (int k = 0; k < pairs; ++k) {
      const double vk = speed * (1.0 + k / 40.0), wk = spin(k), gap = 0.75 * vk * cfg.dt, y = 4 * radius * k;
      v.push_back(vk), w.push_back(wk);
      start.push_back({-radius - gap, y, 0}), start.push_back({radius + gap, y, 0});
      a.push_back(sim.add_particle({.position = {-radius - gap, y, 0}, .velocity = {0.5 * vk, 0, 0},
                                    .angular_velocity = {0, 0, 0.5 * wk}, .radius = radius, .material = id}));
      b.push_back(sim.add_particle({.position = {radius + gap, y, 0}, .velocity = {-0.5 * vk, 0, 0},
                                    .angular_velocity = {0, 0, -0.5 * wk}, .radius = radius, .material = id}));
    }
  }
  /// Pairs k whose spheres overlap (at the positions of the step's force evaluation).
  std::vector<bool> touching() const {
    std::vector<bool> t(pairs);
    for (int k = 0; k < pairs; ++k) t[k] = (sim.position(a[k]) - sim.position(b[k])).norm() < 2 * radius;
    return t;
  }
};

/// Same positions, velocities and spins to `tol` relative: positions to the distance each
/// particle has travelled, velocities and spins to the run's largest.
template <class S>
void same_trajectory(const Row<S>& x, const Row<S>& y, double tol) {
  double dx = 0, dv = 0, dw = 0, vmax = 0, wmax = 0;
  for (int k = 0; k < 2 * pairs; ++k) {
    const ParticleId p = k % 2 == 0 ? x.a[k / 2] : x.b[k / 2], q = k % 2 == 0 ? y.a[k / 2] : y.b[k / 2];
    const double travel = (x.sim.position(p) - x.start[k]).norm();
    dx = std::max(dx, (x.sim.position(p) - y.sim.position(q)).norm() / travel);
    dv = std::max(dv, (x.sim.velocity(p) - y.sim.velocity(q)).norm());
    dw = std::max(dw, (x.sim.angular_velocity(p) - y.sim.angular_velocity(q)).norm());
    vmax = std::max(vmax, x.sim.velocity(p).norm());
    wmax = std::max(wmax, x.sim.angular_velocity(p).norm());
  }
  MESSAGE("simd vs scalar: positions ", dx, ", velocities ", dv / vmax, ", spins ", dw / std::max(wmax, 1e-300));
  CHECK(dx <= tol);
  CHECK(dv <= tol * vmax);
  CHECK(dw <= tol * wmax);
}

}  // namespace

TEST_CASE("a user rolling law with a State<T> runs batched and is used (rolling spring-slider)") {
  using Sim = Simulation<RollingModel, VelocityVerlet, VerletList<CellGrid>>;
  const double v = 0.1, mu_r = 0.5;
  const double m = 4.0 / 3.0 * pi * radius * radius * radius * glassy.density, m_eff = 0.5 * m;
  // Hooke's kn for this pair (e = 1: no damping, a linear spring), from the law itself
  ContactGeometry<double> g0{};
  g0.r_eff = 0.5 * radius, g0.m_eff = m_eff, g0.overlap = 0.0, g0.normal_velocity = 0.0;
  const PairProperties pair{.restitution = 1.0, .sliding = 0.5, .rolling = mu_r};
  const double kn = Hooke{}.force(g0, Hooke{}.make_params({glassy, glassy, pair})).kn;
  const double t_c = pi * std::sqrt(m_eff / kn), dt = t_c / 2000;
  // Even pairs elastic, odd pairs sliding (the two regimes side by side in every batch). Elastic
  // needs the spring's peak k_r w/Omega below the cap's peak mu_r R* kn v/Omega (both vary as
  // sin(pi t/t_c)): w < mu_r v/(kappa R*) = 62.5 rad/s, so w = 3 rad/s (a margin of 20 against
  // the first step, where theta has a whole step and the overlap a part). Sliding throughout
  // needs k_r |w| above the cap's growth rate mu_r R* kn v: |w| > 62.5 rad/s (x 2 for the
  // fastest pair) at all times, and |w| drops by 2.5 mu_r v/r = 125 rad/s (x 2): w = 400 rad/s.
  const auto spin = [](int k) { return k % 2 == 0 ? 3.0 : 400.0; };
  const auto run = [&](KernelPolicy kernel, Lanes& lanes) {
    Config cfg{.dt = dt};
    cfg.kernel = kernel;
    auto row = std::make_unique<Row<Sim>>(cfg, RollingModel{{}, {}, {1.6, &lanes}}, pair, v, +spin);
    std::size_t contact_steps = 0;
    for (int s = 0; s < 4000; ++s) {
      row->sim.step();
      contact_steps += row->sim.pair_contact_count();
    }
    CHECK(row->sim.pair_contact_count() == 0);  // every collision is over
    return std::pair{std::move(row), contact_steps};
  };
  Lanes batched, scalar;
  const auto [x, n_x] = run(KernelPolicy::simd, batched);
  const auto [y, n_y] = run(KernelPolicy::scalar, scalar);
  CHECK(x->sim.kernel_in_use() == KernelPolicy::simd);
  CHECK(y->sim.kernel_in_use() == KernelPolicy::scalar);
  MESSAGE("rolling law: ", n_x, " contact-steps; simd run ", batched.batched, " batched lanes, ", batched.scalar,
          " scalar; scalar run ", scalar.scalar, " scalar");
  // every contact-step of the simd run ran in a batched lane (40 = full batches), none in the
  // scalar reference
  CHECK(n_x > 0);
  CHECK(batched.batched == n_x);
  CHECK(batched.scalar == 0);
  CHECK(scalar.scalar == n_y);
  CHECK(scalar.batched == 0);

  double worst_elastic = 0, worst_sliding = 0;
  for (int k = 0; k < pairs; ++k) {
    CAPTURE(k);
    const double w_rel = (x->sim.angular_velocity(x->a[k]) - x->sim.angular_velocity(x->b[k])).z();
    // rebound (e = 1) and spins: the rolling torque is internal, w_a + w_b stays 0
    CHECK(x->sim.velocity(x->a[k]).x() == doctest::Approx(-0.5 * x->v[k]).epsilon(2e-3));
    CHECK(std::abs((x->sim.angular_velocity(x->a[k]) + x->sim.angular_velocity(x->b[k])).z()) <= 1e-9 * x->w[k]);
    if (k % 2 == 0) {
      // Omega t_c = pi: reversed. The contact's ends fall between steps, but there theta and
      // M vanish (both ~ sin(pi t / t_c)) and w_rel is stationary, so timing costs only
      // O((Omega dt)^2) = 2.5e-6, the Verlet scheme O(dt^2) likewise: 1e-5 asserted (a law
      // that lost its history would leave w_rel about unchanged, an error of 2).
      worst_elastic = std::max(worst_elastic, std::abs(w_rel / -x->w[k] - 1.0));
      CHECK(w_rel == doctest::Approx(-x->w[k]).epsilon(1e-5));
    } else {
      // At the cap in every step, each step's angular kick is mu_r R* times its normal kick, so
      // the drop of w_rel is (2/I) mu_r R* J_n = 2.5 mu_r |dv_a| / r with dv_a the sphere's
      // measured velocity change, to the round-off of 2000 kicks (~1e-13; 1e-9 asserted; a
      // slider that lets the spring overshoot the cap, or a cap with another radius, is off by
      // O(1)). With |dv_a| = v (e = 1, checked above to 2e-3) that is 2.5 mu_r v / r.
      const double drop = x->w[k] - w_rel;
      const double dv = std::abs(x->sim.velocity(x->a[k]).x() - 0.5 * x->v[k]);
      worst_sliding = std::max(worst_sliding, std::abs(drop / (2.5 * mu_r * dv / radius) - 1.0));
      CHECK(drop == doctest::Approx(2.5 * mu_r * dv / radius).epsilon(1e-9));
    }
  }
  MESSAGE("elastic regime: worst relative error of the reversed spin ", worst_elastic,
          "; slider regime: worst relative error of the spin drop ", worst_sliding);
  same_trajectory(*x, *y, 1e-10);
}

TEST_CASE("a whole user ContactModel with a State<T> runs batched and counts its contacts' steps") {
  using Sim = Simulation<CountingSpring, VelocityVerlet, VerletList<CellGrid>>;
  const double k = 50.0, v = 0.02;
  const double m = 4.0 / 3.0 * pi * radius * radius * radius * glassy.density, m_eff = 0.5 * m;
  const double duration = pi * std::sqrt(m_eff / k), dt = duration / 2000;
  const auto run = [&](KernelPolicy kernel, Lanes& lanes) {
    Config cfg{.dt = dt};
    cfg.kernel = kernel;
    auto row = std::make_unique<Row<Sim>>(cfg, CountingSpring{k, &lanes}, PairProperties{}, v,
                                          +[](int) { return 0.0; });
    std::vector<int> touching(pairs, 0);
    std::size_t contact_steps = 0;
    std::map<std::pair<std::uint64_t, std::uint64_t>, int> pair_of;
    for (int q = 0; q < pairs; ++q) {
      const std::uint64_t ia = to_underlying(row->a[q]), ib = to_underlying(row->b[q]);
      pair_of[{std::min(ia, ib), std::max(ia, ib)}] = q;
    }
    bool counts_match = true;
    for (int s = 0; s < 4000; ++s) {
      row->sim.step();
      contact_steps += row->sim.pair_contact_count();
      const std::vector<bool> now = row->touching();
      for (int q = 0; q < pairs; ++q) touching[q] += now[q] ? 1 : 0;
      // each active contact's history: exactly the steps its pair has touched so far
      for (const auto& e : row->sim.pair_histories().active_entries()) {
        const auto it = pair_of.find({std::min(e.key.a, e.key.b), std::max(e.key.a, e.key.b)});
        REQUIRE(it != pair_of.end());
        counts_match = counts_match && now[it->second] && e.history.steps == touching[it->second];
      }
    }
    CHECK(counts_match);
    CHECK(row->sim.pair_contact_count() == 0);
    return std::tuple{std::move(row), touching, contact_steps};
  };
  Lanes batched, scalar;
  const auto [x, touching, n_x] = run(KernelPolicy::simd, batched);
  const auto [y, touching_y, n_y] = run(KernelPolicy::scalar, scalar);
  CHECK(x->sim.kernel_in_use() == KernelPolicy::simd);
  CHECK(y->sim.kernel_in_use() == KernelPolicy::scalar);
  MESSAGE("counting model: ", n_x, " contact-steps; simd run ", batched.batched, " batched lanes, ", batched.scalar,
          " scalar; contact ", touching[0] * dt, " s (theory ", duration, ")");
  CHECK(n_x > 0);
  CHECK(batched.batched == n_x);
  CHECK(batched.scalar == 0);
  CHECK(scalar.scalar == n_y);
  CHECK(scalar.batched == 0);
  for (int q = 0; q < pairs; ++q) {
    CAPTURE(q);
    // the contact starts and ends between steps: O(dt / duration) = 5e-4, so 2e-3 asserted
    CHECK(touching[q] * dt == doctest::Approx(duration).epsilon(2e-3));
    CHECK(touching[q] == touching_y[q]);
    // elastic rebound: velocities reversed
    CHECK(x->sim.velocity(x->a[q]).x() == doctest::Approx(-0.5 * x->v[q]).epsilon(1e-3));
    CHECK(x->sim.velocity(x->b[q]).x() == doctest::Approx(0.5 * x->v[q]).epsilon(1e-3));
  }
  same_trajectory(*x, *y, 1e-10);
}
