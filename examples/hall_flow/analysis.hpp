// SPDX-License-Identifier: MIT
#pragma once
// Measurements of the Hall example beyond the flow record: the solid fraction of the settled
// fill (Monte-Carlo), the angle of repose of the heap on the plate (granule::angle_of_repose with
// the case's aor_* options), and the particle count rate over the steady-flow window.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <granule/analysis/angle_of_repose.hpp>
#include <granule/analysis/mass_flow.hpp>
#include <granule/granule.hpp>
#include <random>
#include <exception>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "case_file.hpp"
#include "cloud.hpp"
#include "geometry.hpp"

namespace hall {

/// The solid fraction of the settled fill, or why it could not be measured.
struct SolidFraction {
  double value = 0.0;  ///< fraction of the sampling region covered by spheres (0: not measured)
  std::string reason;  ///< empty: measured
  double fill_top_m = 0.0;  ///< 99th percentile of the centre heights above the orifice [m]
};

/// Volume inside the funnel from the orifice plane up to height z [m^3] (cone, then cylinder).
inline double funnel_volume_below(const Geometry& g, double z) {
  const double zc = std::clamp(z, 0.0, g.h_cone);
  const double r1 = g.r_orifice + zc * std::tan(g.half_angle);
  double v = granule::pi / 3.0 * zc * (g.r_orifice * g.r_orifice + g.r_orifice * r1 + r1 * r1);
  if (z > g.h_cone) v += granule::pi * g.r_top * g.r_top * (z - g.h_cone);
  return v;
}

/// Solid fraction of the settled fill: Monte-Carlo points in the interior of the fill (inside
/// the funnel at least one d50 from the walls, from 2 d50 above the orifice to 2 d50 below the
/// fill top, the 99th percentile of centre heights), fraction covered by a sphere. A fill too
/// shallow for that region (a few thousand particles of the default powder fill the cone only a
/// few d50 deep) is a genuine limit of the measurement: the result then says why, and how many
/// particles would fill the funnel deep enough (bulk_density_kg_m3 sets a value instead).
inline SolidFraction measure_solid_fraction(const granule::ParticleStore& ps, const Geometry& g,
                                            double d50, std::uint64_t seed) {
  SolidFraction out;
  const std::size_t n = ps.size();
  std::vector<double> zs;
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (ps.position.col(2)[i] > g.z_exit)
      zs.push_back(ps.position.col(2)[i]), rmax = std::max(rmax, ps.radius[i]);
  char why[512];
  if (zs.size() < 100) {
    std::snprintf(why, sizeof why,
                  "only %zu particles in the funnel at the plug removal (at least 100 needed)",
                  zs.size());
    out.reason = why;
    return out;
  }
  std::sort(zs.begin(), zs.end());
  out.fill_top_m = zs[zs.size() * 99 / 100];
  const double z_hi = out.fill_top_m - 2 * d50, z_lo = 2 * d50;
  if (!(z_hi > z_lo)) {
    // particles needed for a sampling region one d50 thick: the count scaled by the funnel
    // volume up to 5 d50 over the volume up to the present fill top (a rough estimate)
    const double v_now = funnel_volume_below(g, out.fill_top_m);
    const double need = v_now > 0 ? static_cast<double>(zs.size()) *
                                        funnel_volume_below(g, 5 * d50) / v_now
                                  : 0.0;
    std::snprintf(why, sizeof why,
                  "the settled fill is too shallow: its top (99th percentile of the centre "
                  "heights) is %.3g m = %.2f d50 above the orifice, and the sampling region "
                  "from 2 d50 above the orifice to 2 d50 below the fill top is empty (a fill "
                  "top above 4 d50 is needed: roughly %.0f particles in this funnel); set "
                  "bulk_density_kg_m3 to use a known bulk density",
                  out.fill_top_m, out.fill_top_m / d50, std::ceil(need / 100) * 100);
    out.reason = why;
    return out;
  }
  const double h = 2 * rmax;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  auto cell = [&](double v) { return static_cast<std::int64_t>(std::floor(v / h)); };
  auto key = [](std::int64_t i, std::int64_t j, std::int64_t k) {
    return ((i + 1048576) << 42) | ((j + 1048576) << 21) | (k + 1048576);
  };
  for (std::size_t i = 0; i < n; ++i)
    grid[key(cell(ps.position.col(0)[i]), cell(ps.position.col(1)[i]), cell(ps.position.col(2)[i]))]
        .push_back(static_cast<std::uint32_t>(i));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::size_t hits = 0, tries = 0, attempts = 0;
  // points are drawn in the square around the funnel and kept inside its interior; the cap on
  // attempts ends the loop for an interior (nearly) empty at every sampled height
  while (tries < 40000 && attempts < 100000000) {
    ++attempts;
    const double z = z_lo + u(rng) * (z_hi - z_lo);
    const double x = (2 * u(rng) - 1) * g.r_top, y = (2 * u(rng) - 1) * g.r_top;
    const double lim = g.inner_radius(z, d50);
    if (!(lim > 0) || x * x + y * y > lim * lim) continue;
    ++tries;
    bool in = false;
    for (std::int64_t a = -1; a <= 1 && !in; ++a)
      for (std::int64_t b = -1; b <= 1 && !in; ++b)
        for (std::int64_t d = -1; d <= 1 && !in; ++d) {
          const auto it = grid.find(key(cell(x) + a, cell(y) + b, cell(z) + d));
          if (it == grid.end()) continue;
          for (std::uint32_t q : it->second) {
            const double dx = x - ps.position.col(0)[q], dy = y - ps.position.col(1)[q],
                         dz = z - ps.position.col(2)[q];
            if (dx * dx + dy * dy + dz * dz < ps.radius[q] * ps.radius[q]) {
              in = true;
              break;
            }
          }
        }
    hits += in;
  }
  if (tries < 40000) {
    std::snprintf(why, sizeof why,
                  "the funnel's interior (one d50 from its walls) between %.3g m and %.3g m "
                  "above the orifice is too narrow to sample (%zu of 40000 points)",
                  z_lo, z_hi, tries);
    out.reason = why;
    return out;
  }
  out.value = static_cast<double>(hits) / static_cast<double>(tries);
  return out;
}

/// Angle of repose of the heap: the spheres more than one d50 below the orifice exit, with the
/// case's aor_* options (bins and foot height in simulated d50).
inline granule::ReposeResult heap_angle(const HallCase& c, const Geometry& g,
                                        const std::vector<Sphere>& s) {
  std::vector<double> x, y, z, r;
  const double d50 = c.d50_m * c.particle_scale;
  for (const Sphere& p : s) {
    if (p.z > g.z_exit - d50) continue;  // still in or at the funnel
    x.push_back(p.x), y.push_back(p.y), z.push_back(p.z), r.push_back(p.r);
  }
  granule::ReposeOptions o;
  o.sectors = static_cast<int>(c.aor_sectors);
  o.bin = c.aor_bin_d50 * d50;
  o.foot_height = c.aor_foot_d50 * d50;
  o.fit_lo = c.aor_fit_lo;
  o.fit_hi = c.aor_fit_hi;
  return granule::angle_of_repose(x, y, z, r, g.z_plate, o);
}

/// An analysis's result, or why it failed.
struct AnalysisOutcome {
  granule::ReposeResult result;  ///< invalid when the analysis failed
  std::string error;             ///< empty: it ran
};

/// heap_angle(), never throwing: a failure (an allocation the grid cannot get, a bad value) comes
/// back as the outcome's error, so the run's other outputs are still written.
inline AnalysisOutcome guarded_heap_angle(const HallCase& c, const Geometry& g,
                                          const std::vector<Sphere>& s) noexcept {
  AnalysisOutcome o;
  try {
    o.result = heap_angle(c, g, s);
  } catch (const std::exception& e) {
    o.result = granule::ReposeResult{};
    o.error = std::string("angle of repose failed: ") + e.what();
  } catch (...) {
    o.result = granule::ReposeResult{};
    o.error = "angle of repose failed";
  }
  return o;
}

/// Particle count rate [1/s]: the least-squares slope of the cumulative count over the window of
/// the steady mass rate (granule::steady_rate with steady_lo, steady_hi).
inline double number_rate(std::span<const granule::FlowSample> flow, double steady_lo,
                          double steady_hi) {
  const auto steady = granule::steady_rate(flow, steady_lo, steady_hi);
  std::vector<double> t, n;
  for (const auto& s : flow)
    if (s.time >= steady.t_begin && s.time <= steady.t_end)
      t.push_back(s.time), n.push_back(static_cast<double>(s.count));
  return granule::fit_line(t, n).slope;
}

}  // namespace hall
