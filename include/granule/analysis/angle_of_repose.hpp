// SPDX-License-Identifier: MIT
#pragma once
// Angle of repose of a heap of spheres on a horizontal plate, by the method of the hall-small
// LIGGGHTS reference case (examples/hall_flow/README.md):
//   heap axis = median (x, y) of the heap particles; polar grid of `sectors` equal angular
//   sectors x radial bins of width `bin` around it; surface height of a cell = max(z + r) - z_plate
//   over its particles; foot radius = centre of the first radial bin whose median cell height
//   (median over the sectors, empty cells as 0) is below `foot_height`, searched from the first
//   bin where every sector holds particles; per sector a least-squares straight line of
//   height against bin-centre radius over the bins with centres in [fit_lo, fit_hi] x foot radius;
//   angle = atan(-slope). min / mean / max over the sectors with a valid fit; each sector's r^2
//   (sector_r2) tells how straight its profile is, and `reason` says why there is no angle.
// A grid of more than ReposeOptions::max_cells cells (a bin far narrower than the heap) is
// refused with InputError before anything is allocated.
// Using only the middle of the slope avoids the rounded top and the foot, where the heap is not
// conical; the sectors show the heap's asymmetry (the paper's "31.2-32.6 deg").
#include <algorithm>
#include <cmath>
#include <granule/analysis/mass_flow.hpp>
#include <granule/core/error.hpp>
#include <granule/core/types.hpp>
#include <cstdio>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace granule {

struct ReposeOptions {
  int sectors = 8;            ///< angular sectors [-]
  double bin = 1e-3;          ///< radial bin width [m] (the LIGGGHTS reference case: 1 d50)
  double foot_height = 1e-3;  ///< height below which the heap has ended [m] (the LIGGGHTS reference case: 1 d50)
  double fit_lo = 0.2;        ///< fit window start, fraction of the foot radius [-]
  double fit_hi = 0.8;        ///< fit window end, fraction of the foot radius [-]
  double max_radius = 0.0;    ///< ignore particles farther from the axis [m] (0: no limit)
  double max_cells = 1e8;     ///< largest polar grid (sectors x radial bins) it will allocate
};

struct ReposeResult {
  bool valid = false;
  double min_deg = 0.0, mean_deg = 0.0, max_deg = 0.0;  ///< over sectors [deg]
  double foot_radius = 0.0;                             ///< [m]
  double axis_x = 0.0, axis_y = 0.0;                    ///< heap axis [m]
  double height = 0.0;                                  ///< top of the heap above the plate [m]
  std::vector<double> sector_deg;                       ///< per sector (NaN: no fit)
  std::vector<double> sector_r2;  ///< per sector: r^2 of its line fit (NaN: no fit)
  std::size_t particles = 0;                            ///< particles used
  std::string reason;  ///< why there is no angle (valid false), or which sectors had no fit
};

namespace detail {
inline double median_of(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
  const double upper = v[h];
  if (v.size() % 2) return upper;
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h)));
}
}  // namespace detail

