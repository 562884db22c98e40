// SPDX-License-Identifier: MIT
#pragma once
// ParticleStore: the SoA particle data of spheres, with a stable id <-> index map.
// [0, owned()) are this process's particles; ghost particles (a later MPI decomposition) would
// occupy [owned(), size()) and are empty here. Every field is visited by for_each_field, so
// permute/remove (and later pack/unpack) cannot forget one.
#include <granule/core/field.hpp>
#include <granule/core/types.hpp>
#include <granule/parallel/omp.hpp>
#include <granule/simd/batch.hpp>

#include <algorithm>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

namespace granule {

class ParticleStore {
 public:
  Field3 position, velocity, angular_velocity;  ///< [m], [m/s], [rad/s]
  Field3 force, torque;                         ///< totals of the last force evaluation [N], [N m]
  Field3 external_force, external_torque;       ///< written by an embedding code; kept between steps
  Field1<double> radius{0.0};                   ///< [m]
  Field1<double> mass{0.0};                     ///< [kg]
  Field1<double> inv_mass{0.0};                 ///< [1/kg]; 0 in padding
  Field1<double> inv_inertia{0.0};              ///< 1 / (2/5 m r^2) [1/(kg m^2)]; 0 in padding
  Field1<std::uint32_t> material{0};
  Field1<std::uint64_t> id{0};

  std::size_t size() const { return radius.size(); }
  std::size_t owned() const { return size(); }
  std::size_t capacity() const { return radius.capacity(); }

  /// Appends a particle; returns its index.
  Index push_back(ParticleId pid, const Vec3& x, const Vec3& v, const Vec3& w, double r, double m,
                  std::uint32_t mat) {
    const std::size_t i = size();
    resize(i + 1);
    position.set(i, x);
    velocity.set(i, v);
    angular_velocity.set(i, w);
    radius[i] = r;
    mass[i] = m;
    inv_mass[i] = 1.0 / m;
    inv_inertia[i] = 1.0 / (0.4 * m * r * r);
    material[i] = mat;
    id[i] = to_underlying(pid);
    const auto u = to_underlying(pid);
    if (u >= index_of_.size()) index_of_.resize(u + 1, invalid_index);
    index_of_[u] = static_cast<Index>(i);
    return static_cast<Index>(i);
  }

  /// Index of a particle id, or invalid_index when it is not (or no longer) stored.
  Index index_of(ParticleId pid) const {
    const auto u = to_underlying(pid);
    return u < index_of_.size() ? index_of_[u] : invalid_index;
  }
  ParticleId id_at(std::size_t i) const { return ParticleId{id[i]}; }

  /// Reorders: new position k holds the particle that was at order[k]. `order` is a permutation.
  void permute(std::span<const Index> order) {
    for_each_field([&](auto& f) { permute_field(f, order); });
    for (std::size_t k = 0; k < size(); ++k) index_of_[id[k]] = static_cast<Index>(k);
  }

  /// Removes the particle at index i by moving the last one into its place.
  void remove(std::size_t i) {
    const std::size_t last = size() - 1;
    index_of_[id[i]] = invalid_index;
    if (i != last) {
      for_each_field([&](auto& f) { move_entry(f, last, i); });
      index_of_[id[i]] = static_cast<Index>(i);
    }
    resize(last);
  }

  /// Rebuilds the id -> index map from the id field (ids below `id_bound`), after a restore.
  void rebuild_index(std::size_t id_bound) {
    index_of_.assign(id_bound, invalid_index);
    for (std::size_t k = 0; k < size(); ++k) index_of_[id[k]] = static_cast<Index>(k);
  }

  void resize(std::size_t n) {
    for_each_field([n](auto& f) { f.resize(n); });
  }

  /// Visits every per-particle field (the single field list).
  template <class F>
  void for_each_field(F&& f) {
    f(position), f(velocity), f(angular_velocity), f(force), f(torque), f(external_force),
        f(external_torque), f(radius), f(mass), f(inv_mass), f(inv_inertia), f(material), f(id);
  }

