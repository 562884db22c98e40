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

/// The derived speed bound of Config::max_speed = 0 [m/s], from the state after a set-up force
/// pass: 10 x (v0 + v_el + sqrt(2 a L)) + 1 m/s, v0 the largest |v| + |w| r, v_el the largest
/// sqrt(2 r |F_contact| / m) (the speed the set-up's contact force would give over a whole
/// radius: what an initial overlap can store), a = |g| + max |F_ext| / m, L the diagonal of the
/// box holding the particles and the finite part of the domain. Energy conservation bounds a
/// particle's speed by those terms for contact laws that dissipate; the factor 10 and the 1 m/s
/// leave room for concentrations of energy a bound per particle cannot see. Beyond: a blow-up.
inline double derived_speed_bound(const ParticleStore& ps, const Vec3& gravity, const Domain* domain) {
  double v0 = 0.0, vel2 = 0.0, a = 0.0;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const double m = ps.mass[i], r = ps.radius[i];
    v0 = std::max(v0, ps.velocity.get(i).norm() + ps.angular_velocity.get(i).norm() * r);
    const Vec3 f_ext = ps.external_force.get(i);
    a = std::max(a, f_ext.norm() / m);
    vel2 = std::max(vel2, 2.0 * r * (ps.force.get(i) - m * gravity - f_ext).norm() / m);
    const Vec3 x = ps.position.get(i);
    lo = lo.cwiseMin(x - Vec3::Constant(r));
    hi = hi.cwiseMax(x + Vec3::Constant(r));
  }
  if (domain)
    for (int k = 0; k < 3; ++k) {
      if (std::isfinite(domain->lo[k])) lo[k] = std::min(lo[k], domain->lo[k]);
      if (std::isfinite(domain->hi[k])) hi[k] = std::max(hi[k], domain->hi[k]);
    }
  const double extent = ps.size() > 0 ? (hi - lo).norm() : 0.0;
  const double bound = 10.0 * (v0 + std::sqrt(vel2) + std::sqrt(2.0 * (gravity.norm() + a) * extent)) + 1.0;
  return std::isfinite(bound) ? bound : std::numeric_limits<double>::infinity();
}

/// Overlaps above cfg.initial_overlap_fraction of the smaller radius among the candidate pairs
/// and with the enabled walls, at a set-up: their count, and a sentence naming the worst.
struct OverlapReport {
  std::size_t count = 0;
  double worst = 0.0;  ///< the largest overlap / smaller radius found [-]
  std::string text;    ///< the worst, in words (empty when count == 0)
};
/// "1.2e-05 m (12 % of radius 0.0001 m)"
inline std::string overlap_words(double overlap, double fraction, double radius) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.3g m (%.3g %% of radius %.3g m)", overlap, 100.0 * fraction, radius);
  return buf;
}
template <class Walls>
OverlapReport initial_overlaps(const ParticleStore& ps, std::span<const PairIndex> pairs, const Walls& walls,
                               double fraction) {
  OverlapReport rep;
  for (const PairIndex& pr : pairs) {
    const double d = (ps.position.get(pr.i) - ps.position.get(pr.j)).norm();
    const double rmin = std::min(ps.radius[pr.i], ps.radius[pr.j]);
    const double q = (ps.radius[pr.i] + ps.radius[pr.j] - d) / rmin;
    if (!(q > fraction)) continue;
    ++rep.count;
    if (q > rep.worst) {
      rep.worst = q;
      const std::uint64_t a = std::min(ps.id[pr.i], ps.id[pr.j]), b = std::max(ps.id[pr.i], ps.id[pr.j]);
      rep.text = "particles " + std::to_string(a) + " and " + std::to_string(b) + " overlap by " +
                 overlap_words(q * rmin, q, rmin);
    }
  }
  walls.for_each_enabled([&](const auto& wall, std::uint32_t slot, std::uint32_t) {
    for (std::size_t i = 0; i < ps.size(); ++i)
      wall.for_each_contact(ps.position.get(i), ps.radius[i], [&](const WallContact& c) {
        const double q = c.overlap / ps.radius[i];
        if (!(q > fraction)) return;
        ++rep.count;
        if (q > rep.worst) {
          rep.worst = q;
          rep.text = "particle " + std::to_string(ps.id[i]) + " overlaps wall " +
                     std::to_string(to_underlying(walls.id_of_slot(slot))) + " by " +
                     overlap_words(c.overlap, q, ps.radius[i]);
        }
      });
  });
  return rep;
}

/// "speed 50.37 m/s above the speed bound 8.938 m/s"
inline std::string speed_words(double v, double bound) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "speed %.4g m/s above the speed bound %.4g m/s", v, bound);
  return buf;
}

/// Config::initial_overlap at a set-up: the overlaps above Config::initial_overlap_fraction
/// counted (returned), and by the option a warning on stderr or an InputError naming the worst.
template <class Walls>
std::size_t check_initial_overlaps(const ParticleStore& ps, std::span<const PairIndex> pairs, const Walls& walls,
                                   const Config& cfg) {
  const OverlapReport rep = initial_overlaps(ps, pairs, walls, cfg.initial_overlap_fraction);
  if (rep.count == 0 || cfg.initial_overlap == OverlapCheck::ignore) return rep.count;
  char head[96];
  std::snprintf(head, sizeof head, "%zu overlap(s) above %.3g %% of the smaller radius", rep.count,
                100.0 * cfg.initial_overlap_fraction);
  const std::string what = std::string(head) + " before the first step; the worst: " + rep.text;
  if (cfg.initial_overlap == OverlapCheck::error) {
    char worst[32];
    std::snprintf(worst, sizeof worst, "%.3g", rep.worst);
    throw InputError("initial overlap", std::string(worst) + " of the smaller radius",
                     what + " (Config::initial_overlap = error)");
  }
  std::fprintf(stderr,
               "granule: warning: %s (overlapping spheres fly apart on the first step; "
               "Config::initial_overlap)\n",
               what.c_str());
  return rep.count;
}

/// Throws DivergenceError naming the step, time, particle id and values for the first particle
/// with a non-finite position, velocity or spin, a speed above max_speed, or an overlap
/// (with a candidate pair or an enabled wall) above cfg.max_overlap_fraction of the radius.
template <class Walls>
void check_divergence(const ParticleStore& ps, std::span<const PairIndex> pairs, const Walls& walls,
                      const Config& cfg, double max_speed, std::uint64_t steps, double time) {
  using detail::to_text;
  auto fail = [&](std::size_t i, const std::string& what) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "at step %llu, t = %.9g s, particle %llu: ", static_cast<unsigned long long>(steps),
                  time, static_cast<unsigned long long>(ps.id[i]));
    throw DivergenceError(std::string("granule: run diverged ") + buf + what);
  };
  const double vmax2 = max_speed * max_speed;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const Vec3 x = ps.position.get(i), v = ps.velocity.get(i), w = ps.angular_velocity.get(i);
    if (!x.allFinite()) fail(i, "non-finite position (" + to_text(x.transpose()) + ")");
    if (!v.allFinite()) fail(i, "non-finite velocity (" + to_text(v.transpose()) + ")");
    if (!w.allFinite()) fail(i, "non-finite angular velocity (" + to_text(w.transpose()) + ")");
    if (v.squaredNorm() > vmax2)
      fail(i, speed_words(v.norm(), max_speed) +
                  (cfg.max_speed > 0.0 ? " (Config::max_speed)"
                                       : " (derived at set-up: Config::max_speed = 0; set it to allow more)"));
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
