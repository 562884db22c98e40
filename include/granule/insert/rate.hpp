// SPDX-License-Identifier: MIT
#pragma once
// Insertion at a rate over time (as LIGGGHTS `fix insert/rate/region`): RateInserter puts
// particles drawn from a size distribution into a region, a packet every `every` steps, at a
// mass rate [kg/s] or a particle rate [1/s], with an initial velocity, never overlapping a
// particle of the Simulation (its current positions) or another new one.
//
// Bookkeeping. Packet k (k = 0, 1, ...) is due at step s0 + k * every (s0: RateOptions::start_step,
// or the step of the first call) and adds rate * every * dt to the mass (or count) due. Sizes are
// drawn by number in one sequence; a drawn particle joins the pending list when the mass drawn so
// far plus half of its own stays within the mass due (so the drawn mass is within half a
// particle of the mass due; the count mode keeps the drawn count within 1/2 of the count due).
// At each insertion the pending particles, largest first, get up to max_attempts candidate
// centres each (region.sample, the overlap test of insert/pack.hpp against the simulation's
// particles near the region and those just inserted); those that find no place stay pending:
// the deficit, carried forward to the next packet and reported (InsertReport::deficit,
// deficit_mass; a warning on stderr when it grows, RateOptions::warn). So, without a deficit, the
// mass inserted by time t lies within one packet (rate * every * dt) plus half a particle of
// rate * (t - t0): packets are inserted at the start of their period.
//
// Calling: `inserter(sim)` after each step (`sim.run(n, inserter)`, Simulation's observer, or a
// user's loop) inserts when a packet is due and returns the report, std::nullopt otherwise; a
// call that finds several packets due (a loop calling it only now and then) inserts them all.
//
// Reproducibility and state. Sizes come from std::mt19937_64(size_stream(seed)), positions from
// std::mt19937_64(seed), through insert/random.hpp. The inserter's whole state (both engines,
// packets done, mass and count due, drawn and inserted, the pending list, the next size drawn)
// is saved by save_state() as text (doubles in hexadecimal, exact) and restored by
// restore_state() into an inserter built with the same region, distribution and options: a run
// checkpointed and resumed inserts the same particles as an uninterrupted one. Without the
// saved state it can be re-created deterministically only by replaying the same calls on the
// same particle states (the placement depends on where the particles are).
#include <granule/core/error.hpp>
#include <granule/core/types.hpp>
#include <granule/insert/pack.hpp>
#include <granule/insert/random.hpp>
#include <granule/insert/region.hpp>
#include <granule/insert/size_distribution.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace granule::insert {

struct RateOptions {
  double mass_rate = 0.0;                   ///< [kg/s]; exactly one of mass_rate and
  double particle_rate = 0.0;               ///< particle_rate [1/s] is > 0
  std::uint64_t every = 1000;               ///< insertion period [steps]
  std::optional<std::uint64_t> start_step{};  ///< step of packet 0 (default: the first call's)
  Vec3 velocity = Vec3::Zero();             ///< of the inserted particles [m/s]
  Vec3 angular_velocity = Vec3::Zero();     ///< [rad/s]
  MaterialId material{};
  std::uint64_t seed = 0;
  double gap = 1.0;                ///< centre distances >= gap (r_i + r_j) at insertion, >= 1
  std::uint64_t max_attempts = 1000;  ///< candidate centres per particle and insertion
  std::uint64_t max_particles = 0;    ///< no more particles drawn after this many (0: no limit)
  double max_mass = 0.0;              ///< nor after this mass [kg] (0: no limit)
  bool warn = true;                   ///< a line on stderr when the deficit grows
};

/// What an insertion did and where the inserter stands.
struct InsertReport {
  std::uint64_t step = 0;
  double time = 0.0;
  std::size_t inserted = 0;       ///< particles inserted by this call
  double inserted_mass = 0.0;     ///< [kg]
  std::size_t deficit = 0;        ///< particles due but not inserted (carried forward)
  double deficit_mass = 0.0;      ///< [kg]
  double due_mass = 0.0;          ///< mass due so far: rate x packets x period (mass mode) [kg]
  double due_count = 0.0;         ///< particles due so far (count mode)
  double total_mass = 0.0;        ///< inserted so far [kg]
  std::uint64_t total_count = 0;  ///< inserted so far
  std::uint64_t packets = 0;      ///< packets processed so far
};

