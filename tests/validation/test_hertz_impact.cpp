// SPDX-License-Identifier: MIT
// Elastic normal impact against Hertz theory: Chung & Ooi (2011) Granular Matter 13:643,
// doi:10.1007/s10035-011-0277-0, test 1 (two identical spheres) and test 2 (a sphere on a rigid
// plane), compared with the closed forms of Johnson (1985) sect. 11.1 (support/hertz_theory.hpp).
// Materials and sizes (from Chung & Ooi's tables as we use them; the comparison is with the
// closed form for exactly these values, so it does not hinge on them):
//   glass           E = 48 GPa,  nu = 0.20, rho = 2800 kg/m^3
//   limestone       E = 20 GPa,  nu = 0.25, rho = 2500 kg/m^3
//   aluminium oxide E = 380 GPa, nu = 0.23, rho = 4000 kg/m^3
//   cast iron       E = 100 GPa, nu = 0.25, rho = 7000 kg/m^3
//   test 1: R = 0.010 m, each sphere at 10 m/s (relative speed 20 m/s)
//   test 2: R = 0.10 m, 0.2 m/s onto a rigid plane (E_wall = 1e25 Pa: E* = E/(1-nu^2) to 1e-14)
// All four materials run in both tests. e = 1 (no damping), NoFriction, no gravity.
// Tolerance: the acceptance bound is 1%; at dt = t_c/2000 velocity Verlet's error is O((dt/t_c)^2)
// ~ 1e-6 and sampling the maximum at discrete steps costs (pi dt/t_c)^2/8 ~ 3e-7, so we assert
// that 1% AND a 0.1% bound that a wrong constant (4/3, sqrt(R*), m*) would break by
// an order of magnitude. The duration is interpolated at the first/last touching step.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include "support/hertz_theory.hpp"
#include "support/impact.hpp"

#include <string>

using namespace granule;
using namespace granule::test;

namespace {
struct NamedMaterial {
  std::string name;
  Material m;
};
const NamedMaterial chung_ooi_materials[] = {
    {"glass", {48e9, 0.20, 2800}},
    {"limestone", {20e9, 0.25, 2500}},
    {"aluminium oxide", {380e9, 0.23, 4000}},
    {"cast iron", {100e9, 0.25, 7000}},
};

void check_against_hertz(const ImpactResult& r, double speed) {
  const double d = hertz_max_overlap(r.m_eff, r.r_eff, r.e_eff, speed);
  const double f = hertz_max_force(r.m_eff, r.r_eff, r.e_eff, speed);
  const double t = hertz_duration(r.m_eff, r.r_eff, r.e_eff, speed);
  const double ed = std::abs(r.max_overlap / d - 1), ef = std::abs(r.max_force / f - 1),
               et = std::abs(r.duration / t - 1);
  MESSAGE("delta_max ", r.max_overlap, " (theory ", d, ", rel err ", ed, "), F_max ", r.max_force,
          " (", f, ", ", ef, "), t_c ", r.duration, " (", t, ", ", et, ")");
  CHECK(ed < 0.01);
  CHECK(ef < 0.01);
  CHECK(et < 0.01);
  CHECK(ed < 1e-3);
  CHECK(ef < 1e-3);
  CHECK(et < 1e-3);
  // the rebound of an undamped impact is elastic (e = 1): energy is conserved to O(dt^2)
  CHECK(r.rebound_normal / speed == doctest::Approx(1.0).epsilon(1e-4));
}
}  // namespace

TEST_CASE("the Hertz duration constant is 2.9432 (Johnson 1985 eq. 11.24)") {
  // 2 int_0^1 (1-x^2.5)^-1/2 dx by the midpoint rule with the singularity at x = 1 removed by
  // x = 1 - u^2 (independent of the Gamma-function form used in hertz_theory.hpp).
  double s = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const double u = (k + 0.5) / n, x = 1 - u * u;
    s += 2 * u / std::sqrt(1 - std::pow(x, 2.5)) / n;
  }
  CHECK(2 * s == doctest::Approx(hertz_duration_constant()).epsilon(1e-6));
  CHECK(hertz_duration_constant() == doctest::Approx(2.9432).epsilon(1e-4));
  // and the material-constant form 2.868 (m*^2/(R* E*^2 v))^(1/5)
  const double m = 1.3, r = 0.02, e = 3e10, v = 1.7;
  CHECK(hertz_duration(m, r, e, v) ==
        doctest::Approx(2.9432 * std::pow(15.0 / 16.0, 0.4) * std::pow(m * m / (r * e * e * v), 0.2))
            .epsilon(1e-4));
}

