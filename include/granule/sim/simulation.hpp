// SPDX-License-Identifier: MIT
#pragma once
// Simulation<Model, Integrator, Search, Walls>: the host of the policies and of the engines.
// It holds the policies by value, the physical state (sim/state.hpp: particles, materials,
// contact histories, clock, domain) and two engines (sim/pair_engine.hpp, sim/wall_engine.hpp)
// with their caches, which add every contact force to one set of force buffers
// (sim/force_buffers.hpp); the guards and time-step checks are in sim/guards.hpp.
// step():  1. integrator.before_force          (VV: half kick + drift)
//          2. neighbour update; history transferred by id when the list was rebuilt
//          3. per thread: the pair engine's contacts, then the wall engine's (per-contact
//             history as for pairs), into the thread's force buffer
//          4. the sums: F = m g + F_ext + contacts, T = T_ext + contacts
//          5. integrator.after_force, t += dt; domain removals and guards
// No virtual calls; no allocation once buffers have grown (neighbour rebuilds reuse capacity).
// Before the first step (and after particles are added) a set-up force evaluation runs
// without advancing histories, as LIGGGHTS' setup(), so velocity Verlet starts from the forces
// of the initial state.
#include <granule/core/concepts.hpp>
#include <granule/core/contact_store.hpp>
#include <granule/core/error.hpp>
#include <granule/core/fused_drift.hpp>
#include <granule/core/materials.hpp>
#include <granule/core/pair_table.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>
#include <granule/geometry/wall_set.hpp>
#include <granule/neighbour/spatial_order.hpp>
#include <granule/parallel/omp.hpp>
#include <granule/sim/config.hpp>
#include <granule/sim/guards.hpp>
#include <granule/sim/force_buffers.hpp>
#include <granule/sim/pair_engine.hpp>
#include <granule/sim/state.hpp>
#include <granule/sim/wall_engine.hpp>
#include <granule/simd/kernel_policy.hpp>
#include <granule/simd/records.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace granule {

