// SPDX-License-Identifier: MIT
#pragma once
// VerletList<Inner>: a candidate list of all pairs within r_i + r_j + skin, built by the inner
// search and reused until some particle has moved more than (skin - reach)/2 since the build
// (then no pair can have come within the contact law's reach unseen: each of the two moved at
// most (skin - reach)/2; reach = 0 for laws that act only in contact). Contact history
// survives rebuilds: it is keyed by particle ids and transferred by the Simulation.
#include <granule/core/error.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace granule {

template <class Inner>
class VerletList {
 public:
  static constexpr std::string_view name = "verlet_list";
  /// Skin [m]. <= 0 selects the smallest particle radius at the first build.
  double skin = 0.0;
  Inner inner{};
  /// Threads for the displacement check of every step and the inner search (a Simulation sets
  /// its own count).
  int threads = 1;
  /// The contact law's range beyond touch [m] (ReachAwareSearch: a Simulation sets it); the
  /// list is kept while every particle has moved less than (skin - reach)/2. Must be < skin.
  double reach = 0.0;

  VerletList() = default;
  explicit VerletList(double skin_, Inner in = {}) : skin(skin_), inner(std::move(in)) {}

  /// True when the next update() will rebuild the list.
  bool needs_rebuild(const ParticleStore& ps) const {
    return !valid_ || ps.size() != n_built_ || moved_beyond_half_skin(ps);
  }

  bool update(const ParticleStore& ps) {
    if (!needs_rebuild(ps)) return false;
    rebuild(ps);
    return true;
  }

  /// needs_rebuild for a caller that knows an upper bound `moved` [m] of every particle's
  /// displacement since the last build (Simulation, from its drift pass): no pass over the
  /// positions while the bound is below skin/2. The answer is the plain needs_rebuild's.
  bool needs_rebuild(const ParticleStore& ps, double moved) const {
    if (valid_ && ps.size() == n_built_ && moved <= displacement_bound_fraction * 0.5 * (skin - reach)) return false;
    return needs_rebuild(ps);
  }
  /// update() with such a bound, which it keeps current: 0 after a build, the measured
  /// displacement after a check that kept the list. Rebuilds exactly when update(ps) would.
  bool update(const ParticleStore& ps, double& moved) {
    if (valid_ && ps.size() == n_built_) {
      if (moved <= displacement_bound_fraction * 0.5 * (skin - reach)) return false;
      const double d2 = max_squared_displacement(ps, x0_, threads);
      if (d2 <= 0.25 * (skin - reach) * (skin - reach)) {
        moved = std::sqrt(d2);
        return false;
      }
    }
    rebuild(ps);
    moved = 0.0;
    return true;
  }
  /// Largest squared displacement of any particle since the last build (0 while the list is
  /// invalid or the particle count changed: the next update rebuilds anyway).
  double max_displacement2(const ParticleStore& ps) const {
    return valid_ && ps.size() == n_built_ ? max_squared_displacement(ps, x0_, threads) : 0.0;
  }
  std::span<const PairIndex> pairs() const { return pairs_; }
  /// The positions the list was built from, column by column (x..., y..., z...; empty before the
  /// first build). Part of the checkpointed state, so anything derived from them (the
  /// Simulation's split of the list over threads) is the same after a restart.
  std::span<const double> reference_positions() const { return x0_; }
  void invalidate() { valid_ = false; }
  /// Number of builds so far.
  std::size_t builds() const { return builds_; }

  /// Checkpoint support: everything that decides future lists (skin, the list, the positions at
  /// the last build, the build counter, the valid flag) and the inner search's state.
  template <class W>
  void write_state(W& w) const {
    w.put(skin);
    w.put_vector(pairs_);
    w.put_vector(x0_);
    w.put(static_cast<std::uint64_t>(n_built_));
    w.put(static_cast<std::uint64_t>(builds_));
    w.put(static_cast<std::uint8_t>(valid_ ? 1 : 0));
    if constexpr (requires { inner.write_state(w); }) inner.write_state(w);
  }
  template <class R>
  void read_state(R& r) {
    std::uint64_t n_built = 0, builds = 0;
    std::uint8_t valid = 0;
    r.get(skin);
    r.get_vector(pairs_);
    r.get_vector(x0_);
    r.get(n_built);
    r.get(builds);
    r.get(valid);
    n_built_ = static_cast<std::size_t>(n_built);
    builds_ = static_cast<std::size_t>(builds);
    valid_ = valid != 0;
    if (x0_.size() != 3 * n_built_ || !(skin >= 0.0))
      throw Error("checkpoint: inconsistent Verlet list state");
    if constexpr (requires { inner.read_state(r); }) inner.read_state(r);
  }

 private:
  void rebuild(const ParticleStore& ps) {
    const std::size_t n = ps.size();
    if (skin <= 0.0 && n > 0) skin = *std::min_element(ps.radius.data(), ps.radius.data() + n);
    if (!(reach >= 0.0 && reach < skin) && n > 0)
      throw ConfigError("the contact model acts up to " + detail::to_text(reach) +
                        " m apart: the Verlet list's skin (" + detail::to_text(skin) + " m) must exceed it");
    if constexpr (requires { inner.threads = 1; }) inner.threads = threads;
    inner.build(ps, skin, pairs_);
    save_positions(ps, x0_);
    n_built_ = n;
    valid_ = true;
    ++builds_;
  }
  bool moved_beyond_half_skin(const ParticleStore& ps) const {
    return !(max_squared_displacement(ps, x0_, threads) <= 0.25 * (skin - reach) * (skin - reach));
  }

  std::vector<PairIndex> pairs_;
  std::vector<double> x0_;
  std::size_t n_built_ = 0, builds_ = 0;
  bool valid_ = false;
};

}  // namespace granule