TEST_CASE("Chung & Ooi test 1: elastic impact of two identical spheres matches Hertz theory") {
  using Model = Contact<Hertz, NoFriction, NoRolling>;
  for (const auto& nm : chung_ooi_materials) {
    CAPTURE(nm.name);
    ImpactSetup s{.sphere = nm.m, .radius = 0.010, .speed = 20.0, .pair = {1.0, 0.0, 0.0}};
    const ImpactResult r = run_impact<Model>(s);
    check_against_hertz(r, s.speed);
    // the measured duration tells the effective mass m* = m/2 of two identical spheres apart
    // from the particle mass m (t_c ~ m*^(2/5): 2^0.4 = 1.32, far outside the 1e-3 above)
    const double t_full_mass = hertz_duration(r.mass, r.r_eff, r.e_eff, s.speed);
    CHECK(std::abs(r.duration / t_full_mass - 1) > 0.2);
  }
}

TEST_CASE("Chung & Ooi test 2: elastic impact of a sphere on a rigid plane matches Hertz theory") {
  using Model = Contact<Hertz, NoFriction, NoRolling>;
  for (const auto& nm : chung_ooi_materials) {
    CAPTURE(nm.name);
    ImpactSetup s{.sphere = nm.m, .wall = rigid, .against_wall = true, .radius = 0.10, .speed = 0.2,
                  .pair = {1.0, 0.0, 0.0}};
    const ImpactResult r = run_impact<Model>(s);
    CHECK(r.e_eff == doctest::Approx(nm.m.young / (1 - nm.m.poisson * nm.m.poisson)).epsilon(1e-12));
    check_against_hertz(r, s.speed);
  }
}

TEST_CASE("e = 1: total energy (kinetic + Hertz elastic) drifts less than 0.1% over an impact") {
  // Elastic energy 8/15 E* sqrt(R*) delta^(5/2) (Johnson 1985 eq. 11.22 integrated). Velocity
  // Verlet is symplectic: the energy error is bounded and O(dt^2); at t_c/200 (coarser than
  // above, so the test has teeth) it stays far below the 0.1% bound.
  using Model = Contact<Hertz, NoFriction, NoRolling>;
  const Material glass = chung_ooi_materials[0].m;
  SUBCASE("sphere-sphere") {
    const ImpactResult r = run_impact<Model>({.sphere = glass, .radius = 0.01, .speed = 20.0,
                                              .pair = {1.0, 0, 0}, .steps_per_contact = 200});
    MESSAGE("energy drift sphere-sphere ", r.energy_drift);
    CHECK(r.energy_drift < 1e-3);
    // velocity Verlet's energy error is second order: halving dt divides the drift by ~4
    // (between 3 and 5.5 allows for the sampling of the maximum; a first-order scheme gives 2)
    const ImpactResult fine = run_impact<Model>({.sphere = glass, .radius = 0.01, .speed = 20.0,
                                                 .pair = {1.0, 0, 0}, .steps_per_contact = 400});
    MESSAGE("drift ratio dt / (dt/2) ", r.energy_drift / fine.energy_drift);
    CHECK(r.energy_drift / fine.energy_drift > 3.0);
    CHECK(r.energy_drift / fine.energy_drift < 5.5);
  }
  SUBCASE("sphere-wall") {
    const ImpactResult r = run_impact<Model>({.sphere = glass, .wall = rigid, .against_wall = true,
                                              .radius = 0.1, .speed = 0.2, .pair = {1.0, 0, 0},
                                              .steps_per_contact = 200});
    MESSAGE("energy drift sphere-wall ", r.energy_drift);
    CHECK(r.energy_drift < 1e-3);
  }
}