/// x, y, z, r: the heap's particles [m] (callers exclude those still in the funnel);
/// z_plate: height of the plate [m].
inline ReposeResult angle_of_repose(std::span<const double> x, std::span<const double> y,
                                    std::span<const double> z, std::span<const double> r,
                                    double z_plate, const ReposeOptions& o = {}) {
  ReposeResult res;
  const std::size_t n = x.size();
  if (n < 10) {
    res.reason = "only " + std::to_string(n) + " particles in the heap (at least 10 needed)";
    return res;
  }
  if (o.sectors < 1 || !(o.bin > 0)) {
    res.reason = "no sectors or no positive bin width";
    return res;
  }
  res.axis_x = detail::median_of({x.begin(), x.end()});
  res.axis_y = detail::median_of({y.begin(), y.end()});
  double rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    rmax = std::max(rmax, std::hypot(x[i] - res.axis_x, y[i] - res.axis_y));
  if (o.max_radius > 0) rmax = std::min(rmax, o.max_radius);
  // the grid's size in floating point first: a bin far narrower than the heap must be refused,
  // not overflow the cell count or exhaust memory
  const double cells = (std::floor(rmax / o.bin) + 1.0) * static_cast<double>(o.sectors);
  if (!(cells <= o.max_cells) || !(cells <= 2e9))
    throw InputError("ReposeOptions::bin", std::to_string(o.bin),
                     "the polar grid would have " + std::to_string(cells) + " cells (" +
                         std::to_string(o.sectors) + " sectors x heap radius / bin), more than max_cells = " +
                         std::to_string(o.max_cells));
  const int nbins = static_cast<int>(rmax / o.bin) + 1;
  const int ns = o.sectors;
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> h(static_cast<std::size_t>(nbins * ns), nan);
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = x[i] - res.axis_x, dy = y[i] - res.axis_y;
    const double rho = std::hypot(dx, dy);
    if (o.max_radius > 0 && rho > o.max_radius) continue;
    const int b = std::min(nbins - 1, static_cast<int>(rho / o.bin));
    double phi = std::atan2(dy, dx);
    if (phi < 0) phi += 2 * pi;
    const int s = std::min(ns - 1, static_cast<int>(phi / (2 * pi) * ns));
    double& cell = h[static_cast<std::size_t>(b * ns + s)];
    const double top = z[i] + r[i] - z_plate;
    if (std::isnan(cell) || top > cell) cell = top;
    res.height = std::max(res.height, top);
    ++res.particles;
  }
  // foot: first bin whose median over sectors is below foot_height (empty cells count as 0),
  // searched from the first bin in which every sector holds particles: the cells
  // near the axis are small, and a low flat mound would otherwise end at its empty centre.
  int first = 0;
  for (; first < nbins; ++first) {
    int filled = 0;
    for (int s = 0; s < ns; ++s) filled += !std::isnan(h[static_cast<std::size_t>(first * ns + s)]);
    if (filled == ns) break;
  }
  double foot = (nbins - 0.5) * o.bin;
  for (int b = first; b < nbins; ++b) {
    std::vector<double> hs;
    for (int s = 0; s < ns; ++s) {
      const double c = h[static_cast<std::size_t>(b * ns + s)];
      hs.push_back(std::isnan(c) ? 0.0 : c);
    }
    if (detail::median_of(hs) < o.foot_height) {
      foot = (b + 0.5) * o.bin;
      break;
    }
  }
  res.foot_radius = foot;
  double sum = 0.0;
  int good = 0;
  int window_bins = 0;  // bin centres inside the fit window
  for (int b = 0; b < nbins; ++b) {
    const double rc = (b + 0.5) * o.bin;
    window_bins += rc >= o.fit_lo * foot && rc <= o.fit_hi * foot;
  }
  std::string no_fit;  // sectors without a fit
  res.min_deg = std::numeric_limits<double>::infinity();
  res.max_deg = -std::numeric_limits<double>::infinity();
  for (int s = 0; s < ns; ++s) {
    std::vector<double> rr, hh;
    for (int b = 0; b < nbins; ++b) {
      const double rc = (b + 0.5) * o.bin;
      const double c = h[static_cast<std::size_t>(b * ns + s)];
      if (rc >= o.fit_lo * foot && rc <= o.fit_hi * foot && !std::isnan(c))
        rr.push_back(rc), hh.push_back(c);
    }
    double deg = nan, r2 = nan;
    if (rr.size() >= 2) {
      const LineFit f = fit_line(rr, hh);
      deg = std::atan(-f.slope) * 180.0 / pi;
      r2 = f.r2;
      sum += deg;
      ++good;
      res.min_deg = std::min(res.min_deg, deg);
      res.max_deg = std::max(res.max_deg, deg);
    } else {
      no_fit += (no_fit.empty() ? "" : ", ") + std::to_string(s);
    }
    res.sector_deg.push_back(deg);
    res.sector_r2.push_back(r2);
  }
  if (good == 0) {
    res.min_deg = res.max_deg = 0.0;
    char why[512];
    if (window_bins < 2)
      std::snprintf(why, sizeof why,
                    "no slope to fit: the median surface height is below the foot height %.3g m "
                    "from radial bin %d (of %d) on, so the foot radius is %.3g m and the fit "
                    "window [%g, %g] x foot radius holds %d bin centre(s), at least 2 needed: the "
                    "heap is lower than the foot height near its axis (a flat layer, or a ring "
                    "around a low centre; highest top %.3g m)",
                    o.foot_height, static_cast<int>(foot / o.bin) + 1, nbins, foot, o.fit_lo,
                    o.fit_hi, window_bins, res.height);
    else
      std::snprintf(why, sizeof why,
                    "no sector has 2 filled bins in the fit window [%g, %g] x foot radius %.3g m",
                    o.fit_lo, o.fit_hi, foot);
    res.reason = why;
    return res;
  }
  if (!no_fit.empty()) res.reason = "sectors without a fit (fewer than 2 filled bins): " + no_fit;
  res.mean_deg = sum / good;
  res.valid = true;
  return res;
}

}  // namespace granule
