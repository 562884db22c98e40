// SPDX-License-Identifier: MIT
#pragma once
// Particle clouds of the Hall example as lists of spheres: read from a cloud file (case key
// cloud_file), generated from the size distribution (radii, then random sequential placement
// inside the funnel), or read back from a run's final_particles.csv (--reanalyse).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "case_file.hpp"
#include "geometry.hpp"
#include "input_files.hpp"
#include "psd.hpp"

namespace hall {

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

/// Radii of the generated cloud from the PSD (simulated scale).
inline std::vector<double> generate_radii(const HallCase& c, std::vector<SizeClass>& classes) {
  const double s = c.particle_scale;
  const auto psd = SplitLogNormal::from_quantiles(c.d10_m * s, c.d50_m * s, c.d90_m * s);
  std::vector<double> r;
  const auto n = static_cast<std::uint64_t>(c.particles);
  if (c.psd_classes > 0) {
    classes = equal_volume_classes(psd, static_cast<int>(c.psd_classes));
    if (c.psd_as_number)
      for (auto& k : classes) k.number_fraction = k.volume_fraction;
    const auto cnt = class_counts(classes, n);
    for (std::size_t k = 0; k < classes.size(); ++k)
      r.insert(r.end(), cnt[k], 0.5 * classes[k].diameter);
  } else {
    std::mt19937_64 rng(static_cast<std::uint64_t>(c.seed) ^ 0x9e3779b97f4a7c15ull);
    if (c.psd_as_number) {
      std::uniform_real_distribution<double> u(c.psd_q_min, c.psd_q_max);
      for (std::uint64_t i = 0; i < n; ++i) r.push_back(0.5 * psd.volume_quantile(u(rng)));
    } else {
      ContinuousSampler smp(psd, c.psd_q_min, c.psd_q_max);
      for (std::uint64_t i = 0; i < n; ++i) r.push_back(0.5 * smp(rng));
    }
  }
  return r;
}

/// The generated cloud's fill region is grown (below) until the spheres take at most this
/// fraction of its volume. Random sequential addition jams near 38 %; close to it a sphere
/// takes thousands of attempts, and a region too small for the cloud made the placement grow
/// with N^2 (20k spheres 5.7 s, 100k 127 s). At 30 % a sphere takes a few.
inline constexpr double kMaxFillFraction = 0.30;

/// Random sequential placement without overlap inside the funnel, largest spheres first. The
/// region [fill_lo, fill_hi] grows upwards (g.fill_hi, and the cylinder with it) first until the
/// spheres fill at most kMaxFillFraction of it, then whenever 3000 attempts in a row fail.
/// Neighbours are looked up in the 27 cells around the sphere in a hash grid of edge 2 r_max (the
/// cost of an attempt does not grow with N). `tick(placed)` is called
/// every 1024 spheres (progress, signals: it may throw to stop). Returns the spheres.
inline std::vector<Sphere> generate_cloud(std::vector<double> radii, Geometry& g, std::uint64_t seed,
                                          const std::function<void(std::size_t)>& tick = {}) {
  std::sort(radii.begin(), radii.end(), std::greater<>());
  const double rmax = radii.front();
  const double h = 2 * rmax;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  auto key = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return ((i + 1048576) << 42) | ((j + 1048576) << 21) | (k + 1048576);
  };
  auto cell = [&](double v) { return static_cast<std::int64_t>(std::floor(v / h)); };
  std::vector<Sphere> out;
  out.reserve(radii.size());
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
  // the region's volume available to sphere centres of the mean radius (200 slices)
  double volume = 0.0, rsum = 0.0;
  for (double r : radii) volume += 4.0 / 3.0 * granule::pi * r * r * r, rsum += r;
  const double rmean = rsum / static_cast<double>(radii.size());
  const auto region = [&] {
    const double zlo = std::max(g.fill_lo, 0.0), dz = (g.fill_hi - zlo) / 200.0;
    double v = 0.0;
    for (int k = 0; k < 200; ++k) {
      const double rho = std::max(0.0, g.inner_radius(zlo + (k + 0.5) * dz, rmean));
      v += granule::pi * rho * rho * dz;
    }
    return v;
  };
  for (int k = 0; k < 1000000 && volume > kMaxFillFraction * region(); ++k) grow();
  for (double r : radii) {
    bool placed = false;
    for (int attempt = 0; !placed; ++attempt) {
      if (attempt > 0 && attempt % 3000 == 0) grow();  // full: grow the region upwards
      const double zlo = std::max(g.fill_lo + r, r * 1.01);
      const double z = zlo + u(rng) * std::max(0.0, g.fill_hi - zlo);
      const double rho_max = g.inner_radius(z, r) / gap;
      if (!(rho_max > 0)) continue;
      const double rho = rho_max * std::sqrt(u(rng)), phi = 2 * granule::pi * u(rng);
      const double x = rho * std::cos(phi), y = rho * std::sin(phi);
      const std::int64_t ci = cell(x), cj = cell(y), ck = cell(z);
      bool ok = true;
      for (std::int64_t a = -1; a <= 1 && ok; ++a)
        for (std::int64_t b = -1; b <= 1 && ok; ++b)
          for (std::int64_t d = -1; d <= 1 && ok; ++d) {
            const auto it = grid.find(key(ci + a, cj + b, ck + d));
            if (it == grid.end()) continue;
            for (std::uint32_t q : it->second) {
              const Sphere& o = out[q];
              const double dx = x - o.x, dy = y - o.y, dz = z - o.z, rs = (r + o.r) * gap;
              if (dx * dx + dy * dy + dz * dz < rs * rs) {
                ok = false;
                break;
              }
            }
          }
      if (!ok) continue;
      grid[key(ci, cj, ck)].push_back(static_cast<std::uint32_t>(out.size()));
      out.push_back({x, y, z, r});
      placed = true;
    }
    if (tick && out.size() % 1024 == 0) tick(out.size());
  }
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
