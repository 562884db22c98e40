// SPDX-License-Identifier: MIT
#pragma once
// A single collision run through granule::Simulation (sphere-sphere head-on, or sphere on a
// Plane), with the quantities the validation tests compare with theory: maximum overlap and
// normal force, contact duration, rebound velocities, impulse integral of |F_n|, energy drift.
#include <granule/granule.hpp>

#include "support/hertz_theory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace granule::test {

/// The "rigid" plane of the impact tests: E = 1e25 Pa makes E* = E_sphere / (1 - nu^2) to 1e-14
/// (Chung & Ooi 2011 model the wall as rigid).
inline const Material rigid{1e25, 0.25, 7000};

struct ImpactSetup {
  Material sphere{};
  Material wall{};              ///< material of the Plane (against_wall only)
  bool against_wall = false;    ///< sphere on a Plane z = 0, else two identical spheres
  double radius = 0.0;          ///< [m]
  double speed = 0.0;           ///< relative normal approach speed [m/s]
  double tangential_speed = 0;  ///< initial tangential velocity along +x (wall case) [m/s]
  PairProperties pair{};        ///< restitution / friction of the contact
  double steps_per_contact = 2000;  ///< dt = Hertz duration / this
  Vec3 gravity = Vec3::Zero();
};

struct ImpactResult {
  double max_overlap = 0, max_force = 0, duration = 0;
  double rebound_normal = 0;  ///< separation speed after the contact (> 0) [m/s]
  Vec3 velocity_out = Vec3::Zero(), angular_velocity_out = Vec3::Zero();  ///< sphere 1 / the sphere
  double abs_fn_impulse = 0;  ///< sum |F_n| dt over the contact [N s]
  double arm_abs_fn_impulse = 0;  ///< sum (r - delta/2) |F_n| dt [N m s]
  double min_force = 0;       ///< most attractive normal force seen (< 0 if it turned attractive)
  double energy_drift = 0;    ///< max |E(t) - E(0)| / E(0), E = kinetic + Hertz elastic energy
  double max_torque_arm_error = 0;  ///< max | |T| - (r - delta/2)|F_t| | / ((r - delta/2)|F_t|)
  // Coulomb bookkeeping (mu = pair.sliding > 0): per touching step, |F_t| / (mu |F_n|)
  double max_coulomb_ratio = 0;    ///< > 1 means the friction force exceeded mu |F_n|
  int contact_steps = 0;
  int stick_steps = 0;             ///< steps with |F_t| < mu |F_n| (spring loading, sticking)
  int stick_after_slide = 0;       ///< such steps after the first sliding step
  double dt = 0, mass = 0, m_eff = 0, r_eff = 0, e_eff = 0;
};

