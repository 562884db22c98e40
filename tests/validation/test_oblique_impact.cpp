// SPDX-License-Identifier: MIT
// Oblique impact of a sphere on a rigid plane in the gross-sliding regime (Chung & Ooi 2011,
// Granular Matter 13:643, tests 4-6 style; Maw, Barber & Fawcett 1976 Wear 38:101; Thornton,
// Cummins & Cleary 2011 Powder Technol. 210:189). When the contact slides throughout, the
// tangential force is mu |F_n| at every instant (Mindlin's Coulomb branch, LIGGGHTS
// src/tangential_model_history.h), so impulse theory gives exactly
//   v_t' = v_t - mu J / m,   w' = mu J_arm / I,   J = int |F_n| dt,  J_arm = int (r - delta/2)|F_n| dt
// (I = 2/5 m r^2; the lever arm is the contact radius r - delta/2). J = (1 + e) m v_n only if
// F_n never turns attractive: we test BOTH cases:
//  * limit_force on: J = m (v_n' + v_n) = (1 + e_achieved) m v_n, and the rigid-body forms
//    v_t' = v_t - mu (1 + e) v_n, w' r = 5/2 mu (1 + e) v_n hold to O(delta/r);
//  * limit_force off (LIGGGHTS default): J = int |F_n| dt measured from the run exceeds
//    (1 + e) m v_n, and the rebound follows J, not (1 + e) m v_n.
// Material: aluminium oxide (E = 380 GPa, nu = 0.23, rho = 4000), R = 2.5 mm, on a rigid plane;
// |v| = 3.9 m/s at 80 deg from the normal, mu = 0.092 (Chung & Ooi's test 6 values as we use
// them) and a second case mu = 0.3 at 70 deg; both satisfy the sliding condition
// v_t > 7/2 mu (1 + e) v_n with margin, checked at the end through the slip velocity.
// The Mindlin spring needs a short loading phase at first touch before |F_s| reaches mu |F_n|
// (|F_s| = kt v_t t grows from zero while the damped F_n starts at gamma_n v_n > 0): during it
// |F_t| < mu |F_n| and the friction impulse falls short of mu J. Its share is measured (steps with
// |F_t| < mu |F_n|, all at the start); for the cases with a small loading share (measured
// 1e-4 .. 7.2e-4 of the friction impulse) impulse theory is asserted to 2e-3, with tangential_damping off so that
// |F_t| <= mu |F_n| always (see the last test for LIGGGHTS' damping in the sticking branch).
// Tolerances: velocity Verlet's velocity change equals sum F_k dt exactly when F vanishes at both
// ends, so J = m (v_n' + v_n) holds to round-off (1e-9); 2e-3 covers the loading deficit; the
// rigid-body spin neglects delta/r ~ 1e-3 in the lever arm (5e-3).
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include "support/impact.hpp"

#include <cmath>
#include <string>

using namespace granule;
using namespace granule::test;

namespace {
const Material alumina{380e9, 0.23, 4000};

struct Case {
  double mu, angle_deg, e;
};
}  // namespace

namespace {
ImpactResult oblique(const Case& c, bool clip, bool tangential_damping) {
  using Model = Contact<Hertz, Mindlin, NoRolling>;
  const double th = c.angle_deg * pi / 180;
  ImpactSetup s{.sphere = alumina, .wall = rigid, .against_wall = true, .radius = 2.5e-3,
                .speed = 3.9 * std::cos(th), .tangential_speed = 3.9 * std::sin(th),
                .pair = {c.e, c.mu, 0.0}, .steps_per_contact = 2000};
  return run_impact<Model>(
      s, Model{Hertz{.limit_force = clip, .tangential_damping = tangential_damping}, {}, {}});
}
}  // namespace

