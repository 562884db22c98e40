// SPDX-License-Identifier: MIT
#pragma once
// Random sequential placement of spheres without overlap (random sequential addition, RSA:
// Widom 1966, J. Chem. Phys. 44:3888; Feder 1980, J. Theor. Biol. 87:237; as LIGGGHTS
// `fix insert/pack`) into an insertion region (insert/region.hpp: box, cylinder, cone frustum,
// closed mesh, or a user's region), optionally avoiding spheres already there (the particles of a
// Simulation: spheres_of(sim)), then added to a Simulation (add_to).
//
// Method: the spheres are placed one at a time, largest first (a large sphere finds no room once
// small ones are scattered). For each, the region draws a candidate centre where the sphere fits
// (region.sample); the candidate is kept when no sphere placed or avoided is closer than
//     |c - c_o| >= gap (r + r_o)            (gap >= 1; 1 lets spheres touch)
// and otherwise another is drawn, up to max_attempts consecutive failures for one sphere; then
// the packer stops with an InputError naming the region, the fill fraction reached and the
// target. The spheres already placed (and the avoided ones) are binned in a hash grid of cubic
// cells of edge gap (r_max + max(r_max, largest avoided radius)), the largest centre distance at
// which two spheres can conflict, so the test visits the 27 cells around the candidate: the cost
// of an attempt does not grow with the number of spheres, and placing N
// spheres at a fill fraction well below the jamming limit takes O(N) time (equal spheres jam
// near 0.38 of the volume in RSA, Feder 1980; near it a sphere needs ever more attempts).
// Optional hooks: on_stall every stall_attempts consecutive failures (a user's region may grow
// there, as the Hall example's funnel fill does), tick(placed) every tick_every spheres
// (progress; it may throw to stop).
//
// Reproducibility: the positions come from std::mt19937_64(seed) through insert/random.hpp (no
// std::uniform_real_distribution), the sizes drawn by pack_count / pack_fraction from a second
// engine seeded with size_stream(seed); the distance test is written out in scalar arithmetic
// ((dx dx + dy dy) + dz dz < (gap (r + r_o))^2), so a seed gives the same spheres, bit for bit,
// with any C++ standard library. What remains platform-dependent: the transcendental functions
// of the C library (exp, log, erfc in the size laws, cos and sin in the cylinder and cone
// samplers; glibc's differ from others' in the last bit at times) and fused multiply-adds if the
// compiler is allowed to contract (-ffp-contract, -march with FMA).
#include <granule/core/error.hpp>
#include <granule/core/types.hpp>
#include <granule/insert/random.hpp>
#include <granule/insert/region.hpp>
#include <granule/insert/size_distribution.hpp>
#include <granule/sim/config.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace granule::insert {

/// A sphere: centre [m] and radius [m].
struct Sphere {
  Vec3 centre = Vec3::Zero();
  double radius = 0.0;
};

struct PackOptions {
  std::uint64_t seed = 0;             ///< seed of the position engine (sizes: size_stream(seed))
  double gap = 1.0;                   ///< centre distances >= gap (r_i + r_j), gap >= 1
  std::uint64_t max_attempts = 100000;  ///< consecutive failed attempts for one sphere before
                                        ///< giving up (InputError); 0: no limit
  std::uint64_t stall_attempts = 0;   ///< call on_stall every this many consecutive failures
  std::function<void()> on_stall{};   ///< e.g. let the region grow
  std::uint64_t tick_every = 1024;    ///< call tick(placed) every this many spheres
  std::function<void(std::size_t)> tick{};
};

struct PackResult {
  std::vector<Sphere> spheres;   ///< in placement order (radii non-increasing)
  double volume_fraction = 0.0;  ///< their volume / region.volume() at the end
  std::uint64_t attempts = 0;    ///< candidate centres drawn
  std::uint64_t pair_tests = 0;  ///< sphere-sphere distance tests (linear in N, not quadratic)
};

