// SPDX-License-Identifier: MIT
#pragma once
// BruteForce: every pair tested, O(N^2). The reference that the other searches are tested against.
// As a NeighbourSearch it rebuilds every step; as the inner search of VerletList it builds with a
// skin. Pairs are emitted with id(i) < id(j), in ascending order of the first index.
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>

#include <span>
#include <utility>
#include <vector>

namespace granule {

namespace detail {
/// Appends (i, j) ordered so that the smaller particle id comes first. Branch-free: in a
/// reordered store which one has the smaller id is a coin toss, so a branch on it cannot be
/// predicted (bench/README.md, "Design decisions, measured").
inline void push_pair(const ParticleStore& ps, Index i, Index j, std::vector<PairIndex>& out) {
  const bool keep = ps.id[i] < ps.id[j];
  out.push_back({keep ? i : j, keep ? j : i});
}
}  // namespace detail

struct BruteForce {
  static constexpr std::string_view name = "brute_force";

  /// All pairs with |x_i - x_j| < r_i + r_j + skin.
  void build(const ParticleStore& ps, double skin, std::vector<PairIndex>& out) const {
    out.clear();
    const std::size_t n = ps.size();
    const double *x = ps.position.col(0), *y = ps.position.col(1), *z = ps.position.col(2);
    const double* r = ps.radius.data();
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        const double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
        const double cut = r[i] + r[j] + skin;
        if (dx * dx + dy * dy + dz * dz < cut * cut)
          detail::push_pair(ps, static_cast<Index>(i), static_cast<Index>(j), out);
      }
  }

  /// Pairs up to this gap beyond touch [m]: a Simulation sets it to its contact model's range
  /// (ReachAwareSearch; 0 for laws that act only in contact).
  double reach = 0.0;

  bool update(const ParticleStore& ps) {
    build(ps, reach, pairs_);
    return true;
  }
  std::span<const PairIndex> pairs() const { return pairs_; }
  void invalidate() {}

  /// Checkpoint support (W: put/put_vector, R: get/get_vector of trivially copyable types).
  template <class W>
  void write_state(W& w) const {
    w.put_vector(pairs_);
  }
  template <class R>
  void read_state(R& r) {
    r.get_vector(pairs_);
  }

 private:
  std::vector<PairIndex> pairs_;
};

}  // namespace granule
