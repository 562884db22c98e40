// SPDX-License-Identifier: MIT
#pragma once
// Shared set-up of the benchmarks: the settle-box beds (LIGGGHTS dumps of settled polydisperse
// beds, anchors/settle-box/: the reference powder's PSD scaled to d50 = 1 mm) with the anchor's
// model, material and walls. N = 10 000 and 50 000 are the anchor's own beds; 200 000 tiles the
// 50 000 bed 2 x 2 in x and y, mirrored (a 40 mm box). Without the anchor folder (CI) a seeded
// random cloud of the same PSD stands in (labelled "synthetic").
#include <granule/granule.hpp>
#include <granule/io/liggghts.hpp>

#include <fstream>
#include <random>
#include <string>
#include <vector>

#ifndef GRANULE_ANCHOR_DIR
#define GRANULE_ANCHOR_DIR ""
#endif

namespace granule::bench {

struct Atom {
  double x, y, z, vx, vy, vz, r;
};
struct Dump {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  std::vector<Atom> atoms;
};

/// The last snapshot of a LIGGGHTS `dump custom` text file (io/liggghts.hpp: columns by name;
/// id, x y z and radius required, vx vy vz when present). Throws granule::InputError naming the
/// file and line when it cannot be read.
inline Dump read_dump(const std::string& path) {
  const io::liggghts::Snapshot s = io::liggghts::read_dump(path);
  Dump d;
  const Vec3 lo = s.box.bound_lo(), hi = s.box.bound_hi();
  for (int k = 0; k < 3; ++k) d.lo[k] = lo[k], d.hi[k] = hi[k];
  d.atoms.reserve(s.atoms.size());
  for (const io::liggghts::Atom& a : s.atoms)
    d.atoms.push_back({a.position.x(), a.position.y(), a.position.z(), a.velocity.x(),
                       a.velocity.y(), a.velocity.z(), a.radius});
  return d;
}

/// A seeded random cloud of the reference PSD (no anchor folder): n particles in a box.
inline Dump synthetic_bed(std::size_t n) {
  constexpr double radius[5] = {0.18182e-3, 0.33052e-3, 0.5e-3, 0.670105e-3, 1.022725e-3};
  constexpr double share[5] = {0.806361, 0.134229, 0.038773, 0.016107, 0.004531};
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Dump d;
  double volume = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double q = u(rng);
    double acc = 0;
    int c = 0;
    for (; c < 4; ++c)
      if (q < (acc += share[c])) break;
    d.atoms.push_back({0, 0, 0, 0, 0, 0, radius[c]});
    volume += 4.0 / 3.0 * pi * radius[c] * radius[c] * radius[c];
  }
  const double side = std::cbrt(volume / 0.5);
  for (auto& a : d.atoms) {
    a.x = a.r + (side - 2 * a.r) * u(rng);
    a.y = a.r + (side - 2 * a.r) * u(rng);
    a.z = a.r + (side - 2 * a.r) * u(rng);
  }
  d.hi[0] = d.hi[1] = d.hi[2] = side;
  return d;
}

/// Whether the anchor's settled beds are there (else bed() returns the synthetic cloud).
inline bool anchor_beds() {
  return std::ifstream(std::string(GRANULE_ANCHOR_DIR) + "/box10000_settled.txt").good();
}

/// Tiles the bed 2 x 2 in x and y, mirrored across the seams (the 200k bed from the 50k one).
/// Each new tile is the bed reflected in x and/or y (velocities too), so a particle that leaned
/// on a side wall now leans on its own mirror image at the seam: the seam supports the bed as
/// the wall did. (Translated copies left a planar crack there -- particles that touched opposite
/// walls facing each other with no overlap and no lateral support -- and that bed loosened:
/// 2 x contacts / N = 3.1-3.2 over the timed steps, against 4.03 mirrored and 4.05 on the 50k
/// bed itself.)
inline void tile_mirrored(Dump& d) {
  const double two_hi[2] = {2.0 * d.hi[0], 2.0 * d.hi[1]};
  const std::size_t m = d.atoms.size();
  for (int t = 1; t < 4; ++t)
    for (std::size_t i = 0; i < m; ++i) {
      Atom a = d.atoms[i];
      if (t & 1) a.x = two_hi[0] - a.x, a.vx = -a.vx;
      if (t >> 1) a.y = two_hi[1] - a.y, a.vy = -a.vy;
      d.atoms.push_back(a);
    }
  d.hi[0] = two_hi[0] - d.lo[0];
  d.hi[1] = two_hi[1] - d.lo[1];
}

/// The bed of n = 10 000, 50 000 or 200 000 particles; `synthetic` tells whether it is made up.
inline Dump bed(std::size_t n, bool& synthetic) {
  const std::string dir = GRANULE_ANCHOR_DIR;
  const std::string file = dir + (n <= 10000 ? "/box10000_settled.txt" : "/box50000_settled.txt");
  synthetic = !std::ifstream(file).good();
  if (synthetic) return synthetic_bed(n);
  Dump d = read_dump(file);
  if (n > 50000) tile_mirrored(d);
  return d;
}

using Model = Contact<Hertz, Mindlin, Cdt>;
using Sim = Simulation<Model, VelocityVerlet, VerletList<CellGrid>>;

inline Model settle_box_model() {
  Model m;
  m.normal.limit_force = true;  // limitForce on
  return m;
}

/// The settle-box case: anchor material and model, five plane walls, dt 5e-6 s, skin 0.2 mm.
inline void fill(Sim& sim, const Dump& d) {
  const MaterialId steel = sim.add_material({.young = 1.0e7, .poisson = 0.267, .density = 7980});
  sim.set_pair(steel, steel, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.5});
  sim.add_wall(Plane{{d.lo[0], 0, 0}, {1, 0, 0}}, steel);
  sim.add_wall(Plane{{d.hi[0], 0, 0}, {-1, 0, 0}}, steel);
  sim.add_wall(Plane{{0, d.lo[1], 0}, {0, 1, 0}}, steel);
  sim.add_wall(Plane{{0, d.hi[1], 0}, {0, -1, 0}}, steel);
  sim.add_wall(Plane{{0, 0, d.lo[2]}, {0, 0, 1}}, steel);
  for (const Atom& a : d.atoms)
    sim.add_particle({.position = {a.x, a.y, a.z}, .velocity = {a.vx, a.vy, a.vz},
                      .angular_velocity = {0, 0, 0}, .radius = a.r, .material = steel});
}

/// The settle-box search: VerletList, skin 0.2 mm, over a size-aware CellGrid.
inline VerletList<CellGrid> search() {
  CellGrid g;
  g.size_aware = true;
  return VerletList<CellGrid>(0.2e-3, g);
}

inline Config config(int threads, KernelPolicy kernel = KernelPolicy::simd) {
  Config c{.dt = 5.0e-6, .gravity = {0, 0, -9.81}};
  c.threads = threads;
  c.kernel = kernel;
  c.timestep_warning = false;
  return c;
}

/// Resident memory of the process (VmRSS) and its peak (VmHWM) [MiB].
inline double proc_mib(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::string k = key;
  while (std::getline(f, line))
    if (line.rfind(k, 0) == 0) return std::stod(line.substr(k.size())) / 1024.0;
  return -1;
}

}  // namespace granule::bench
