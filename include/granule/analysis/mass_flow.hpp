// SPDX-License-Identifier: MIT
#pragma once
// Mass flow through a counting disc (the Hall flow meter's measurement): each particle is counted
// once, when its centre crosses the plane z = z_plane downwards within radius `radius` of the
// axis (as LIGGGHTS `fix massflow/mesh ... count once` with a planar disc mesh), and
// the cumulative mass and count are sampled at a fixed interval. steady_rate() gives the mean
// rate over the steady part of a record: the least-squares slope of cumulative mass against time
// over the samples between two fractions of the final mass (the hall-small LIGGGHTS reference case uses 0.2-0.8).
#include <cmath>
#include <cstdint>
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>
#include <limits>
#include <span>
#include <vector>

namespace granule {

/// One sample of a flow record.
struct FlowSample {
  double time = 0.0;         ///< [s]
  double mass = 0.0;         ///< cumulative mass through the plane [kg]
  std::uint64_t count = 0;   ///< cumulative particle count
  std::uint64_t inside = 0;  ///< particles still in the vessel (user-defined region), if tracked
};

/// Counts particles crossing a horizontal disc downwards, once per particle id.
class MassFlowCounter {
 public:
  MassFlowCounter() = default;
  /// Disc at height z_plane [m], centred on (x0, y0), radius [m] (infinite: every crossing).
  MassFlowCounter(double z_plane, double x0, double y0, double radius)
      : z_(z_plane), x0_(x0), y0_(y0), r2_(radius * radius) {}

  /// Starts tracking: remembers which side each particle is on; earlier crossings are ignored.
  void arm(const ParticleStore& ps) {
    prev_z_.assign(prev_z_.size(), std::numeric_limits<double>::quiet_NaN());
    for (std::size_t i = 0; i < ps.size(); ++i) remember(ps.id[i], ps.position.col(2)[i]);
    armed_ = true;
  }
  /// Checks every particle for a downward crossing since the last call (call every step).
  void update(const ParticleStore& ps) {
    if (!armed_) return;
    const double *x = ps.position.col(0), *y = ps.position.col(1), *z = ps.position.col(2);
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const std::uint64_t id = ps.id[i];
      if (id >= prev_z_.size()) grow(id);
      const double zp = prev_z_[id];
      if (counted_[id]) continue;
      if (zp > z_ && z[i] <= z_) {
        const double dx = x[i] - x0_, dy = y[i] - y0_;
        if (dx * dx + dy * dy <= r2_) {
          counted_[id] = 1;
          mass_ += ps.mass[i];
          ++count_;
        }
      }
      prev_z_[id] = z[i];
    }
  }
  double mass() const { return mass_; }
  std::uint64_t count() const { return count_; }
  bool counted(std::uint64_t id) const { return id < counted_.size() && counted_[id]; }
  double plane() const { return z_; }

  // state access (checkpointing)
  const std::vector<double>& previous_heights() const { return prev_z_; }
  const std::vector<unsigned char>& counted_flags() const { return counted_; }
  bool armed() const { return armed_; }
  void restore(std::vector<double> prev_z, std::vector<unsigned char> counted, double mass,
               std::uint64_t count, bool armed) {
    prev_z_ = std::move(prev_z);
    counted_ = std::move(counted);
    mass_ = mass;
    count_ = count;
    armed_ = armed;
  }

 private:
  void grow(std::uint64_t id) {
    prev_z_.resize(id + 1, std::numeric_limits<double>::quiet_NaN());
    counted_.resize(id + 1, 0);
  }
  void remember(std::uint64_t id, double z) {
    if (id >= prev_z_.size()) grow(id);
    prev_z_[id] = z;
  }

  double z_ = 0.0, x0_ = 0.0, y0_ = 0.0, r2_ = std::numeric_limits<double>::infinity();
  std::vector<double> prev_z_;
  std::vector<unsigned char> counted_;
  double mass_ = 0.0;
  std::uint64_t count_ = 0;
  bool armed_ = false;
};

/// Least-squares straight line y = a + b t.
struct LineFit {
  double intercept = 0.0, slope = 0.0;
  double r2 = 0.0;    ///< coefficient of determination [-]
  std::size_t n = 0;  ///< points used
};

inline LineFit fit_line(std::span<const double> t, std::span<const double> y) {
  LineFit f;
  f.n = t.size();
  if (f.n < 2) return f;
  double st = 0, sy = 0;
  for (std::size_t k = 0; k < f.n; ++k) st += t[k], sy += y[k];
  const double mt = st / static_cast<double>(f.n), my = sy / static_cast<double>(f.n);
  double stt = 0, sty = 0, syy = 0;
  for (std::size_t k = 0; k < f.n; ++k) {
    stt += (t[k] - mt) * (t[k] - mt);
    sty += (t[k] - mt) * (y[k] - my);
    syy += (y[k] - my) * (y[k] - my);
  }
  if (!(stt > 0)) return f;
  f.slope = sty / stt;
  f.intercept = my - f.slope * mt;
  f.r2 = syy > 0 ? sty * sty / (stt * syy) : 1.0;
  return f;
}

/// Steady mass flow of a record.
struct SteadyFlow {
  double rate = 0.0;        ///< mean mass flow rate [kg/s] (0 when too few samples)
  double t_begin = 0.0;     ///< first sample used [s]
  double t_end = 0.0;       ///< last sample used [s]
  double r2 = 0.0;          ///< linearity of the cumulative mass over the window [-]
  std::size_t samples = 0;  ///< samples in the window
};

/// Least-squares slope of cumulative mass against time over the samples whose mass lies in
/// [lo, hi] x the final mass (the hall-small LIGGGHTS reference case's rule: lo = 0.2, hi = 0.8).
inline SteadyFlow steady_rate(std::span<const FlowSample> rec, double lo = 0.2, double hi = 0.8) {
  SteadyFlow s;
  if (rec.empty()) return s;
  const double total = rec.back().mass;
  std::vector<double> t, m;
  for (const FlowSample& r : rec)
    if (r.mass >= lo * total && r.mass <= hi * total) t.push_back(r.time), m.push_back(r.mass);
  if (t.size() < 2) return s;
  const LineFit f = fit_line(t, m);
  s.rate = f.slope;
  s.r2 = f.r2;
  s.t_begin = t.front();
  s.t_end = t.back();
  s.samples = t.size();
  return s;
}

}  // namespace granule