namespace detail {
/// Full access to a Simulation's state, for checkpoint/restart (io/checkpoint.hpp) only.
struct SimulationAccess;
}  // namespace detail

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
    st_.params_dirty = true;
    return st_.materials.add(m);
  }
  void set_pair(MaterialId a, MaterialId b, const PairProperties& p) {
    st_.materials.set_pair(a, b, p);
    st_.params_dirty = true;
  }

  template <class W>
    requires Walls::template holds<W>
  WallId add_wall(const W& wall, MaterialId material) {
    st_.materials.check(material);
    st_.params_dirty = true;
    return walls_.add(wall, material);
  }
  void set_wall_enabled(WallId w, bool on) { walls_.set_enabled(w, on); }
  bool wall_enabled(WallId w) const { return walls_.enabled(w); }
  /// Forgets every sphere-wall tangential/rolling history (LIGGGHTS does so when a wall fix is
  /// re-created, e.g. at the plug removal of the hall-small reference case).
  void reset_wall_histories() { st_.wall_histories.clear(); }

  ParticleId add_particle(const ParticleSpec& s) {
    using detail::to_text;
    st_.materials.check(s.material);
    if (!(std::isfinite(s.radius) && s.radius > 0))
      throw InputError("radius", to_text(s.radius), "particle radius must be finite and > 0 [m]");
    if (!s.position.allFinite())
      throw InputError("position", to_text(s.position.transpose()), "must be finite [m]");
    if (!s.velocity.allFinite())
      throw InputError("velocity", to_text(s.velocity.transpose()), "must be finite [m/s]");
    if (!s.angular_velocity.allFinite())
      throw InputError("angular_velocity", to_text(s.angular_velocity.transpose()),
                       "must be finite [rad/s]");
    if (!st_.domain.contains(s.position))
      throw InputError("position", to_text(s.position.transpose()), "outside the simulation domain");
    walls_.for_each([&](const auto& wall, WallId w, std::uint32_t, bool enabled) {
      if constexpr (SidedWall<std::remove_cvref_t<decltype(wall)>>)
        if (enabled && wall.signed_distance(s.position) < 0.0)
          throw InputError("position", to_text(s.position.transpose()),
                           "particle centre behind wall " + std::to_string(to_underlying(w)));
    });
    const double rho = st_.materials.material(s.material).density;
    const double m = 4.0 / 3.0 * pi * s.radius * s.radius * s.radius * rho;
    if (!(std::isfinite(m) && m > 0))
      throw InputError("radius", to_text(s.radius), "gives a zero or non-finite mass");
    const ParticleId id{st_.next_id++};
    const Index i = st_.particles.push_back(id, s.position, s.velocity, s.angular_velocity, s.radius, m,
                                  to_underlying(s.material));
    st_.particles.force.set(i, Vec3::Zero());
    st_.particles.torque.set(i, Vec3::Zero());
    st_.particles.external_force.set(i, Vec3::Zero());
    st_.particles.external_torque.set(i, Vec3::Zero());
    st_.needs_setup = true;
    search_.invalidate();
    return id;
  }

  /// Removes a particle (its contacts end). The other particles keep the forces of the last
  /// step (no set-up pass), so removing a far-away particle does not perturb the run.
  void remove_particle(ParticleId p) {
    const Index i = index(p);
    const Index last = static_cast<Index>(st_.particles.size() - 1);
    st_.particles.remove(i);
    st_.wall_histories.on_remove(i, last);
    search_.invalidate();
    if (st_.steps == 0) st_.needs_setup = true;
  }

  /// Sets the domain: particles whose centre leaves it are removed at the end of the step and
  /// recorded in lost_particles(). Without a domain nothing is removed.
  void set_domain(const Domain& d) {
    if (!(d.lo.array() < d.hi.array()).all())
      throw InputError("domain", detail::to_text(d.lo.transpose()) + " .. " + detail::to_text(d.hi.transpose()),
                       "domain needs lo < hi in every direction");
    st_.domain = d;
    st_.has_domain = true;
  }
  const Domain& domain() const { return st_.domain; }
  /// Every particle removed for leaving the domain, in order.
  const std::vector<LostParticle>& lost_particles() const { return st_.lost; }

  /// Runs the divergence guards now (also run every Config::guard_every steps, and at the
  /// 1st, 2nd, 4th, ... step after each set-up).
  void check_divergence() const {
    guards::check_divergence(st_.particles, search_.pairs(), walls_, cfg_, speed_bound(), st_.steps, st_.time);
  }
  /// The speed bound the guards apply [m/s]: Config::max_speed, or with max_speed = 0 the bound
  /// derived at the last set-up (guards::derived_speed_bound; before the first, from now).
  double speed_bound() const {
    if (cfg_.max_speed > 0.0) return cfg_.max_speed;
    return derived_speed_ > 0.0 ? derived_speed_ : derive_speed_bound();
  }
  /// Overlaps above Config::initial_overlap_fraction found by the last set-up (pairs and walls).
  std::size_t initial_overlaps() const { return initial_overlaps_; }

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
  double time() const { return st_.time; }
  std::uint64_t steps() const { return st_.steps; }
  std::size_t size() const { return st_.particles.size(); }
  double dt() const { return cfg_.dt; }
  /// Changes the time step (time keeps counting from the current value).
  void set_dt(double dt) {
    if (!(std::isfinite(dt) && dt > 0))
      throw InputError("dt", detail::to_text(dt), "time step must be finite and > 0 [s]");
    st_.time_offset = st_.time - static_cast<double>(st_.steps) * dt;
    cfg_.dt = dt;
    st_.dt_checked = false;
  }
  const Config& config() const { return cfg_; }
  /// Changes the thread count of the force and integration loops (0 = all available). Results
  /// are byte-identical run to run for a given count, not across counts.
  void set_threads(int n) {
    cfg_.threads = n;
    nthreads_ = parallel::resolve_threads(n);
    share_threads();
    pair_engine_.list_changed();
  }
  /// Threads actually used (1 without OpenMP).
  int threads() const { return nthreads_; }
  /// The pair and wall kernel that runs: KernelPolicy::simd when Config::kernel asks for it and
  /// the model is a BatchedContactModel (batched_model_reason<Model>() says why not), else scalar.
  KernelPolicy kernel_in_use() const {
    return batched && cfg_.kernel == KernelPolicy::simd ? KernelPolicy::simd : KernelPolicy::scalar;
  }

  Vec3 position(ParticleId p) const { return st_.particles.position.get(index(p)); }
  Vec3 velocity(ParticleId p) const { return st_.particles.velocity.get(index(p)); }
  Vec3 angular_velocity(ParticleId p) const { return st_.particles.angular_velocity.get(index(p)); }
  /// Total force on the particle at the end of the last step (contacts, gravity, external) [N].
  Vec3 force(ParticleId p) const { return st_.particles.force.get(index(p)); }
  Vec3 torque(ParticleId p) const { return st_.particles.torque.get(index(p)); }
  double radius(ParticleId p) const { return st_.particles.radius[index(p)]; }
  double mass(ParticleId p) const { return st_.particles.mass[index(p)]; }

  void set_position(ParticleId p, const Vec3& x) {
    st_.particles.position.set(index(p), x);
    search_.invalidate();
  }
  void set_velocity(ParticleId p, const Vec3& v) { st_.particles.velocity.set(index(p), v); }
  void set_angular_velocity(ParticleId p, const Vec3& w) { st_.particles.angular_velocity.set(index(p), w); }
  /// External force/torque (CFD coupling): kept until changed, added every step.
  void set_external_force(ParticleId p, const Vec3& f) { st_.particles.external_force.set(index(p), f); }
  void set_external_torque(ParticleId p, const Vec3& t) { st_.particles.external_torque.set(index(p), t); }

  Index index(ParticleId p) const {
    const Index i = st_.particles.index_of(p);
    if (i == invalid_index)
      throw InputError("particle", detail::to_text(to_underlying(p)), "unknown particle id");
    return i;
  }

  /// SoA views for embedding codes and kernels. After changing positions, radii or the
  /// particle count through the mutable view, call invalidate(): the neighbour lists trust the
  /// integrator's drift extent for how far particles have moved.
  ParticleStore& particles() { return st_.particles; }
  const ParticleStore& particles() const { return st_.particles; }
  const Walls& walls() const { return walls_; }
  Walls& walls() { return walls_; }
  const MaterialTable& materials() const { return st_.materials; }
  Model& model() { return model_; }
  const Model& model() const { return model_; }
  Search& search() { return search_; }
  const Search& search() const { return search_; }
  const PairContactStore<History>& pair_histories() const { return st_.pair_histories; }
  const WallContactStore<History>& wall_histories() const { return st_.wall_histories; }

  /// Sphere-sphere contacts of the last force evaluation.
  std::size_t pair_contact_count() const { return st_.pair_contacts; }
  /// Near-list builds so far (Config::near_fraction; diagnostics) and the candidates in the
  /// current near lists.
  std::size_t near_list_builds() const { return pair_engine_.near_builds(); }
  std::size_t near_pair_count() const { return pair_engine_.near_pair_count(nthreads_, search_.pairs().size()); }
  std::size_t wall_contact_count() const { return st_.wall_contacts; }

  /// The split of the candidate list over the force region's threads: thread t tests
  /// candidates [c[t], c[t + 1]) (weighted by contact at the list's build; diagnostics).
  std::span<const std::size_t> thread_chunks() const { return pair_engine_.thread_chunks(); }

  /// The time per phase of the steps since the last reset (Config::phase_timing), as thread t
  /// of the force region saw it (its own phases inside the region; the calling thread's
  /// integrate, search and force_region).
  PhaseTimes phase_times(int t = 0) const {
    PhaseTimes p = pair_engine_.phase(t);
    p.integrate = phase_.integrate, p.search = phase_.search, p.force_region = phase_.force_region;
    return p;
  }
  void reset_phase_times() {
    phase_ = {};
    pair_engine_.reset_phase_times();
  }

  /// Calls f(i, j, result) for every touching pair (by index) with the current state, without
  /// changing any history (analysis: coordination numbers, stresses).
  template <class F>
  void for_each_pair_contact(F&& f) const {
    const auto pairs = search_.pairs();
    for (std::size_t k = 0; k < pairs.size(); ++k)
      if (st_.pair_histories.active(k)) f(pairs[k].i, pairs[k].j);
  }

  // ---- time-step checks ------------------------------------------------------------------------
  /// Smallest Rayleigh time over the particles [s] (infinity with no particles).
  double rayleigh_time() const { return guards::rayleigh_time(st_.particles, st_.materials); }
  /// Shortest Hertzian contact duration at impact speed v_max [s]: every particle against an
  /// identical one (m* = m/2, R* = r/2) and against every wall material (m*, R* of the
  /// particle), Johnson's duration (core/timestep.hpp). LIGGGHTS' check/timestep/gran reports
  /// 1.32x this for identical spheres at the same speed (it puts the full mass for m*).
  double hertz_time(double v_max) const { return guards::hertz_time(st_.particles, st_.materials, walls_, v_max); }

  /// Forces the set-up pass before the next step (after editing particle arrays directly).
  void invalidate() {
    st_.needs_setup = true;
    moved_ = unbounded;
    pair_engine_.moved(unbounded);
    search_.invalidate();
  }

  /// Runs what the next step starts with when it is due: after particles were added the
  /// set-up (pair and time-step checks, the initial-overlap check, the set-up force pass), after
  /// a wall or material pair was added the pair table. Calling it early only moves that work:
  /// an initial state's errors then show before anything else is done.
  void prepare() {
    if (st_.needs_setup) {
      finish_deferred();  // (a set-up pass recomputes the forces the deferred kick needs)
      setup();
    } else if (st_.params_dirty) {
      prepare_params();  // a wall or material pair added mid-run
    }
  }

 private:
  friend struct detail::SimulationAccess;

  /// One step; may_defer: the second half kick may be left to the next step's fused pass.
  void advance(bool may_defer) {
    prepare();
    const double dt = cfg_.dt;
    const bool timing = cfg_.phase_timing;
    double clk = timing ? detail::phase_clock() : 0.0;
    if constexpr (has_fused_drift) {
      // one pass: [the deferred kick,] kick, drift, the pair kernels' records, the drift's extent
      if (kin_.size() < st_.particles.size() * simd::kin_stride) kin_.resize(st_.particles.size() * simd::kin_stride);
      if (extent_.size() < static_cast<std::size_t>(nthreads_))
        extent_.resize(static_cast<std::size_t>(nthreads_));
      const FusedDrift pass{.kin = kin_.data(), .finish_previous = kick_deferred_, .extent = extent_.data()};
      integrate([&] { integ_.before_force_fused(st_.particles, dt, pass); });
      kick_deferred_ = false;
      kin_packed_ = true;
      const double d = drift_bound(extent_.data(), nthreads_);
      moved_ += d;
      pair_engine_.moved(d);
    } else if constexpr (PackedDriftIntegrator<Integ>) {
      // the drift writes the pair kernels' records in the same pass (unless a reorder follows)
      if (kin_.size() < st_.particles.size() * simd::kin_stride) kin_.resize(st_.particles.size() * simd::kin_stride);
      integrate([&] { integ_.before_force_packed(st_.particles, dt, kin_.data()); });
      kin_packed_ = true;
      moved_ = unbounded;
    pair_engine_.moved(unbounded);
    } else {
      integrate([&] { integ_.before_force(st_.particles, dt); });
      moved_ = unbounded;
    pair_engine_.moved(unbounded);  // no drift extent: the displacement checks run
    }
    // walls with a prescribed motion (moving meshes) move with the particles' drift, so the
    // forces below see both at t + dt
    walls_.advance(dt);  // the MovingWall types of the set
    if (timing) clk = detail::lap(phase_.integrate, clk);
    if (reorder_due()) reorder();
    if (update_search()) {
      st_.pair_histories.remap(search_.pairs(), st_.particles);
      pair_engine_.list_changed();
    }
    if (timing) clk = detail::lap(phase_.search, clk);
    compute_forces<true>();
    if (timing) clk = detail::lap(phase_.force_region, clk);
    ++st_.steps;
    st_.time = static_cast<double>(st_.steps) * dt + st_.time_offset;
    // the end of this step is observed by after_step when a domain is set or a guard is due
    const bool observed = st_.has_domain || guard_due();
    if (has_fused_drift && may_defer && !observed) {
      kick_deferred_ = true;
    } else {
      integrate([&] { integ_.after_force(st_.particles, dt); });
      if (timing) detail::lap(phase_.integrate, clk);
    }
    after_step();
  }

  /// Applies a deferred second half kick (run(n) only leaves one between its own steps).
  void finish_deferred() {
    if (!kick_deferred_) return;
    kick_deferred_ = false;
    integrate([&] { integ_.after_force(st_.particles, cfg_.dt); });
  }

  /// The search's update, given the drift's displacement bound when the search takes one.
  bool update_search() {
    if constexpr (BoundedDisplacementSearch<Search>)
      return search_.update(st_.particles, moved_);
    else
      return search_.update(st_.particles);
  }

  void after_step() {
    if (st_.has_domain) {
      for (std::size_t i = st_.particles.size(); i-- > 0;) {
        const Vec3 x = st_.particles.position.get(i);
        if (st_.domain.contains(x)) continue;
        st_.lost.push_back({st_.particles.id_at(i), st_.time, st_.steps, x, st_.particles.velocity.get(i), st_.particles.radius[i], st_.particles.mass[i]});
        remove_particle(st_.particles.id_at(i));
      }
    }
    if (guard_due()) {
      guards::check_motion_bound(search_, st_.particles, moved_, st_.steps);
      check_divergence();
    }
  }
  /// The guards run at this step: every guard_every steps, and at the 1st, 2nd, 4th, ... step
  /// after the last set-up while that is sooner.
  bool guard_due() const {
    if (cfg_.guard_every == 0) return false;
    if (st_.steps % cfg_.guard_every == 0) return true;
    const std::uint64_t k = st_.steps - guard_origin_;
    return k > 0 && k < cfg_.guard_every && (k & (k - 1)) == 0;
  }

  void prepare_params() {
    build_params();
    st_.params_dirty = false;
    guards::check_pairs(st_.particles, walls_, params_);
  }

  void setup() {
    prepare_params();
    if (!st_.dt_checked) {
      st_.dt_checked = true;  // (kept when the check throws, as before)
      st_.dt_checked = guards::check_timestep(st_.particles, st_.materials, cfg_, st_.warned);
    }
    if (cfg_.reorder_interval != 0 && st_.particles.size() >= cfg_.reorder_min_particles) reorder();
    search_.invalidate();
    search_.update(st_.particles);
    check_initial_overlaps();
    st_.pair_histories.remap(search_.pairs(), st_.particles);
    pair_engine_.list_changed();
    compute_forces<false>();
    st_.needs_setup = false;
    start_guards();
  }

  /// guards::derived_speed_bound of the current state (particles, gravity, the domain if any).
  double derive_speed_bound() const {
    return guards::derived_speed_bound(st_.particles, cfg_.gravity, st_.has_domain ? &st_.domain : nullptr);
  }
  /// After a set-up or a restore: the speed bound derived again, and the next steps guarded as
  /// the first ones (guard_due).
  void start_guards() {
    derived_speed_ = derive_speed_bound();
    guard_origin_ = st_.steps;
  }

  /// Config::initial_overlap at a set-up (guards::check_initial_overlaps; the search's
  /// candidates hold every touching pair).
  void check_initial_overlaps() {
    initial_overlaps_ = guards::check_initial_overlaps(st_.particles, search_.pairs(), walls_, cfg_);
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
    if (cfg_.reorder_interval == 0 || st_.particles.size() < cfg_.reorder_min_particles) return false;
    if constexpr (RebuildCountingSearch<Search>) {
      if constexpr (requires { search_.needs_rebuild(st_.particles, moved_); })
        return (search_.builds() + 1) % cfg_.reorder_interval == 0 && search_.needs_rebuild(st_.particles, moved_);
      else
        return (search_.builds() + 1) % cfg_.reorder_interval == 0 && search_.needs_rebuild(st_.particles);
    } else {
      return (st_.steps + 1) % cfg_.reorder_interval == 0;
    }
  }
  /// Morton-orders the particles; wall histories follow the indices, pair histories are keyed
  /// by id and are transferred when the list is rebuilt (forced here).
  void reorder() {
    const std::span<const Index> order = order_.compute(st_.particles);
    st_.particles.permute(order);
    kin_packed_ = false;
    st_.wall_histories.on_permute(order);
    search_.invalidate();
  }

  // ---- force evaluation: the engines ----------------------------------------------------------
  template <bool Commit>
  void compute_forces() {
    const std::size_t n = st_.particles.size();
    const int nt = nthreads_;
    if (kin_.size() < n * simd::kin_stride) kin_.resize(n * simd::kin_stride);
    std::span<const double> x0;  // the search's reference positions weight the thread chunks
    if constexpr (ReferencePositionSearch<Search>) x0 = search_.reference_positions();
    double margin = 0.0;  // near lists: a fraction of the Verlet skin
    if constexpr (SkinnedSearch<Search>) margin = cfg_.near_fraction > 0.0 ? cfg_.near_fraction * search_.skin : 0.0;
    const auto pairs = search_.pairs();
    pair_engine_.template begin<Commit>(st_.particles, pairs, x0, nt, margin, reach_);
    const ForcePass<Model> pass{st_.particles, kin_.data(), kin_packed_, model_, params_, cfg_,
                                kernel_in_use() == KernelPolicy::simd};
    forces_.begin(nt);
    wall_engine_.begin(pass, walls_, st_.wall_histories, forces_, nt, pair_engine_.near_margin(),
                       pair_engine_.near_stale(), reach_);
    st_.wall_histories.begin(nt);
    if constexpr (Commit) st_.pair_histories.begin_pass();
    // each thread: its pair contacts, then its particles' wall contacts, into its force buffer;
    // after the barrier, its share of the sums of all buffers (sim/force_buffers.hpp)
    parallel::run(nt, [&](int t, int team) {
      pair_engine_.template forces<Commit>(pass, st_.pair_histories, pairs, forces_, t);
      const bool timing = Commit && cfg_.phase_timing;  // (a set-up pass is not a step)
      PhaseTimes& ph = pair_engine_.phase(t);
      double clk = timing ? detail::phase_clock() : 0.0;
      wall_engine_.template forces<Commit>(t, team);
      if (timing) clk = detail::lap(ph.walls, clk);
      if (team > 1) {
        GRANULE_OMP_BARRIER
      }
      if (timing) clk = detail::lap(ph.pair_wait, clk);
      forces_.sums(st_.particles, cfg_.gravity, t, team);
      if (timing) detail::lap(ph.sums, clk);
    });
    st_.wall_histories.end(Commit);
    kin_packed_ = false;
    st_.pair_contacts = pair_engine_.template end<Commit>(nt);
    st_.wall_contacts = wall_engine_.end(nt);
  }

  /// After a checkpoint was read into the state (detail::SimulationAccess): the caches are
  /// rebuilt (thread chunks, near lists, the pair table) and the displacement checks measure
  /// until the next list builds.
  void after_restore() {
    st_.params_dirty = true;
    pair_engine_.invalidate();
    moved_ = unbounded;
    // (the guards' derived speed bound is not part of a checkpoint: derived again from the
    // restored state, and the first steps after the restore are guarded as after a set-up)
    start_guards();
    if (!st_.needs_setup) {
      build_params();
      st_.params_dirty = false;
    }
  }

  /// The pair table from the materials, and the model's reach over it (RangedContactModel: the
  /// largest range of any material pair's parameters, for the largest sphere present), handed
  /// to the search. Runs at every set-up, so particles added later widen the reach.
  void build_params() {
    params_.build(st_.materials, model_);
    reach_ = 0.0;
    if constexpr (RangedContactModel<Model>) {
      const auto nm = static_cast<std::uint32_t>(st_.materials.size());
      double r_max = 0.0;
      for (std::size_t i = 0; i < st_.particles.size(); ++i) r_max = std::max(r_max, st_.particles.radius[i]);
      for (std::uint32_t a = 0; a < nm; ++a)
        for (std::uint32_t b = 0; b < nm; ++b) {
          if (!params_.has(a, b)) continue;
          const double r = range_of(model_, params_(a, b), r_max);
          if (!(std::isfinite(r) && r >= 0.0))
            throw ConfigError("the contact model's range for material pair (" + std::to_string(a) + ", " +
                              std::to_string(b) + ") is " + detail::to_text(r) + " m: it must be finite and >= 0");
          reach_ = std::max(reach_, r);
        }
    }
    if constexpr (ReachAwareSearch<Search>) {
      search_.reach = reach_;
    } else if (reach_ > 0.0) {
      throw ConfigError("the contact model acts up to " + detail::to_text(reach_) +
                        " m apart, but the neighbour search has no `double reach` (ReachAwareSearch): it would "
                        "find only touching pairs");
    }
  }

  static constexpr bool batched = BatchedContactModel<Model>;
  static constexpr bool has_fused_drift = FusedDriftIntegrator<Integ>;
  static constexpr double unbounded = std::numeric_limits<double>::infinity();
  Config cfg_;
  Model model_;
  Integ integ_;
  Search search_;
  Walls walls_;
  SimState<History> st_;  // the physical state (with the walls' and the search's own)
  // caches, rebuilt from the state
  PairTable<Params> params_;
  PairEngine<Model> pair_engine_;
  ForceBuffers forces_;  // the one route of pair and wall forces to the particles
  WallEngine<Model, Walls> wall_engine_;
  PhaseTimes phase_;  // the calling thread's phases (Config::phase_timing)
  int nthreads_ = 1;
  aligned_vector<double> kin_;     // simd::kin_stride doubles per particle, packed each step
  bool kin_packed_ = false;        // kin_ holds the current state (written by the integrator's drift)
  bool kick_deferred_ = false;     // the last step's after_force is left to the next fused pass
  double reach_ = 0.0;             // the model's range over the pair table [m] (build_params)
  double moved_ = unbounded;       // bound of any particle's displacement since the last list build [m]
  double derived_speed_ = 0.0;     // the guards' speed bound derived at the last set-up [m/s] (0: none yet)
  std::uint64_t guard_origin_ = 0;  // the step of the last set-up (the guards' first steps count from it)
  std::size_t initial_overlaps_ = 0;  // overlaps the last set-up found
  std::vector<DriftExtent> extent_;  // the fused drift's extent, per thread
  SpatialOrder order_;
};

}  // namespace granule
