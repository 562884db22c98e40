// SPDX-License-Identifier: MIT
// Cohesion: the LIGGGHTS-identical laws Sjkr and Sjkr2 (Contact's fourth slot) against LIGGGHTS
// 3.8 runs of the same three spheres (tests/data/liggghts_cohesion: set-up forces and a
// 2000-step run), and the JKR normal law (contact/jkr.hpp) against Johnson, Kendall & Roberts
// (1971): the force-overlap curve (their eqs. for a(F) and dn(a), here in the parametric form
// dn(a), F(a)), the pull-off force 3/2 pi w R*, the neck breaking at dn_c = -3/4 (pi^2 w^2 R* /
// E*^2)^(1/3) with F = -5/9 F_c, and no attraction before the first touch. Also: the scalar and
// batched kernels agree, the neck state is checkpointed, the tangential spring is released
// while apart, and the errors for missing or bad cohesion properties.
#include <granule/granule.hpp>
#include <granule/io/checkpoint.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace granule;

namespace {

/// One line of a LIGGGHTS dump of the reference runs: id type x y z radius, then 3 or 6 values.
struct CohesionDumpRow {
  int id = 0, type = 0;
  double x[3]{}, r = 0, a[3]{}, b[3]{};
};

/// The last snapshot of a LIGGGHTS dump written by tests/data/liggghts_cohesion/in.coh*.
std::vector<CohesionDumpRow> read_cohesion_dump(const std::string& name, int values) {
  std::ifstream in(std::string(GRANULE_TEST_FIXTURES_DIR) + "/liggghts_cohesion/" + name);
  REQUIRE_MESSAGE(in.good(), "cannot read ", name);
  std::vector<CohesionDumpRow> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("ITEM: ATOMS", 0) == 0) {
      rows.clear();
      for (int k = 0; k < 3 && std::getline(in, line); ++k) {
        std::istringstream ls(line);
        CohesionDumpRow row;
        ls >> row.id >> row.type >> row.x[0] >> row.x[1] >> row.x[2] >> row.r >> row.a[0] >> row.a[1] >> row.a[2];
        if (values == 6) ls >> row.b[0] >> row.b[1] >> row.b[2];
        REQUIRE(!ls.fail());
        rows.push_back(row);
      }
    }
  }
  REQUIRE(rows.size() == 3);
  return rows;
}

/// The reference case of tests/data/liggghts_cohesion: three spheres of pair.data, the plane
/// z = 0 of material 1, with or without the initial velocities of in.cohrun.
template <class Cohesion>
struct CohesionCase {
  using Model = Contact<Hertz, Mindlin, NoRolling, Cohesion>;
  Simulation<Model, VelocityVerlet, VerletList<CellGrid>> sim;
  std::vector<ParticleId> p;
  CohesionCase(bool moving, KernelPolicy kernel) : sim({.dt = 1e-7, .timestep_warning = false, .kernel = kernel}) {
    const MaterialId m1 = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 2500});
    const MaterialId m2 = sim.add_material({.young = 2e7, .poisson = 0.25, .density = 2500});
    const auto pair = [](double k) {
      return PairProperties{.restitution = 0.5, .sliding = 0.5}.set("cohesion_energy_density", k);
    };
    sim.set_pair(m1, m1, pair(3e5));
    sim.set_pair(m1, m2, pair(2e5));
    sim.set_pair(m2, m2, pair(1e5));
    sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m1);
    const Vec3 v1 = moving ? Vec3{0.02, -0.01, 0} : Vec3::Zero(), v2 = moving ? Vec3{-0.03, 0, 0.01} : Vec3::Zero(),
               v3 = moving ? Vec3{0.01, 0, -0.05} : Vec3::Zero(), w1 = moving ? Vec3{0, 0, 5} : Vec3::Zero();
    p.push_back(sim.add_particle({.position = {0, 0, 0.003}, .velocity = v1, .angular_velocity = w1, .radius = 0.001,
                                  .material = m1}));
    p.push_back(sim.add_particle({.position = {0.00155, 0.0003, 0.0032}, .velocity = v2, .radius = 0.0006,
                                  .material = m2}));
    p.push_back(sim.add_particle({.position = {0.005, 0, 0.00098}, .velocity = v3, .radius = 0.001, .material = m1}));
  }
};