template <InsertionRegion R, SizeDistribution D>
class RateInserter {
 public:
  RateInserter(R region, D dist, RateOptions opt)
      : region_(std::move(region)), dist_(std::move(dist)), opt_(opt), sizes_(size_stream(opt.seed)),
        positions_(opt.seed) {
    using granule::detail::to_text;
    detail::validate_region(region_);
    detail::check_gap(opt_.gap);
    const bool m = opt_.mass_rate > 0, n = opt_.particle_rate > 0;
    if (m == n || !std::isfinite(opt_.mass_rate) || !std::isfinite(opt_.particle_rate) ||
        opt_.mass_rate < 0 || opt_.particle_rate < 0)
      throw InputError("rate", "mass_rate " + to_text(opt_.mass_rate) + ", particle_rate " + to_text(opt_.particle_rate),
                       "exactly one of mass_rate [kg/s] and particle_rate [1/s] must be finite and > 0");
    if (opt_.every == 0) throw InputError("every", "0", "the insertion period must be >= 1 step");
    if (opt_.max_attempts == 0) throw InputError("max_attempts", "0", "must be >= 1");
    if (!(std::isfinite(opt_.max_mass) && opt_.max_mass >= 0))
      throw InputError("max_mass", to_text(opt_.max_mass), "must be finite and >= 0 [kg]");
  }

  /// Inserts when a packet is due (the observer of Simulation::run(n, observer)).
  template <class Sim>
  std::optional<InsertReport> operator()(Sim& sim) {
    if (!started_) {
      s0_ = opt_.start_step.value_or(sim.steps());
      started_ = true;
    }
    if (sim.steps() < s0_ || sim.steps() < s0_ + next_packet_ * opt_.every) return std::nullopt;
    const std::uint64_t last = (sim.steps() - s0_) / opt_.every;
    const double packet = (opt_.mass_rate > 0 ? opt_.mass_rate : opt_.particle_rate) *
                          static_cast<double>(opt_.every) * sim.dt();
    for (; next_packet_ <= last; ++next_packet_) (opt_.mass_rate > 0 ? due_mass_ : due_count_) += packet;
    return insert(sim);
  }

  const R& region() const { return region_; }
  const D& distribution() const { return dist_; }
  const RateOptions& options() const { return opt_; }
  double inserted_mass() const { return inserted_mass_; }
  std::uint64_t inserted_count() const { return inserted_count_; }
  std::size_t deficit() const { return pending_.size(); }
  /// Mass of the pending particles at the density of the last insertion [kg].
  double deficit_mass() const { return deficit_mass_; }
  double due_mass() const { return due_mass_; }
  double due_count() const { return due_count_; }
  std::uint64_t packets() const { return next_packet_; }

  /// The whole state as text (exact).
  std::string save_state() const {
    std::ostringstream os;
    os << "granule-rate-inserter 1\n"
       << started_ << ' ' << s0_ << ' ' << next_packet_ << ' ' << drawn_count_ << ' ' << inserted_count_ << ' '
       << has_next_ << ' ' << last_deficit_ << '\n';
    for (double v : {due_mass_, due_count_, drawn_mass_, inserted_mass_, deficit_mass_, next_d_}) os << hex(v) << ' ';
    os << '\n' << pending_.size();
    for (double d : pending_) os << ' ' << hex(d);
    os << '\n' << sizes_ << '\n' << positions_ << '\n';
    return os.str();
  }
  /// Restores a state written by save_state() (of an inserter with the same region,
  /// distribution and options). Throws InputError for text that is not such a state.
  void restore_state(std::string_view text) {
    std::istringstream is{std::string(text)};
    std::string tag;
    int version = 0;
    RateInserter s = *this;
    auto fail = [](const char* what) {
      return InputError("rate inserter state", what, "not a state written by RateInserter::save_state");
    };
    if (!(is >> tag >> version) || tag != "granule-rate-inserter" || version != 1) throw fail("header");
    if (!(is >> s.started_ >> s.s0_ >> s.next_packet_ >> s.drawn_count_ >> s.inserted_count_ >> s.has_next_ >>
          s.last_deficit_))
      throw fail("counters");
    for (double* v : {&s.due_mass_, &s.due_count_, &s.drawn_mass_, &s.inserted_mass_, &s.deficit_mass_, &s.next_d_})
      if (!read_hex(is, *v)) throw fail("totals");
    std::size_t n = 0;
    if (!(is >> n) || n > (std::size_t{1} << 32)) throw fail("pending count");
    s.pending_.assign(n, 0.0);
    for (double& d : s.pending_)
      if (!read_hex(is, d) || !(d > 0)) throw fail("pending diameters");
    if (!(is >> s.sizes_ >> s.positions_)) throw fail("engines");
    *this = std::move(s);
  }

