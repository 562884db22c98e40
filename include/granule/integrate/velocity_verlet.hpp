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
#include <granule/integrate/fused_drift.hpp>
#include <granule/parallel/omp.hpp>
#include <granule/simd/records.hpp>

#include <algorithm>
#include <cmath>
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
  /// block by block while the block is in L1 (the same values as before_force then
  /// simd::pack_kinematics, one pass over memory fewer).
  void before_force_packed(ParticleStore& ps, double dt, double* kin) const {
    before_force_fused(ps, dt, FusedDrift{.kin = kin});
  }

  /// The fused first half Simulation uses (integrate/fused_drift.hpp): [the deferred
  /// after_force], before_force, the records, and the drift's extent, in one pass. The same
  /// values as the separate calls, bit for bit (the same operations in the same order).
  void before_force_fused(ParticleStore& ps, double dt, const FusedDrift& pass) const {
    constexpr std::size_t block = 256;
    const std::size_t n = ps.size();
    DriftExtent ext{};
    GRANULE_OMP_FOR
    for (std::size_t b = 0; b < n; b += block) {
      const std::size_t e = std::min(n, b + block);
      const DriftExtent d = pass.finish_previous ? kick_drift_range<2>(ps, dt, b, e)
                                                 : kick_drift_range<1>(ps, dt, b, e);
      ext.step2 = d.step2 > ext.step2 ? d.step2 : ext.step2;
      ext.coord = d.coord > ext.coord ? d.coord : ext.coord;
      if (pass.kin != nullptr) simd::pack_range(ps, pass.kin, b, e);
    }
    if (pass.extent != nullptr) pass.extent[parallel::thread_id()] = ext;
  }

  /// Kicks half steps (v += dt/2 F/m, w += dt/2 T/I, written as kick_range writes them, so
  /// the same bits) then drifts (as drift_range) particles [begin, end) in one loop; returns the
  /// range's largest |dt v|^2 (from |v|^2, scaled once) and |x|, NaN skipped.
  template <int Kicks>
  static DriftExtent kick_drift_range(ParticleStore& ps, double dt, std::size_t begin, std::size_t end) {
    // Written through the columns, statement by statement, exactly as kick_range and
    // drift_range: a compiler that contracts a * b + c into an FMA then contracts each kick on
    // its own as there (register temporaries let it share the product of the two kicks and
    // round differently: run(n) would no longer equal n x step(), which a test checks).
    const double h = 0.5 * dt;
    const double* im = ps.inv_mass.data();
    const double* ii = ps.inv_inertia.data();
    double *v0 = ps.velocity.col(0), *v1 = ps.velocity.col(1), *v2 = ps.velocity.col(2);
    double *w0 = ps.angular_velocity.col(0), *w1 = ps.angular_velocity.col(1),
           *w2 = ps.angular_velocity.col(2);
    const double *f0 = ps.force.col(0), *f1 = ps.force.col(1), *f2 = ps.force.col(2);
    const double *t0 = ps.torque.col(0), *t1 = ps.torque.col(1), *t2 = ps.torque.col(2);
    double *x0 = ps.position.col(0), *x1 = ps.position.col(1), *x2 = ps.position.col(2);
    double s2 = 0.0, c = 0.0;
    GRANULE_SIMD_MAX(s2, c)
    for (std::size_t i = begin; i < end; ++i) {
      for (int k = 0; k < Kicks; ++k) {
        v0[i] += h * f0[i] * im[i];
        v1[i] += h * f1[i] * im[i];
        v2[i] += h * f2[i] * im[i];
        w0[i] += h * t0[i] * ii[i];
        w1[i] += h * t1[i] * ii[i];
        w2[i] += h * t2[i] * ii[i];
      }
      x0[i] += dt * v0[i];
      x1[i] += dt * v1[i];
      x2[i] += dt * v2[i];
      const double q = v0[i] * v0[i] + v1[i] * v1[i] + v2[i] * v2[i];
      s2 = q > s2 ? q : s2;
      const double a = std::max(std::max(std::abs(x0[i]), std::abs(x1[i])), std::abs(x2[i]));
      c = a > c ? a : c;
    }
    return {dt * dt * s2, c};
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
