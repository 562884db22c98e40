// SPDX-License-Identifier: MIT
#pragma once
// The virtual Hall flow meter run (HallRunT): geometry, particles, phases and measurements.
// All mutable run bookkeeping lives in RunState (phase, counters, flow record, snapshot list), so
// a run can be checkpointed between two calls of HallRun::advance() and resumed from a state.
//   phase settle     plug closed, gravity on; ends when the translational kinetic energy per
//                    particle is below ke_stop_j (tested every check_every_steps) or at
//                    settle_max_s
//   phase discharge  plug disabled and particle-wall histories reset (as LIGGGHTS re-creating its
//                    wall fix); ends when no particle centre is left in the funnel, or when the
//                    count in the funnel did not change over one check interval (clogged)
//   phase heap       until the kinetic energy criterion holds again, or heap_max_s
// The pieces it is built from: walls.hpp (the wall set), geometry.hpp (the funnel's dimensions),
// cloud.hpp (reading and generating the particles with granule/insert), run_state.hpp (RunState
// and its checkpoint serialisation), analysis.hpp (solid fraction, angle of repose), outputs.hpp
// (summary.json, CSV, VTK, progress lines).
#include <algorithm>
#include <chrono>
#include <functional>
#include <optional>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <granule/analysis/energy.hpp>
#include <granule/analysis/mass_flow.hpp>
#include <granule/granule.hpp>
#include <granule/io/checkpoint.hpp>
#include <unistd.h>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis.hpp"
#include "case_file.hpp"
#include "cloud.hpp"
#include "geometry.hpp"
#include "outputs.hpp"
#include "input_files.hpp"
#include "run_binding.hpp"
#include "run_state.hpp"
#include "walls.hpp"

namespace hall {

/// Passes the thread count to the core when it has a thread setting; returns the threads used.
template <class S>
int set_threads_if_supported(S& sim, int n) {
  if constexpr (requires { sim.set_threads(n); sim.threads(); }) {
    sim.set_threads(n);
    return sim.threads();
  } else if constexpr (requires { sim.set_threads(n); }) {
    sim.set_threads(n);
    return n;
  } else {
    if (n > 1)
      std::fprintf(
          stderr,
          "hall_flow: note: this build of the core is single-threaded; threads = %d ignored\n", n);
    return 1;
  }
}

/// Thrown by a set-up that a signal asked to stop (HallRunT::set_stop_check): nothing written.
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(const std::string& when) : std::runtime_error("interrupted " + when) {}
};

/// One Hall-meter run with Hertz + Mindlin + the rolling law `Rolling` (granule::Cdt or
/// granule::Epsd; key rolling_model).
template <class Rolling>
class HallRunT {
 public:
  using Model = granule::Contact<granule::Hertz, granule::Mindlin, Rolling>;
  using Sim = granule::Simulation<Model, granule::VelocityVerlet,
                                  granule::VerletList<granule::CellGrid>, Walls>;

  HallRunT(const HallCase& c, std::string out_dir)
      : case_(c),
        out_(std::move(out_dir)),
        g_(Geometry::from(c)),
        sim_(config(c),
             make_model(c), granule::VelocityVerlet{},
             granule::VerletList<granule::CellGrid>(c.skin_m, cells(c))) {}

  /// The core's settings: the time step is set in setup(); a cloud file overlapping beyond
  /// cloud_overlap_max is refused at the first step (the generated cloud never overlaps); the
  /// speed bound of the divergence guards is derived from the case (Config::max_speed = 0).
  static granule::Config config(const HallCase& c) {
    granule::Config cfg{.dt = c.dt_s > 0 ? c.dt_s : 1.0,
                        .gravity = {0, 0, -c.gravity_m_s2},
                        .rayleigh_fraction = c.dt_warn_fraction,
                        .strict_timestep = false,
                        .timestep_warning = false};
    cfg.initial_overlap = granule::OverlapCheck::error;
    cfg.initial_overlap_fraction = c.cloud_file.empty() ? 0.05 : c.cloud_overlap_max;
    return cfg;
  }

  /// The neighbour search's cells: uniform (the default) or size-aware (case key size_aware_cells).
  static granule::CellGrid cells(const HallCase& c) {
    granule::CellGrid g;
    g.size_aware = c.size_aware_cells;
    return g;
  }

