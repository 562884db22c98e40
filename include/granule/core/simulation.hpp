// SPDX-License-Identifier: MIT
#pragma once
// Simulation<Model, Integrator, Search, Walls>: the host of the policies. Holds particles,
// materials, the pair table, contact histories, walls and the policies by value.
// step():  1. integrator.before_force          (VV: half kick + drift)
//          2. neighbour update; history transferred by id when the list was rebuilt
//          3. F = m g + F_ext, T = T_ext
//          4. pair loop: geometry once, model.evaluate, f_i += F, f_j -= F
//          5. wall loop over enabled walls (per-contact history as for pairs)
//          6. integrator.after_force, t += dt
// No virtual calls; no allocation once buffers have grown (neighbour rebuilds reuse capacity).
// Before the first step (and after particles are added or removed) a set-up force evaluation
// runs without advancing histories, as LIGGGHTS' setup(), so velocity Verlet starts from the
// forces of the initial state.
#include <granule/contact/geometry.hpp>
#include <granule/core/concepts.hpp>
#include <granule/core/contact_store.hpp>
#include <granule/core/error.hpp>
#include <granule/core/materials.hpp>
#include <granule/core/pair_table.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/timestep.hpp>
#include <granule/core/types.hpp>
#include <granule/geometry/wall_set.hpp>
#include <granule/core/fused_drift.hpp>
#include <granule/geometry/revolved_segment.hpp>
#include <granule/neighbour/spatial_order.hpp>
#include <granule/parallel/omp.hpp>
#include <granule/simd/kernel_policy.hpp>
#include <granule/simd/narrow_phase.hpp>
#include <granule/simd/pair_kernel.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <cstdio>
#include <limits>
#include <set>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace granule {

namespace detail {
/// Seconds of a monotonic clock (phase timing).
inline double phase_clock() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
/// Full access to a Simulation's state, for checkpoint/restart (io/checkpoint.hpp) only.
struct SimulationAccess;
}  // namespace detail

/// Run-wide settings.
struct Config {
  double dt = 0.0;                     ///< time step [s]
  Vec3 gravity = Vec3::Zero();         ///< [m/s^2]
  double rayleigh_fraction = 0.2;      ///< dt above this fraction of t_R warns (LIGGGHTS: 0.2)
  bool strict_timestep = false;        ///< make that warning an error
  bool timestep_warning = true;        ///< print the warning (stderr, once)
  /// Divergence guards, run every `guard_every` steps (0 = never): non-finite positions,
  /// velocities or angular velocities, a speed above `max_speed`, an overlap above
  /// `max_overlap_fraction` of the smaller radius. A failure throws DivergenceError naming the
  /// step, time, particle id and values.
  std::uint32_t guard_every = 100;
  double max_overlap_fraction = 0.5;   ///< [-]
  double max_speed = std::numeric_limits<double>::infinity();  ///< [m/s]
  /// Performance settings (the physics does not depend on them beyond round-off):
  /// OpenMP threads of the force and integration loops (0 = all available; 1 without OpenMP).
  /// For a given count, runs are deterministic (byte-identical run to run).
  int threads = 1;
  /// Pair-force kernel: simd (batched, when the model supports it) or scalar (the reference).
  KernelPolicy kernel = KernelPolicy::simd;
  /// Reorder the particles along a Morton curve at set-up and every `reorder_interval`
  /// neighbour-list builds (0 = never), when there are at least `reorder_min_particles`.
  /// Indices (not ids) change on a reorder.
  std::uint32_t reorder_interval = 20;
  std::size_t reorder_min_particles = 2048;
  /// Near list: with a Verlet list of skin s, each step tests for contact only the candidates
  /// found within r_i + r_j + near_fraction * s at the last near-list build (rebuilt when a
  /// particle has moved near_fraction * s / 2 since, and with every Verlet-list build). The
  /// contacts found, their order and so the results are the same as without it (bit for bit);
  /// it only skips candidates that cannot touch yet. 0 turns it off.
  double near_fraction = 0.25;
  /// Accumulate the wall-clock time of each phase of the steps (Simulation::phase_times; for
  /// profiling: two clock reads per phase and thread, nothing when off).
  bool phase_timing = false;
  /// Print a warning (stderr, once) when kernel = simd is asked for a model the batched kernel
  /// cannot run (it then runs the scalar kernel; Simulation::kernel_in_use says which runs).
  bool kernel_warning = true;
};

/// Wall-clock seconds spent in each phase of the steps since the last reset, with
/// Config::phase_timing. integrate, search and force_region are timed by the calling thread;
/// the phases inside the force region by each thread of the team (Simulation::phase_times(t)),
/// so pair_wait shows the load imbalance and force_region minus a thread's phases the region's
/// fork and join.
struct PhaseTimes {
  double integrate = 0.0;     ///< kicks and drifts (the fused pass and any closing kick)
  double search = 0.0;        ///< reorders, neighbour-list updates and the history transfer
  double force_region = 0.0;  ///< the whole parallel force region
  double near_lists = 0.0;    ///< near-list builds (the thread's chunk of the candidates)
  double narrow = 0.0;        ///< contact tests of the near list (or chunk), with the prefetch
                              ///< of the contacts' histories
  double pairs = 0.0;         ///< pair kernel and accumulation of the contacts found
  double pair_wait = 0.0;     ///< waiting for the team before the force sums
  double sums = 0.0;          ///< the force sums (and the barrier that ends them)
  double walls = 0.0;         ///< particle-wall contacts (the thread's particles)
};

/// Optional simulation domain: particles whose centre leaves it are removed and reported.
struct Domain {
  Vec3 lo = Vec3::Constant(-std::numeric_limits<double>::infinity());  ///< [m]
  Vec3 hi = Vec3::Constant(std::numeric_limits<double>::infinity());   ///< [m]
  bool contains(const Vec3& x) const {
    return (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
  }
};

/// A particle that left the domain: when and where.
struct LostParticle {
  ParticleId id;
  double time;      ///< [s]
  std::uint64_t step;
  Vec3 position;    ///< [m]
  Vec3 velocity;    ///< [m/s]
  double radius;    ///< [m]
  double mass;      ///< [kg]
};

/// What add_particle takes. The mass follows from the material's density.
struct ParticleSpec {
  Vec3 position = Vec3::Zero();          ///< [m]
  Vec3 velocity = Vec3::Zero();          ///< [m/s]
  Vec3 angular_velocity = Vec3::Zero();  ///< [rad/s]
  double radius = 0.0;                   ///< [m]
  MaterialId material{};
};

template <class Model, class Integ, class Search, class Walls = DefaultWalls>
class Simulation {
  static_assert(check_contact_model<Model>());
  static_assert(check_integrator<Integ>());
  static_assert(NeighbourSearch<Search>,
                "a NeighbourSearch needs `bool update(const ParticleStore&)`, "
                "`std::span<const PairIndex> pairs() const` and `void invalidate()`");

 public:
  using model_type = Model;
  using integrator_type = Integ;
  using search_type = Search;
  using walls_type = Walls;
  using History = typename Model::History;
  using Params = typename Model::Params;

  explicit Simulation(Config cfg, Model model = {}, Integ integ = {}, Search search = {})
      : cfg_(cfg), model_(std::move(model)), integ_(std::move(integ)), search_(std::move(search)) {
    nthreads_ = parallel::resolve_threads(cfg_.threads);
    share_threads();
    set_dt(cfg_.dt);
    if (cfg_.kernel == KernelPolicy::simd && !batched && cfg_.kernel_warning)
      std::fprintf(stderr, "granule: warning: Config::kernel = simd, but the model runs the scalar kernel: %s\n",
                   batched_model_reason<Model>().c_str());
    if (!cfg_.gravity.allFinite())
      throw InputError("gravity", detail::to_text(cfg_.gravity.transpose()), "must be finite");
  }

  // ---- set-up ------------------------------------------------------------------------------
  MaterialId add_material(const Material& m) {
    params_dirty_ = true;
    return materials_.add(m);
  }
  void set_pair(MaterialId a, MaterialId b, const PairProperties& p) {
    materials_.set_pair(a, b, p);
    params_dirty_ = true;
  }

  template <class W>
    requires Walls::template holds<W>
  WallId add_wall(const W& wall, MaterialId material) {
    materials_.check(material);
    params_dirty_ = true;
    return walls_.add(wall, material);
  }
  void set_wall_enabled(WallId w, bool on) { walls_.set_enabled(w, on); }
  bool wall_enabled(WallId w) const { return walls_.enabled(w); }
  /// Forgets every sphere-wall tangential/rolling history (LIGGGHTS does so when a wall fix is
  /// re-created, e.g. at the plug removal of the hall-small reference case).
  void reset_wall_histories() { wall_hist_.clear(); }

  ParticleId add_particle(const ParticleSpec& s) {
    using detail::to_text;
    materials_.check(s.material);
    if (!(std::isfinite(s.radius) && s.radius > 0))
      throw InputError("radius", to_text(s.radius), "particle radius must be finite and > 0 [m]");
    if (!s.position.allFinite())
      throw InputError("position", to_text(s.position.transpose()), "must be finite [m]");
    if (!s.velocity.allFinite())
      throw InputError("velocity", to_text(s.velocity.transpose()), "must be finite [m/s]");
    if (!s.angular_velocity.allFinite())
      throw InputError("angular_velocity", to_text(s.angular_velocity.transpose()),
                       "must be finite [rad/s]");
    if (!domain_.contains(s.position))
      throw InputError("position", to_text(s.position.transpose()), "outside the simulation domain");
    walls_.for_each([&](const auto& wall, WallId w, std::uint32_t, bool enabled) {
      if constexpr (SidedWall<std::remove_cvref_t<decltype(wall)>>)
        if (enabled && wall.signed_distance(s.position) < 0.0)
          throw InputError("position", to_text(s.position.transpose()),
                           "particle centre behind wall " + std::to_string(to_underlying(w)));
    });
    const double rho = materials_.material(s.material).density;
    const double m = 4.0 / 3.0 * pi * s.radius * s.radius * s.radius * rho;
    if (!(std::isfinite(m) && m > 0))
      throw InputError("radius", to_text(s.radius), "gives a zero or non-finite mass");
    const ParticleId id{next_id_++};
    const Index i = ps_.push_back(id, s.position, s.velocity, s.angular_velocity, s.radius, m,
                                  to_underlying(s.material));
    ps_.force.set(i, Vec3::Zero());
    ps_.torque.set(i, Vec3::Zero());
    ps_.external_force.set(i, Vec3::Zero());
    ps_.external_torque.set(i, Vec3::Zero());
    needs_setup_ = true;
    search_.invalidate();
    return id;
  }

