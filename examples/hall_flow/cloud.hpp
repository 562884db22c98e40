// SPDX-License-Identifier: MIT
#pragma once
// Particle clouds of the Hall example as lists of spheres: read from a cloud file (case key
// cloud_file), generated from the size distribution (radii from granule/insert/size_distribution,
// then random sequential placement inside the funnel with granule/insert/pack), or read back
// from a run's final_particles.csv (--reanalyse).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <granule/insert/pack.hpp>
#include <granule/insert/size_distribution.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "case_file.hpp"
#include "geometry.hpp"
#include "input_files.hpp"

namespace hall {

using granule::insert::SizeClass;

struct Sphere {
  double x, y, z, r;
};

/// Reads 'id x y z radius' lines (SI); '#' starts a comment.
/// The file must be a readable, non-empty regular file or device of at most kMaxCloudBytes.
inline std::vector<Sphere> read_cloud(const std::string& path) {
  std::istringstream in(read_input_file("cloud_file", path, kMaxCloudBytes));
  std::vector<Sphere> s;
  std::string line;
  std::size_t ln = 0;
  while (std::getline(in, line)) {
    ++ln;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double id, x, y, z, r;
    if (!(ls >> id >> x >> y >> z >> r) || !(r > 0) || !std::isfinite(x + y + z + r))
      throw CaseError("cloud_file", path,
                      "line " + std::to_string(ln) + " is not 'id x y z radius' with radius > 0");
    s.push_back({x, y, z, r});
  }
  if (s.empty()) throw CaseError("cloud_file", path, "no particles in the file");
  return s;
}

/// The number CDF of the split log-normal between its volume quantiles q_lo and q_hi, tabulated
/// in ln d (number density = volume density / d^3, trapezoid rule over `table` intervals), for
/// continuous sampling (psd_classes = 0). The library's Truncated<SplitLogNormal> samples the
/// same law exactly; this table (4000 intervals: quantiles within ~1e-7 of it) is kept so that
/// the clouds of earlier versions are generated again bit for bit.
inline granule::insert::TabulatedCdf number_table(const granule::insert::SplitLogNormal& psd, double q_lo,
                                                  double q_hi, int table = 4000) {
  const double a = std::log(psd.volume_quantile(q_lo)), b = std::log(psd.volume_quantile(q_hi));
  std::vector<double> x(static_cast<std::size_t>(table) + 1), cdf(x.size(), 0.0);
  for (int i = 0; i <= table; ++i) x[i] = a + (b - a) * i / table;
  auto dens = [&](double v) { return psd.density_ln(std::exp(v)) * std::exp(-3 * v); };
  for (int i = 1; i <= table; ++i)
    cdf[i] = cdf[i - 1] + 0.5 * (dens(x[i - 1]) + dens(x[i])) * (x[i] - x[i - 1]);
  for (auto& v : cdf) v /= cdf.back();
  return granule::insert::TabulatedCdf::from_log_diameters(std::move(x), std::move(cdf),
                                                           granule::insert::Basis::number);
}

/// Radii of the generated cloud from the PSD (simulated scale): the split log-normal volume
/// distribution through D10/D50/D90 (granule::insert::SplitLogNormal). psd_classes = K > 0: K
/// equal-volume classes, counts by largest remainder (with psd_as_number the classes' volume
/// fractions are used as number fractions). K = 0: diameters drawn by number between the volume
/// quantiles psd_q_min..psd_q_max (number_table), or with psd_as_number from the volume law read
/// as a number law, between its quantiles psd_q_min..psd_q_max; the size engine is seeded with
/// granule::insert::size_stream(seed).
inline std::vector<double> generate_radii(const HallCase& c, std::vector<SizeClass>& classes) {
  namespace ins = granule::insert;
  const double s = c.particle_scale;
  const auto psd = ins::SplitLogNormal::from_quantiles(c.d10_m * s, c.d50_m * s, c.d90_m * s);
  std::vector<double> r;
  const auto n = static_cast<std::uint64_t>(c.particles);
  if (c.psd_classes > 0) {
    classes = ins::equal_volume_classes(psd, static_cast<int>(c.psd_classes));
    if (c.psd_as_number)
      for (auto& k : classes) k.number_fraction = k.volume_fraction;
    const auto cnt = ins::class_counts(classes, n);
    for (std::size_t k = 0; k < classes.size(); ++k)
      r.insert(r.end(), cnt[k], 0.5 * classes[k].diameter);
  } else {
    ins::Engine rng(ins::size_stream(static_cast<std::uint64_t>(c.seed)));
    if (c.psd_as_number) {
      const auto law = ins::Truncated<ins::SplitLogNormal>::by_number_quantiles(
          ins::SplitLogNormal(psd.d50(), psd.sigma_lo(), psd.sigma_hi(), ins::Basis::number),
          c.psd_q_min, c.psd_q_max);
      for (std::uint64_t i = 0; i < n; ++i) r.push_back(0.5 * ins::sample_diameter(law, rng));
    } else {
      const auto table = number_table(psd, c.psd_q_min, c.psd_q_max);
      for (std::uint64_t i = 0; i < n; ++i) r.push_back(0.5 * ins::sample_diameter(table, rng));
    }
  }
  return r;
}

/// The generated cloud's fill region is grown (below) until the spheres take at most this
/// fraction of its volume. Random sequential addition jams near 38 %; close to it a sphere
/// takes thousands of attempts, and a region too small for the cloud made the placement grow
/// with N^2 (20k spheres 5.7 s, 100k 127 s). At 30 % a sphere takes a few.
inline constexpr double kMaxFillFraction = 0.30;

/// The funnel's fill region as an insertion region of granule::insert: heights
/// [max(fill_lo + r, 1.01 r), fill_hi] (drawn uniformly), then a point drawn uniformly in the
/// disc of radius inner_radius(z, r) / gap at that height (so that the sphere keeps a gap of
/// (gap - 1) from the cone and the cylinder). Holds the geometry by reference: a region grown
/// between attempts is seen by the next one.
class FunnelFill {
 public:
  FunnelFill(const Geometry& g, double gap) : g_(&g), gap_(gap) {}
  std::string name() const { return "funnel fill"; }
  std::pair<granule::Vec3, granule::Vec3> bounds() const {
    return {{-g_->r_top, -g_->r_top, std::max(g_->fill_lo, 0.0)}, {g_->r_top, g_->r_top, g_->fill_hi}};
  }
  /// The volume available to centres of spheres of radius r between the fill bounds (200 slices).
  double centre_volume(double r) const {
    const double zlo = std::max(g_->fill_lo, 0.0), dz = (g_->fill_hi - zlo) / 200.0;
    double v = 0.0;
    for (int k = 0; k < 200; ++k) {
      const double rho = std::max(0.0, g_->inner_radius(zlo + (k + 0.5) * dz, r));
      v += granule::pi * rho * rho * dz;
    }
    return v;
  }
  double volume() const { return centre_volume(0.0); }
  std::optional<granule::Vec3> sample(double r, granule::insert::Engine& rng) const {
    using granule::insert::uniform01;
    const double zlo = std::max(g_->fill_lo + r, r * 1.01);
    const double z = zlo + uniform01(rng) * std::max(0.0, g_->fill_hi - zlo);
    const double rho_max = g_->inner_radius(z, r) / gap_;
    if (!(rho_max > 0)) return std::nullopt;
    const double rho = rho_max * std::sqrt(uniform01(rng)), phi = 2 * granule::pi * uniform01(rng);
    return granule::Vec3(rho * std::cos(phi), rho * std::sin(phi), z);
  }

