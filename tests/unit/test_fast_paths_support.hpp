// SPDX-License-Identifier: MIT
#pragma once
// Shared set-up of the fast-path tests: a seeded polydisperse cloud (the five size classes of
// the reference powder, ratio 1:5.6, shares by number as in the LIGGGHTS settle-box reference
// case, bench/README.md) in a box with five
// plane walls, dense enough that most particles touch, run with the settle-box contact model.
#include <granule/granule.hpp>

#include <cmath>
#include <random>
#include <set>
#include <utility>
#include <vector>

namespace granule::test {

using FastModel = Contact<Hertz, Mindlin, Cdt>;
using FastSim = Simulation<FastModel, VelocityVerlet, VerletList<CellGrid>>;

/// Radii [m] of the reference powder's classes (d50 = 1 mm scaling) and their number fractions.
inline constexpr double psd_radius[5] = {0.18182e-3, 0.33052e-3, 0.5e-3, 0.670105e-3, 1.022725e-3};
inline constexpr double psd_share[5] = {0.806361, 0.134229, 0.038773, 0.016107, 0.004531};

struct CloudOptions {
  std::size_t n = 3000;
  double solid_fraction = 0.45;  ///< of the box, so that many particles overlap
  std::uint64_t seed = 7;
  int materials = 1;             ///< > 1: particles get materials at random (mixed pairs)
  bool lid = false;              ///< a sixth wall closing the box at the top
};

inline Config fast_config(int threads, KernelPolicy kernel, std::uint32_t reorder) {
  Config c{.dt = 5e-6, .gravity = {0, 0, -9.81}};
  c.guard_every = 0;  // overlapping start: the divergence guard is not what is tested here
  c.initial_overlap = OverlapCheck::ignore;  // (nor the overlap warning: counted only)
  c.timestep_warning = false;
  c.threads = threads;
  c.kernel = kernel;
  c.reorder_interval = reorder;
  c.reorder_min_particles = 1000;
  return c;
}

/// Fills sim with the cloud; returns the box edge [m].
template <class Sim>
inline double fill_cloud(Sim& sim, const CloudOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> radii(o.n);
  double volume = 0;
  for (auto& r : radii) {
    double q = u(rng), acc = 0;
    int c = 0;
    for (; c < 4; ++c) {
      acc += psd_share[c];
      if (q < acc) break;
    }
    r = psd_radius[c];
    volume += 4.0 / 3.0 * pi * r * r * r;
  }
  const double side = std::cbrt(volume / o.solid_fraction);
  std::vector<MaterialId> mats;
  for (int m = 0; m < o.materials; ++m)
    mats.push_back(sim.add_material({.young = 1e7 * (1 + m), .poisson = 0.267, .density = 7980}));
  for (int a = 0; a < o.materials; ++a)
    for (int b = a; b < o.materials; ++b)
      sim.set_pair(mats[static_cast<std::size_t>(a)], mats[static_cast<std::size_t>(b)],
                   {.restitution = 0.3 + 0.1 * (a + b), .sliding = 0.5, .rolling = 0.5});
  sim.add_wall(Plane{{0, 0, 0}, {1, 0, 0}}, mats[0]);
  sim.add_wall(Plane{{side, 0, 0}, {-1, 0, 0}}, mats[0]);
  sim.add_wall(Plane{{0, 0, 0}, {0, 1, 0}}, mats[0]);
  sim.add_wall(Plane{{0, side, 0}, {0, -1, 0}}, mats[0]);
  sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, mats[0]);
  if (o.lid) sim.add_wall(Plane{{0, 0, side}, {0, 0, -1}}, mats[0]);
  std::uniform_int_distribution<int> pick(0, o.materials - 1);
  std::normal_distribution<double> vel(0.0, 0.01), spin(0.0, 20.0);
  for (std::size_t i = 0; i < o.n; ++i) {
    const double r = radii[i];
    const Vec3 x(r + (side - 2 * r) * u(rng), r + (side - 2 * r) * u(rng), r + (side - 2 * r) * u(rng));
    sim.add_particle({.position = x,
                      .velocity = {vel(rng), vel(rng), vel(rng)},
                      .angular_velocity = {spin(rng), spin(rng), spin(rng)},
                      .radius = r,
                      .material = mats[static_cast<std::size_t>(pick(rng))]});
  }
  return side;
}

inline FastModel settle_box_model() {
  FastModel m;
  m.normal.limit_force = true;
  return m;
}

/// Every byte of the particle state that a run produces (positions, velocities, spins, forces,
/// torques), for byte-identity checks.
template <class Sim>
inline std::vector<double> state_bytes(const Sim& sim) {
  std::vector<double> out;
  const auto& ps = sim.particles();
  for (const Field3* f : {&ps.position, &ps.velocity, &ps.angular_velocity, &ps.force, &ps.torque})
    for (int k = 0; k < 3; ++k) out.insert(out.end(), f->col(k), f->col(k) + ps.size());
  return out;
}

/// Touching pairs of the last force evaluation, by particle ids.
inline std::set<std::pair<std::uint64_t, std::uint64_t>> contact_set(const FastSim& sim) {
  std::set<std::pair<std::uint64_t, std::uint64_t>> out;
  const auto& ps = sim.particles();
  sim.for_each_pair_contact([&](Index i, Index j) {
    const auto a = ps.id[i], b = ps.id[j];
    out.insert({std::min(a, b), std::max(a, b)});
  });
  return out;
}

/// max over particles |F_a - F_b| (and torques) relative to the largest |F| (|T|) of a.
struct Difference {
  double force = 0, torque = 0, position = 0;
};
inline Difference difference(const FastSim& a, const FastSim& b) {
  Difference d;
  double fmax = 0, tmax = 0;
  const auto& pa = a.particles();
  for (std::size_t i = 0; i < pa.size(); ++i) {
    const ParticleId id = pa.id_at(i);
    fmax = std::max(fmax, a.force(id).norm());
    tmax = std::max(tmax, a.torque(id).norm());
    d.force = std::max(d.force, (a.force(id) - b.force(id)).norm());
    d.torque = std::max(d.torque, (a.torque(id) - b.torque(id)).norm());
    d.position = std::max(d.position, (a.position(id) - b.position(id)).norm());
  }
  d.force /= fmax;
  d.torque /= tmax;
  return d;
}

}  // namespace granule::test