  /// Builds walls and particles, checks the time step and the orifice against the particles.
  /// Writes no file (a resume must not touch the outputs before its checkpoint is loaded): a
  /// fresh run then calls start_outputs().
  void setup() {
    using namespace granule;
    const HallCase& c = case_;
    facts_.threads_used = set_threads_if_supported(sim_, static_cast<int>(c.threads));
    // particles
    std::vector<Sphere> cloud;
    if (!c.cloud_file.empty()) {
      cloud = read_cloud(c.cloud_file);
      check_memory(cloud.size(), "cloud_file", c.cloud_file);
    } else {
      check_memory(static_cast<std::size_t>(c.particles), "particles", std::to_string(c.particles));
      const auto radii = generate_radii(c, facts_.classes);
      const double fill0 =
          std::min(g_.fill_hi, g_.z_top - *std::max_element(radii.begin(), radii.end()));
      const auto t0 = std::chrono::steady_clock::now();
      auto last = t0;
      cloud = generate_cloud(radii, g_, static_cast<std::uint64_t>(c.seed), [&](std::size_t placed) {
        if (stop_requested_ && stop_requested_()) throw Interrupted("during the cloud generation");
        const auto now = std::chrono::steady_clock::now();
        if (c.progress_every_s > 0 && now - last > std::chrono::seconds(1)) {
          std::fprintf(stderr, "hall_flow: placing particles: %zu of %zu (%.0f s)\n", placed, radii.size(),
                       std::chrono::duration<double>(now - t0).count());
          last = now;
        }
      });
      facts_.fill_grown = g_.fill_hi - fill0;
    }
    double rmin = 1e300, rmax = 0;
    for (const Sphere& s : cloud) rmin = std::min(rmin, s.r), rmax = std::max(rmax, s.r);
    facts_.r_min = rmin;
    facts_.r_max = rmax;
    if (!(2 * g_.r_orifice > 2 * rmax))
      throw CaseError(
          "orifice_diameter_m", std::to_string(2 * g_.r_orifice),
          "the orifice (x geometry_scale) is not larger than the largest particle (diameter " +
              std::to_string(2 * rmax) + " m)");
    const Material mat{.young = c.young_pa, .poisson = c.poisson, .density = c.density_kg_m3};
    facts_.t_rayleigh = granule::rayleigh_time(rmin, mat);
    facts_.dt = c.dt_s > 0 ? c.dt_s : c.dt_rayleigh_fraction * facts_.t_rayleigh;
    char buf[160], why[320];
    std::snprintf(buf, sizeof buf, "%.4g", facts_.dt);
    std::snprintf(why, sizeof why,
                  "time step is %.3g x the Rayleigh time %.4g s of the smallest particle, above "
                  "dt_error_fraction = %g (unstable); lower dt_s or soften young_pa",
                  facts_.dt / facts_.t_rayleigh, facts_.t_rayleigh, c.dt_error_fraction);
    if (facts_.dt > c.dt_error_fraction * facts_.t_rayleigh) throw CaseError("dt_s", buf, why);
    if (facts_.dt > c.dt_warn_fraction * facts_.t_rayleigh)
      std::fprintf(
          stderr,
          "hall_flow: warning: dt_s = %s s is %.2f x the Rayleigh time %.4g s (above %.2f)\n", buf,
          facts_.dt / facts_.t_rayleigh, facts_.t_rayleigh, c.dt_warn_fraction);
    sim_.set_dt(facts_.dt);
    const MaterialId pm = sim_.add_material(mat);
    const MaterialId wm = sim_.add_material(mat);
    sim_.set_pair(pm, pm,
                  {.restitution = c.restitution, .sliding = c.sliding, .rolling = c.rolling});
    sim_.set_pair(pm, wm,
                  {.restitution = c.wall_restitution.value_or(c.restitution),
                   .sliding = c.wall_sliding.value_or(c.sliding),
                   .rolling = c.wall_rolling.value_or(c.rolling)});
    sim_.set_pair(wm, wm,
                  {.restitution = c.restitution, .sliding = c.sliding, .rolling = c.rolling});
    // walls: cone, cylinder on top, optional throat, plug at the exit, base plate; or the funnel
    // and plug as triangle meshes (geometry = stl), the plate staying analytic
    if (c.geometry == "stl") {
      for (const char* f : {"/funnel.stl", "/plug.stl"}) {
        if (!std::filesystem::exists(c.stl_dir + f))
          throw CaseError("stl_dir", c.stl_dir, std::string("no ") + (f + 1) + " in this folder");
        check_input_file("stl_dir", c.stl_dir + f, kMaxStlBytes);
      }
      sim_.add_wall(Mesh::from_stl(c.stl_dir + "/funnel.stl"), wm);
      plug_ = sim_.add_wall(Mesh::from_stl(c.stl_dir + "/plug.stl"), wm);
    } else {
    sim_.add_wall(ConeFrustum{.apex_side = Vec3::Zero(),
                              .axis = Vec3::UnitZ(),
                              .small_radius = g_.r_orifice,
                              .large_radius = g_.r_top,
                              .half_angle = g_.half_angle},
                  wm);
    if (g_.h_cyl > 0)
      sim_.add_wall(Cylinder{.base = {0, 0, g_.h_cone},
                             .axis = Vec3::UnitZ(),
                             .radius = g_.r_top,
                             .length = g_.h_cyl},
                    wm);
    if (g_.throat > 0)
      sim_.add_wall(Cylinder{.base = {0, 0, g_.z_exit},
                             .axis = Vec3::UnitZ(),
                             .radius = g_.r_orifice,
                             .length = g_.throat},
                    wm);
    plug_ = sim_.add_wall(
        Disk{.centre = {0, 0, g_.z_exit}, .normal = Vec3::UnitZ(), .radius = g_.r_plug}, wm);
    }
    sim_.add_wall(
        RectPlate{.centre = {0, 0, g_.z_plate}, .half_x = g_.plate_half, .half_y = g_.plate_half},
        wm);
    for (const Sphere& s : cloud)
      sim_.add_particle({.position = {s.x, s.y, s.z},
                         .velocity = Vec3::Zero(),
                         .angular_velocity = Vec3::Zero(),
                         .radius = s.r,
                         .material = pm});
    facts_.created = cloud.size();
    std::vector<double> d;
    for (const Sphere& s : cloud)
      d.push_back(2 * s.r), facts_.mass0 += 4.0 / 3.0 * pi * s.r * s.r * s.r * c.density_kg_m3;
    const double q[] = {0.1, 0.5, 0.9};
    facts_.realised = granule::insert::volume_quantiles(d, q);
    st_.counter = MassFlowCounter(g_.z_count, 0.0, 0.0, g_.r_count);
    st_.in_funnel_prev = count_in_funnel(sim_.particles(), g_);
    try {
      sim_.prepare();  // the core's checks of the initial state (overlaps) before any output
    } catch (const granule::InputError& e) {
      if (c.cloud_file.empty() || e.field() != "initial overlap") throw;
      throw CaseError("cloud_file", c.cloud_file,
                      std::string(e.what()) + "; the tolerance is cloud_overlap_max = " + std::to_string(c.cloud_overlap_max));
    }
    std::filesystem::create_directories(out_);
    if (c.vtk_every_s > 0) std::filesystem::create_directories(out_ + "/vtk");
    wall0_ = std::chrono::steady_clock::now();
    progress_.start(wall0_);
  }

