// SPDX-License-Identifier: MIT
#pragma once
// Sjkr and Sjkr2: simplified JKR cohesion, exactly as LIGGGHTS 3.8 `cohesion sjkr` and
// `cohesion sjkr2` (src/cohesion_model_sjkr.h, src/cohesion_model_sjkr2.h). While two surfaces
// overlap (dn > 0, no range beyond touch) an attractive force along the normal
//   F_coh = -k A
// is added to the normal law's force, with k the cohesion energy density [J/m^3] of the material
// pair (LIGGGHTS `cohesionEnergyDensity peratomtypepair`; here the named pair property
// "cohesion_energy_density") and A a contact area:
//   sjkr,  pair:  A = pi a^2 with a the radius of the circle where the two undeformed spheres
//                 intersect: a^2 = [(r_i + r_j)^2 - d^2] [d^2 - (r_i - r_j)^2] / (4 d^2),
//                 d = r_i + r_j - dn the centre distance
//          wall:  A = pi (r_i^2 - d^2), d = r_i - dn the distance of the centre from the wall
//   sjkr2, pair:  A = 2 pi (2 r_i r_j / (r_i + r_j)) dn  = 4 pi R* dn
//          wall:  A = 2 pi r_i dn                          = 2 pi R* dn
// (sjkr2's pair and wall areas differ by the factor 2 of the 2 r_i r_j / (r_i + r_j) in
// LIGGGHTS' expression: kept, so that runs compare one to one.) LIGGGHTS' area_ratio is 1 for
// spheres. With tangential_reduce (LIGGGHTS `tangential_reduce on`, off by default) the
// tangential and rolling laws see F_n + F_coh in their Coulomb limits; off, they see the normal
// law's F_n alone, and CDT's rolling torque uses kn dn in either case (LIGGGHTS
// src/rolling_model_cdt.h).
// References: Johnson, Kendall, Roberts (1971) Proc. R. Soc. A 324:301,
// doi:10.1098/rspa.1971.0141 (the adhesion energy per contact area behind the model); the
// LIGGGHTS 3.8 documentation of `gran cohesion sjkr` / `sjkr2`.
// The radii come from the geometry: r_i = arm_i + dn/2, r_j = arm_j + dn/2, and a wall contact
// is the one whose arm_j is 0 (core/contact_geometry.hpp).
#include <granule/core/contact_geometry.hpp>
#include <granule/core/error.hpp>
#include <granule/core/materials.hpp>
#include <granule/core/math.hpp>

#include <cmath>
#include <string_view>

namespace granule {

namespace detail {
/// The cohesion energy density of a material pair [J/m^3]: named pair property
/// "cohesion_energy_density", >= 0, required.
inline double cohesion_energy_density(const MaterialPair& mp, std::string_view law) {
  const double k = mp.pair.get("cohesion_energy_density");
  if (!(k >= 0.0 && std::isfinite(k)))
    throw InputError("cohesion_energy_density", detail::to_text(k),
                     "must be finite and >= 0 [J/m^3] (cohesion law " + std::string(law) + ")");
  return k;
}
}  // namespace detail

struct Sjkr {
  static constexpr std::string_view name = "sjkr";
  static constexpr bool is_cohesive = true;
  bool tangential_reduce = false;  ///< LIGGGHTS `tangential_reduce on`: F_coh enters the Coulomb limits

  struct Params {
    double energy_density;  ///< k [J/m^3]
  };
  Params make_params(const MaterialPair& mp) const { return {detail::cohesion_energy_density(mp, name)}; }

  template <class T>
  T force(const ContactGeometry<T>& g, const Params& p) const {
    const T dn = g.overlap;
    const T ri = g.arm_i + 0.5 * dn, rj = g.arm_j + 0.5 * dn;
    const T d = ri + rj - dn;  // centre distance (a wall: rj = dn/2, d = r_i - dn/2: not used)
    // pair: pi/4 [(ri + rj)^2 - d^2][d^2 - (ri - rj)^2] / d^2 (LIGGGHTS' product of four factors)
    const T pair_area = (-0.25 * pi) * ((d - ri - rj) * (d + ri - rj) * (d - ri + rj) * (d + ri + rj)) * rcp(d * d);
    const T dw = ri - dn;  // a wall: the centre's distance from the wall
    const T wall_area = pi * (ri * ri - dw * dw);
    const T area = select(g.arm_j == T(0.0), wall_area, pair_area);
    return select(dn > T(0.0), -p.energy_density * area, T(0.0));
  }
};

struct Sjkr2 {
  static constexpr std::string_view name = "sjkr2";
  static constexpr bool is_cohesive = true;
  bool tangential_reduce = false;  ///< LIGGGHTS `tangential_reduce on`: F_coh enters the Coulomb limits

  struct Params {
    double energy_density;  ///< k [J/m^3]
  };
  Params make_params(const MaterialPair& mp) const { return {detail::cohesion_energy_density(mp, name)}; }

  template <class T>
  T force(const ContactGeometry<T>& g, const Params& p) const {
    // pair: 2 pi (2 R*) dn; wall (R* = r_i): 2 pi R* dn
    const T factor = select(g.arm_j == T(0.0), T(2.0 * pi), T(4.0 * pi));
    return select(g.overlap > T(0.0), -p.energy_density * factor * g.r_eff * g.overlap, T(0.0));
  }
};

}  // namespace granule