template <class Cohesion>
void check_setup_forces(const char* file) {
  const auto ref = read_cohesion_dump(file, 3);
  for (const KernelPolicy kernel : {KernelPolicy::scalar, KernelPolicy::simd}) {
    CAPTURE(to_string(kernel));
    CohesionCase<Cohesion> c(false, kernel);
    c.sim.prepare();
    for (int k = 0; k < 3; ++k) {
      const Vec3 f = c.sim.force(c.p[k]);
      const double scale = Vec3(ref[k].a[0], ref[k].a[1], ref[k].a[2]).norm();
      for (int d = 0; d < 3; ++d) {
        CAPTURE(k);
        CAPTURE(d);
        // the same formulas in another order of operations: round-off of a few terms of
        // 1e-2..1e-3 N, far below 1e-11 of the force (a missing cohesion term is 20-100 %)
        CHECK(std::abs(f[d] - ref[k].a[d]) <= 1e-11 * scale);
      }
    }
  }
}

}  // namespace

TEST_CASE("Sjkr and Sjkr2: the set-up forces of LIGGGHTS 3.8 `cohesion sjkr` / `sjkr2`, pair and wall") {
  check_setup_forces<Sjkr>("forces_sjkr.txt");
  check_setup_forces<Sjkr2>("forces_sjkr2.txt");
  // the cohesion terms are large in this case: without them the pair force on sphere 1 is
  // 2x (sjkr) to 6x (sjkr2, of the other sign) what LIGGGHTS gives
  CohesionCase<NoCohesion> bare(false, KernelPolicy::scalar);
  bare.sim.prepare();
  for (const char* file : {"forces_sjkr.txt", "forces_sjkr2.txt"}) {
    const auto ref = read_cohesion_dump(file, 3);
    CHECK(std::abs(bare.sim.force(bare.p[0]).x() - ref[0].a[0]) > 0.5 * std::abs(ref[0].a[0]));
  }
}

TEST_CASE("Sjkr and Sjkr2: 2000 steps as LIGGGHTS 3.8 (positions, velocities, spins)") {
  for (const auto& [file, sjkr2] : {std::pair{"run_sjkr.txt", false}, std::pair{"run_sjkr2.txt", true}}) {
    CAPTURE(file);
    const auto ref = read_cohesion_dump(file, 6);
    const auto check = [&](auto& c) {
      c.sim.run(2000);
      for (int k = 0; k < 3; ++k) {
        CAPTURE(k);
        // Tolerances: the same physics and integrator; measured here 3e-21 m of position,
        // 7e-17 m/s and 1e-13 rad/s (the dump's 17 digits and round-off), both kernels. The
        // limits leave ~1000 ulps for another instruction set's roots; a cohesion law off by
        // 1e-6 of its force (4e-8 N on 1e-5 kg for 0.2 ms) moves sphere 3 by ~1e-10 m, 1e-6 m/s.
        for (int d = 0; d < 3; ++d) {
          CHECK(std::abs(c.sim.position(c.p[k])[d] - ref[k].x[d]) < 1e-15);
          CHECK(std::abs(c.sim.velocity(c.p[k])[d] - ref[k].a[d]) < 1e-13);
          CHECK(std::abs(c.sim.angular_velocity(c.p[k])[d] - ref[k].b[d]) < 1e-10);
        }
      }
    };
    for (const KernelPolicy kernel : {KernelPolicy::scalar, KernelPolicy::simd}) {
      CAPTURE(to_string(kernel));
      if (sjkr2) {
        CohesionCase<Sjkr2> c(true, kernel);
        check(c);
      } else {
        CohesionCase<Sjkr> c(true, kernel);
        check(c);
      }
    }
  }
}