  /// Removes a particle (its contacts end). The other particles keep the forces of the last
  /// step (no set-up pass), so removing a far-away particle does not perturb the run.
  void remove_particle(ParticleId p) {
    const Index i = index(p);
    const Index last = static_cast<Index>(ps_.size() - 1);
    ps_.remove(i);
    wall_hist_.on_remove(i, last);
    search_.invalidate();
    if (steps_ == 0) needs_setup_ = true;
  }

  /// Sets the domain: particles whose centre leaves it are removed at the end of the step and
  /// recorded in lost_particles(). Without a domain nothing is removed.
  void set_domain(const Domain& d) {
    if (!(d.lo.array() < d.hi.array()).all())
      throw InputError("domain", detail::to_text(d.lo.transpose()) + " .. " + detail::to_text(d.hi.transpose()),
                       "domain needs lo < hi in every direction");
    domain_ = d;
    has_domain_ = true;
  }
  const Domain& domain() const { return domain_; }
  /// Every particle removed for leaving the domain, in order.
  const std::vector<LostParticle>& lost_particles() const { return lost_; }

  /// Runs the divergence guards now (also run every Config::guard_every steps).
  void check_divergence() const {
    auto fail = [&](std::size_t i, const std::string& what) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "at step %llu, t = %.9g s, particle %llu: ",
                    static_cast<unsigned long long>(steps_), time_,
                    static_cast<unsigned long long>(ps_.id[i]));
      throw DivergenceError(std::string("granule: run diverged ") + buf + what);
    };
    const double vmax2 = cfg_.max_speed * cfg_.max_speed;
    for (std::size_t i = 0; i < ps_.size(); ++i) {
      const Vec3 x = ps_.position.get(i), v = ps_.velocity.get(i), w = ps_.angular_velocity.get(i);
      if (!x.allFinite()) fail(i, "non-finite position (" + detail::to_text(x.transpose()) + ")");
      if (!v.allFinite()) fail(i, "non-finite velocity (" + detail::to_text(v.transpose()) + ")");
      if (!w.allFinite()) fail(i, "non-finite angular velocity (" + detail::to_text(w.transpose()) + ")");
      if (v.squaredNorm() > vmax2)
        fail(i, "speed " + detail::to_text(v.norm()) + " m/s above max_speed " + detail::to_text(cfg_.max_speed));
    }
    const auto pairs = search_.pairs();
    for (const PairIndex& pr : pairs) {
      const double d = (ps_.position.get(pr.i) - ps_.position.get(pr.j)).norm();
      const double overlap = ps_.radius[pr.i] + ps_.radius[pr.j] - d;
      const double rmin = std::min(ps_.radius[pr.i], ps_.radius[pr.j]);
      if (overlap > cfg_.max_overlap_fraction * rmin)
        fail(pr.i, "overlap " + detail::to_text(overlap) + " m with particle " +
                       std::to_string(ps_.id[pr.j]) + " exceeds " +
                       detail::to_text(cfg_.max_overlap_fraction) + " of radius " + detail::to_text(rmin));
    }
    walls_.for_each_enabled([&](const auto& wall, std::uint32_t slot, std::uint32_t) {
      for (std::size_t i = 0; i < ps_.size(); ++i)
        wall.for_each_contact(ps_.position.get(i), ps_.radius[i], [&](const WallContact& c) {
          if (c.overlap > cfg_.max_overlap_fraction * ps_.radius[i])
            fail(i, "overlap " + detail::to_text(c.overlap) + " m with wall " +
                        std::to_string(to_underlying(walls_.id_of_slot(slot))) + " exceeds " +
                        detail::to_text(cfg_.max_overlap_fraction) + " of radius " +
                        detail::to_text(ps_.radius[i]));
        });
    });
  }

  // ---- running ------------------------------------------------------------------------------
  void step() { advance(false); }
  /// Runs n steps. Between its own steps (nothing can observe them) the second half kick of
  /// an integrator with a fused first half (before_force_fused) is deferred into the next
  /// step's pass: the same state, bit for bit, as n calls of step(), with one pass over memory
  /// fewer per step. Steps whose end is observed (a domain's removals record velocities, the
  /// divergence guards) are not deferred; an exception leaves the state of a whole step.
  void run(std::uint64_t n) {
    try {
      for (std::uint64_t k = 0; k < n; ++k) advance(k + 1 < n);
    } catch (...) {
      finish_deferred();
      throw;
    }
  }
  /// Runs n steps, calling observer(*this) after each.
  template <class Observer>
  void run(std::uint64_t n, Observer&& observer) {
    for (std::uint64_t k = 0; k < n; ++k) {
      step();
      observer(*this);
    }
  }

  // ---- state ----------------------------------------------------------------------------------
  double time() const { return time_; }
  std::uint64_t steps() const { return steps_; }
  std::size_t size() const { return ps_.size(); }
  double dt() const { return cfg_.dt; }
  /// Changes the time step (time keeps counting from the current value).
  void set_dt(double dt) {
    if (!(std::isfinite(dt) && dt > 0))
      throw InputError("dt", detail::to_text(dt), "time step must be finite and > 0 [s]");
    time_offset_ = time_ - static_cast<double>(steps_) * dt;
    cfg_.dt = dt;
    dt_checked_ = false;
  }
  const Config& config() const { return cfg_; }
  /// Changes the thread count of the force and integration loops (0 = all available). Results
  /// are byte-identical run to run for a given count, not across counts.
  void set_threads(int n) {
    cfg_.threads = n;
    nthreads_ = parallel::resolve_threads(n);
    share_threads();
    chunks_stale_ = true;
  }
  /// Threads actually used (1 without OpenMP).
  int threads() const { return nthreads_; }
  /// The pair and wall kernel that runs: KernelPolicy::simd when Config::kernel asks for it and
  /// the model is a BatchedContactModel (batched_model_reason<Model>() says why not), else scalar.
  KernelPolicy kernel_in_use() const {
    return batched && cfg_.kernel == KernelPolicy::simd ? KernelPolicy::simd : KernelPolicy::scalar;
  }

  Vec3 position(ParticleId p) const { return ps_.position.get(index(p)); }
  Vec3 velocity(ParticleId p) const { return ps_.velocity.get(index(p)); }
  Vec3 angular_velocity(ParticleId p) const { return ps_.angular_velocity.get(index(p)); }
  /// Total force on the particle at the end of the last step (contacts, gravity, external) [N].
  Vec3 force(ParticleId p) const { return ps_.force.get(index(p)); }
  Vec3 torque(ParticleId p) const { return ps_.torque.get(index(p)); }
  double radius(ParticleId p) const { return ps_.radius[index(p)]; }
  double mass(ParticleId p) const { return ps_.mass[index(p)]; }

  void set_position(ParticleId p, const Vec3& x) {
    ps_.position.set(index(p), x);
    search_.invalidate();
  }
  void set_velocity(ParticleId p, const Vec3& v) { ps_.velocity.set(index(p), v); }
  void set_angular_velocity(ParticleId p, const Vec3& w) { ps_.angular_velocity.set(index(p), w); }
  /// External force/torque (CFD coupling): kept until changed, added every step.
  void set_external_force(ParticleId p, const Vec3& f) { ps_.external_force.set(index(p), f); }
  void set_external_torque(ParticleId p, const Vec3& t) { ps_.external_torque.set(index(p), t); }

  Index index(ParticleId p) const {
    const Index i = ps_.index_of(p);
    if (i == invalid_index)
      throw InputError("particle", detail::to_text(to_underlying(p)), "unknown particle id");
    return i;
  }

  /// SoA views for embedding codes and kernels. After changing positions, radii or the
  /// particle count through the mutable view, call invalidate(): the neighbour lists trust the
  /// integrator's drift extent for how far particles have moved.
  ParticleStore& particles() { return ps_; }
  const ParticleStore& particles() const { return ps_; }
  const Walls& walls() const { return walls_; }
  Walls& walls() { return walls_; }
  const MaterialTable& materials() const { return materials_; }
  Model& model() { return model_; }
  const Model& model() const { return model_; }
  Search& search() { return search_; }
  const Search& search() const { return search_; }
  const PairContactStore<History>& pair_histories() const { return pair_hist_; }
  const WallContactStore<History>& wall_histories() const { return wall_hist_; }

  /// Sphere-sphere contacts of the last force evaluation.
  std::size_t pair_contact_count() const { return pair_contacts_; }
  /// Near-list builds so far (Config::near_fraction; diagnostics) and the candidates in the
  /// current near lists.
  std::size_t near_list_builds() const { return near_builds_; }
  std::size_t near_pair_count() const {
    std::size_t c = 0;
    for (std::size_t t = 0; t < scratch_.size() && t < static_cast<std::size_t>(nthreads_); ++t)
      c += scratch_[t].near_count;
    return near_margin_ > 0.0 ? c : search_.pairs().size();
  }
  std::size_t wall_contact_count() const { return wall_contacts_; }

  /// The split of the candidate list over the force region's threads: thread t tests
  /// candidates [c[t], c[t + 1]) (weighted by contact at the list's build; diagnostics).
  std::span<const std::size_t> thread_chunks() const { return chunk_bounds_; }

  /// The time per phase of the steps since the last reset (Config::phase_timing), as thread t
  /// of the force region saw it (its own phases inside the region; the calling thread's
  /// integrate, search and force_region).
  PhaseTimes phase_times(int t = 0) const {
    PhaseTimes p = static_cast<std::size_t>(t) < scratch_.size() ? scratch_[static_cast<std::size_t>(t)].phase
                                                                 : PhaseTimes{};
    p.integrate = phase_.integrate, p.search = phase_.search, p.force_region = phase_.force_region;
    return p;
  }
  void reset_phase_times() {
    phase_ = {};
    for (auto& sc : scratch_) sc.phase = {};
  }

  /// Calls f(i, j, result) for every touching pair (by index) with the current state, without
  /// changing any history (analysis: coordination numbers, stresses).
  template <class F>
  void for_each_pair_contact(F&& f) const {
    const auto pairs = search_.pairs();
    for (std::size_t k = 0; k < pairs.size(); ++k)
      if (pair_hist_.active(k)) f(pairs[k].i, pairs[k].j);
  }

  // ---- time-step checks ------------------------------------------------------------------------
  /// Smallest Rayleigh time over the particles [s] (infinity with no particles).
  double rayleigh_time() const {
    double t = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < ps_.size(); ++i)
      t = std::min(t, granule::rayleigh_time(ps_.radius[i],
                                             materials_.material(MaterialId{ps_.material[i]})));
    return t;
  }
  /// Shortest Hertzian contact duration at impact speed v_max [s]: every particle against an
  /// identical one (m* = m/2, R* = r/2) and against every wall material (m*, R* of the
  /// particle), Johnson's duration (core/timestep.hpp). LIGGGHTS' check/timestep/gran reports
  /// 1.32x this for identical spheres at the same speed (it puts the full mass for m*).
  double hertz_time(double v_max) const {
    double t = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < ps_.size(); ++i) {
      const Material& m = materials_.material(MaterialId{ps_.material[i]});
      t = std::min(t, granule::hertz_time(0.5 * ps_.mass[i], 0.5 * ps_.radius[i],
                                          effective_young(m, m), v_max));
      walls_.for_each([&](const auto&, WallId, std::uint32_t wm, bool) {
        const Material& w = materials_.material(MaterialId{wm});
        t = std::min(t, granule::hertz_time(ps_.mass[i], ps_.radius[i], effective_young(m, w), v_max));
      });
    }
    return t;
  }

  /// Forces the set-up pass before the next step (after editing particle arrays directly).
  void invalidate() {
    needs_setup_ = true;
    moved_ = near_moved_ = unbounded;
    search_.invalidate();
  }

 private:
  friend struct detail::SimulationAccess;

  /// One step; may_defer: the second half kick may be left to the next step's fused pass.
  void advance(bool may_defer) {
    if (needs_setup_) {
      finish_deferred();  // (a set-up pass recomputes the forces the deferred kick needs)
      setup();
    } else if (params_dirty_) {
      prepare_params();  // a wall or material pair added mid-run
    }
    const double dt = cfg_.dt;
    const bool timing = cfg_.phase_timing;
    double clk = timing ? detail::phase_clock() : 0.0;
    if constexpr (has_fused_drift) {
      // one pass: [the deferred kick,] kick, drift, the pair kernels' records, the drift's extent
      if (kin_.size() < ps_.size() * simd::kin_stride) kin_.resize(ps_.size() * simd::kin_stride);
      if (extent_.size() < static_cast<std::size_t>(nthreads_))
        extent_.resize(static_cast<std::size_t>(nthreads_));
      const FusedDrift pass{.kin = kin_.data(), .finish_previous = kick_deferred_, .extent = extent_.data()};
      integrate([&] { integ_.before_force_fused(ps_, dt, pass); });
      kick_deferred_ = false;
      kin_packed_ = true;
      const double d = drift_bound(extent_.data(), nthreads_);
      moved_ += d;
      near_moved_ += d;
    } else if constexpr (PackedDriftIntegrator<Integ>) {
      // the drift writes the pair kernels' records in the same pass (unless a reorder follows)
      if (kin_.size() < ps_.size() * simd::kin_stride) kin_.resize(ps_.size() * simd::kin_stride);
      integrate([&] { integ_.before_force_packed(ps_, dt, kin_.data()); });
      kin_packed_ = true;
      moved_ = near_moved_ = unbounded;
    } else {
      integrate([&] { integ_.before_force(ps_, dt); });
      moved_ = near_moved_ = unbounded;  // no drift extent: the displacement checks run
    }
    // walls with a prescribed motion (moving meshes) move with the particles' drift, so the
    // forces below see both at t + dt
    walls_.advance(dt);  // the MovingWall types of the set
    if (timing) clk = lap(phase_.integrate, clk);
    if (reorder_due()) reorder();
    if (update_search()) {
      pair_hist_.remap(search_.pairs(), ps_);
      chunks_stale_ = true;
    }
    if (timing) clk = lap(phase_.search, clk);
    compute_forces<true>();
    if (timing) clk = lap(phase_.force_region, clk);
    ++steps_;
    time_ = static_cast<double>(steps_) * dt + time_offset_;
    // the end of this step is observed by after_step when a domain is set or a guard is due
    const bool observed = has_domain_ || (cfg_.guard_every != 0 && steps_ % cfg_.guard_every == 0);
    if (has_fused_drift && may_defer && !observed) {
      kick_deferred_ = true;
    } else {
      integrate([&] { integ_.after_force(ps_, dt); });
      if (timing) lap(phase_.integrate, clk);
    }
    after_step();
  }

  /// Applies a deferred second half kick (run(n) only leaves one between its own steps).
  void finish_deferred() {
    if (!kick_deferred_) return;
    kick_deferred_ = false;
    integrate([&] { integ_.after_force(ps_, cfg_.dt); });
  }

  /// The search's update, given the drift's displacement bound when the search takes one.
  bool update_search() {
    if constexpr (BoundedDisplacementSearch<Search>)
      return search_.update(ps_, moved_);
    else
      return search_.update(ps_);
  }

  void after_step() {
    if (has_domain_) {
      for (std::size_t i = ps_.size(); i-- > 0;) {
        const Vec3 x = ps_.position.get(i);
        if (domain_.contains(x)) continue;
        lost_.push_back({ps_.id_at(i), time_, steps_, x, ps_.velocity.get(i), ps_.radius[i], ps_.mass[i]});
        remove_particle(ps_.id_at(i));
      }
    }
    if (cfg_.guard_every != 0 && steps_ % cfg_.guard_every == 0) {
      check_motion_bound();
      check_divergence();
    }
  }

  /// With the guards: the particles' measured displacement since the last list build must be
  /// within the drift bound that lets the displacement checks be skipped. Positions changed
  /// outside the integrator without invalidate() break it (contacts could then be missed
  /// silently): a clear error instead.
  void check_motion_bound() const {
    if constexpr (DisplacementMeasuringSearch<Search>) {
      if (!std::isfinite(moved_)) return;
      const double d2 = search_.max_displacement2(ps_);
      const double limit = moved_ * (1.0 + 1e-6);
      if (d2 > limit * limit) {
        char msg[320];
        std::snprintf(msg, sizeof msg,
                      "granule: at step %llu a particle has moved %.6g m since the last "
                      "neighbour-list build, more than the integrator's drifts (%.6g m): positions "
                      "were changed outside the integrator; call Simulation::invalidate() after "
                      "editing particles() directly",
                      static_cast<unsigned long long>(steps_), std::sqrt(d2), moved_);
        throw ConfigError(msg);
      }
    }
  }

  void prepare_params() {
    params_.build(materials_, model_);
    params_dirty_ = false;
    check_pairs();
  }

  void setup() {
    prepare_params();
    if (!dt_checked_) check_timestep();
    if (cfg_.reorder_interval != 0 && ps_.size() >= cfg_.reorder_min_particles) reorder();
    search_.invalidate();
    search_.update(ps_);
    pair_hist_.remap(search_.pairs(), ps_);
    chunks_stale_ = true;
    compute_forces<false>();
    needs_setup_ = false;
  }

  void check_pairs() const {
    std::set<std::uint32_t> used;
    for (std::size_t i = 0; i < ps_.size(); ++i) used.insert(ps_.material[i]);
    for (auto a : used) {
      for (auto b : used) params_.require(a, b, "particle-particle contacts");
      walls_.for_each([&](const auto&, WallId, std::uint32_t wm, bool) {
        params_.require(a, wm, "particle-wall contacts");
      });
    }
  }

  void check_timestep() {
    dt_checked_ = true;
    if (ps_.size() == 0) {
      dt_checked_ = false;
      return;
    }
    const double tr = rayleigh_time();
    if (cfg_.dt > cfg_.rayleigh_fraction * tr) {
      char msg[256];
      std::snprintf(msg, sizeof msg,
                    "dt = %.4g s exceeds %.0f%% of the Rayleigh time %.4g s (dt/t_R = %.3f)",
                    cfg_.dt, 100 * cfg_.rayleigh_fraction, tr, cfg_.dt / tr);
      if (cfg_.strict_timestep) throw InputError("dt", detail::to_text(cfg_.dt), msg);
      if (cfg_.timestep_warning && !warned_) std::fprintf(stderr, "granule: warning: %s\n", msg);
      warned_ = true;
    }
  }

  /// Adds the time since t0 to a phase and returns the clock (phase timing).
  static double lap(double& phase, double t0) {
    const double t = detail::phase_clock();
    phase += t - t0;
    return t;
  }

  /// Runs an integrator phase: inside one parallel region when the integrator's loops are
  /// worksharing loops (Integ::parallel_loops), else on the calling thread.
  template <class F>
  void integrate(F&& phase) {
    if constexpr (ParallelIntegrator<Integ>) {
      if (nthreads_ > 1) {
        parallel::run(nthreads_, [&](int, int) { phase(); });
        return;
      }
    }
    phase();
  }

  /// A search with a thread count of its own (VerletList's displacement check) uses ours.
  void share_threads() {
    if constexpr (ThreadedSearch<Search>) search_.threads = nthreads_;
  }

  /// A reorder is due when the list is about to be rebuilt for the reorder_interval-th time
  /// since the last one (decided from the search's own build counter, so it is restored with it
  /// by a checkpoint); searches without a counter rebuild every step and reorder every
  /// reorder_interval steps.
  bool reorder_due() const {
    if (cfg_.reorder_interval == 0 || ps_.size() < cfg_.reorder_min_particles) return false;
    if constexpr (RebuildCountingSearch<Search>) {
      if constexpr (requires { search_.needs_rebuild(ps_, moved_); })
        return (search_.builds() + 1) % cfg_.reorder_interval == 0 && search_.needs_rebuild(ps_, moved_);
      else
        return (search_.builds() + 1) % cfg_.reorder_interval == 0 && search_.needs_rebuild(ps_);
    } else {
      return (steps_ + 1) % cfg_.reorder_interval == 0;
    }
  }
  /// Morton-orders the particles; wall histories follow the indices, pair histories are keyed
  /// by id and are transferred when the list is rebuilt (forced here).
  void reorder() {
    const std::span<const Index> order = order_.compute(ps_);
    ps_.permute(order);
    kin_packed_ = false;
    wall_hist_.on_permute(order);
    search_.invalidate();
  }

  // ---- force evaluation ------------------------------------------------------------------------
  // Pairs: each step the particles' kinematics are packed into one AoS record per particle
  // (simd/records.hpp: position, radius, velocity, mass, spin in two cache lines; written by
  // the integrator's drift pass when it has before_force_packed, else by pack_kinematics) and
  // the candidate list is split into nthreads_ contiguous chunks. Each thread, slice by slice
  // of its chunk (or of the chunk's near list),
  //   1. keeps the touching candidates (the others lose their history),
  //   2. evaluates them, simd::width at a time with the batched kernel (KernelPolicy::simd and a
  //      SimdContactModel) or one at a time through Model::evaluate (the scalar reference),
  //   3. accumulates f_i += F, f_j -= F (Newton's third law written out) into its own AoS buffer
  //      (force and torque of a particle in one cache line), of which the sums read only the
  //      sub-blocks of 16 particles its chunk's candidates touch (after a spatial reorder, the
  //      chunk's own index range and a thin halo);
  // then, particle by particle, F = m g + F_ext + the buffers in thread order, clearing the
  // buffers for the next step. The sums are thus race-free and, for a given thread count,
  // identical run to run.
  /// One sphere-wall contact found in the current wall's pass, for the batched wall kernel.
  struct WallHit {
    Index i;
    std::size_t hist;  // WallContactStore::find_index
    Vec3 normal;
    double overlap;
    Vec3 velocity;
  };

  /// One sphere-plane contact (the plane's normal and zero velocity are common to all).
  struct PlaneHit {
    Index i;
    std::size_t hist;  // WallContactStore::find_index
    double overlap;
  };

  struct PlaneTest {  // a plane wall's point and normal, for the pre-test
    Vec3 point, normal;
  };
  struct alignas(64) ThreadScratch {  // (own cache lines: no false sharing between threads)
    aligned_vector<double> acc;             // simd::acc_stride doubles per particle
    std::vector<std::uint32_t> contacts;    // touching candidates of this thread's chunk
    std::vector<std::uint32_t> near_k;      // near candidates of the chunk (candidate numbers)
    std::vector<PairIndex> near_pairs;      // and their particle pairs, packed
    std::size_t near_count = 0;
    std::vector<WallHit> wall_hits;         // the current wall's contacts in this thread's range
    std::vector<PlaneHit> plane_hits;       // the same for a plane (batched kernel)
    std::vector<Index> plane_near;          // particles of the range near a plane, plane by plane:
    std::size_t plane_start[9] = {};        // plane p's at [plane_start[p], plane_start[p + 1])
    PlaneTest planes[8];                    // the planes plane_near was listed for
    int planes_cached = -1;                 // their count (-1: no list)
    std::size_t plane_lo = 0, plane_hi = 0; // and the range
    std::vector<Index> rev_near;            // the same for the first 8 revolved walls (disks,
    std::size_t rev_start[9] = {};          // cylinders, cone frusta): wall q's particles at
    detail::MeridianSegment rev_seg[8];     // [rev_start[q], rev_start[q + 1]), listed for these
    int rev_cached = 0;                     // segments (the first rev_cached walls)
    bool rev_valid = false;                 // the lists hold for the walls compared so far
    std::size_t rev_lo = 0, rev_hi = 0;
    std::size_t wall_contacts = 0;
    std::size_t count = 0;                  // contacts found
    std::vector<std::uint32_t> touched;     // per block of 512 particles: the sub-blocks of 16
                                            // the chunk's candidates touch (bit s: [16 s, 16 s + 16))
    bool acc_clean = false;                 // acc is all zeros (the sums of the last step zeroed it)
    PhaseTimes phase;                       // this thread's phases (Config::phase_timing)
  };

  template <bool Commit>
  void compute_forces() {
    const std::size_t n = ps_.size();
    const int nt = nthreads_;
    if (scratch_.size() < static_cast<std::size_t>(nt)) scratch_.resize(static_cast<std::size_t>(nt));
    if (kin_.size() < n * simd::kin_stride) kin_.resize(n * simd::kin_stride);
    if (nt != chunk_threads_) chunks_stale_ = true;
    if (chunks_stale_) split_pairs(nt);
    if constexpr (Commit) update_near_state(n);
    near_wall_.resize(n);
    near_revolved_.resize(n);
    wall_hist_.begin(nt);
    if constexpr (Commit) pair_hist_.begin_pass();
    parallel::run(nt, [&](int t, int team) {
      pair_forces<Commit>(t, team, n);
      const bool timing = Commit && cfg_.phase_timing;  // (a set-up pass is not a step)
      const double clk = timing ? detail::phase_clock() : 0.0;
      wall_forces<Commit>(t, team, n);  // after the pair sums (the barrier of their loop)
      if (timing) lap(scratch_[static_cast<std::size_t>(t)].phase.walls, clk);
    });
    wall_hist_.end(Commit);
    chunks_stale_ = false;
    kin_packed_ = false;
    if constexpr (Commit) {
      if (near_stale_ && near_margin_ > 0.0) ++near_builds_;
      near_stale_ = false;
    } else {
      near_stale_ = true;  // a set-up pass does not build near lists (it must not end histories)
    }
    chunk_threads_ = nt;
    std::size_t contacts = 0;
    for (int t = 0; t < nt; ++t) contacts += scratch_[static_cast<std::size_t>(t)].count;
    pair_contacts_ = contacts;
    std::size_t wcontacts = 0;
    for (int t = 0; t < nt; ++t) wcontacts += scratch_[static_cast<std::size_t>(t)].wall_contacts;
    wall_contacts_ = wcontacts;
  }

  /// Splits the candidate list into nt contiguous chunks, one per thread, of about equal work.
  /// A candidate costs its contact test each step, a contact about ten times more (the pair
  /// kernel and the accumulation; 10k bed, one thread: ~1.5 ns per candidate tested, ~16 ns per
  /// contact), so with a Verlet list each candidate weighs 1 + 10 x [touching at the list's
  /// build] (its reference positions: the split is a function of checkpointed state, and a
  /// restarted run splits as the uninterrupted one did); other searches split the candidates
  /// evenly. An even split of a bed whose contact density varies along the curve (the tiled
  /// 200k bed) left one thread ~20 % more contacts.
  void split_pairs(int nt) {
    const auto pairs = search_.pairs();
    const std::size_t m = pairs.size(), team = static_cast<std::size_t>(nt);
    chunk_bounds_.resize(team + 1);
    chunk_bounds_[0] = 0;
    for (std::size_t t = 1; t <= team; ++t)
      chunk_bounds_[t] = parallel::split(m, static_cast<int>(t) - 1, nt).end;
    if constexpr (ReferencePositionSearch<Search>) {
      const std::span<const double> x0 = search_.reference_positions();
      const std::size_t n = ps_.size();
      if (team < 2 || x0.size() != 3 * n) return;
      const double *x = x0.data(), *y = x + n, *z = y + n, *r = ps_.radius.data();
      const auto weight = [&](std::size_t k) -> std::uint64_t {
        const Index i = pairs[k].i, j = pairs[k].j;
        const double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j], rs = r[i] + r[j];
        return dx * dx + dy * dy + dz * dz < rs * rs ? 11u : 1u;
      };
      std::uint64_t total = 0;
      for (std::size_t k = 0; k < m; ++k) total += weight(k);
      std::uint64_t acc = 0;
      std::size_t t = 1;
      for (std::size_t k = 0; k < m && t < team; ++k) {
        acc += weight(k);
        while (t < team && acc * team >= total * t) chunk_bounds_[t++] = k + 1;
      }
      for (; t < team; ++t) chunk_bounds_[t] = m;
    }
  }

  /// Decides whether the near lists are rebuilt this step (before the force region): with every
  /// Verlet-list build or thread-count change, and when a particle has moved more than half
  /// the margin since the last near-list build (so no candidate outside a near list can have
  /// closed the margin: each of the two particles moved less than half of it).
  void update_near_state(std::size_t n) {
    double margin = 0.0;
    if constexpr (SkinnedSearch<Search>)
      margin = cfg_.near_fraction > 0.0 ? cfg_.near_fraction * search_.skin : 0.0;
    if (!(margin > 0.0 && std::isfinite(margin))) {
      near_margin_ = 0.0;
      return;
    }
    if (!near_stale_ && !chunks_stale_ && margin == near_margin_ && near_x0_.size() == 3 * n) {
      // the drift's bound first (no pass over the positions), then the measured displacement
      if (near_moved_ <= displacement_bound_fraction * 0.5 * margin) return;
      const double d2 = max_squared_displacement(ps_, near_x0_, nthreads_);
      if (d2 <= 0.25 * margin * margin) {
        near_moved_ = std::sqrt(d2);
        return;
      }
    }
    near_stale_ = true;
    near_margin_ = margin;
    save_positions(ps_, near_x0_);
    near_moved_ = 0.0;
  }

  template <bool Commit>
  void pair_forces(int t, int team, std::size_t n) {
    constexpr std::size_t AS = simd::acc_stride;
    double* kin = kin_.data();
    if (!kin_packed_) simd::pack_kinematics(ps_, kin);  // a worksharing loop
    const auto pairs = search_.pairs();
    ThreadScratch& sc = scratch_[static_cast<std::size_t>(t)];
    const parallel::Range range{chunk_bounds_[static_cast<std::size_t>(t)],
                                chunk_bounds_[static_cast<std::size_t>(t) + 1]};

    // the parts of the buffer this chunk's candidates can touch (recomputed when the list
    // changed): per block of the sum loop, a bit per sub-block of 16 particles. With a spatial
    // order a chunk touches its own index range and a thin halo in the others' (a Verlet
    // neighbour across a boundary of the curve); the sums read and clear only those parts.
    constexpr std::size_t block = 512, sub = block / 32;
    if (chunks_stale_) {
      sc.touched.assign((n + block - 1) / block, 0u);
      for (std::size_t k = range.begin; k < range.end; ++k) {
        sc.touched[pairs[k].i / block] |= 1u << (pairs[k].i % block / sub);
        sc.touched[pairs[k].j / block] |= 1u << (pairs[k].j % block / sub);
      }
    }
    // The sum loop below zeroes every record it reads, so the buffer is all zeros at the start
    // of a step; it is cleared in full only when that did not happen (first step, growth,
    // an interrupted step).
    if (sc.acc.size() < n * AS) {
      sc.acc.resize(n * AS);
      sc.acc_clean = false;
    }
    if (!sc.acc_clean) std::fill(sc.acc.begin(), sc.acc.end(), 0.0);
    sc.acc_clean = false;
    double* acc = sc.acc.data();

    // 1. touching candidates (a contact that ended loses its history); with near lists, only
    // the near candidates are tested: the others cannot touch before the next near-list build,
    // and lose their history when that list is built
    sc.contacts.resize(range.end - range.begin + 1);
    // a contact that ends needs no call: the pass below touches the ones that go on
    // (PairContactStore::begin_pass, in compute_forces)
    const auto end_contact = [](std::uint32_t) {};
    const bool timing = Commit && cfg_.phase_timing;  // (a set-up pass is not a step)
    double clk = timing ? detail::phase_clock() : 0.0;
    const PairIndex* list = pairs.data();  // what is tested: the chunk, or its near list
    const std::uint32_t* numbers = nullptr;
    std::size_t first = range.begin, last = range.end;
    if (Commit && near_margin_ > 0.0) {
      if (near_stale_) {
        sc.near_k.resize(range.end - range.begin + 1);
        sc.near_pairs.resize(range.end - range.begin + 1);
        sc.near_count = simd::close_pairs(pairs.data(), nullptr, range.begin, range.end, kin,
                                          near_margin_, sc.near_k.data(), end_contact);
        for (std::size_t q = 0; q < sc.near_count; ++q) sc.near_pairs[q] = pairs[sc.near_k[q]];
        if (timing) clk = lap(sc.phase.near_lists, clk);
      }
      list = sc.near_pairs.data(), numbers = sc.near_k.data(), first = 0, last = sc.near_count;
    }
    // 2. + 3. evaluate and accumulate, in slices of the tested list: a slice's contacts are
    // evaluated (whole batches; a batch may span slices) while their records are still in L1.
    // The contacts, their batches and the order of the sums are those of one pass.
    bool batched = false;
    if constexpr (simd::SimdContactModel<Model>) batched = cfg_.kernel == KernelPolicy::simd;
    constexpr std::size_t slice = 256;
    std::size_t cnt = 0, b = 0;
    for (std::size_t s0 = first; s0 < last; s0 += slice) {
      const std::size_t found = cnt;
      cnt += simd::close_pairs(list, numbers, s0, std::min(last, s0 + slice), kin, 0.0,
                               sc.contacts.data() + cnt, end_contact);
      // the slice's contacts' histories and their two accumulation records, ahead of their
      // evaluation: in list order but sparse, and the hardware prefetchers do not keep up
      // (histories: 50k bed, one thread, -16 %; accumulation records: 200k bed, one thread,
      // -7 %, where cachegrind put half a DRAM miss per contact on the accumulation's
      // read-modify-write, bench/cachegrind_step.sh). The kinematic records' second lines
      // prefetched too: no gain.
      if constexpr (Commit)
        for (std::size_t q = found; q < cnt; ++q) {
          const std::uint32_t k = sc.contacts[q];
          pair_hist_.prefetch(k);
          __builtin_prefetch(acc + AS * pairs[k].i, 1);
          __builtin_prefetch(acc + AS * pairs[k].j, 1);
        }
      if (timing) clk = lap(sc.phase.narrow, clk);
      if constexpr (simd::SimdContactModel<Model>)
        if (batched) b = pair_batches<Commit>(sc, acc, b, cnt, false);
      if (timing) clk = lap(sc.phase.pairs, clk);
    }
    if constexpr (simd::SimdContactModel<Model>)
      if (batched) b = pair_batches<Commit>(sc, acc, b, cnt, true);
    sc.count = cnt;
    for (; b < cnt; ++b) pair_scalar<Commit>(sc.contacts[b], acc);
    if (timing) clk = lap(sc.phase.pairs, clk);

    if (team > 1) {
      GRANULE_OMP_BARRIER
    }
    if (timing) clk = lap(sc.phase.pair_wait, clk);
    // F = m g + F_ext + contacts, T = T_ext + contacts, particle by particle, in thread order
    double *f0 = ps_.force.col(0), *f1 = ps_.force.col(1), *f2 = ps_.force.col(2);
    double *t0 = ps_.torque.col(0), *t1 = ps_.torque.col(1), *t2 = ps_.torque.col(2);
    const double *e0 = ps_.external_force.col(0), *e1 = ps_.external_force.col(1),
                 *e2 = ps_.external_force.col(2);
    const double *u0 = ps_.external_torque.col(0), *u1 = ps_.external_torque.col(1),
                 *u2 = ps_.external_torque.col(2);
    const double* m = ps_.mass.data();
    const double gx = cfg_.gravity.x(), gy = cfg_.gravity.y(), gz = cfg_.gravity.z();
    double* const cols[6] = {f0, f1, f2, t0, t1, t2};
    const double* const base[6] = {e0, e1, e2, u0, u1, u2};
    const double g[3] = {gx, gy, gz};
    GRANULE_OMP_FOR
    for (std::size_t b0 = 0; b0 < n; b0 += block) {
      const std::size_t b1 = std::min(n, b0 + block);
      // runs of sub-blocks: those thread 0's candidates touch get m g + F_ext and thread 0's
      // sums in one pass, the others m g + F_ext alone
      const std::uint32_t m0 = scratch_[0].touched[b0 / block];
      for (std::size_t s0 = 0; b0 + sub * s0 < b1;) {
        const bool on = (m0 >> s0) & 1u;
        std::size_t s1 = s0 + 1;
        while (s1 < 32 && ((m0 >> s1) & 1u) == on) ++s1;
        const std::size_t lo = b0 + sub * s0, hi = std::min(b1, b0 + sub * s1);
        if (on) {
          simd::set_and_drain(scratch_[0].acc.data(), lo, hi, cols, base, m, g);
        } else {
          simd::sum_columns<simd::SumMode::set>(nullptr, lo, hi, cols, base, m, g);
        }
        s0 = s1;
      }
      // then the other threads' sums in thread order, over the sub-blocks their candidates
      // touch (the other records are zero: skipping them changes no sum); the records read
      // are cleared
      for (int u = 1; u < team; ++u) {
        ThreadScratch& o = scratch_[static_cast<std::size_t>(u)];
        std::uint32_t m = o.touched[b0 / block];
        while (m != 0) {  // each run of touched sub-blocks in one call
          const int s0 = __builtin_ctz(m);
          const int s1 = s0 + __builtin_ctzll(~(static_cast<std::uint64_t>(m) >> s0));
          m = s1 >= 32 ? 0u : m & ~((1u << s1) - 1u);
          const std::size_t lo = b0 + sub * static_cast<std::size_t>(s0);
          const std::size_t hi = std::min(b1, b0 + sub * static_cast<std::size_t>(s1));
          simd::drain_accumulators(o.acc.data(), lo, hi, cols);
        }
      }
    }
    // (after the loop's barrier every thread's touched records are zero; no other was written)
    sc.acc_clean = true;
    if (timing) lap(sc.phase.sums, clk);
  }

  /// Adds one contact's result to an accumulation buffer (j gets -force).
  static void accumulate(double* acc, Index i, Index j, const double* force, const double* ti,
                         const double* tj) {
    double* a = acc + simd::acc_stride * i;
    double* b = acc + simd::acc_stride * j;
    for (int c = 0; c < 3; ++c) {
      a[c] += force[c];
      b[c] -= force[c];
      a[3 + c] += ti[c];
      b[3 + c] += tj[c];
    }
  }

  /// The scalar reference kernel for candidate k (known to touch).
  template <bool Commit>
  void pair_scalar(std::uint32_t k, double* acc) {
    const auto pairs = search_.pairs();
    const Index i = pairs[k].i, j = pairs[k].j;
    const double* r = ps_.radius.data();
    const double* m = ps_.mass.data();
    const std::uint32_t* mat = ps_.material.data();
    ContactGeometry<double> g = pair_geometry(
        ps_.position.get(i), ps_.position.get(j), ps_.velocity.get(i), ps_.velocity.get(j),
        ps_.angular_velocity.get(i), ps_.angular_velocity.get(j), r[i], r[j], m[i], m[j], cfg_.dt);
    g.update_history = Commit;  // the set-up pass: LIGGGHTS shearupdate = 0
    const Params& p = params_(mat[i], mat[j]);
    ContactResult<double> res;
    if constexpr (Commit) {
      res = model_.evaluate(g, p, pair_hist_.touch(k));
    } else {
      History h = pair_hist_.active(k) ? pair_hist_.history(k) : History{};
      res = model_.evaluate(g, p, h);
    }
    accumulate(acc, i, j, res.force.data(), res.torque_i.data(), res.torque_j.data());
  }

  /// The batched kernel over this thread's contacts [from, to), P batches of simd::width at a
  /// time where the laws allow it (simd::Pack: the P batches' dependency chains interleaved),
  /// else one; a batch whose lanes mix material pairs runs through the scalar kernel. Returns
  /// the end of the contacts done: the rest, fewer than P batches (`last`: fewer than one),
  /// waits for the next slice or the scalar kernel. The batches, their lanes and the order of
  /// the sums do not depend on P.
  template <bool Commit>
  std::size_t pair_batches(ThreadScratch& sc, double* acc, std::size_t from, std::size_t to, bool last)
    requires simd::SimdContactModel<Model>
  {
    constexpr std::size_t W = simd::width;
    constexpr std::size_t P = simd::PackedContactModel<Model> ? 2 : 1;
    const auto pairs = search_.pairs();
    const std::uint32_t* mat = ps_.material.data();
    const std::size_t full = from + (to - from) / (last ? W : P * W) * (last ? W : P * W);
    Index ii[P * W], jj[P * W];
    History* hp[P * W];
    History copies[P * W];
    simd::BatchResult out[P];
    // lanes [0, n) from contacts ks: indices, and whether they share one material pair
    const auto lanes = [&](const std::uint32_t* ks, std::size_t n) {
      bool uniform = true;
      for (std::size_t l = 0; l < n; ++l) {
        ii[l] = pairs[ks[l]].i;
        jj[l] = pairs[ks[l]].j;
        uniform = uniform && mat[ii[l]] == mat[ii[0]] && mat[jj[l]] == mat[jj[0]];
      }
      for (std::size_t l = 0; uniform && l < n; ++l) {
        if constexpr (Commit) {
          hp[l] = &pair_hist_.touch(ks[l]);
        } else {
          copies[l] = pair_hist_.active(ks[l]) ? pair_hist_.history(ks[l]) : History{};
          hp[l] = &copies[l];
        }
      }
      return uniform;
    };
    std::size_t b = from;
    if constexpr (P > 1) {
      for (; b + P * W <= full; b += P * W) {
        const std::uint32_t* ks = sc.contacts.data() + b;
        if (!lanes(ks, P * W)) break;  // mixed materials: batch by batch from here
        // (the accumulation records were prefetched with the slice's contacts, in pair_forces)
        simd::evaluate_pairs_packed<Commit, P>(model_, params_(mat[ii[0]], mat[jj[0]]), kin_.data(),
                                               ii, jj, hp, cfg_.dt, out);
        for (std::size_t q = 0; q < P; ++q) simd::accumulate_batch(acc, ii + W * q, jj + W * q, out[q], W);
      }
    }
    for (; b < full; b += W) {
      const std::uint32_t* ks = sc.contacts.data() + b;
      if (!lanes(ks, W)) {
        for (std::size_t l = 0; l < W; ++l) pair_scalar<Commit>(ks[l], acc);
        continue;
      }
      simd::evaluate_pairs<Commit>(model_, params_(mat[ii[0]], mat[jj[0]]), kin_.data(), ii, jj,
                                   hp, W, cfg_.dt, out[0]);
      simd::accumulate_batch(acc, ii, jj, out[0], W);
    }
    return full;
  }

  // Walls: each thread takes its own contiguous range of particles and visits the walls in slot
  // order, each wall's contacts in particle order (for planes, after a vectorised pre-test of
  // the signed distances); with the batched kernel they are collected and evaluated
  // simd::width at a time (KernelPolicy::simd), else one at a time through Model::evaluate.
  // A particle's wall forces are added in slot, then key order by the one thread owning it, so
  // the wall sums do not depend on the thread count; the history store merges the threads'
  // passes back into (slot, particle, key) order.
  /// NP planes' points and normals, hoisted into arrays (so the particle loop vectorises), and
  /// the one pre-test formula: bit p set when the signed distance to plane p is below r + extra
  /// plus a margin far above the round-off of the two ways of computing it (the planes' own
  /// test decides).
  template <int NP>
  struct PlaneMasks {
    double px[NP], py[NP], pz[NP], nx[NP], ny[NP], nz[NP];
    explicit PlaneMasks(const PlaneTest* pl) {
      for (int p = 0; p < NP; ++p) {
        px[p] = pl[p].point.x(), py[p] = pl[p].point.y(), pz[p] = pl[p].point.z();
        nx[p] = pl[p].normal.x(), ny[p] = pl[p].normal.y(), nz[p] = pl[p].normal.z();
      }
    }
    std::uint8_t operator()(double x, double y, double z, double r, double extra) const {
      unsigned mask = 0;
      for (int p = 0; p < NP; ++p) {
        const double ax = x - px[p], ay = y - py[p], az = z - pz[p];
        const double d = ax * nx[p] + ay * ny[p] + az * nz[p];
        const double margin = 1e-12 * (std::abs(ax) + std::abs(ay) + std::abs(az) + r);
        mask |= (d < r + margin + extra ? 1u : 0u) << p;
      }
      return static_cast<std::uint8_t>(mask);
    }
  };
  /// Calls f.template operator()<NP>() with NP = np (1..8; more planes than 8: 8).
  template <class F>
  static void with_plane_count(int np, F&& f) {
    switch (np) {
      case 0: return;
      case 1: return f.template operator()<1>();
      case 2: return f.template operator()<2>();
      case 3: return f.template operator()<3>();
      case 4: return f.template operator()<4>();
      case 5: return f.template operator()<5>();
      case 6: return f.template operator()<6>();
      case 7: return f.template operator()<7>();
      default: return f.template operator()<8>();
    }
  }
  /// near_wall_[i] for particles [lo, hi): the pre-test bits of the first np planes.
  void plane_pretest(const PlaneTest* pl, int np, std::size_t lo, std::size_t hi, double extra = 0.0) {
    with_plane_count(np, [&]<int NP>() {
      // local restrict pointers: the byte stores may otherwise alias everything (a scalar loop)
      const double* __restrict x = ps_.position.col(0);
      const double* __restrict y = ps_.position.col(1);
      const double* __restrict z = ps_.position.col(2);
      const double* __restrict rad = ps_.radius.data();
      std::uint8_t* __restrict flag = near_wall_.data();
      const PlaneMasks<NP> m(pl);
      for (std::size_t i = lo; i < hi; ++i) flag[i] = m(x[i], y[i], z[i], rad[i], extra);
    });
  }
  /// The planes' pre-test of this thread's particles [lo, hi) for a step. With near lists
  /// (Commit steps), the particles within r + margin/2 of plane p are listed in sc.plane_near
  /// (plane p's part: plane_start) when the near lists are built (or the planes changed):
  /// until the next build no particle moves more than margin/2, so no other can touch the
  /// plane, and only the listed ones go to its exact test. Returns whether the lists apply
  /// (else every particle of the range was pre-tested into near_wall_).
  template <bool Commit>
  bool plane_pretest_step(ThreadScratch& sc, const PlaneTest* pl, int np, std::size_t lo, std::size_t hi) {
    if (!Commit || !(near_margin_ > 0.0) || np == 0) {
      sc.planes_cached = -1;
      plane_pretest(pl, np, lo, hi);
      return false;
    }
    bool same = near_stale_ ? false : sc.planes_cached == np && sc.plane_lo == lo && sc.plane_hi == hi;
    for (int p = 0; same && p < np; ++p)
      same = pl[p].point == sc.planes[p].point && pl[p].normal == sc.planes[p].normal;
    if (!same) {  // list the particles within r + margin/2 (+ 0.1 % for the rounding of both tests)
      plane_pretest(pl, np, lo, hi, 0.5005 * near_margin_);
      std::size_t count[8] = {};  // one buffer for all planes (grows like one list, not eight)
      for (std::size_t i = lo; i < hi; ++i)
        for (unsigned m = near_wall_[i]; m != 0; m &= m - 1) ++count[__builtin_ctz(m)];
      sc.plane_start[0] = 0;
      for (int p = 0; p < np; ++p) sc.plane_start[p + 1] = sc.plane_start[p] + count[p];
      sc.plane_near.resize(sc.plane_start[np]);
      std::size_t at[8];
      for (int p = 0; p < np; ++p) at[p] = sc.plane_start[p];
      for (std::size_t i = lo; i < hi; ++i)
        for (unsigned m = near_wall_[i]; m != 0; m &= m - 1)
          sc.plane_near[at[__builtin_ctz(m)]++] = static_cast<Index>(i);
      for (int p = 0; p < np; ++p) sc.planes[p] = pl[p];
      sc.planes_cached = np, sc.plane_lo = lo, sc.plane_hi = hi;
    }
    // the listed particles go straight to each plane's exact test (a pre-test of these few
    // would cost about as much as the test itself; measured 2.7 % of a step slower)
    return true;
  }
  /// The particles of [lo, hi) within r + margin/2 of the q-th revolved wall (segment sg), in
  /// increasing index: the list of the previous pass if it holds (no near-list build since, the
  /// same range, the same segments of walls 0..q), else listed now (walls q.. of the pass are
  /// then listed again). Until the next near-list build no particle moves more than margin/2,
  /// so no other can touch the wall.
  const Index* revolved_list(ThreadScratch& sc, int q, const detail::MeridianSegment& sg, std::size_t lo,
                             std::size_t hi) {
    const auto same = [](const detail::MeridianSegment& a, const detail::MeridianSegment& b) {
      return a.origin == b.origin && a.axis == b.axis && a.rho0 == b.rho0 && a.h0 == b.h0 && a.rho1 == b.rho1 &&
             a.h1 == b.h1;
    };
    const auto uq = static_cast<std::size_t>(q);
    if (sc.rev_valid && q < sc.rev_cached && same(sc.rev_seg[uq], sg)) return sc.rev_near.data();
    sc.rev_valid = false;  // this wall and the ones after it are listed again
    revolved_pretest(sg, lo, hi, 0.5005 * near_margin_);  // + 0.1 % for the rounding of both tests
    std::size_t count = 0;
    for (std::size_t i = lo; i < hi; ++i) count += near_revolved_[i];
    const std::size_t at = sc.rev_start[uq];
    sc.rev_near.resize(at + count);  // one buffer for all walls (grows like one list)
    std::size_t k = at;
    for (std::size_t i = lo; i < hi; ++i)
      if (near_revolved_[i] != 0) sc.rev_near[k++] = static_cast<Index>(i);
    sc.rev_start[uq + 1] = k;
    sc.rev_seg[uq] = sg;
    sc.rev_cached = q + 1;
    return sc.rev_near.data();
  }
  /// near_revolved_[i] = 1 for particles [lo, hi) that may touch the surface swept by the
  /// meridian segment sg: the point-segment distance of detail::revolved_segment_contact,
  /// vectorised (a multiplication by 1/|segment|^2 instead of the division), compared with
  /// r_i plus a margin far above the round-off of the two ways of computing it.
  void revolved_pretest(const detail::MeridianSegment& sg, std::size_t lo, std::size_t hi, double extra = 0.0) {
    using B = simd::Batch;
    constexpr std::size_t W = simd::width;
    const double *x = ps_.position.col(0), *y = ps_.position.col(1), *z = ps_.position.col(2);
    const double* rad = ps_.radius.data();
    std::uint8_t* flag = near_revolved_.data();
    const double sr = sg.rho1 - sg.rho0, sh = sg.h1 - sg.h0, len2 = sr * sr + sh * sh;
    const double inv_len2 = len2 > 0.0 ? 1.0 / len2 : 0.0;
    const double scale = std::abs(sg.rho0) + std::abs(sg.rho1) + std::abs(sg.h0) + std::abs(sg.h1);
    const double hmin = std::min(sg.h0, sg.h1), hmax = std::max(sg.h0, sg.h1);
    const auto test = [&](auto xi, auto yi, auto zi, auto ri) {
      using std::sqrt, xsimd::sqrt, std::abs, xsimd::abs, std::min, xsimd::min, std::max, xsimd::max;
      using T = decltype(xi);
      const T dx = xi - sg.origin.x(), dy = yi - sg.origin.y(), dz = zi - sg.origin.z();
      const T hp = dx * sg.axis.x() + dy * sg.axis.y() + dz * sg.axis.z();
      const T rx = dx - hp * sg.axis.x(), ry = dy - hp * sg.axis.y(), rz = dz - hp * sg.axis.z();
      const T rho = sqrt(rx * rx + ry * ry + rz * rz);
      const T t = min(max(((rho - sg.rho0) * sr + (hp - sg.h0) * sh) * inv_len2, T(0.0)), T(1.0));
      const T er = rho - (sg.rho0 + t * sr), eh = hp - (sg.h0 + t * sh);
      const T reach = ri + extra + 1e-9 * (abs(dx) + abs(dy) + abs(dz) + ri + scale);
      return (er * er + eh * eh < reach * reach) && (hp + reach >= hmin) && (hp - reach <= hmax);
    };
    std::size_t i = lo;
    for (; i + W <= hi; i += W) {
      const auto hit = test(B::load_unaligned(x + i), B::load_unaligned(y + i), B::load_unaligned(z + i),
                            B::load_unaligned(rad + i));
      alignas(64) double f[W];
      xsimd::select(hit, B(1.0), B(0.0)).store_aligned(f);
      for (std::size_t l = 0; l < W; ++l) flag[i + l] = f[l] != 0.0 ? 1 : 0;
    }
    for (; i < hi; ++i) flag[i] = test(x[i], y[i], z[i], rad[i]) ? 1 : 0;
  }

  template <bool Commit>
  void wall_forces(int t, int team, std::size_t n) {
    const double* r = ps_.radius.data();
    bool batched = false;
    if constexpr (simd::SimdContactModel<Model>) batched = cfg_.kernel == KernelPolicy::simd;
    ThreadScratch& sc = scratch_[static_cast<std::size_t>(t)];
    const parallel::Range range = parallel::split(n, t, team);
    std::size_t wcontacts = 0;
    // Plane pre-tests in one pass over this thread's particles for the first 8 enabled planes:
    // bit p of near_wall_[i] = particle i may touch the p-th plane (one read of the positions
    // instead of one per plane: at large N that pass is a stream from memory).
    PlaneTest planes[8];
    int nplanes = 0;
    walls_.for_each_enabled([&](const auto& wall, std::uint32_t, std::uint32_t) {
      if constexpr (PlanarWall<std::remove_cvref_t<decltype(wall)>>)
        if (nplanes < 8) planes[nplanes++] = {wall.point, wall.normal};
    });
    const bool listed = plane_pretest_step<Commit>(sc, planes, nplanes, range.begin, range.end);
    int plane_no = 0;
    // revolved walls: lists as for planes, made at near-list builds and whenever a wall's
    // segment or the set of revolved walls changed (compared wall by wall, in slot order)
    const bool rev_listed = Commit && near_margin_ > 0.0;
    int rev_no = 0;
    if (rev_listed) {
      sc.rev_valid = !near_stale_ && sc.rev_lo == range.begin && sc.rev_hi == range.end;
      sc.rev_lo = range.begin, sc.rev_hi = range.end;
    }
    walls_.for_each_enabled([&](const auto& wall, std::uint32_t slot, std::uint32_t wmat) {
      wall_hist_.begin_slot(t, slot, static_cast<Index>(range.begin));
      std::size_t hits = 0;
      auto visit = [&](std::size_t i) {
        const Vec3 xi = ps_.position.get(i);
        wall.for_each_contact(xi, r[i], [&](const WallContact& c) {
          ++wcontacts;
          const WallHit hit{static_cast<Index>(i), wall_hist_.find_index(t, slot, static_cast<Index>(i), c.key),
                            c.normal, c.overlap, c.velocity};
          if (!batched) {
            wall_scalar<Commit>(t, hit, wmat);
            return;
          }
          if (hits == sc.wall_hits.size()) sc.wall_hits.emplace_back();
          sc.wall_hits[hits++] = hit;
        });
      };
      // the particles whose flag has `bit`, then the wall's own exact test (visit)
      const auto visit_flagged = [&](const std::uint8_t* flag, std::uint8_t bit, auto&& visit) {
        const std::uint64_t bits = 0x0101010101010101ull * bit;
        const std::size_t lo = range.begin, hi = range.end;
        std::size_t i = lo;
        for (; i + 8 <= hi; i += 8) {  // skip eight clear flags at a time (most particles)
          std::uint64_t word;
          std::memcpy(&word, flag + i, 8);
          if ((word & bits) == 0) continue;
          for (std::size_t l = i; l < i + 8; ++l)
            if (flag[l] & bit) visit(l);
        }
        for (; i < hi; ++i)
          if (flag[i] & bit) visit(i);
      };
      bool tested = false, plane_hits = false;
      using WallType = std::remove_cvref_t<decltype(wall)>;
      if constexpr (PlanarWall<WallType>) {
        const int p = plane_no++;
        if (p < 8) {
          tested = true;
          const auto bit = static_cast<std::uint8_t>(1u << p);
          // batched: Plane::for_each_contact's test and overlap, each contact kept as (particle,
          // history, overlap); the plane's normal and (zero) velocity are the same for all
          plane_hits = batched;
          const auto plane_visit = [&](std::size_t i) {
            wall.for_each_contact(ps_.position.get(i), r[i], [&](const WallContact& c) {
              ++wcontacts;
              if (hits == sc.plane_hits.size()) sc.plane_hits.emplace_back();
              sc.plane_hits[hits++] = {static_cast<Index>(i),
                                       wall_hist_.find_index(t, slot, static_cast<Index>(i), c.key), c.overlap};
            });
          };
          const auto each = [&](auto&& f) {
            if (listed) {  // the plane's listed particles only (increasing index: the same visit order)
              for (std::size_t q = sc.plane_start[p]; q < sc.plane_start[p + 1]; ++q) f(sc.plane_near[q]);
            } else {
              visit_flagged(near_wall_.data(), bit, f);
            }
          };
          if (plane_hits) each(plane_visit);
          else each(visit);
        }
      } else if constexpr (RevolvedWall<WallType>) {
        tested = true;  // disks, cylinders, cone frusta
        const int q = rev_no++;
        if (q < 8 && rev_listed) {  // the wall's listed particles (increasing index, as flagged)
          const Index* near = revolved_list(sc, q, wall.meridian_segment(), range.begin, range.end);
          for (std::size_t k = sc.rev_start[q]; k < sc.rev_start[q + 1]; ++k) visit(near[k]);
        } else {
          revolved_pretest(wall.meridian_segment(), range.begin, range.end);
          visit_flagged(near_revolved_.data(), 1, visit);
        }
      }
      if (!tested) {  // walls without a pre-test (and planes beyond the eighth)
        for (std::size_t i = range.begin; i < range.end; ++i) visit(i);
      }
      if constexpr (simd::SimdContactModel<Model>) {
        if constexpr (PlanarWall<WallType>)
          if (plane_hits) {
            if (hits > 0) plane_batches<Commit>(t, sc, hits, wmat, wall.normal);
            return;
          }
        if (hits > 0) wall_batches<Commit>(t, sc, hits, wmat);
      }
    });
    sc.wall_contacts = wcontacts;
  }

  /// The scalar reference kernel for one sphere-wall contact of thread t (wall material wmat).
  template <bool Commit>
  void wall_scalar(int t, const WallHit& c, std::uint32_t wmat) {
    ContactGeometry<double> g =
        wall_geometry(c.normal, c.overlap, ps_.velocity.get(c.i), ps_.angular_velocity.get(c.i),
                      c.velocity, ps_.radius[c.i], ps_.mass[c.i], cfg_.dt);
    g.update_history = Commit;  // the set-up pass: LIGGGHTS shearupdate = 0
    const ContactResult<double> res =
        model_.evaluate(g, params_(ps_.material[c.i], wmat), wall_hist_.pending(t, c.hist));
    ps_.force.add(c.i, res.force);
    ps_.torque.add(c.i, res.torque_i);
  }

  /// The batched wall kernel over the current wall's hits (wall material wmat): simd::width at a
  /// time, the last batch padded; a batch whose particles mix materials runs one at a time.
  template <bool Commit>
  void wall_batches(int t, ThreadScratch& sc, std::size_t hits, std::uint32_t wmat)
    requires simd::SimdContactModel<Model>
  {
    constexpr std::size_t W = simd::width;
    alignas(64) double normal[3][W], overlap[W], velocity[3][W];
    wall_batch_loop<Commit>(t, sc.wall_hits.data(), hits, wmat, [](const WallHit& c) { return c; },
                            [&](const WallHit* hit, std::size_t count, const Index* ii) {
                              for (std::size_t l = 0; l < W; ++l) {
                                const WallHit& c = hit[l < count ? l : 0];
                                overlap[l] = c.overlap;
                                for (int k = 0; k < 3; ++k) {
                                  normal[k][l] = c.normal[k];
                                  velocity[k][l] = c.velocity[k];
                                }
                              }
                              return simd::wall_geometry(kin_.data(), ii, normal, overlap, velocity, cfg_.dt);
                            });
  }
  /// The batched kernel over a plane's hits: wall_batches with the normal broadcast and zero
  /// wall velocity (the values Plane::for_each_contact gives every contact).
  template <bool Commit>
  void plane_batches(int t, ThreadScratch& sc, std::size_t hits, std::uint32_t wmat, const Vec3& normal)
    requires simd::SimdContactModel<Model>
  {
    constexpr std::size_t W = simd::width;
    const Vec3T<simd::Batch> n(simd::Batch(normal.x()), simd::Batch(normal.y()), simd::Batch(normal.z()));
    const Vec3T<simd::Batch> still(simd::Batch(0.0), simd::Batch(0.0), simd::Batch(0.0));
    alignas(64) double overlap[W];
    const PlaneHit* end = sc.plane_hits.data() + hits;
    wall_batch_loop<Commit>(
        t, sc.plane_hits.data(), hits, wmat,
        [&](const PlaneHit& c) { return WallHit{c.i, c.hist, normal, c.overlap, Vec3::Zero()}; },
        [&](const PlaneHit* hit, std::size_t count, const Index* ii) {
          for (std::size_t l = 0; l < W; ++l) overlap[l] = hit[l < count ? l : 0].overlap;
          // a plane's particles lie apart in memory: fetch the next batch's records meanwhile
          for (const PlaneHit* q = hit + W; q < std::min(end, hit + 2 * W); ++q) {
            const double* r = kin_.data() + simd::kin_stride * q->i;
            __builtin_prefetch(r);
            __builtin_prefetch(r + 8);
          }
          return simd::wall_geometry(kin_.data(), ii, n, simd::Batch::load_aligned(overlap), still, cfg_.dt);
        });
  }
  /// The loop of both: batches of hits[0, count) (each with .i and .hist), a batch of mixed
  /// materials through wall_scalar(as_wall_hit(hit)), the others through geometry(hit, count,
  /// ii) and the batched laws.
  template <bool Commit, class Hit, class AsWallHit, class Geometry>
  void wall_batch_loop(int t, const Hit* hits, std::size_t n, std::uint32_t wmat, AsWallHit&& as_wall_hit,
                       Geometry&& geometry) {
    constexpr std::size_t W = simd::width;
    const std::uint32_t* mat = ps_.material.data();
    Index ii[W];
    History* hp[W];
    simd::BatchResult out;
    for (std::size_t b = 0; b < n; b += W) {
      const std::size_t count = std::min(W, n - b);
      const Hit* hit = hits + b;
      bool uniform = true;
      for (std::size_t l = 0; l < count; ++l) uniform = uniform && mat[hit[l].i] == mat[hit[0].i];
      if (!uniform) {
        for (std::size_t l = 0; l < count; ++l) wall_scalar<Commit>(t, as_wall_hit(hit[l]), wmat);
        continue;
      }
      for (std::size_t l = 0; l < W; ++l) {
        const Hit& c = hit[l < count ? l : 0];
        ii[l] = c.i;
        hp[l] = &wall_hist_.pending(t, c.hist);
      }
      simd::evaluate_geometry<Commit>(model_, params_(mat[hit[0].i], wmat), geometry(hit, count, ii), hp, count,
                                      out);
      add_wall_results(ii, out, count);
    }
  }
  /// Adds a wall batch's lanes [0, count) to the force and torque columns, lane by lane.
  void add_wall_results(const Index* ii, const simd::BatchResult& out, std::size_t count) {
    double *f0 = ps_.force.col(0), *f1 = ps_.force.col(1), *f2 = ps_.force.col(2);
    double *t0 = ps_.torque.col(0), *t1 = ps_.torque.col(1), *t2 = ps_.torque.col(2);
    for (std::size_t l = 0; l < count; ++l) {
      const Index i = ii[l];
      f0[i] += out.force[0][l], f1[i] += out.force[1][l], f2[i] += out.force[2][l];
      t0[i] += out.torque_i[0][l], t1[i] += out.torque_i[1][l], t2[i] += out.torque_i[2][l];
    }
  }

  static constexpr bool batched = BatchedContactModel<Model>;
  Config cfg_;
  Model model_;
  Integ integ_;
  Search search_;
  Walls walls_;
  ParticleStore ps_;
  MaterialTable materials_;
  PairTable<Params> params_;
  PairContactStore<History> pair_hist_;
  PhaseTimes phase_;  // the calling thread's phases (Config::phase_timing)
  WallContactStore<History> wall_hist_;
  double time_ = 0.0, time_offset_ = 0.0;
  std::uint64_t steps_ = 0, next_id_ = 0;
  std::size_t pair_contacts_ = 0, wall_contacts_ = 0;
  Domain domain_{};
  bool has_domain_ = false;
  std::vector<LostParticle> lost_;
  bool params_dirty_ = true, needs_setup_ = true, dt_checked_ = false, warned_ = false;
  // performance state (scratch: not part of the physical state)
  int nthreads_ = 1, chunk_threads_ = 0;
  bool chunks_stale_ = true;
  std::vector<std::size_t> chunk_bounds_;  // thread t's candidates: [bounds[t], bounds[t + 1])
  bool near_stale_ = true;      // the near lists must be rebuilt before the next contact test
  double near_margin_ = 0.0;    // margin of the current near lists [m] (0: no near lists)
  std::size_t near_builds_ = 0;
  std::vector<double> near_x0_;  // positions at the last near-list build (x..., y..., z...)
  std::vector<ThreadScratch> scratch_;
  aligned_vector<double> kin_;  // simd::kin_stride doubles per particle, packed each step
  bool kin_packed_ = false;     // kin_ holds the current state (written by the integrator's drift)
  // Integ has before_force_fused (integrate/fused_drift.hpp)
  static constexpr bool has_fused_drift =
      FusedDriftIntegrator<Integ>;
  static constexpr double unbounded = std::numeric_limits<double>::infinity();
  bool kick_deferred_ = false;   // the last step's after_force is left to the next fused pass
  double moved_ = unbounded;     // bound of any particle's displacement since the last list build [m]
  double near_moved_ = unbounded;  // ... since the last near-list build [m]
  std::vector<DriftExtent> extent_;  // the fused drift's extent, per thread
  std::vector<std::uint8_t> near_wall_;      // plane pre-test flags (bit p: the p-th plane)
  std::vector<std::uint8_t> near_revolved_;  // the current revolved wall's pre-test flags
  SpatialOrder order_;
};

}  // namespace granule