 private:
  static std::string hex(double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%a", v);
    return b;
  }
  static bool read_hex(std::istream& is, double& v) {
    std::string t;
    if (!(is >> t)) return false;
    char* end = nullptr;
    v = std::strtod(t.c_str(), &end);
    return end == t.c_str() + t.size() && std::isfinite(v);
  }

  template <class Sim>
  InsertReport insert(Sim& sim) {
    const double rho = sim.materials().material(opt_.material).density;
    const auto mass = [rho](double d) { return rho * pi * d * d * d / 6.0; };
    // draw the sizes now due
    for (;;) {
      if (opt_.max_particles > 0 && drawn_count_ >= opt_.max_particles) break;
      if (!has_next_) {
        next_d_ = sample_diameter(dist_, sizes_);
        has_next_ = true;
      }
      const double m = mass(next_d_);
      if (opt_.max_mass > 0 && drawn_mass_ + 0.5 * m > opt_.max_mass) break;
      if (opt_.mass_rate > 0 ? drawn_mass_ + 0.5 * m > due_mass_ : drawn_count_ + 0.5 > due_count_) break;
      pending_.push_back(next_d_);
      drawn_mass_ += m;
      ++drawn_count_;
      has_next_ = false;
    }
    InsertReport rep;
    rep.step = sim.steps();
    rep.time = sim.time();
    if (!pending_.empty()) place(sim, rep, mass);
    deficit_mass_ = 0;
    for (double d : pending_) deficit_mass_ += mass(d);
    rep.deficit = pending_.size();
    rep.deficit_mass = deficit_mass_;
    rep.due_mass = due_mass_;
    rep.due_count = due_count_;
    rep.total_mass = inserted_mass_;
    rep.total_count = inserted_count_;
    rep.packets = next_packet_;
    if (opt_.warn && rep.deficit > last_deficit_)
      std::fprintf(stderr,
                   "granule: warning: insertion into region %s at step %llu: %zu particles (%.4g kg) due but "
                   "not inserted (no free place in %llu attempts each), carried forward\n",
                   region_.name().c_str(), static_cast<unsigned long long>(rep.step), rep.deficit, rep.deficit_mass,
                   static_cast<unsigned long long>(opt_.max_attempts));
    last_deficit_ = rep.deficit;
    return rep;
  }

  template <class Sim, class Mass>
  void place(Sim& sim, InsertReport& rep, const Mass& mass) {
    std::stable_sort(pending_.begin(), pending_.end(), std::greater<>());
    const double r_new = 0.5 * pending_.front();
    const auto& ps = sim.particles();
    double r_old = 0;
    for (std::size_t i = 0; i < ps.size(); ++i) r_old = std::max(r_old, ps.radius[i]);
    const double reach = opt_.gap * (r_new + std::max(r_new, r_old));
    auto [lo, hi] = region_.bounds();
    lo.array() -= reach;
    hi.array() += reach;
    detail::SphereGrid grid(reach);
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const Vec3 x = ps.position.get(i);
      if ((x.array() >= lo.array()).all() && (x.array() <= hi.array()).all()) grid.add(x, ps.radius[i]);
    }
    std::vector<double> left;
    std::uint64_t tests = 0;
    for (double d : pending_) {
      const double r = 0.5 * d;
      bool placed = false;
      for (std::uint64_t a = 0; a < opt_.max_attempts && !placed; ++a) {
        const std::optional<Vec3> c = region_.sample(r, positions_);
        if (!c || !grid.is_free(*c, r, opt_.gap, tests)) continue;
        sim.add_particle({.position = *c,
                          .velocity = opt_.velocity,
                          .angular_velocity = opt_.angular_velocity,
                          .radius = r,
                          .material = opt_.material});
        grid.add(*c, r);
        placed = true;
        ++rep.inserted;
        rep.inserted_mass += mass(d);
      }
      if (!placed) left.push_back(d);
    }
    inserted_count_ += rep.inserted;
    inserted_mass_ += rep.inserted_mass;
    pending_ = std::move(left);
  }

  R region_;
  D dist_;
  RateOptions opt_;
  Engine sizes_, positions_;
  bool started_ = false, has_next_ = false;
  std::uint64_t s0_ = 0, next_packet_ = 0, drawn_count_ = 0, inserted_count_ = 0;
  std::size_t last_deficit_ = 0;
  double due_mass_ = 0, due_count_ = 0, drawn_mass_ = 0, inserted_mass_ = 0, deficit_mass_ = 0, next_d_ = 0;
  std::vector<double> pending_;
};

}  // namespace granule::insert