TEST_CASE("Sjkr: tangential_reduce puts the cohesive force into the Coulomb limit") {
  // A sphere pressed by cohesion onto a plane, dragged sideways: with tangential_reduce off the
  // friction limit is mu |F_hertz| (LIGGGHTS' default), on it is mu |F_hertz + F_coh|.
  const auto drag = [](bool reduce) {
    using Model = Contact<Hertz, Mindlin, NoRolling, Sjkr>;
    Model model;
    model.cohesion.tangential_reduce = reduce;
    Simulation<Model, VelocityVerlet, BruteForce> sim({.dt = 1e-7, .timestep_warning = false}, model);
    const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 2500});
    sim.set_pair(m, m, PairProperties{.restitution = 0.5, .sliding = 0.5}.set("cohesion_energy_density", 3e5));
    sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
    // far into sliding: 1 m/s for 1000 steps = 0.1 mm of tangential displacement
    const ParticleId p = sim.add_particle({.position = {0, 0, 0.00098}, .velocity = {1, 0, 0}, .radius = 0.001,
                                           .material = m});
    sim.prepare();
    const double fz = sim.force(p).z();
    sim.run(1000);
    return std::pair{sim.force(p).x(), fz};
  };
  const auto [ft_off, fz] = drag(false);
  const auto [ft_on, fz_on] = drag(true);
  CHECK(fz == fz_on);  // the normal force on the body is the same
  CHECK(ft_off < 0.0);
  CHECK(ft_on < 0.0);
  CHECK(std::abs(ft_on) != doctest::Approx(std::abs(ft_off)).epsilon(1e-3));
}

namespace {
// JKR test material: soft spheres so that adhesion matters (E* = 5.5e6 Pa, w = 0.5 J/m^2,
// R* = 0.5 mm: F_c = 1.18 mN, dn_c = -2.6 um, a0 = 68 um)
constexpr double jkr_r = 1e-3, jkr_w = 0.5;
const Material jkr_mat{1e7, 0.3, 2500};

MaterialPair jkr_pair(const PairProperties& pp) { return MaterialPair{jkr_mat, jkr_mat, pp}; }
PairProperties jkr_props() { return PairProperties{.restitution = 0.5, .sliding = 0.5}.set("work_of_adhesion", jkr_w); }

ContactGeometry<double> static_pair_geometry(double overlap) {
  ContactGeometry<double> g{};
  g.normal = Vec3::UnitX();
  g.overlap = overlap;
  g.r_eff = 0.5 * jkr_r;
  g.m_eff = 0.5 * (4.0 / 3.0 * pi * jkr_r * jkr_r * jkr_r * jkr_mat.density);
  g.arm_i = g.arm_j = jkr_r - 0.5 * overlap;
  g.rolling_radius = g.r_eff;
  g.normal_velocity = 0.0;
  g.tangential_velocity = g.relative_angular_velocity = Vec3::Zero();
  g.dt = 1e-7;
  return g;
}
}  // namespace