TEST_CASE("oblique impact, gross sliding: rebound equals impulse theory with mu int|F_n|dt") {
  const double speed = 3.9, r = 2.5e-3;
  for (const Case c : {Case{0.092, 80, 0.5}, Case{0.3, 70, 0.9}}) {
    for (bool clip : {true, false}) {
      CAPTURE(c.mu);
      CAPTURE(c.angle_deg);
      CAPTURE(c.e);
      CAPTURE(clip);
      const double th = c.angle_deg * pi / 180;
      const double vn = speed * std::cos(th), vt = speed * std::sin(th);
      const ImpactResult res = oblique(c, clip, false);
      const double m = res.mass, inertia = 0.4 * m * r * r;
      const double vt_out = res.velocity_out.x(), w_out = res.angular_velocity_out.y();
      const double e_ach = res.velocity_out.z() / vn;
      const double j_rigid = (1 + e_ach) * m * vn;  // = m (v_n' + v_n)
      MESSAGE("mu ", c.mu, " angle ", c.angle_deg, " e_in ", c.e,
              std::string(clip ? " clipped" : " unclipped"), ": e_achieved ", e_ach,
              ", int|Fn|dt / ((1+e) m v_n) = ", res.abs_fn_impulse / j_rigid,
              ", friction impulse / (mu int|Fn|dt) = ", m * (vt - vt_out) / (c.mu * res.abs_fn_impulse),
              ", spin / theory = ", w_out * inertia / (c.mu * res.arm_abs_fn_impulse),
              ", loading steps ", res.stick_steps, " of ", res.contact_steps);
      // Coulomb: |F_t| <= mu |F_n| at every step; sliding from the end of the loading phase on
      CHECK(res.max_coulomb_ratio <= 1 + 1e-9);
      if (clip) CHECK(res.stick_after_slide == 0);
      // (unclipped, F_n passes through zero and turns attractive at the end, so |F_n| grows
      //  again while the spring is short: a few re-loading steps there, measured 2-12 of ~2000)
      else CHECK(res.stick_after_slide < res.contact_steps / 50);
      // impulse theory with the friction impulse mu int|F_n|dt
      CHECK(vt - vt_out == doctest::Approx(c.mu * res.abs_fn_impulse / m).epsilon(2e-3));
      CHECK(w_out == doctest::Approx(c.mu * res.arm_abs_fn_impulse / inertia).epsilon(2e-3));
      CHECK(std::abs(res.velocity_out.y()) < 1e-12 * vt);  // no sideways motion
      // torque on the sphere = (r - delta/2) |F_t| at every step
      CHECK(res.max_torque_arm_error < 1e-9);
      // still sliding at separation: contact-point velocity v_t - r w > 0 (gross sliding)
      CHECK(vt_out - r * w_out > 0.1 * vt);
      if (clip) {
        // F_n >= 0: int|F_n|dt = (1 + e) m v_n and the rigid-body forms hold
        CHECK(res.min_force >= 0);
        CHECK(res.abs_fn_impulse == doctest::Approx(j_rigid).epsilon(1e-9));
        CHECK(vt - vt_out == doctest::Approx(c.mu * (1 + e_ach) * vn).epsilon(2e-3));
        CHECK(w_out * r == doctest::Approx(2.5 * c.mu * (1 + e_ach) * vn).epsilon(5e-3));
      } else {
        // F_n turns attractive at the end: int|F_n|dt exceeds (1 + e) m v_n, and the
        // tangential rebound follows int|F_n|dt (checked above), not (1 + e) m v_n
        CHECK(res.min_force < 0);
        CHECK(res.abs_fn_impulse > (1 + 1e-3) * j_rigid);
        CHECK(e_ach == doctest::Approx(c.e).epsilon(1e-2));
        if (c.e < 0.6)
          CHECK(std::abs((vt - vt_out) / (c.mu * (1 + e_ach) * vn) - 1) > 0.02);
      }
    }
  }
}

TEST_CASE("oblique impact, strong damping: the Mindlin loading phase is measured, then F_t = mu|F_n|") {
  // e = 0.3: the damped normal force is large right at first touch, so the tangential spring
  // takes longer to reach the Coulomb limit; the shortfall is real model behaviour (LIGGGHTS
  // tangential history), not an error. Measured: loading ~1.7% of the friction impulse.
  const Case c{0.3, 70, 0.3};
  for (bool clip : {true, false}) {
    CAPTURE(clip);
    const ImpactResult res = oblique(c, clip, false);
    const double vt = 3.9 * std::sin(c.angle_deg * pi / 180);
    const double ratio = res.mass * (vt - res.velocity_out.x()) / (c.mu * res.abs_fn_impulse);
    MESSAGE("e 0.3", std::string(clip ? " clipped" : " unclipped"), ": friction impulse / (mu int|Fn|dt) = ",
            ratio, ", loading steps ", res.stick_steps, " of ", res.contact_steps);
    CHECK(res.max_coulomb_ratio <= 1 + 1e-9);
    CHECK(res.stick_after_slide < res.contact_steps / 50);
    CHECK(res.stick_steps < res.contact_steps / 10);
    CHECK(ratio < 1.0);
    CHECK(ratio > 0.95);
  }
}

TEST_CASE("LIGGGHTS tangential damping acts in the sticking branch: friction can exceed mu|F_n|") {
  // src/tangential_model_history.h adds -gamma_t v_t only when |F_s| <= mu |F_n|, after the
  // Coulomb test, so during the loading phase of a fast oblique impact |F_t| can exceed mu |F_n|
  // (LIGGGHTS' order; granule reproduces it). Measured with mu = 0.092, 80 deg:
  // the friction impulse then exceeds mu int|F_n|dt by ~5%.
  const Case c{0.092, 80, 0.5};
  const ImpactResult res = oblique(c, true, true);
  const double vt = 3.9 * std::sin(c.angle_deg * pi / 180);
  const double ratio = res.mass * (vt - res.velocity_out.x()) / (c.mu * res.abs_fn_impulse);
  MESSAGE("tangential damping on: max |F_t|/(mu|F_n|) ", res.max_coulomb_ratio,
          ", friction impulse / (mu int|Fn|dt) = ", ratio);
  CHECK(res.max_coulomb_ratio > 1.5);
  CHECK(ratio > 1.01);
}