 private:
  const Geometry* g_;
  double gap_;
};

/// Random sequential placement without overlap inside the funnel, largest spheres first
/// (granule::insert::pack into FunnelFill, 0.1 % gap between spheres and from the walls). The
/// region [fill_lo, fill_hi] grows upwards (g.fill_hi, and the cylinder with it) first until the
/// spheres fill at most kMaxFillFraction of the volume available to centres of the mean radius,
/// then whenever 3000 attempts in a row fail (PackOptions::on_stall). `tick(placed)` is called
/// every 1024 spheres (progress, signals: it may throw to stop). Returns the spheres.
inline std::vector<Sphere> generate_cloud(std::vector<double> radii, Geometry& g, std::uint64_t seed,
                                          const std::function<void(std::size_t)>& tick = {}) {
  std::sort(radii.begin(), radii.end(), std::greater<>());
  const double rmax = radii.front();
  const double gap = 1.001;
  g.fill_hi = std::min(g.fill_hi, g.z_top - rmax);  // the region starts inside the funnel
  const auto grow = [&] {
    g.fill_hi += rmax;
    if (g.fill_hi + rmax > g.z_top) {
      g.h_cyl = g.fill_hi + 2 * rmax - g.h_cone;
      const double margin = g.dom_zmax - g.z_top;
      g.z_top = g.h_cone + g.h_cyl;
      g.dom_zmax = g.z_top + margin;
    }
  };
  double volume = 0.0, rsum = 0.0;
  for (double r : radii) volume += 4.0 / 3.0 * granule::pi * r * r * r, rsum += r;
  const double rmean = rsum / static_cast<double>(radii.size());
  const FunnelFill region(g, gap);
  for (int k = 0; k < 1000000 && volume > kMaxFillFraction * region.centre_volume(rmean); ++k) grow();
  const granule::insert::PackOptions opt{.seed = seed,
                                         .gap = gap,
                                         .max_attempts = 0,  // the region grows instead
                                         .stall_attempts = 3000,
                                         .on_stall = grow,
                                         .tick_every = 1024,
                                         .tick = tick};
  const auto placed = granule::insert::pack(region, std::move(radii), opt);
  std::vector<Sphere> out;
  out.reserve(placed.spheres.size());
  for (const auto& p : placed.spheres) out.push_back({p.centre.x(), p.centre.y(), p.centre.z(), p.radius});
  return out;
}

/// Reads the x, y, z, radius columns of a final_particles.csv (any column order).
inline std::vector<Sphere> read_particles_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CaseError("--reanalyse", path, "cannot open the file");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  {
    std::stringstream hs(line);
    std::string h;
    while (std::getline(hs, h, ',')) head.push_back(h);
  }
  int col[4] = {-1, -1, -1, -1};
  const char* names[4] = {"x", "y", "z", "radius"};
  for (int k = 0; k < 4; ++k)
    for (std::size_t i = 0; i < head.size(); ++i)
      if (head[i] == names[k]) col[k] = static_cast<int>(i);
  for (int k = 0; k < 4; ++k)
    if (col[k] < 0) throw CaseError("--reanalyse", path, std::string("no column ") + names[k]);
  std::vector<Sphere> out;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ls(line);
    std::string f;
    while (std::getline(ls, f, ',')) v.push_back(std::strtod(f.c_str(), nullptr));
    if (v.size() < head.size()) continue;
    out.push_back({v[col[0]], v[col[1]], v[col[2]], v[col[3]]});
  }
  return out;
}

}  // namespace hall
