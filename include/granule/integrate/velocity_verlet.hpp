// SPDX-License-Identifier: MIT
#pragma once
// VelocityVerlet: kick-drift-kick for translation and rotation of spheres (I = 2/5 m r^2), as
// LIGGGHTS `fix nve/sphere` and mesa_pd's kernel/VelocityVerlet.h. Second order, symplectic.
//   before_force: v += dt/2 F/m;  w += dt/2 T/I;  x += dt v
//   after_force:  v += dt/2 F/m;  w += dt/2 T/I
// The loops are element-wise (no reductions), vectorised, and worksharing loops when called
// inside a parallel region (parallel_loops: Simulation then runs each phase on its threads); the
// result does not depend on the thread count.
#include <granule/core/particles.hpp>
#include <granule/parallel/omp.hpp>
#include <granule/simd/records.hpp>

#include <algorithm>
#include <cstddef>
#include <string_view>

namespace granule {

struct VelocityVerlet {
  static constexpr std::string_view name = "velocity_verlet";
  static constexpr bool parallel_loops = true;

  void before_force(ParticleStore& ps, double dt) const {
    kick(ps, 0.5 * dt);
    drift(ps, dt);
  }
  void after_force(ParticleStore& ps, double dt) const { kick(ps, 0.5 * dt); }

  /// before_force and the packing of the pair kernels' records (simd::pack_range) in one pass,
  /// block by block while the block is in L1 (Simulation calls it when the integrator has it;
  /// the same values as before_force then simd::pack_kinematics, one pass over memory fewer).
  void before_force_packed(ParticleStore& ps, double dt, double* kin) const {
    constexpr std::size_t block = 256;
    const std::size_t n = ps.size();
    GRANULE_OMP_FOR
    for (std::size_t b = 0; b < n; b += block) {
      const std::size_t e = std::min(n, b + block);
      kick_range(ps, 0.5 * dt, b, e);
      drift_range(ps, dt, b, e);
      simd::pack_range(ps, kin, b, e);
    }
  }

  static void kick(ParticleStore& ps, double h) {
    constexpr std::size_t block = 1024;
    const std::size_t n = ps.size();
    GRANULE_OMP_FOR
    for (std::size_t b = 0; b < n; b += block) kick_range(ps, h, b, std::min(n, b + block));
  }
  static void drift(ParticleStore& ps, double dt) {
    constexpr std::size_t block = 1024;
    const std::size_t n = ps.size();
    GRANULE_OMP_FOR
    for (std::size_t b = 0; b < n; b += block) drift_range(ps, dt, b, std::min(n, b + block));
  }
  /// v += h F/m, w += h T/I for particles [begin, end).
  static void kick_range(ParticleStore& ps, double h, std::size_t begin, std::size_t end) {
    const double* im = ps.inv_mass.data();
    const double* ii = ps.inv_inertia.data();
    double *v0 = ps.velocity.col(0), *v1 = ps.velocity.col(1), *v2 = ps.velocity.col(2);
    double *w0 = ps.angular_velocity.col(0), *w1 = ps.angular_velocity.col(1),
           *w2 = ps.angular_velocity.col(2);
    const double *f0 = ps.force.col(0), *f1 = ps.force.col(1), *f2 = ps.force.col(2);
    const double *t0 = ps.torque.col(0), *t1 = ps.torque.col(1), *t2 = ps.torque.col(2);
    GRANULE_SIMD
    for (std::size_t i = begin; i < end; ++i) {
      v0[i] += h * f0[i] * im[i];
      v1[i] += h * f1[i] * im[i];
      v2[i] += h * f2[i] * im[i];
      w0[i] += h * t0[i] * ii[i];
      w1[i] += h * t1[i] * ii[i];
      w2[i] += h * t2[i] * ii[i];
    }
  }
  /// x += dt v for particles [begin, end).
  static void drift_range(ParticleStore& ps, double dt, std::size_t begin, std::size_t end) {
    double *x0 = ps.position.col(0), *x1 = ps.position.col(1), *x2 = ps.position.col(2);
    const double *v0 = ps.velocity.col(0), *v1 = ps.velocity.col(1), *v2 = ps.velocity.col(2);
    GRANULE_SIMD
    for (std::size_t i = begin; i < end; ++i) {
      x0[i] += dt * v0[i];
      x1[i] += dt * v1[i];
      x2[i] += dt * v2[i];
    }
  }
};

}  // namespace granule