TEST_CASE("Jkr: the force-overlap curve of Johnson, Kendall & Roberts (1971)") {
  const Jkr law;
  const Jkr::Params p = law.make_params(jkr_pair(jkr_props()));
  const double e = effective_young(jkr_mat, jkr_mat), rs = 0.5 * jkr_r;
  // JKR in parametric form: for a contact radius a, dn = a^2/R* - sqrt(2 pi w a / E*) and
  // F = 4 E* a^3 / (3 R*) - sqrt(8 pi w E* a^3) (Johnson 1985, eqs. 5.37-5.40). The stable
  // branch is a >= a_c with a_c^(3/2) = sqrt(2 pi w / E*) R* / 4 (d dn / da = 0).
  const double a_c = std::pow(std::sqrt(2 * pi * jkr_w / e) * rs / 4, 2.0 / 3.0);
  double worst = 0.0;
  for (double x = 1.001; x < 1e3; x *= 1.05) {
    const double a = a_c * x;
    const double dn = a * a / rs - std::sqrt(2 * pi * jkr_w * a / e);
    const double f = 4 * e * a * a * a / (3 * rs) - std::sqrt(8 * pi * jkr_w * e * a * a * a);
    Jkr::History h{1.0};  // a neck that has formed
    const NormalForce<double> fn = law.force(static_pair_geometry(dn), p, h);
    const double scale = std::max(std::abs(f), 1.5 * pi * jkr_w * rs);
    worst = std::max(worst, std::abs(fn.total - f) / scale);
    CHECK(Jkr::contact_radius(dn, rs, p.c) == doctest::Approx(a).epsilon(1e-9));
    CHECK(fn.elastic == doctest::Approx(4 * e * a * a * a / (3 * rs)).epsilon(1e-9));
    CHECK(fn.kt == doctest::Approx(8 * effective_shear(jkr_mat, jkr_mat) * a).epsilon(1e-9));
  }
  // closed-form root against the parametric curve: round-off of the Cardano/Ferrari solution,
  // amplified near the branch end where dn(a) is flat (a = 1.001 a_c: d a / d dn ~ 1/sqrt)
  MESSAGE("JKR force-overlap curve: worst relative error ", worst);
  CHECK(worst < 1e-9);
}

TEST_CASE("Jkr: pull-off force 3/2 pi w R*, break at dn_c with -5/9 F_c, no attraction before touch") {
  const Jkr law;
  const Jkr::Params p = law.make_params(jkr_pair(jkr_props()));
  const double e = effective_young(jkr_mat, jkr_mat), rs = 0.5 * jkr_r;
  const double f_c = 1.5 * pi * jkr_w * rs;
  const double dn_c = -0.75 * std::cbrt(pi * pi * jkr_w * jkr_w * rs / (e * e));
  // the least force along the curve (force control) is -F_c: sampled in dn every 1e-3 |dn_c|
  // from dn_c up; near the minimum F is quadratic in dn, so the sample misses it by < 1e-5 F_c
  double f_min = 0.0;
  for (int k = 0; k <= 4000; ++k) {
    Jkr::History h{1.0};
    f_min = std::min(f_min, law.force(static_pair_geometry(dn_c * (1.0 - 1e-3 * k)), p, h).total);
  }
  CHECK(f_min == doctest::Approx(-f_c).epsilon(1e-5));
  // at the break point F = -5/9 F_c (a = a_c); beyond it, no force and the neck state cleared
  {
    Jkr::History h{1.0};
    CHECK(law.force(static_pair_geometry(dn_c * (1 - 1e-9)), p, h).total ==
          doctest::Approx(-5.0 / 9.0 * f_c).epsilon(1e-4));  // (a ~ sqrt(dn - dn_c) there)
    CHECK(h.bonded == 1.0);
    const NormalForce<double> gone = law.force(static_pair_geometry(dn_c * (1 + 1e-9)), p, h);
    CHECK(gone.total == 0.0);
    CHECK(gone.kt == 0.0);
    CHECK(h.bonded == 0.0);
  }
  // approaching spheres within the range do not attract before they touch
  Jkr::History fresh;
  CHECK(law.force(static_pair_geometry(0.5 * dn_c), p, fresh).total == 0.0);
  CHECK(fresh.bonded == 0.0);
  CHECK(law.force(static_pair_geometry(1e-9), p, fresh).total < 0.0);  // touched: adhesive at once
  CHECK(fresh.bonded == 1.0);
  // the range Simulation asks for covers the largest R* (a wall contact: R* = r)
  CHECK(law.range(p, jkr_r) == doctest::Approx(0.75 * std::cbrt(pi * pi * jkr_w * jkr_w * jkr_r / (e * e))));
}

