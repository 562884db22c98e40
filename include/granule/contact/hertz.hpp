// SPDX-License-Identifier: MIT
#pragma once
// Hertz: non-linear viscoelastic normal law with damping from the coefficient of restitution,
// exactly as LIGGGHTS 3.8 `model hertz` (src/normal_model_hertz.h):
//   kn = 4/3 E* sqrt(R* dn)         Sn = 2 E* sqrt(R* dn)        St = 8 G* sqrt(R* dn)
//   beta = ln e / sqrt(ln^2 e + pi^2)
//   gamma_n = -2 sqrt(5/6) beta sqrt(Sn m*)      gamma_t = -2 sqrt(5/6) beta sqrt(St m*)
//   F_n = kn dn - gamma_n v_n                    (v_n < 0 approaching)
// and hands kt = St, gamma_t to the tangential law (gamma_t = 0 with tangential_damping off).
// With limit_force = false (LIGGGHTS' default `limitForce off`) F_n may turn attractive at the
// end of a contact; limit_force = true clips it at zero (`limitForce on`).
// References: Tsuji, Tanaka, Ishida (1992) Powder Technol. 71:239, doi:10.1016/0032-5910(92)88030-L;
// Johnson (1985) Contact Mechanics; Di Renzo & Di Maio (2004) Chem. Eng. Sci. 59:525.
#include <granule/core/contact_geometry.hpp>
#include <granule/core/math.hpp>
#include <granule/core/mixing.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/materials.hpp>

#include <cmath>
#include <string_view>

namespace granule {

struct Hertz {
  static constexpr std::string_view name = "hertz";
  bool limit_force = false;        ///< clip F_n at zero (LIGGGHTS limitForce on)
  bool tangential_damping = true;  ///< pass gamma_t != 0 to the tangential law

  struct Params {
    double young_eff;  ///< E* [Pa]
    double shear_eff;  ///< G* [Pa]
    double beta;       ///< beta(e) [-]
  };
  Params make_params(const MaterialPair& mp) const {
    return {effective_young(mp.a, mp.b), effective_shear(mp.a, mp.b),
            restitution_beta(mp.pair.restitution)};
  }

  /// One body for every number type T (core/math.hpp). sqrt(St m*) is taken as
  /// sqrt(4 G*/E*) sqrt(Sn m*) (St / Sn = 4 G*/E*): one root fewer per contact.
  template <class T>
  NormalForce<T> force(const ContactGeometry<T>& g, const Params& p) const {
    constexpr double sqrt_5_6 = 0.91287092917527685576;  // sqrt(5/6)
    const T sqrtval = sqrt_nonneg(g.r_eff * g.overlap);
    const T sn = (2.0 * p.young_eff) * sqrtval;
    const T st = (8.0 * p.shear_eff) * sqrtval;
    const T kn = ((4.0 / 3.0) * p.young_eff) * sqrtval;
    const T root_sn_m = sqrt_nonneg(sn * g.m_eff);
    const T gamma_n = (-2.0 * sqrt_5_6 * p.beta) * root_sn_m;
    const T gamma_t = tangential_damping
                          ? T((-2.0 * sqrt_5_6 * p.beta * std::sqrt(4.0 * p.shear_eff / p.young_eff)) * root_sn_m)
                          : T(0.0);
    const T elastic = kn * g.overlap;
    T total = elastic - gamma_n * g.normal_velocity;
    if (limit_force) total = select(total < T(0.0), T(0.0), total);
    return {total, elastic, kn, st, gamma_n, gamma_t};
  }
};

}  // namespace granule
