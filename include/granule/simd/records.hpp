// SPDX-License-Identifier: MIT
#pragma once
// The packed records the pair kernels read and write: per particle, the kinematics in one AoS
// record (kin_stride doubles, two cache lines) and the force/torque accumulation record (one
// line). Kept apart from the kernels so an integrator can write the kinematics records in the
// same pass as its drift (VelocityVerlet::before_force_packed).
#include <granule/core/particles.hpp>
#include <granule/parallel/omp.hpp>

#include <algorithm>
#include <cstddef>

namespace granule::simd {

/// Packed per-particle kinematics read by the pair kernels, one record of kin_stride doubles
/// (two cache lines) per particle: x y z r | vx vy vz m | wx wy wz -.
inline constexpr std::size_t kin_stride = 12;
/// Accumulation record per particle: fx fy fz tx ty tz - - (one cache line).
inline constexpr std::size_t acc_stride = 8;

/// Packs particles [begin, end) of the store into their records in `kin` (the one definition
/// of the layout).
inline void pack_range(const ParticleStore& ps, double* kin, std::size_t begin, std::size_t end) {
  const double *x = ps.position.col(0), *y = ps.position.col(1), *z = ps.position.col(2);
  const double *vx = ps.velocity.col(0), *vy = ps.velocity.col(1), *vz = ps.velocity.col(2);
  const double *wx = ps.angular_velocity.col(0), *wy = ps.angular_velocity.col(1),
               *wz = ps.angular_velocity.col(2);
  const double *r = ps.radius.data(), *m = ps.mass.data();
  for (std::size_t i = begin; i < end; ++i) {
    double* q = kin + kin_stride * i;
    q[0] = x[i], q[1] = y[i], q[2] = z[i], q[3] = r[i];
    q[4] = vx[i], q[5] = vy[i], q[6] = vz[i], q[7] = m[i];
    q[8] = wx[i], q[9] = wy[i], q[10] = wz[i], q[11] = 0.0;
  }
}

/// Packs the store into `kin` (n records); a worksharing loop inside a parallel region.
inline void pack_kinematics(const ParticleStore& ps, double* kin) {
  constexpr std::size_t block = 256;
  const std::size_t n = ps.size();
  GRANULE_OMP_FOR
  for (std::size_t b = 0; b < n; b += block) pack_range(ps, kin, b, std::min(n, b + block));
}

}  // namespace granule::simd
