// SPDX-License-Identifier: MIT
// Achieved normal coefficient of restitution of Hertz and Hooke (LIGGGHTS 3.8 src/normal_model_
// hertz.h, normal_model_hooke.h), sphere-sphere and sphere-wall, e in {0.3, 0.5, 0.9}.
// Reference values:
//  * Hooke: a linear spring-dashpot gives exactly e = exp(-pi zeta / sqrt(1 - zeta^2)) when the
//    contact ends at zero overlap (limitForce off), the relation LIGGGHTS' gamma_n inverts
//    (e.g. Schwager & Poeschel 2007 Phys. Rev. E 75:051304 for the caveats when clipped).
//  * Hertz: the damped Hertz law m x'' = -kn(x) x - gamma_n(x) x' with gamma_n ~ x^(1/4) gives a
//    velocity-independent restitution that is a function of beta alone (Tsuji et al. 1992,
//    Powder Technol. 71:239; Antypov & Elliott 2011 EPL 94:50004). We integrate that ODE
//    independently with RK4 at dt/50 (support/hertz_theory.hpp) as the reference; with
//    LIGGGHTS' constant 2 sqrt(5/6) it reproduces the input e (measured: |e_ODE - e| < 1e-5),
//    so "within 1% of the input" holds for Hertz too and is asserted as such.
//  * Clipped (limit_force): once the damped force would turn attractive it is zero and the sphere
//    leaves with the velocity it has then; e rises above the input (0.3 -> 0.397). The reference
//    is the same RK4 integration with the force clipped at zero.
// Tolerances: 1% against the input e (the acceptance bound); 1e-3 against the ODE, since at
// dt = t_c/4000 velocity Verlet resolves the contact to O((dt/t_c)^2) and the non-smooth start
// of the force (kn ~ sqrt(x), gamma ~ x^(1/4)) costs O(dt/t_c) ~ 2.5e-4 (measured deviations
// below 3e-4 for Hooke, 4e-5 for Hertz).
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include "support/hertz_theory.hpp"
#include "support/impact.hpp"

#include <cmath>

using namespace granule;
using namespace granule::test;

namespace {
const Material glass{48e9, 0.20, 2800};
}  // namespace

TEST_CASE_TEMPLATE("default (no clipping): achieved restitution equals the input e", Law, Hertz,
                   Hooke) {
  for (double e : {0.3, 0.5, 0.9}) {
    for (bool wall : {false, true}) {
      CAPTURE(e);
      CAPTURE(wall);
      const ImpactSetup s{.sphere = glass, .wall = rigid, .against_wall = wall, .radius = 0.01,
                          .speed = 1.0, .pair = {e, 0, 0}, .steps_per_contact = 4000};
      const ImpactResult r = run_impact<Contact<Law>>(s);
      const double achieved = r.rebound_normal / s.speed;
      MESSAGE(Law::name, " e_in ", e, (wall ? " wall" : " pair"), " e_achieved ", achieved,
              " min F_n ", r.min_force);
      CHECK(achieved == doctest::Approx(e).epsilon(0.01));
      CHECK(achieved == doctest::Approx(e).epsilon(1e-3));
      // limitForce off: the damped force does turn attractive at the end of the contact
      CHECK(r.min_force < 0.0);
    }
  }
}

TEST_CASE("Hertz restitution: the independent ODE integration agrees with the input e") {
  // The reference itself, checked: e from RK4 at two step sizes agrees to 1e-5 with the input.
  const double m = 1e-2, r = 5e-3, E = 2.5e10;
  for (double e : {0.3, 0.5, 0.9}) {
    const double tc = hertz_duration(m, r, E, 1.0);
    const auto f = [&](double x, double xd) { return damped_hertz_force(x, xd, m, r, E, e, false); };
    const ImpactOde a = integrate_impact(m, 1.0, tc / 20000, f);
    const ImpactOde b = integrate_impact(m, 1.0, tc / 40000, f);
    CHECK(a.restitution == doctest::Approx(b.restitution).epsilon(1e-5));
    CHECK(a.restitution == doctest::Approx(e).epsilon(1e-4));
  }
  // and the restitution of damped Hertz does not depend on the impact speed (Tsuji et al. 1992)
  for (double v : {0.05, 5.0}) {
    const ImpactSetup s{.sphere = glass, .radius = 0.01, .speed = v, .pair = {0.5, 0, 0},
                        .steps_per_contact = 4000};
    const ImpactResult res = run_impact<Contact<Hertz>>(s);
    CHECK(res.rebound_normal / v == doctest::Approx(0.5).epsilon(1e-3));
  }
}

TEST_CASE("clipped Hertz (limit_force): achieved restitution matches the clipped damped-Hertz ODE") {
  const Contact<Hertz> clipped{Hertz{.limit_force = true}};
  for (double e : {0.3, 0.5, 0.9}) {
    for (bool wall : {false, true}) {
      CAPTURE(e);
      CAPTURE(wall);
      const ImpactSetup s{.sphere = glass, .wall = rigid, .against_wall = wall, .radius = 0.01,
                          .speed = 1.0, .pair = {e, 0, 0}, .steps_per_contact = 4000};
      const ImpactResult r = run_impact<Contact<Hertz>>(s, clipped);
      const ImpactOde ode = integrate_impact(r.m_eff, s.speed, r.dt / 50, [&](double x, double xd) {
        return damped_hertz_force(x, xd, r.m_eff, r.r_eff, r.e_eff, e, true);
      });
      const double achieved = r.rebound_normal / s.speed;
      MESSAGE("clipped hertz e_in ", e, (wall ? " wall" : " pair"), " e_achieved ", achieved,
              " ODE ", ode.restitution);
      CHECK(achieved == doctest::Approx(ode.restitution).epsilon(1e-3));
      CHECK(r.min_force >= 0.0);  // never attractive
      // clipping raises e above the input (by 32% at e = 0.3): the check above can tell them apart
      if (e < 0.6) CHECK(achieved > 1.05 * e);
    }
  }
}
