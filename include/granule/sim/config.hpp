// SPDX-License-Identifier: MIT
#pragma once
// The value types of a run: its settings (Config), what add_particle takes (ParticleSpec), the
// optional domain and the particles that left it, and the per-phase wall-clock times.
#include <granule/core/materials.hpp>
#include <granule/core/types.hpp>
#include <granule/simd/kernel_policy.hpp>

#include <chrono>
#include <cstdint>
#include <limits>

namespace granule {

namespace detail {
/// Seconds of a monotonic clock (phase timing).
inline double phase_clock() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
/// Adds the time since t0 to a phase and returns the clock (phase timing).
inline double lap(double& phase, double t0) {
  const double t = phase_clock();
  phase += t - t0;
  return t;
}
}  // namespace detail

/// What a set-up does about overlapping particles (Config::initial_overlap).
enum class OverlapCheck { ignore, warn, error };

/// Run-wide settings.
struct Config {
  double dt = 0.0;                     ///< time step [s]
  Vec3 gravity = Vec3::Zero();         ///< [m/s^2]
  double rayleigh_fraction = 0.2;      ///< dt above this fraction of t_R warns (LIGGGHTS: 0.2)
  bool strict_timestep = false;        ///< make that warning an error
  bool timestep_warning = true;        ///< print the warning (stderr, once)
  /// Divergence guards, run every `guard_every` steps (0 = never) and, after every set-up
  /// (the first step, and each after particles were added), at its 1st, 2nd, 4th, 8th, ...
  /// step until the regular ones take over, so a blow-up is caught when it starts: non-finite
  /// positions, velocities or angular velocities, a speed above the speed bound, an overlap
  /// above `max_overlap_fraction` of the smaller radius. A failure throws DivergenceError
  /// naming the step, time, particle id and values.
  std::uint32_t guard_every = 100;
  double max_overlap_fraction = 0.5;   ///< [-]
  /// The speed bound [m/s]. 0 (the default): derived at each set-up (Simulation::speed_bound),
  /// 10 x (v0 + v_el + sqrt(2 a L)) + 1 m/s with v0 the largest particle speed (translation
  /// plus spin times radius), v_el the largest sqrt(2 r |F_contact| / m) of the set-up forces
  /// (what initial overlaps can release), a = |g| + the largest |F_ext| / m, L the diagonal of
  /// the box holding the particles and the domain (where finite): ten times the fastest speed
  /// the initial state and a fall through the whole system can give. With walls that move, or
  /// forces applied later, set it (infinity: no bound).
  double max_speed = 0.0;
  /// Initial overlaps: at each set-up, the candidate pairs and the enabled walls are checked
  /// for overlaps above `initial_overlap_fraction` of the smaller radius (a placement error: a
  /// cloud of overlapping spheres explodes on the first step). warn: one line on stderr per
  /// set-up that finds any (count and the worst); error: an InputError naming the worst;
  /// ignore: counted only (Simulation::initial_overlaps).
  OverlapCheck initial_overlap = OverlapCheck::warn;
  double initial_overlap_fraction = 0.05;  ///< [-]
  /// Performance settings (the physics does not depend on them beyond round-off):
  /// OpenMP threads of the force and integration loops (0 = all available; 1 without OpenMP).
  /// For a given count, runs are deterministic (byte-identical run to run).
  int threads = 1;
  /// Pair-force kernel: simd (batched, when the model supports it) or scalar (the reference).
  KernelPolicy kernel = KernelPolicy::simd;
  /// Reorder the particles along a Morton curve at set-up and every `reorder_interval`
  /// neighbour-list builds (0 = never), when there are at least `reorder_min_particles`.
  /// Indices (not ids) change on a reorder.
  std::uint32_t reorder_interval = 20;
  std::size_t reorder_min_particles = 2048;
  /// Near list: with a Verlet list of skin s, each step tests for contact only the candidates
  /// found within r_i + r_j + near_fraction * s at the last near-list build (rebuilt when a
  /// particle has moved near_fraction * s / 2 since, and with every Verlet-list build). The
  /// contacts found, their order and so the results are the same as without it (bit for bit);
  /// it only skips candidates that cannot touch yet. 0 turns it off.
  double near_fraction = 0.25;
  /// Accumulate the wall-clock time of each phase of the steps (Simulation::phase_times; for
  /// profiling: two clock reads per phase and thread, nothing when off).
  bool phase_timing = false;
  /// Print a warning (stderr, once) when kernel = simd is asked for a model the batched kernel
  /// cannot run (it then runs the scalar kernel; Simulation::kernel_in_use says which runs).
  bool kernel_warning = true;
};

/// Wall-clock seconds spent in each phase of the steps since the last reset, with
/// Config::phase_timing. integrate, search and force_region are timed by the calling thread;
/// the phases inside the force region by each thread of the team (Simulation::phase_times(t)),
/// so pair_wait shows the load imbalance and force_region minus a thread's phases the region's
/// fork and join.
struct PhaseTimes {
  double integrate = 0.0;     ///< kicks and drifts (the fused pass and any closing kick)
  double search = 0.0;        ///< reorders, neighbour-list updates and the history transfer
  double force_region = 0.0;  ///< the whole parallel force region
  double near_lists = 0.0;    ///< near-list builds (the thread's chunk of the candidates)
  double narrow = 0.0;        ///< contact tests of the near list (or chunk), with the prefetch
                              ///< of the contacts' histories
  double pairs = 0.0;         ///< pair kernel and accumulation of the contacts found
  double pair_wait = 0.0;     ///< waiting for the team (after pairs and walls) before the sums
  double sums = 0.0;          ///< the force sums (and the barrier that ends them)
  double walls = 0.0;         ///< particle-wall contacts (the thread's particles)
};

/// Optional simulation domain: particles whose centre leaves it are removed and reported.
struct Domain {
  Vec3 lo = Vec3::Constant(-std::numeric_limits<double>::infinity());  ///< [m]
  Vec3 hi = Vec3::Constant(std::numeric_limits<double>::infinity());   ///< [m]
  bool contains(const Vec3& x) const {
    return (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
  }
};

/// A particle that left the domain: when and where.
struct LostParticle {
  ParticleId id;
  double time;      ///< [s]
  std::uint64_t step;
  Vec3 position;    ///< [m]
  Vec3 velocity;    ///< [m/s]
  double radius;    ///< [m]
  double mass;      ///< [kg]
};

/// What add_particle takes. The mass follows from the material's density.
struct ParticleSpec {
  Vec3 position = Vec3::Zero();          ///< [m]
  Vec3 velocity = Vec3::Zero();          ///< [m/s]
  Vec3 angular_velocity = Vec3::Zero();  ///< [rad/s]
  double radius = 0.0;                   ///< [m]
  MaterialId material{};
};

}  // namespace granule