namespace detail {

inline double sphere_volume(double r) { return 4.0 / 3.0 * pi * r * r * r; }

inline std::string fixed(double v, int digits = 4) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

/// Spheres binned in a hash grid of cubic cells; a query visits the 27 cells around a point.
/// The cells live in one open-addressing table (linear probing, at most half full), each holding
/// the head of a list through the spheres (next_): a query touches a table slot and the
/// spheres, no per-cell allocation.
class SphereGrid {
 public:
  explicit SphereGrid(double cell) : h_(cell) { table_.assign(1024, Slot{}); }
  void add(const Vec3& c, double r) {
    const auto id = static_cast<std::uint32_t>(spheres_.size());
    spheres_.push_back({c.x(), c.y(), c.z(), r});
    if (2 * (filled_ + 1) > table_.size()) grow();
    Slot& s = slot(key(c));
    if (s.head == empty) {
      ++filled_;
      next_.push_back(empty);
    } else {
      next_.push_back(s.head);
    }
    s.head = id;
  }
  /// No stored sphere o with |c - c_o| < gap (r + r_o); `tests` counts the distance tests.
  bool is_free(const Vec3& c, double r, double gap, std::uint64_t& tests) const {
    const Key k0 = key(c);
    for (std::int64_t a = -1; a <= 1; ++a)
      for (std::int64_t b = -1; b <= 1; ++b)
        for (std::int64_t d = -1; d <= 1; ++d) {
          const Key k{k0.i + a, k0.j + b, k0.k + d};
          for (std::size_t m = hash(k) & (table_.size() - 1);; m = (m + 1) & (table_.size() - 1)) {
            const Slot& s = table_[m];
            if (s.head == empty) break;  // no such cell
            if (!(s.key == k)) continue;
            for (std::uint32_t q = s.head; q != empty; q = next_[q]) {
              ++tests;
              const Stored& o = spheres_[q];
              const double dx = c.x() - o.x, dy = c.y() - o.y, dz = c.z() - o.z;
              const double rs = (r + o.r) * gap;
              if (dx * dx + dy * dy + dz * dz < rs * rs) return false;
            }
            break;
          }
        }
    return true;
  }
  std::size_t size() const { return spheres_.size(); }

 private:
  static constexpr std::uint32_t empty = 0xffffffffu;
  struct Key {
    std::int64_t i = 0, j = 0, k = 0;
    bool operator==(const Key&) const = default;
  };
  struct Slot {
    Key key;
    std::uint32_t head = empty;
  };
  struct Stored {
    double x, y, z, r;
  };
  /// The three indices folded by the SplitMix64 finaliser (Steele, Lea & Flood 2014).
  static std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  static std::size_t hash(const Key& k) {
    return static_cast<std::size_t>(mix(static_cast<std::uint64_t>(k.i) +
                                        mix(static_cast<std::uint64_t>(k.j) + mix(static_cast<std::uint64_t>(k.k)))));
  }
  Slot& slot(const Key& k) {
    std::size_t m = hash(k) & (table_.size() - 1);
    while (table_[m].head != empty && !(table_[m].key == k)) m = (m + 1) & (table_.size() - 1);
    table_[m].key = k;
    return table_[m];
  }
  void grow() {
    std::vector<Slot> old(2 * table_.size(), Slot{});
    old.swap(table_);
    for (const Slot& s : old)
      if (s.head != empty) slot(s.key).head = s.head;
  }
  std::int64_t index(double v) const {
    const double f = std::floor(v / h_);
    return static_cast<std::int64_t>(std::clamp(f, -4.0e18, 4.0e18));
  }
  Key key(const Vec3& c) const { return {index(c.x()), index(c.y()), index(c.z())}; }
  double h_;
  std::vector<Slot> table_;
  std::size_t filled_ = 0;
  std::vector<Stored> spheres_;
  std::vector<std::uint32_t> next_;
};

template <class R>
void validate_region(const R& region) {
  if constexpr (requires { region.validate(); }) region.validate();
}

inline void check_gap(double gap) {
  if (!(std::isfinite(gap) && gap >= 1.0))
    throw InputError("gap", granule::detail::to_text(gap), "the separation factor must be finite and >= 1");
}

}  // namespace detail

