// SPDX-License-Identifier: MIT
#pragma once
// Measurements of the Hall example beyond the flow record: the solid fraction of the settled
// fill (Monte-Carlo), the angle of repose of the heap on the plate (granule::angle_of_repose with
// the case's aor_* options), and the particle count rate over the steady-flow window.
#include <algorithm>
#include <cmath>
#include <cstdint>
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

/// Solid fraction of the settled fill: Monte-Carlo points in the interior of the fill (inside
/// the funnel at least one d50 from the walls, from 2 d50 above the orifice to 2 d50 below the
/// fill top, the 99th percentile of centre heights), fraction covered by a sphere.
inline double measure_solid_fraction(const granule::ParticleStore& ps, const Geometry& g,
                                     double d50, std::uint64_t seed) {
  const std::size_t n = ps.size();
  std::vector<double> zs;
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (ps.position.col(2)[i] > g.z_exit)
      zs.push_back(ps.position.col(2)[i]), rmax = std::max(rmax, ps.radius[i]);
  if (zs.size() < 100) return 0.0;
  std::sort(zs.begin(), zs.end());
  const double z_hi = zs[zs.size() * 99 / 100] - 2 * d50, z_lo = 2 * d50;
  if (!(z_hi > z_lo)) return 0.0;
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
  std::size_t hits = 0, tries = 0;
  while (tries < 40000) {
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
  return static_cast<double>(hits) / static_cast<double>(tries);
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
