// SPDX-License-Identifier: MIT
#pragma once
// The optional fused first half of a step that Simulation asks of an integrator which offers
// `before_force_fused(ParticleStore&, double dt, const FusedDrift&)` (VelocityVerlet does):
// one pass over the particles, block by block, that
//   1. applies the previous step's after_force first when Simulation deferred it
//      (Simulation::run(n) defers it between its own steps, where nothing can observe the
//      velocities: the two half kicks are then one pass over memory instead of two, with the
//      same two roundings, so the result is the same to the bit);
//   2. does before_force;
//   3. writes the pair kernels' records (simd::pack_range) while the block is in L1;
//   4. reports the longest drift of the step, from which Simulation bounds how far any particle
//      has moved since the last neighbour-list build: the displacement checks (a pass over all
//      positions each) are skipped while the bound is far from the threshold.
#include <cmath>
#include <cstddef>

namespace granule {

/// One thread's part of a drift's extent (one cache line, so threads do not share lines).
struct alignas(64) DriftExtent {
  double step2 = 0.0;  // largest squared drift |x_new - x_old|^2 computed as |dt v|^2 [m^2]
  double coord = 0.0;  // largest |coordinate| after the drift [m] (for the rounding of x + dt v)
};

struct FusedDrift {
  double* kin = nullptr;           // the records to write (simd::kin_stride doubles per particle)
  bool finish_previous = false;    // apply the previous step's after_force first
  DriftExtent* extent = nullptr;   // per thread (parallel::thread_id()); null: not measured
};

/// Upper bound of every particle's displacement in a drift of the given extents: the longest
/// |dt v| plus the rounding of x + dt v and of the product (a few ulps of the largest
/// coordinate and of the step).
inline double drift_bound(const DriftExtent* e, int threads) {
  double s2 = 0.0, c = 0.0;
  for (int t = 0; t < threads; ++t) {
    s2 = e[t].step2 > s2 ? e[t].step2 : s2;
    c = e[t].coord > c ? e[t].coord : c;
  }
  constexpr double eps = 2.220446049250313e-16;
  // s2 and c are NaN-free: the drift's max skips NaN (and a NaN particle is the guards' business)
  return std::sqrt(s2) * (1.0 + 8.0 * eps) + 4.0 * eps * c;
}

}  // namespace granule
