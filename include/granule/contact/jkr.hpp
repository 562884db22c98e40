// SPDX-License-Identifier: MIT
#pragma once
// Jkr: the Johnson-Kendall-Roberts normal law of elastic spheres with adhesion (Johnson, Kendall,
// Roberts 1971, Proc. R. Soc. A 324:301, doi:10.1098/rspa.1971.0141; Johnson 1985, Contact
// Mechanics, sec. 5.5). With w the work of adhesion [J/m^2] (w = 2 gamma for two surfaces of
// surface energy gamma; the named pair property "work_of_adhesion"), E* and R* as in Hertz, the
// contact radius a and the force follow from the overlap dn through
//   dn = a^2 / R* - sqrt(2 pi w a / E*)                     (1)
//   F  = 4 E* a^3 / (3 R*) - sqrt(8 pi w E* a^3)             (2)   (> 0 repulsive)
// A contact forms when the spheres touch (dn > 0) and holds, on the stable branch of (1), while
// the spheres are pulled apart to the separation
//   dn_c = -3/4 (pi^2 w^2 R* / E*^2)^(1/3)                   (the neck breaks: F = -5/9 F_c)
// so the law acts beyond touch (a ranged law: range = |dn_c| for the largest R* present) and
// keeps one number per contact, whether the neck has formed (hysteresis: approaching spheres do
// not attract before they touch). Under force control the force is at least
//   -F_c = -3/2 pi w R*                                      (the pull-off force)
// a is found in closed form: with s = sqrt(a), (1) is the quartic s^4 - c R* s - dn R* = 0,
// c = sqrt(2 pi w / E*), solved by Ferrari's resolvent m^3 + dn R* m - (c R*)^2 / 8 = 0 (one real
// root on the stable branch, by Cardano, written without cancellation for either sign of dn),
// then s = (sqrt(2m) + sqrt(2 c R* / sqrt(2m) - 2m)) / 2, the larger root (the stable branch).
// Damping and the tangential stiffness extend the library's Hertz law (LIGGGHTS `model hertz`)
// with the JKR contact radius in place of sqrt(R* dn): Sn = 2 E* a, St = 8 G* a,
// gamma_n = -2 sqrt(5/6) beta sqrt(Sn m*) (Tsuji, Tanaka, Ishida 1992), as LAMMPS' `jkr` normal
// model with `tsuji` damping does. The result's `elastic` is the Hertzian part of (2),
// 4 E* a^3 / (3 R*) >= 0, so that CDT's rolling torque mu_r R* kn dn keeps its sense; `total`
// (the damped force, (2) included) enters the equations of motion and the Coulomb limit.
// While not in contact (apart, no neck) every output is 0, and the tangential and rolling
// springs are released (contact/mindlin.hpp, contact/epsd.hpp: kt = 0).
#include <granule/core/contact_geometry.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/error.hpp>
#include <granule/core/materials.hpp>
#include <granule/core/math.hpp>
#include <granule/core/mixing.hpp>

#include <cmath>
#include <string_view>

namespace granule {

struct Jkr {
  static constexpr std::string_view name = "jkr";
  static constexpr bool is_cohesive = true;
  bool tangential_damping = true;  ///< pass gamma_t != 0 to the tangential law

  struct Params {
    double young_eff;   ///< E* [Pa]
    double shear_eff;   ///< G* [Pa]
    double beta;        ///< beta(e) [-]
    double c;           ///< sqrt(2 pi w / E*) [m^(1/2)]
    double adhesion;    ///< sqrt(8 pi w E*) [N m^(-3/2)]
    double break_coef;  ///< |dn_c| / R*^(1/3) = 3/4 (pi w / E*)^(2/3) [m^(2/3)]
  };
  /// Per contact: 1 while the neck holds, 0 before the first touch.
  template <class T>
  struct State {
    T bonded = T(0.0);
  };
  using History = State<double>;

