// SPDX-License-Identifier: MIT
#pragma once
// Time-step limits of a DEM run.
//   Rayleigh time  t_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766),   G = E / (2 (1 + nu))
//     (Li, Xu, Thornton 2005 Powder Technol. 160:219; the smallest over particles), as LIGGGHTS
//     `fix check/timestep/gran` computes it.
//   Hertz time     t_H = 2.87 (m*^2 / (R* E*^2 v))^(1/5)
//     the duration of a Hertzian impact at relative speed v (Johnson 1985, eq. 11.24) with the
//     pair's own m*, R*, E*. This is NOT LIGGGHTS' value: `fix check/timestep/gran` puts the
//     full particle mass m for m* (with R* = r/2, particle-particle E* only, and
//     v = max(2 v_max, v_max + v_mesh)), which makes its time 4^(1/5) = 1.32 times Johnson's
//     duration of two identical spheres at the same v (Johnson's is 0.76x LIGGGHTS').
#include <granule/core/mixing.hpp>
#include <granule/core/materials.hpp>

#include <cmath>

namespace granule {

inline double rayleigh_time(double radius, const Material& m) {
  const double shear = m.young / (2.0 * (1.0 + m.poisson));
  return pi * radius * std::sqrt(m.density / shear) / (0.1631 * m.poisson + 0.8766);
}

inline double hertz_time(double m_eff, double r_eff, double young_eff, double v_max) {
  return 2.87 * std::pow(m_eff * m_eff / (r_eff * young_eff * young_eff * v_max), 0.2);
}

}  // namespace granule
