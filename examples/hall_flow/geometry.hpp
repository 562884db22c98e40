// SPDX-License-Identifier: MIT
#pragma once
// The Hall funnel's dimensions in simulation units (Geometry, derived from the case and its
// geometry_scale) and the funnel region used to follow the discharge (count_in_funnel).
#include <cmath>
#include <cstdint>
#include <granule/granule.hpp>

#include "case_file.hpp"

namespace hall {

/// Derived geometry in metres (scaled), z up, orifice top at z = 0.
struct Geometry {
  double r_orifice, half_angle, r_top, h_cone, h_cyl, z_top, throat, z_exit, r_plug, z_plate,
      plate_half, z_count, r_count, dom_half, dom_zmin, dom_zmax, fill_lo, fill_hi;
  static Geometry from(const HallCase& c) {
    const double s = c.geometry_scale;
    Geometry g{};
    g.r_orifice = 0.5 * c.orifice_diameter_m * s;
    g.half_angle = c.cone_half_angle_deg * granule::pi / 180.0;
    g.r_top = c.top_radius_m * s;
    g.h_cone = (g.r_top - g.r_orifice) / std::tan(g.half_angle);
    g.h_cyl = c.cylinder_height_m * s;
    g.z_top = g.h_cone + g.h_cyl;
    g.throat = c.throat_length_m * s;
    g.z_exit = -g.throat;
    g.r_plug = c.plug_radius_m * s;
    g.z_plate = g.z_exit - c.drop_height_m * s;
    g.plate_half = c.plate_half_width_m * s;
    g.z_count = g.z_exit - c.count_depth_m * s;
    g.r_count = c.count_radius_m * s;
    g.dom_half = c.domain_half_width_m * s;
    g.dom_zmin = g.z_plate - c.domain_margin_m * s;
    g.dom_zmax = g.z_top + c.domain_margin_m * s;
    g.fill_lo = c.fill_bottom_m * s;
    g.fill_hi = c.fill_top_m * s;
    return g;
  }
  /// Largest centre distance from the axis for a sphere of radius r at height z inside the funnel.
  double inner_radius(double z, double r) const {
    if (z < h_cone) return r_orifice + z * std::tan(half_angle) - r / std::cos(half_angle);
    return r_top - r;
  }
};

/// Counts particle centres inside the funnel region (cylinder of radius r_top from the orifice
/// exit to the top), as the anchor's LIGGGHTS region `rfun`.
inline std::uint64_t count_in_funnel(const granule::ParticleStore& ps, const Geometry& g) {
  std::uint64_t n = 0;
  const double *x = ps.position.col(0), *y = ps.position.col(1), *z = ps.position.col(2);
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (z[i] >= g.z_exit && z[i] <= g.z_top && x[i] * x[i] + y[i] * y[i] <= g.r_top * g.r_top) ++n;
  return n;
}

}  // namespace hall