TEST_CASE("Jkr in a Simulation: a neck pulled apart breaks at dn_c; scalar and batched agree; checkpoint") {
  // Two spheres touching at rest, then pulled apart at 1 mm/s each: the force follows the JKR
  // curve and vanishes past dn_c. Run with both kernels and with a checkpoint half-way.
  const double e = effective_young(jkr_mat, jkr_mat), rs = 0.5 * jkr_r;
  const double dn_c = -0.75 * std::cbrt(pi * pi * jkr_w * jkr_w * rs / (e * e));
  using Model = Contact<Jkr, Mindlin, Cdt>;
  struct Pull {
    Simulation<Model, VelocityVerlet, VerletList<CellGrid>> sim;
    ParticleId a, b;
    explicit Pull(KernelPolicy k) : sim({.dt = 1e-7, .timestep_warning = false, .kernel = k}) {
      const MaterialId m = sim.add_material(jkr_mat);
      sim.set_pair(m, m, jkr_props());
      a = sim.add_particle({.position = {0, 0, 0}, .radius = jkr_r, .material = m});
      b = sim.add_particle({.position = {2 * jkr_r - 1e-6, 0, 0}, .radius = jkr_r, .material = m});
    }
    double overlap() const { return 2 * jkr_r - (sim.position(b) - sim.position(a)).norm(); }
  };
  const auto pull = [&](Pull& s, int steps, double& last_overlap_with_force) {
    for (int k = 0; k < steps; ++k) {
      s.sim.set_velocity(s.a, {-1e-3, 0, 0});  // displacement control: prescribed velocities
      s.sim.set_velocity(s.b, {1e-3, 0, 0});
      s.sim.step();
      if (s.sim.force(s.b).x() != 0.0) last_overlap_with_force = s.overlap();
    }
  };
  double last_scalar = 1, last_simd = 1, last_resumed = 1;
  Pull scalar(KernelPolicy::scalar), simd(KernelPolicy::simd);
  pull(scalar, 40000, last_scalar);  // 8 um of separation in all: well past dn_c = -2.6 um
  pull(simd, 10000, last_simd);      // 2 um: overlap -1 um, the neck holds
  const std::vector<std::byte> image = checkpoint_bytes(simd.sim);
  CHECK(simd.sim.force(simd.b).x() < 0.0);  // still held by the neck (attractive on b: -x)
  Pull resumed(KernelPolicy::simd);
  restore_checkpoint_bytes(resumed.sim, image);
  last_resumed = last_simd;
  pull(simd, 30000, last_simd);
  pull(resumed, 30000, last_resumed);
  CHECK(resumed.sim.position(resumed.b) == simd.sim.position(simd.b));
  CHECK(last_resumed == last_simd);
  // the last overlap with a force lies within one step's separation (2e-10 m) of dn_c
  CHECK(last_scalar == doctest::Approx(dn_c).epsilon(1e-3));
  CHECK(last_simd == doctest::Approx(last_scalar).epsilon(1e-6));
  CHECK(scalar.sim.force(scalar.b).norm() == 0.0);
  CHECK(scalar.sim.position(scalar.b).x() == doctest::Approx(simd.sim.position(simd.b).x()).epsilon(1e-12));
}