/// Runs one impact to its end with the given model (Simulation with VelocityVerlet, BruteForce).
template <class Model, class Integ = VelocityVerlet>
ImpactResult run_impact(const ImpactSetup& s, Model model = {}) {
  ImpactResult out;
  const double m = 4.0 / 3.0 * hertz_pi * std::pow(s.radius, 3) * s.sphere.density;
  out.mass = m;
  out.m_eff = s.against_wall ? m : 0.5 * m;
  out.r_eff = s.against_wall ? s.radius : 0.5 * s.radius;
  out.e_eff = s.against_wall ? effective_young(s.sphere, s.wall) : effective_young(s.sphere, s.sphere);
  const double tc = hertz_duration(out.m_eff, out.r_eff, out.e_eff, s.speed);
  out.dt = tc / s.steps_per_contact;
  const double dt = out.dt;

  Simulation<Model, Integ, BruteForce> sim({.dt = dt, .gravity = s.gravity}, model);
  const MaterialId mat = sim.add_material(s.sphere);
  sim.set_pair(mat, mat, s.pair);
  const double gap = 3.0 * s.speed * dt;  // touch after about three steps
  ParticleId a{}, b{};
  if (s.against_wall) {
    const MaterialId wm = sim.add_material(s.wall);
    sim.set_pair(mat, wm, s.pair);
    sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, wm);
    a = sim.add_particle({.position = {0, 0, s.radius + gap},
                          .velocity = {s.tangential_speed, 0, -s.speed},
                          .radius = s.radius,
                          .material = mat});
  } else {
    a = sim.add_particle({.position = {-s.radius - 0.5 * gap, 0, 0},
                          .velocity = {0.5 * s.speed, 0, 0},
                          .radius = s.radius,
                          .material = mat});
    b = sim.add_particle({.position = {s.radius + 0.5 * gap, 0, 0},
                          .velocity = {-0.5 * s.speed, 0, 0},
                          .radius = s.radius,
                          .material = mat});
  }
  // normal n (into sphere a), overlap, normal relative velocity
  auto state = [&](Vec3& n, double& overlap, double& vn) {
    if (s.against_wall) {
      n = Vec3::UnitZ();
      overlap = s.radius - sim.position(a).z();
      vn = sim.velocity(a).z();
    } else {
      const Vec3 d = sim.position(a) - sim.position(b);
      n = d.normalized();
      overlap = 2 * s.radius - d.norm();
      vn = (sim.velocity(a) - sim.velocity(b)).dot(n);
    }
  };
  auto energy = [&](double overlap) {
    return kinetic_energy(sim.particles()) + hertz_elastic_energy(out.r_eff, out.e_eff, overlap);
  };
  Vec3 n;
  double overlap, vn;
  state(n, overlap, vn);
  const double e0 = energy(overlap);
  double prev_overlap = overlap, t_start = -1, t_end = -1;
  bool slid = false;
  const auto max_steps = static_cast<std::uint64_t>(20 * s.steps_per_contact + 100);
  for (std::uint64_t k = 0; k < max_steps; ++k) {
    const double t_prev = sim.time();
    sim.step();
    state(n, overlap, vn);
    const double fn = sim.force(a).dot(n) - m * s.gravity.dot(n);
    if (overlap > 0) {
      if (t_start < 0) t_start = t_prev + dt * (-prev_overlap) / (overlap - prev_overlap);
      out.max_overlap = std::max(out.max_overlap, overlap);
      out.max_force = std::max(out.max_force, fn);
      out.min_force = std::min(out.min_force, fn);
      out.abs_fn_impulse += std::abs(fn) * dt;
      out.arm_abs_fn_impulse += (s.radius - 0.5 * overlap) * std::abs(fn) * dt;
      const Vec3 f_t = sim.force(a) - m * s.gravity - sim.force(a).dot(n) * n + m * s.gravity.dot(n) * n;
      const double expect = (s.radius - 0.5 * overlap) * f_t.norm();
      if (expect > 0)
        out.max_torque_arm_error =
            std::max(out.max_torque_arm_error, std::abs(sim.torque(a).norm() - expect) / expect);
      ++out.contact_steps;
      if (s.pair.sliding > 0 && fn != 0) {
        const double ratio = f_t.norm() / (s.pair.sliding * std::abs(fn));
        out.max_coulomb_ratio = std::max(out.max_coulomb_ratio, ratio);
        if (ratio < 1 - 1e-9) {
          ++out.stick_steps;
          if (slid) ++out.stick_after_slide;
        } else {
          slid = true;
        }
      }
    } else if (t_start >= 0) {
      t_end = t_prev + dt * prev_overlap / (prev_overlap - overlap);
      break;
    }
    out.energy_drift = std::max(out.energy_drift, std::abs(energy(std::max(overlap, 0.0)) - e0) / e0);
    prev_overlap = overlap;
  }
  if (t_end < 0) throw std::runtime_error("impact did not end");
  out.duration = t_end - t_start;
  out.rebound_normal = vn;
  out.velocity_out = sim.velocity(a);
  out.angular_velocity_out = sim.angular_velocity(a);
  return out;
}

}  // namespace granule::test
