// SPDX-License-Identifier: MIT
#pragma once
// ContactGeometry<T>: the kinematics of one contact (or of a batch of contacts, T = simd::Batch),
// computed once by the framework and passed to every law. Laws never ask whether the partner is
// a wall: the geometry already holds the wall conventions of LIGGGHTS 3.8
// (src/surface_model_default.h, normal_model_hertz.h, rolling_model_cdt.h, rolling_model_epsd2.h):
//   pair i-j: n = (x_i - x_j)/|x_i - x_j|, overlap = r_i + r_j - |x_i - x_j|,
//             r_eff = r_i r_j/(r_i + r_j), m_eff = m_i m_j/(m_i + m_j),
//             arm_i = r_i - overlap/2, arm_j = r_j - overlap/2, rolling_radius = r_eff,
//             w_rel = w_i - w_j
//   wall:     n from the wall's contact point to the centre, r_eff = r_i, m_eff = m_i,
//             arm_i = r_i - overlap/2, arm_j = 0, rolling_radius = r_i (LIGGGHTS: reff = radi),
//             w_rel = w_i (r_i - overlap/2)/(r_i - overlap) (LIGGGHTS' sidata.wr of a wall
//             contact: the spin times the contact radius over the centre distance; EPSD2 uses
//             it as is, CDT only its direction)
// The formulas are written once, generic in T: pair_geometry(PairInputs<T>) and
// wall_geometry<T>(...) serve the scalar reference (T = double) and the batched kernel
// (simd/pair_kernel.hpp loads the inputs from its packed records and calls them).
#include <granule/core/math.hpp>
#include <granule/core/types.hpp>

namespace granule {

template <class T>
struct ContactGeometry {
  Vec3T<T> normal;                     ///< unit normal, pointing into body i [-]
  T overlap;                           ///< delta_n > 0 in contact [m]
  T r_eff;                             ///< effective radius R* [m]
  T m_eff;                             ///< effective mass m* [kg]
  T arm_i;                             ///< lever arm of the contact point on i [m]
  T arm_j;                             ///< lever arm on j (0 for a wall) [m]
  T rolling_radius;                    ///< radius of the CDT rolling torque [m]
  T normal_velocity;                   ///< v_n = (v_i - v_j).n, negative when approaching [m/s]
  Vec3T<T> tangential_velocity;        ///< relative tangential velocity at the contact point [m/s]
  Vec3T<T> relative_angular_velocity;  ///< w_i - w_j; a wall: see above [rad/s]
  double dt;                           ///< time step [s] (history increments)
  /// False in the set-up force pass before the first step (LIGGGHTS' shearupdate = 0): a law
  /// then computes its force from its stored state without advancing it (what is written to
  /// the state in that pass is discarded in any case).
  bool update_history = true;
};

/// The two particles' state that a sphere-sphere contact reads (one contact, or a batch).
template <class T>
struct PairInputs {
  Vec3T<T> d, vr, wi, wj;  ///< x_i - x_j, v_i - v_j, w_i, w_j
  T ri, rj, mi, mj;
};

/// Geometry of a sphere-sphere contact from its inputs (|d| > 0; in contact overlap > 0):
/// 1/|d| once, then n = d / |d| and |d| = d.d / |d|; R* and m* harmonic; arms r - overlap/2;
/// v_t = v_r - v_n n - (a_i w_i + a_j w_j) x n (the surface velocity of i minus that of j).
template <class T>
inline ContactGeometry<T> pair_geometry(const PairInputs<T>& in, double dt) {
  ContactGeometry<T> g;
  const T d2 = in.d.squaredNorm();
  const T inv_dist = rsqrt(d2);
  const T dist = d2 * inv_dist;
  g.normal = in.d * inv_dist;
  g.overlap = in.ri + in.rj - dist;
  g.r_eff = in.ri * in.rj * rcp(in.ri + in.rj);
  g.m_eff = in.mi * in.mj * rcp(in.mi + in.mj);
  g.arm_i = in.ri - 0.5 * g.overlap;
  g.arm_j = in.rj - 0.5 * g.overlap;
  g.rolling_radius = g.r_eff;
  g.normal_velocity = in.vr.dot(g.normal);
  g.tangential_velocity =
      in.vr - g.normal_velocity * g.normal - (g.arm_i * in.wi + g.arm_j * in.wj).cross(g.normal);
  g.relative_angular_velocity = in.wi - in.wj;
  g.dt = dt;
  return g;
}

/// Builds the geometry of a sphere-sphere contact (i, j). `overlap` must be > 0.
inline ContactGeometry<double> pair_geometry(const Vec3& xi, const Vec3& xj, const Vec3& vi,
                                             const Vec3& vj, const Vec3& wi, const Vec3& wj,
                                             double ri, double rj, double mi, double mj,
                                             double dt) {
  return pair_geometry(PairInputs<double>{xi - xj, vi - vj, wi, wj, ri, rj, mi, mj}, dt);
}

/// Builds the geometry of a sphere-wall contact. `normal` points from the wall into the sphere,
/// `vr` is the sphere's velocity minus the wall's velocity at the contact point.
template <class T>
inline ContactGeometry<T> wall_geometry_relative(const Vec3T<T>& normal, const T& overlap,
                                                 const Vec3T<T>& vr, const Vec3T<T>& wi,
                                                 const T& ri, const T& mi, double dt) {
  ContactGeometry<T> g;
  g.normal = normal;
  g.overlap = overlap;
  g.r_eff = ri;
  g.m_eff = mi;
  g.arm_i = ri - 0.5 * overlap;
  g.arm_j = T(0.0);
  g.rolling_radius = ri;
  g.normal_velocity = vr.dot(normal);
  g.tangential_velocity = vr - g.normal_velocity * normal - (g.arm_i * wi).cross(normal);
  g.relative_angular_velocity = (g.arm_i * rcp(ri - overlap)) * wi;
  g.dt = dt;
  return g;
}

/// Builds the geometry of a sphere-wall contact. `normal` points from the wall into the sphere,
/// `wall_velocity` is the wall's velocity at the contact point.
inline ContactGeometry<double> wall_geometry(const Vec3& normal, double overlap, const Vec3& vi,
                                             const Vec3& wi, const Vec3& wall_velocity,
                                             double ri, double mi, double dt) {
  return wall_geometry_relative<double>(normal, overlap, vi - wall_velocity, wi, ri, mi, dt);
}

}  // namespace granule