  /// The first outputs of a fresh run: funnel.vtp, plug.vtp and the starting cloud as snapshot 0
  /// (when vtk_every_s > 0).
  void start_outputs() {
    if (case_.vtk_every_s > 0) {
      write_surfaces(out_, g_, vtk_encoding(case_));
      snapshot();  // the starting cloud, at t = 0
    }
  }

  /// Refuses a particle count whose memory (about kBytesPerParticle each) exceeds the machine's.
  static void check_memory(std::size_t n, const char* key, const std::string& value) {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || page <= 0) return;
    const double have = static_cast<double>(pages) * static_cast<double>(page);
    const double need = static_cast<double>(n) * kBytesPerParticle;
    if (need > have) {
      char why[200];
      std::snprintf(why, sizeof why,
                    "%zu particles need about %.3g GB of memory, more than this machine's %.3g GB",
                    n, need * 1e-9, have * 1e-9);
      throw CaseError(key, value, why);
    }
  }
  /// A generous estimate of a particle's memory in a run (fields, neighbour list, histories).
  static constexpr double kBytesPerParticle = 4096;

  /// One time step and its bookkeeping; false once the run has ended.
  bool advance() {
    if (st_.phase == Phase::done) return false;
    sim_.step();
    const std::uint64_t k = sim_.steps() - st_.phase_start_step;
    const double t = sim_.time();
    if (st_.phase != Phase::settle) st_.counter.update(sim_.particles());
    if (sim_.steps() % 100 == 0) delete_outside();
    // the record runs on through the heap phase (as the anchor's `fix print`): particles between
    // the exit and the counting plane when the funnel empties are still counted
    if (st_.phase != Phase::settle && (sim_.steps() - st_.plug_open_step) % record_steps() == 0)
      record();
    if (case_.vtk_every_s > 0 && t + 0.5 * facts_.dt >= st_.next_vtk_s) snapshot();
    if (k % static_cast<std::uint64_t>(case_.check_every_steps) == 0) check_phase(k);
    if (case_.stop_at_s > 0 && t >= case_.stop_at_s - 0.5 * facts_.dt && st_.phase != Phase::done) {
      st_.stopped_early = true;
      end_run();
    }
    if (case_.progress_every_s > 0) progress(false);
    return st_.phase != Phase::done;
  }

  void run() {
    while (advance()) {
    }
    if (case_.progress_every_s > 0) progress(true);
  }

  // ---- checkpoint / restart ---------------------------------------------------------------
  /// Writes DIR's checkpoint: the whole simulation plus this run's RunState (run_state.hpp:
  /// serialize) and what the run is bound to (run_binding.hpp: inputs, arithmetic, threads),
  /// atomically (granule::save_checkpoint). The saved state counts this segment's wall-clock
  /// time (`segment_wall_s`, default: until now) and CPU time into the earlier segments' cost,
  /// so a run resumed from it reports the cost of all its segments.
  void save_checkpoint(const std::string& path, std::optional<double> segment_wall_s = {}) {
    RunState saved = st_;
    saved.wall_before_s += segment_wall_s ? *segment_wall_s : wall_seconds();
    saved.cpu_before_s += cpu_seconds();
    saved.segments_before += 1;
    std::vector<std::byte> user = state_bytes(saved);
    append_binding(user, make_binding(case_));
    granule::save_checkpoint(path, sim_, user);
  }
  /// Restores a checkpoint written by save_checkpoint into a run set up from the same case (the
  /// caller compares the bindings first: read_binding, binding_mismatch). The restored run state
  /// is validated (validate_state) before it replaces this run's.
  void load_checkpoint(const std::string& path) {
    const std::vector<std::byte> user = granule::load_checkpoint(path, sim_);
    const auto [state, binding] = split_binding(user);
    if (!binding) throw granule::CheckpointError("checkpoint: no run binding in the user section");
    RunState s = st_;  // the counting disc (plane, centre, radius) comes from the case
    read_state(state, s);
    validate_state(s, sim_.steps(), sim_.time(), facts_.created);
    st_ = std::move(s);
    progress_.resume_at(sim_.steps());
    // the collection file lists exactly the restored frames
    if (case_.vtk_every_s > 0) write_collection(out_, st_.pvd);
  }

  // ---- results --------------------------------------------------------------------------
  const RunState& state() const { return st_; }
  RunState& state() { return st_; }
  Sim& sim() { return sim_; }
  const Geometry& geometry() const { return g_; }
  /// CPU time of this process (user + system) [s]: the cost on a shared machine.
  static double cpu_seconds() { return hall::cpu_seconds(); }
  double wall_seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  }

  /// The cost so far: this segment's wall-clock time (`segment_wall_s`) and this process's CPU
  /// time, plus those of the segments before it (stored in the checkpoint it resumed from).
  RunCost cost(double segment_wall_s) const {
    RunCost k;
    k.wall_segment_s = segment_wall_s;
    k.cpu_segment_s = cpu_seconds();
    k.wall_s = st_.wall_before_s + k.wall_segment_s;
    k.cpu_s = st_.cpu_before_s + k.cpu_segment_s;
    k.segments = st_.segments_before + 1;
    return k;
  }

  /// The summary; an analysis that fails (the angle of repose throwing) leaves its results
  /// null and its message under analysis_errors, and every other result in place.
  nlohmann::json summary(const RunCost& cost) const {
    return summary_json(case_, g_, st_, facts_, angle_of_repose(), sim_.time(), sim_.steps(),
                        cost);
  }
  /// A stop (--stop-at) at simulated time t, for the progress lines' ETA (0: none).
  void set_pause_at(double t) { progress_.set_pause_at(t); }

  AnalysisOutcome angle_of_repose() const {
    const auto& ps = sim_.particles();
    std::vector<Sphere> s;
    for (std::size_t i = 0; i < ps.size(); ++i)
      s.push_back(
          {ps.position.col(0)[i], ps.position.col(1)[i], ps.position.col(2)[i], ps.radius[i]});
    return guarded_heap_angle(case_, g_, s);
  }

  void write_outputs(const nlohmann::json& summary) const {
    hall::write_outputs(out_, summary, st_, sim_.particles());
  }
  /// A check the long parts of the set-up (the cloud generation) poll: true stops them with
  /// Interrupted (a signal's flag).
  void set_stop_check(std::function<bool()> f) { stop_requested_ = std::move(f); }

 private:
  static Model make_model(const HallCase& c) {
    Model m;
    m.normal.limit_force = c.limit_force;
    return m;
  }
  std::uint64_t record_steps() const {
    return std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::llround(case_.flow_interval_s / facts_.dt)));
  }
  double ke_per_particle() const {
    const auto& ps = sim_.particles();
    return ps.size() ? granule::translational_kinetic_energy(ps) / static_cast<double>(ps.size())
                     : 0.0;
  }

  void record() {
    const std::uint64_t in = count_in_funnel(sim_.particles(), g_);
    st_.flow.push_back({sim_.time(), st_.counter.mass(), st_.counter.count(), in});
    if (in == 0 && st_.empty_s < 0) st_.empty_s = sim_.time();
  }

  void delete_outside() {
    const auto& ps = sim_.particles();
    std::vector<granule::ParticleId> gone;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const double x = ps.position.col(0)[i], y = ps.position.col(1)[i], z = ps.position.col(2)[i];
      if (std::abs(x) > g_.dom_half || std::abs(y) > g_.dom_half || z < g_.dom_zmin ||
          z > g_.dom_zmax || !std::isfinite(x + y + z)) {
        gone.push_back(ps.id_at(i));
        st_.lost_list.push_back({ps.id_at(i), sim_.time(), sim_.steps(), ps.position.get(i),
                                 ps.velocity.get(i), ps.radius[i], ps.mass[i]});
      }
    }
    for (auto id : gone) sim_.remove_particle(id);
    st_.lost += gone.size();
  }

  void open_plug() {
    st_.settle_ke_per_particle = ke_per_particle();
    const SolidFraction sf =
        measure_solid_fraction(sim_.particles(), g_, case_.d50_m * case_.particle_scale,
                               static_cast<std::uint64_t>(case_.seed) + 7);
    st_.solid_fraction = sf.value;
    st_.solid_fraction_reason = sf.reason;
    sim_.set_wall_enabled(plug_, false);
    sim_.reset_wall_histories();  // LIGGGHTS re-creates its wall fix here
    st_.counter.arm(sim_.particles());
    st_.plug_open_s = sim_.time();
    st_.plug_open_step = sim_.steps();
    st_.phase = Phase::discharge;
    st_.phase_start_step = sim_.steps();
    st_.in_funnel_prev = count_in_funnel(sim_.particles(), g_);
    record();
  }

  void check_phase(std::uint64_t k) {
    const double phase_time = static_cast<double>(k) * facts_.dt;
    switch (st_.phase) {
      case Phase::settle:
        if (ke_per_particle() < case_.ke_stop_j) {
          open_plug();
        } else if (phase_time >= case_.settle_max_s - 0.5 * facts_.dt) {
          st_.settle_timeout = true;
          open_plug();
        }
        break;
      case Phase::discharge: {
        const std::uint64_t in = count_in_funnel(sim_.particles(), g_);
        const bool empty = in == 0, stuck = in == st_.in_funnel_prev;
        st_.in_funnel_prev = in;
        if (empty || stuck || phase_time >= case_.discharge_max_s - 0.5 * facts_.dt) {
          st_.clogged = !empty && stuck;
          st_.discharge_timeout = !empty && !stuck;
          st_.discharge_end_s = sim_.time();
          st_.phase = Phase::heap;
          st_.phase_start_step = sim_.steps();
        }
        break;
      }
      case Phase::heap:
        if (ke_per_particle() < case_.ke_stop_j) {
          end_run();
        } else if (phase_time >= case_.heap_max_s - 0.5 * facts_.dt) {
          st_.heap_timeout = true;
          end_run();
        }
        break;
      default:
        break;
    }
  }

  void end_run() {
    st_.final_ke_per_particle = ke_per_particle();
    st_.end_s = sim_.time();
    st_.phase = Phase::done;
    if (case_.vtk_every_s > 0) snapshot();
  }

  void snapshot() {
    const std::string name =
        write_particles_frame(out_, st_.vtk_frames, sim_.particles(), vtk_encoding(case_));
    st_.pvd.push_back({sim_.time(), name, 0});
    write_collection(out_, st_.pvd);
    ++st_.vtk_frames;
    st_.next_vtk_s = sim_.time() + case_.vtk_every_s;
  }
  void progress(bool final) {
    progress_.print(final, case_, st_, facts_, g_, sim_.particles(), sim_.time(), sim_.steps());
  }

  HallCase case_;
  std::string out_;
  Geometry g_;
  Sim sim_;
  RunState st_;
  granule::WallId plug_{};
  SetupFacts facts_;
  std::chrono::steady_clock::time_point wall0_;
  ProgressReport progress_;
  std::function<bool()> stop_requested_;
};

using HallRun = HallRunT<granule::Cdt>;

}  // namespace hall
