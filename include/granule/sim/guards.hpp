// SPDX-License-Identifier: MIT
#pragma once
// The guards of a run, as functions of its state: the divergence checks (Config::guard_every),
// the motion bound that lets the displacement checks be skipped, the time-step checks
// (Rayleigh and Hertz times) and the material-pair check before the first step.
#include <granule/core/concepts.hpp>
#include <granule/core/error.hpp>
#include <granule/core/materials.hpp>
#include <granule/core/pair_table.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/timestep.hpp>
#include <granule/core/types.hpp>
#include <granule/geometry/wall_contact.hpp>
#include <granule/sim/config.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <set>
#include <span>
#include <string>

namespace granule::guards {

/// Throws DivergenceError naming the step, time, particle id and values for the first particle
/// with a non-finite position, velocity or spin, a speed above cfg.max_speed, or an overlap
/// (with a candidate pair or an enabled wall) above cfg.max_overlap_fraction of the radius.
template <class Walls>
void check_divergence(const ParticleStore& ps, std::span<const PairIndex> pairs, const Walls& walls,
                      const Config& cfg, std::uint64_t steps, double time) {
  using detail::to_text;
  auto fail = [&](std::size_t i, const std::string& what) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "at step %llu, t = %.9g s, particle %llu: ", static_cast<unsigned long long>(steps),
                  time, static_cast<unsigned long long>(ps.id[i]));
    throw DivergenceError(std::string("granule: run diverged ") + buf + what);
  };
  const double vmax2 = cfg.max_speed * cfg.max_speed;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const Vec3 x = ps.position.get(i), v = ps.velocity.get(i), w = ps.angular_velocity.get(i);
    if (!x.allFinite()) fail(i, "non-finite position (" + to_text(x.transpose()) + ")");
    if (!v.allFinite()) fail(i, "non-finite velocity (" + to_text(v.transpose()) + ")");
    if (!w.allFinite()) fail(i, "non-finite angular velocity (" + to_text(w.transpose()) + ")");
    if (v.squaredNorm() > vmax2)
      fail(i, "speed " + to_text(v.norm()) + " m/s above max_speed " + to_text(cfg.max_speed));
  }
  for (const PairIndex& pr : pairs) {
    const double d = (ps.position.get(pr.i) - ps.position.get(pr.j)).norm();
    const double overlap = ps.radius[pr.i] + ps.radius[pr.j] - d;
    const double rmin = std::min(ps.radius[pr.i], ps.radius[pr.j]);
    if (overlap > cfg.max_overlap_fraction * rmin)
      fail(pr.i, "overlap " + to_text(overlap) + " m with particle " + std::to_string(ps.id[pr.j]) + " exceeds " +
                     to_text(cfg.max_overlap_fraction) + " of radius " + to_text(rmin));
  }
  walls.for_each_enabled([&](const auto& wall, std::uint32_t slot, std::uint32_t) {
    for (std::size_t i = 0; i < ps.size(); ++i)
      wall.for_each_contact(ps.position.get(i), ps.radius[i], [&](const WallContact& c) {
        if (c.overlap > cfg.max_overlap_fraction * ps.radius[i])
          fail(i, "overlap " + to_text(c.overlap) + " m with wall " +
                      std::to_string(to_underlying(walls.id_of_slot(slot))) + " exceeds " +
                      to_text(cfg.max_overlap_fraction) + " of radius " + to_text(ps.radius[i]));
      });
  });
}

/// The particles' measured displacement since the last list build must be within the drift
/// bound `moved` that lets the displacement checks be skipped. Positions changed outside the
/// integrator without Simulation::invalidate() break it (contacts could then be missed
/// silently): a ConfigError instead.
template <class Search>
void check_motion_bound(const Search& search, const ParticleStore& ps, double moved, std::uint64_t steps) {
  if constexpr (DisplacementMeasuringSearch<Search>) {
    if (!std::isfinite(moved)) return;
    const double d2 = search.max_displacement2(ps);
    const double limit = moved * (1.0 + 1e-6);
    if (d2 > limit * limit) {
      char msg[320];
      std::snprintf(msg, sizeof msg,
                    "granule: at step %llu a particle has moved %.6g m since the last "
                    "neighbour-list build, more than the integrator's drifts (%.6g m): positions "
                    "were changed outside the integrator; call Simulation::invalidate() after "
                    "editing particles() directly",
                    static_cast<unsigned long long>(steps), std::sqrt(d2), moved);
      throw ConfigError(msg);
    }
  }
}

/// Smallest Rayleigh time over the particles [s] (infinity with no particles).
inline double rayleigh_time(const ParticleStore& ps, const MaterialTable& materials) {
  double t = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < ps.size(); ++i)
    t = std::min(t, granule::rayleigh_time(ps.radius[i], materials.material(MaterialId{ps.material[i]})));
  return t;
}

/// Shortest Hertzian contact duration at impact speed v_max [s]: every particle against an
/// identical one (m* = m/2, R* = r/2) and against every wall material (m*, R* of the particle),
/// Johnson's duration (core/timestep.hpp). LIGGGHTS' check/timestep/gran reports 1.32x this for
/// identical spheres at the same speed (it puts the full mass for m*).
template <class Walls>
double hertz_time(const ParticleStore& ps, const MaterialTable& materials, const Walls& walls, double v_max) {
  double t = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const Material& m = materials.material(MaterialId{ps.material[i]});
    t = std::min(t, granule::hertz_time(0.5 * ps.mass[i], 0.5 * ps.radius[i], effective_young(m, m), v_max));
    walls.for_each([&](const auto&, WallId, std::uint32_t wm, bool) {
      const Material& w = materials.material(MaterialId{wm});
      t = std::min(t, granule::hertz_time(ps.mass[i], ps.radius[i], effective_young(m, w), v_max));
    });
  }
  return t;
}

/// Every material pair that can meet (the particles' materials among themselves and with every
/// wall's) must have contact properties: an InputError naming the pair otherwise.
template <class Params, class Walls>
void check_pairs(const ParticleStore& ps, const Walls& walls, const PairTable<Params>& params) {
  std::set<std::uint32_t> used;
  for (std::size_t i = 0; i < ps.size(); ++i) used.insert(ps.material[i]);
  for (auto a : used) {
    for (auto b : used) params.require(a, b, "particle-particle contacts");
    walls.for_each([&](const auto&, WallId, std::uint32_t wm, bool) { params.require(a, wm, "particle-wall contacts"); });
  }
}

/// The time step against cfg.rayleigh_fraction of the Rayleigh time: an InputError with
/// cfg.strict_timestep, else a warning on stderr (once: `warned`). Returns false when there is
/// nothing to check yet (no particles), so the check runs again at the next set-up.
inline bool check_timestep(const ParticleStore& ps, const MaterialTable& materials, const Config& cfg, bool& warned) {
  if (ps.size() == 0) return false;
  const double tr = rayleigh_time(ps, materials);
  if (cfg.dt > cfg.rayleigh_fraction * tr) {
    char msg[256];
    std::snprintf(msg, sizeof msg, "dt = %.4g s exceeds %.0f%% of the Rayleigh time %.4g s (dt/t_R = %.3f)", cfg.dt,
                  100 * cfg.rayleigh_fraction, tr, cfg.dt / tr);
    if (cfg.strict_timestep) throw InputError("dt", detail::to_text(cfg.dt), msg);
    if (cfg.timestep_warning && !warned) std::fprintf(stderr, "granule: warning: %s\n", msg);
    warned = true;
  }
  return true;
}

}  // namespace granule::guards