namespace detail {

/// pack() with the target fraction named in the error (NaN: the volume of all the radii).
template <InsertionRegion R>
PackResult pack_spheres(const R& region, std::vector<double> radii, const PackOptions& opt,
                        std::span<const Sphere> avoid, double target_fraction) {
  validate_region(region);
  check_gap(opt.gap);
  PackResult res;
  if (radii.empty()) return res;
  for (double r : radii)
    if (!(std::isfinite(r) && r > 0))
      throw InputError("radius", granule::detail::to_text(r), "a sphere radius must be finite and > 0 [m]");
  std::sort(radii.begin(), radii.end(), std::greater<>());
  double r_avoid = 0;
  for (const Sphere& s : avoid) r_avoid = std::max(r_avoid, s.radius);
  const double rmax = radii.front();
  SphereGrid grid(opt.gap * (rmax + std::max(rmax, r_avoid)));
  for (const Sphere& s : avoid) grid.add(s.centre, s.radius);
  Engine rng(opt.seed);
  res.spheres.reserve(radii.size());
  double placed_volume = 0;
  for (double r : radii) {
    for (std::uint64_t attempt = 0;; ++attempt) {
      if (opt.max_attempts > 0 && attempt >= opt.max_attempts) {
        const double v = region.volume();
        double target = target_fraction;
        if (std::isnan(target)) {
          double total = 0;
          for (double q : radii) total += sphere_volume(q);
          target = total / v;
        }
        throw InputError(
            "fill fraction", fixed(target),
            "region " + region.name() + ": reached a fill fraction of " + fixed(placed_volume / v) +
                " (" + std::to_string(res.spheres.size()) + " of " + std::to_string(radii.size()) +
                " spheres placed), short of the target " + fixed(target) + ": the next sphere (radius " +
                fixed(r) + " m) found no free place in " + std::to_string(opt.max_attempts) +
                " attempts (random sequential addition of equal spheres jams near 0.38)");
      }
      if (attempt > 0 && opt.stall_attempts > 0 && attempt % opt.stall_attempts == 0 && opt.on_stall)
        opt.on_stall();
      ++res.attempts;
      const std::optional<Vec3> c = region.sample(r, rng);
      if (!c || !grid.is_free(*c, r, opt.gap, res.pair_tests)) continue;
      grid.add(*c, r);
      res.spheres.push_back({*c, r});
      placed_volume += sphere_volume(r);
      break;
    }
    if (opt.tick && opt.tick_every > 0 && res.spheres.size() % opt.tick_every == 0) opt.tick(res.spheres.size());
  }
  res.volume_fraction = placed_volume / region.volume();
  return res;
}

}  // namespace detail

/// Places spheres of the given radii [m] in the region, largest first, none closer than
/// gap (r_i + r_j) to another or to a sphere of `avoid`. Throws InputError (field "fill fraction",
/// value the target: the volume of all the radii over the region's) when a sphere finds no
/// place in max_attempts consecutive attempts.
template <InsertionRegion R>
PackResult pack(const R& region, std::vector<double> radii, const PackOptions& opt = {},
                std::span<const Sphere> avoid = {}) {
  return detail::pack_spheres(region, std::move(radii), opt, avoid, std::nan(""));
}

/// n spheres with diameters drawn by number from `dist` (engine size_stream(opt.seed)), packed.
template <InsertionRegion R, SizeDistribution D>
PackResult pack_count(const R& region, const D& dist, std::size_t n, const PackOptions& opt = {},
                      std::span<const Sphere> avoid = {}) {
  Engine sizes(size_stream(opt.seed));
  std::vector<double> radii(n);
  for (double& r : radii) r = 0.5 * sample_diameter(dist, sizes);
  return pack(region, std::move(radii), opt, avoid);
}

/// Spheres drawn by number from `dist` (engine size_stream(opt.seed)) until their volume is
/// nearest to `fraction` of the region's volume (a draw is kept while the total stays below the
/// target by at least half of its volume), packed. The avoided spheres are not counted.
template <InsertionRegion R, SizeDistribution D>
PackResult pack_fraction(const R& region, const D& dist, double fraction, const PackOptions& opt = {},
                         std::span<const Sphere> avoid = {}) {
  detail::validate_region(region);
  if (!(fraction > 0 && fraction < 1))
    throw InputError("fill fraction", granule::detail::to_text(fraction), "must lie in (0, 1)");
  const double target = fraction * region.volume();
  Engine sizes(size_stream(opt.seed));
  std::vector<double> radii;
  double v = 0;
  for (;;) {
    const double r = 0.5 * sample_diameter(dist, sizes), dv = detail::sphere_volume(r);
    if (v + 0.5 * dv > target) break;
    radii.push_back(r);
    v += dv;
    if (radii.size() > 100'000'000)
      throw InputError("fill fraction", granule::detail::to_text(fraction),
                       "region " + region.name() + " would take more than 1e8 spheres");
  }
  return detail::pack_spheres(region, std::move(radii), opt, avoid, fraction);
}

/// The particles of a simulation (anything with particles(): position, radius) as spheres.
template <class Sim>
std::vector<Sphere> spheres_of(const Sim& sim) {
  const auto& ps = sim.particles();
  std::vector<Sphere> s(ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) s[i] = {ps.position.get(i), ps.radius[i]};
  return s;
}

/// Adds the spheres to the simulation as particles of one material with one velocity;
/// returns their ids in order.
template <class Sim>
std::vector<ParticleId> add_to(Sim& sim, std::span<const Sphere> spheres, MaterialId material,
                               const Vec3& velocity = Vec3::Zero(),
                               const Vec3& angular_velocity = Vec3::Zero()) {
  std::vector<ParticleId> ids;
  ids.reserve(spheres.size());
  for (const Sphere& s : spheres)
    ids.push_back(sim.add_particle({.position = s.centre,
                                    .velocity = velocity,
                                    .angular_velocity = angular_velocity,
                                    .radius = s.radius,
                                    .material = material}));
  return ids;
}

}  // namespace granule::insert