TEST_CASE("Jkr: no tangential spring gathered while apart before touch (Mindlin released at kt = 0)") {
  // Two spheres sliding past each other within the JKR range but not touching for 1000 steps,
  // then brought into contact: the tangential force at the first touching step is that of a
  // fresh contact (v_t dt of one step), not of the displacement gathered while apart.
  using Model = Contact<Jkr, Mindlin, NoRolling>;
  Model model;
  model.normal.tangential_damping = false;  // the spring alone
  Simulation<Model, VelocityVerlet, BruteForce> sim({.dt = 1e-7, .timestep_warning = false}, model);
  const MaterialId m = sim.add_material(jkr_mat);
  sim.set_pair(m, m, jkr_props());
  const ParticleId a = sim.add_particle({.position = {0, 0, 0}, .radius = jkr_r, .material = m});
  const ParticleId b = sim.add_particle({.position = {2 * jkr_r + 1e-6, 0, 0}, .radius = jkr_r, .material = m});
  for (int k = 0; k < 1000; ++k) {
    sim.set_velocity(a, Vec3::Zero());
    sim.set_velocity(b, {0, 0.01, 0});  // 1 um of tangential travel while apart
    sim.step();
    REQUIRE(sim.force(b).norm() == 0.0);
  }
  CHECK(sim.pair_contact_count() == 1);  // within the range: a contact record, without force
  sim.set_position(b, sim.position(b) - Vec3{2e-6, 0, 0});  // now overlapping by 1 um
  sim.set_velocity(b, {0, 0.01, 0});
  sim.step();
  const double ft = std::abs(sim.force(b).y());
  // fresh contact: kt |s| with s = v_t dt = 1e-9 m, kt = 8 G* a ~ 6e2 N/m: ~6e-7 N; with the
  // 1e-6 m gathered while apart it would be ~6e-4 N (or the Coulomb limit, ~5e-4 N)
  CHECK(ft > 0.0);
  CHECK(ft < 1e-5);
}

TEST_CASE("cohesion laws: missing or bad properties are clear errors") {
  {
    Simulation<Contact<Hertz, Mindlin, NoRolling, Sjkr>, VelocityVerlet, BruteForce> sim({.dt = 1e-7});
    const MaterialId m = sim.add_material(jkr_mat);
    sim.set_pair(m, m, {.restitution = 0.5, .sliding = 0.5});
    sim.add_particle({.position = {0, 0, 0}, .radius = jkr_r, .material = m});
    CHECK_THROWS_WITH_AS(sim.step(), doctest::Contains("cohesion_energy_density"), InputError);
    sim.set_pair(m, m, PairProperties{.restitution = 0.5}.set("cohesion_energy_density", -1.0));
    CHECK_THROWS_WITH_AS(sim.step(), doctest::Contains(">= 0"), InputError);
  }
  const Jkr law;
  CHECK_THROWS_WITH_AS((void)law.make_params(jkr_pair({.restitution = 0.5})), doctest::Contains("work_of_adhesion"),
                       InputError);
  CHECK_THROWS_WITH_AS((void)law.make_params(jkr_pair(PairProperties{.restitution = 0.5}.set("work_of_adhesion", 0.0))),
                       doctest::Contains("Hertz"), InputError);
  // the model names and traits
  CHECK(Contact<Hertz, Mindlin, Cdt, Sjkr2>::name() == "hertz+mindlin+cdt+sjkr2");
  CHECK(Contact<Hertz, Mindlin, Cdt>::name() == "hertz+mindlin+cdt");
  static_assert(Contact<Hertz, Mindlin, Cdt, Sjkr>::is_cohesive && Contact<Jkr, Mindlin, Cdt>::is_cohesive);
  static_assert(!Contact<Hertz, Mindlin, Cdt>::is_cohesive);
  static_assert(BatchedContactModel<Contact<Hertz, Mindlin, Cdt, Sjkr>> && BatchedContactModel<Contact<Jkr, Mindlin, Epsd>>);
  static_assert(RangedContactModel<Contact<Jkr, Mindlin, Cdt>> && !RangedContactModel<Contact<Hertz, Mindlin, Cdt, Sjkr>>);
  // the default slot costs nothing: the stock model's parameters are the three laws' only
  static_assert(sizeof(Contact<Hertz, Mindlin, Cdt>::Params) ==
                sizeof(Hertz::Params) + sizeof(Mindlin::Params) + sizeof(Cdt::Params));
}
