// SPDX-License-Identifier: MIT
#pragma once
// The time left that the progress lines print (outputs.hpp: ProgressReport).
//   RateWindow   the current phase's rate, simulated seconds per wall-clock second, over the last
//                `window` progress intervals (the ratio of their sums); none until the phase has
//                had that many intervals, so a rate measured over one noisy interval, or carried
//                over from another phase (a packing bed slows the steps down several-fold), is
//                never shown
//   phase_eta()  what is left at that rate: of a phase whose end is known (the discharge, from
//                the particles still in the funnel and the count rate, once the flow has run for
//                20 flow samples), the estimate; of a phase
//                that ends on the kinetic-energy criterion (settle, heap), only the bound its
//                time limit sets; or the time to a stop (stop_at_s, --stop-at) that comes first
//   eta_text()   "ETA --", "phase ETA ~12 s", "phase ETA <= 95 s", "ETA ~40 s to the stop"
// No dependency on the simulation: tests/test_eta.cpp drives it with synthetic timings.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <deque>
#include <optional>
#include <string>

namespace hall {

/// Simulated seconds per wall-clock second of the current phase over its last `window`
/// progress intervals.
class RateWindow {
 public:
  static constexpr std::size_t kDefaultWindow = 5;
  explicit RateWindow(std::size_t window = kDefaultWindow) : n_(std::max<std::size_t>(1, window)) {}
  /// A new phase: earlier measurements no longer count.
  void reset() { pts_.clear(); }
  /// One progress report: simulated time and wall-clock time [s] (both cumulative).
  void add(double sim_s, double wall_s) {
    pts_.push_back({sim_s, wall_s});
    while (pts_.size() > n_ + 1) pts_.pop_front();
  }
  std::size_t intervals() const { return pts_.empty() ? 0 : pts_.size() - 1; }
  std::size_t window() const { return n_; }
  /// The rate over the last `window` intervals; none before the phase has had that many, or when
  /// the clock or the simulation did not advance.
  std::optional<double> rate() const {
    if (intervals() < n_) return std::nullopt;
    const double dsim = pts_.back().sim - pts_.front().sim;
    const double dwall = pts_.back().wall - pts_.front().wall;
    if (!(dsim > 0) || !(dwall > 0) || !std::isfinite(dsim / dwall)) return std::nullopt;
    return dsim / dwall;
  }

 private:
  struct Point {
    double sim, wall;
  };
  std::size_t n_;
  std::deque<Point> pts_;
};

/// What the current phase has left, in simulated seconds.
struct PhaseLeft {
  double bound_s = 0.0;              ///< up to the phase's time limit
  std::optional<double> estimate_s;  ///< the expected rest, when the phase's end is predictable
  std::optional<double> to_stop_s;   ///< up to a stop (stop_at_s, --stop-at), if one is set
  /// The phase's end is predictable but not yet predicted (the discharge before its flow rate is
  /// measured): no ETA rather than its limit (discharge_max_s is far beyond its usual length).
  bool awaits_estimate = false;
};

/// The time left, wall-clock seconds.
struct Eta {
  enum Kind { unknown, estimate, bound, to_stop } kind = unknown;
  double seconds = 0.0;
};

/// The ETA of the current phase at `rate` (simulated s per wall s; none: not measured yet).
inline Eta phase_eta(std::optional<double> rate, const PhaseLeft& left) {
  if (!rate || !(*rate > 0)) return {};
  const double phase = left.estimate_s ? std::min(*left.estimate_s, left.bound_s) : left.bound_s;
  if (left.to_stop_s && *left.to_stop_s <= phase)
    return {Eta::to_stop, std::max(0.0, *left.to_stop_s) / *rate};
  if (left.awaits_estimate && !left.estimate_s) return {};
  return {left.estimate_s ? Eta::estimate : Eta::bound, std::max(0.0, phase) / *rate};
}

inline std::string eta_text(const Eta& e) {
  char b[64];
  switch (e.kind) {
    case Eta::estimate:
      std::snprintf(b, sizeof b, "phase ETA ~%.0f s", e.seconds);
      break;
    case Eta::bound:
      std::snprintf(b, sizeof b, "phase ETA <= %.0f s", e.seconds);
      break;
    case Eta::to_stop:
      std::snprintf(b, sizeof b, "ETA ~%.0f s to the stop", e.seconds);
      break;
    default:
      return "ETA --";
  }
  return b;
}

}  // namespace hall