  Params make_params(const MaterialPair& mp) const {
    const double w = mp.pair.get("work_of_adhesion");
    if (!(w > 0.0 && std::isfinite(w)))
      throw InputError("work_of_adhesion", detail::to_text(w),
                       "must be finite and > 0 [J/m^2] (normal law jkr; without adhesion use Hertz)");
    const double e = effective_young(mp.a, mp.b);
    return {e,
            effective_shear(mp.a, mp.b),
            restitution_beta(mp.pair.restitution),
            std::sqrt(2.0 * pi * w / e),
            std::sqrt(8.0 * pi * w * e),
            0.75 * std::cbrt((pi * w / e) * (pi * w / e))};
  }
  /// The largest separation at which a neck holds for spheres of radius <= max_radius [m]
  /// (R* <= max_radius: a wall contact's R* is the sphere's radius).
  double range(const Params& p, double max_radius) const { return p.break_coef * std::cbrt(max_radius); }

  /// The contact radius a [m] on the stable branch of (1) at overlap dn >= dn_c.
  template <class T>
  static T contact_radius(const T& dn, const T& r_eff, double c) {
    const T cr = c * r_eff;
    const T pp = dn * r_eff;             // P of the resolvent m^3 + P m + Q = 0
    const T qh = (cr * cr) * (1.0 / 16.0);  // -Q/2 > 0
    const T disc = qh * qh + pp * pp * pp * (1.0 / 27.0);
    const T u = pow(qh + sqrt_nonneg(disc), 1.0 / 3.0);
    const T u2 = u * u;
    // m = u - P/(3u): for P >= 0 as -Q / (u^2 + P/3 + P^2/(9 u^2)) (no cancellation)
    const T m = select(pp >= T(0.0), (2.0 * qh) * rcp(u2 + pp * (1.0 / 3.0) + pp * pp * rcp(9.0 * u2)),
                       u - pp * rcp(3.0 * u));
    const T w = sqrt_nonneg(2.0 * m);
    const T s = 0.5 * (w + sqrt_nonneg(2.0 * cr * rcp(w) - w * w));
    return s * s;
  }

  template <class T>
  NormalForce<T> force(const ContactGeometry<T>& g, const Params& p, State<T>& h) const {
    constexpr double sqrt_5_6 = 0.91287092917527685576;  // sqrt(5/6)
    const T dn = g.overlap;
    const T dn_c = -p.break_coef * pow(g.r_eff, 1.0 / 3.0);
    const T bonded = select(dn > T(0.0), T(1.0), select(dn > dn_c, h.bonded, T(0.0)));
    if (g.update_history) h.bonded = bonded;  // (not in the set-up pass)
    const auto on = bonded > T(0.5);
    const T a = contact_radius(max(dn, dn_c), g.r_eff, p.c);  // (lanes not in contact: clamped, unused)
    const T a32 = a * sqrt_nonneg(a);
    const T hertz = ((4.0 / 3.0) * p.young_eff) * (a32 * a32) * rcp(g.r_eff);
    const T sn = (2.0 * p.young_eff) * a;
    const T root_sn_m = sqrt_nonneg(sn * g.m_eff);
    const T gamma_n = (-2.0 * sqrt_5_6 * p.beta) * root_sn_m;
    const T gamma_t = tangential_damping
                          ? T((-2.0 * sqrt_5_6 * p.beta * std::sqrt(4.0 * p.shear_eff / p.young_eff)) * root_sn_m)
                          : T(0.0);
    const T total = hertz - p.adhesion * a32 - gamma_n * g.normal_velocity;
    const T zero(0.0);
    return {select(on, total, zero),
            select(on, hertz, zero),
            select(on, ((4.0 / 3.0) * p.young_eff) * a, zero),
            select(on, (8.0 * p.shear_eff) * a, zero),
            select(on, gamma_n, zero),
            select(on, gamma_t, zero)};
  }
};

}  // namespace granule
