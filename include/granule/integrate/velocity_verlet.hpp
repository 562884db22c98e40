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

  /// The columns a step touches, with the kick and the drift of one particle written once
  /// (kick_range, drift_range and kick_drift_range all use them: the same statements, so the
  /// same bits whatever the compiler contracts into FMAs).
  struct Columns {
    const double *im, *ii;
    double *v0, *v1, *v2, *w0, *w1, *w2;
    const double *f0, *f1, *f2, *t0, *t1, *t2;
    double *x0, *x1, *x2;
    explicit Columns(ParticleStore& ps)
        : im(ps.inv_mass.data()), ii(ps.inv_inertia.data()),
          v0(ps.velocity.col(0)), v1(ps.velocity.col(1)), v2(ps.velocity.col(2)),
          w0(ps.angular_velocity.col(0)), w1(ps.angular_velocity.col(1)), w2(ps.angular_velocity.col(2)),
          f0(ps.force.col(0)), f1(ps.force.col(1)), f2(ps.force.col(2)),
          t0(ps.torque.col(0)), t1(ps.torque.col(1)), t2(ps.torque.col(2)),
          x0(ps.position.col(0)), x1(ps.position.col(1)), x2(ps.position.col(2)) {}
    // Through the columns, statement by statement: register temporaries would let a compiler
    // share the product of two kicks and round otherwise (run(n) would no longer equal
    // n x step(), which a test checks).
    void kick(double h, std::size_t i) const {
      v0[i] += h * f0[i] * im[i];
      v1[i] += h * f1[i] * im[i];
      v2[i] += h * f2[i] * im[i];
      w0[i] += h * t0[i] * ii[i];
      w1[i] += h * t1[i] * ii[i];
      w2[i] += h * t2[i] * ii[i];
    }
    void drift(double dt, std::size_t i) const {
      x0[i] += dt * v0[i];
      x1[i] += dt * v1[i];
      x2[i] += dt * v2[i];
    }
  };

  /// Kicks half steps (Kicks times) then drifts particles [begin, end) in one loop, as
  /// kick_range and drift_range would; returns the range's largest |dt v|^2 (from |v|^2, scaled
  /// once) and |x|, NaN skipped.
  template <int Kicks>
  static DriftExtent kick_drift_range(ParticleStore& ps, double dt, std::size_t begin, std::size_t end) {
    const double h = 0.5 * dt;
    const Columns c(ps);
    double s2 = 0.0, xm = 0.0;
    GRANULE_SIMD_MAX(s2, xm)
    for (std::size_t i = begin; i < end; ++i) {
      for (int k = 0; k < Kicks; ++k) c.kick(h, i);
      c.drift(dt, i);
      const double q = c.v0[i] * c.v0[i] + c.v1[i] * c.v1[i] + c.v2[i] * c.v2[i];
      s2 = q > s2 ? q : s2;
      const double a = std::max(std::max(std::abs(c.x0[i]), std::abs(c.x1[i])), std::abs(c.x2[i]));
      xm = a > xm ? a : xm;
    }
    return {dt * dt * s2, xm};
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
    const Columns c(ps);
    GRANULE_SIMD
    for (std::size_t i = begin; i < end; ++i) c.kick(h, i);
  }
  /// x += dt v for particles [begin, end).
  static void drift_range(ParticleStore& ps, double dt, std::size_t begin, std::size_t end) {
    const Columns c(ps);
    GRANULE_SIMD
    for (std::size_t i = begin; i < end; ++i) c.drift(dt, i);
  }
};

}  // namespace granule