 private:
  static void move_entry(Field3& f, std::size_t from, std::size_t to) { f.set(to, f.get(from)); }
  template <class T>
  static void move_entry(Field1<T>& f, std::size_t from, std::size_t to) {
    f[to] = f[from];
  }
  // permute() reuses these buffers, so periodic reordering allocates nothing once they have grown.
  template <class T>
  std::vector<T>& scratch() {
    if constexpr (std::is_same_v<T, double>)
      return scratch_f64_;
    else if constexpr (std::is_same_v<T, std::uint64_t>)
      return scratch_u64_;
    else
      return scratch_u32_;
  }
  void permute_field(Field3& f, std::span<const Index> order) {
    std::vector<double>& tmp = scratch<double>();
    tmp.resize(order.size());
    for (int k = 0; k < 3; ++k) {
      double* c = f.col(k);
      for (std::size_t i = 0; i < order.size(); ++i) tmp[i] = c[order[i]];
      std::copy(tmp.begin(), tmp.end(), c);
    }
  }
  template <class T>
  void permute_field(Field1<T>& f, std::span<const Index> order) {
    static_assert(std::is_same_v<T, double> || std::is_same_v<T, std::uint64_t> ||
                  std::is_same_v<T, std::uint32_t>);
    std::vector<T>& tmp = scratch<T>();
    tmp.resize(order.size());
    for (std::size_t i = 0; i < order.size(); ++i) tmp[i] = f[order[i]];
    std::copy(tmp.begin(), tmp.end(), f.data());
  }

  std::vector<Index> index_of_;
  std::vector<double> scratch_f64_;
  std::vector<std::uint64_t> scratch_u64_;
  std::vector<std::uint32_t> scratch_u32_;
};

/// Positions saved column by column (x..., y..., z...: 3 n doubles), as neighbour lists keep
/// them to decide when to rebuild.
inline void save_positions(const ParticleStore& ps, std::vector<double>& x0) {
  const std::size_t n = ps.size();
  x0.resize(3 * n);
  for (int k = 0; k < 3; ++k) std::copy_n(ps.position.col(k), n, x0.data() + static_cast<std::size_t>(k) * n);
}
/// A displacement check may be skipped while a known upper bound of every particle's motion
/// stays below this fraction of its threshold (the margin covers the rounding of positions
/// and of the bound, ~1e-12 relative): the check's answer is then known.
inline constexpr double displacement_bound_fraction = 0.999;

/// Largest squared displacement of particles [begin, end) since save_positions() (x0 saved for
/// the whole store; a NaN position is skipped: the divergence guards report it).
inline double max_squared_displacement(const ParticleStore& ps, const std::vector<double>& x0,
                                       std::size_t begin, std::size_t end) {
  using B = simd::Batch;
  constexpr std::size_t W = simd::width;
  const std::size_t n = ps.size();
  const double *x = ps.position.col(0), *y = ps.position.col(1), *z = ps.position.col(2);
  const double *x0p = x0.data(), *y0 = x0p + n, *z0 = y0 + n;
  B m(0.0);  // lane-wise maxima; select() keeps m where d is NaN
  std::size_t i = begin;
  for (; i + W <= end; i += W) {
    const B dx = B::load_unaligned(x + i) - B::load_unaligned(x0p + i);
    const B dy = B::load_unaligned(y + i) - B::load_unaligned(y0 + i);
    const B dz = B::load_unaligned(z + i) - B::load_unaligned(z0 + i);
    const B d = dx * dx + dy * dy + dz * dz;
    m = xsimd::select(d > m, d, m);
  }
  alignas(64) double lanes[W];
  m.store_aligned(lanes);
  double worst = 0.0;
  for (const double v : lanes) worst = v > worst ? v : worst;
  for (; i < end; ++i) {
    const double dx = x[i] - x0p[i], dy = y[i] - y0[i], dz = z[i] - z0[i];
    const double d = dx * dx + dy * dy + dz * dz;
    worst = d > worst ? d : worst;
  }
  return worst;
}
/// The same over the whole store.
inline double max_squared_displacement(const ParticleStore& ps, const std::vector<double>& x0) {
  return max_squared_displacement(ps, x0, 0, ps.size());
}
/// The same on `threads` threads (each a contiguous part; the maximum does not depend on the
/// split). Below 8192 particles per thread the calling thread does it alone.
inline double max_squared_displacement(const ParticleStore& ps, const std::vector<double>& x0, int threads) {
  const std::size_t n = ps.size();
  if (threads <= 1 || n < 8192 * static_cast<std::size_t>(threads)) return max_squared_displacement(ps, x0);
  constexpr int max_threads = 256;
  threads = threads < max_threads ? threads : max_threads;
  double part[max_threads] = {};
  parallel::run(threads, [&](int t, int team) {
    const parallel::Range r = parallel::split(n, t, team);
    part[t] = max_squared_displacement(ps, x0, r.begin, r.end);
  });
  double worst = 0.0;
  for (int t = 0; t < threads; ++t) worst = part[t] > worst ? part[t] : worst;
  return worst;
}

}  // namespace granule
