// SPDX-License-Identifier: MIT
#pragma once
// What a Hall run writes: the summary (summary.json, its keys built by summary_json()), the flow
// record (flow.csv) and the end state (final_particles.csv), the ParaView files (funnel.vtp,
// plug.vtp, vtk/particles_NNNNN.vtu and their collection particles.pvd), and the progress lines
// on stderr.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <granule/analysis/angle_of_repose.hpp>
#include <granule/analysis/mass_flow.hpp>
#include <granule/granule.hpp>
#include <granule/insert/size_distribution.hpp>
#include <granule/io/csv.hpp>
#include <granule/io/output_file.hpp>
#include <granule/io/vtk.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis.hpp"
#include "case_file.hpp"
#include "eta.hpp"
#include "geometry.hpp"
#include "results.hpp"
#include "run_state.hpp"

namespace hall {

/// CPU time of this process (user + system) [s]: the cost on a shared machine.
inline double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// ---- summary.json, flow.csv, final_particles.csv -------------------------------------------

/// What a run cost: over all its segments (a run stopped and resumed is several) and in this one.
struct RunCost {
  double wall_s = 0.0;          ///< wall-clock time of all segments [s]
  double wall_segment_s = 0.0;  ///< of this segment (this process) [s]
  double cpu_s = 0.0;           ///< CPU time of all segments [s]
  double cpu_segment_s = 0.0;   ///< of this process [s]
  std::uint64_t segments = 1;   ///< segments so far, this one included
};

/// The reasons of null results (summary key -> why) and the warnings, for a run's state.
inline void add_reasons(nlohmann::json& reasons, const FlowResults& r, const RunState& st,
                        double t_sim) {
  auto why = [&](const char* key, bool has_value, const std::string& reason) {
    if (!has_value) reasons[key] = reason;
  };
  why("mass_flow_rate_g_s", r.q.has_value(), r.q_reason);
  why("steady_flow.number_rate_per_s", r.number_rate.has_value(), r.q_reason);
  why("hall_s_per_50g", r.hall.has_value(), r.hall_reason);
  why("beverloo.mass_flow_rate_real_g_s", r.q_real.has_value(), r.hall_reason);
  why("beverloo.C", r.C.has_value(), r.C_reason);
  why("beverloo.bulk_density_kg_m3", r.rho_b.has_value(), r.rho_reason);
  if (!r.solid_fraction)
    reasons["beverloo.solid_fraction_settled"] =
        st.plug_open_s < 0 ? "measured at the plug removal: " + plug_reason(st, t_sim)
        : st.solid_fraction_reason.empty() ? std::string("not measured")
                                           : st.solid_fraction_reason;
  const std::string plug = plug_reason(st, t_sim);
  why("plug_open_s", st.plug_open_s >= 0, plug);
  why("phase_end_s.settle", st.plug_open_s >= 0, plug);
  std::string discharge;
  if (st.plug_open_s < 0)
    discharge = plug;
  else
    discharge = format("the run ended or was stopped during the discharge, at t = %.4g s", t_sim);
  why("phase_end_s.discharge", st.discharge_end_s >= 0, discharge);
  if (st.empty_s < 0) {
    const unsigned long long in = st.flow.empty() ? st.in_funnel_prev : st.flow.back().inside;
    std::string e;
    if (st.plug_open_s < 0)
      e = plug;
    else if (st.clogged)
      e = format("the powder clogged: %llu particles stayed in the funnel", in);
    else if (st.discharge_timeout)
      e = format("discharge_max_s ended the discharge with %llu particles in the funnel", in);
    else
      e = format("the funnel still holds %llu particles: the run ended or was stopped during the "
                 "discharge, at t = %.4g s",
                 in, t_sim);
    reasons["flow_end_s"] = e;
  }
}

/// The summary of a run at simulated time t_sim after `steps` steps: results (each null one
/// with its reason under "reasons"), warnings, the rules the results were measured with, cost,
/// and the inputs.
inline nlohmann::json summary_json(const HallCase& c, const Geometry& g, const RunState& st,
                                   const SetupFacts& f, const AnalysisOutcome& aor_outcome,
                                   double t_sim, std::uint64_t steps, const RunCost& cost) {
  using nlohmann::json;
  json j;
  const FlowResults r = flow_results(c, g, st, t_sim);
  const granule::ReposeResult& aor = aor_outcome.result;
  const auto& steady = r.steady;
  const double d50_sim = c.d50_m * c.particle_scale, D_sim = 2 * g.r_orifice;
  auto nul = [](double v, bool ok) { return ok ? json(v) : json(nullptr); };
  auto opt = [](const std::optional<double>& v, double scale = 1.0) {
    return v ? json(*v * scale) : json(nullptr);
  };
  j["particles"] = f.created;
  j["particles_lost"] = st.lost;
  json lost = json::array();
  for (const auto& l : st.lost_list)
    lost.push_back({{"id", static_cast<std::uint64_t>(l.id)},
                    {"time_s", l.time},
                    {"position_m", {l.position.x(), l.position.y(), l.position.z()}},
                    {"radius_m", l.radius}});
  j["lost_particles"] = lost;  // every particle deleted for leaving the domain
  j["mass_flow_rate_g_s"] = opt(r.q, 1e3);
  j["hall_s_per_50g"] = opt(r.hall);
  j["aor_deg"] = {{"min", nul(aor.min_deg, aor.valid)},
                  {"mean", nul(aor.mean_deg, aor.valid)},
                  {"max", nul(aor.max_deg, aor.valid)}};
  // analyses that failed (their results above are null); the others' results stand
  j["analysis_errors"] = json::object();
  if (!aor_outcome.error.empty()) j["analysis_errors"]["angle_of_repose"] = aor_outcome.error;
  // why each null result is null, and the warnings (results kept, status unchanged)
  json reasons = json::object();
  add_reasons(reasons, r, st, t_sim);
  if (!aor.valid) reasons["aor_deg"] = aor_reason(aor_outcome);
  j["reasons"] = reasons;
  json warnings = json::array();
  add_run_warnings(warnings, c, st, f, r);
  add_aor_warnings(warnings, c, aor);
  j["warnings"] = warnings;
  j["plug_open_s"] = nul(st.plug_open_s, st.plug_open_s >= 0);
  j["flow_end_s"] = nul(st.empty_s - st.plug_open_s, st.empty_s >= 0);
  j["sim_time_s"] = t_sim;
  j["wall_time_s"] = cost.wall_s;
  j["wall_time_this_segment_s"] = cost.wall_segment_s;
  j["wall_time_segments"] = cost.segments;
  j["cpu_time_s"] = cost.cpu_s;
  j["cpu_time_this_segment_s"] = cost.cpu_segment_s;
  j["steps"] = steps;
  j["threads"] = f.threads_used;
  j["status"] = st.stopped_early ? "stopped_at_stop_at_s" : st.clogged ? "clogged" : "complete";
  j["clogged"] = st.clogged;
  j["timeouts"] = {{"settle", st.settle_timeout},
                   {"discharge", st.discharge_timeout},
                   {"heap", st.heap_timeout}};
  j["mass_total_kg"] = f.mass0;
  j["mass_out_kg"] = st.counter.mass();
  j["count_out"] = st.counter.count();
  j["steady_flow"] = {{"rule",
                       "least-squares slope of cumulative mass vs time over the samples between "
                       "steady_lo and steady_hi of the total mass out"},
                      {"t_begin_s", steady.t_begin},
                      {"t_end_s", steady.t_end},
                      {"samples", steady.samples},
                      {"r2", steady.r2},
                      {"number_rate_per_s", opt(r.number_rate)}};
  j["beverloo"] = {{"law",
                    "Q = C rho_b sqrt(g) (D - k d)^2.5, C fitted from the simulated Q, applied "
                    "to the real funnel (the Hall value needs neither C nor rho_b: they cancel)"},
                   {"C", opt(r.C)},
                   {"k", c.beverloo_k},
                   {"D_sim_m", D_sim},
                   {"d_sim_m", d50_sim},
                   {"D_real_m", c.hall_orifice_m},
                   {"d_real_m", c.d50_m},
                   {"bulk_density_kg_m3", opt(r.rho_b)},
                   {"solid_fraction_settled", opt(r.solid_fraction)},
                   {"mass_flow_rate_real_g_s", opt(r.q_real, 1e3)},
                   {"d", "d50 (volume-based)"}};
  j["aor_detail"] = {
      {"method",
       "polar grid around the median (x, y); sectors x radial bins; cell height max(z + r) above "
       "the plate; foot = first bin with median height < aor_foot_d50 d50; per-sector line fit "
       "over [aor_fit_lo, aor_fit_hi] x foot radius"},
      {"sectors_deg", aor.sector_deg},
      {"sectors_r2", aor.sector_r2},
      {"foot_radius_m", aor.foot_radius},
      {"heap_height_m", aor.height},
      {"axis_xy_m", {aor.axis_x, aor.axis_y}},
      {"particles", aor.particles}};
  json psd = {
      {"model",
       std::string(c.psd_classes > 0 ? "split log-normal (volume), equal-volume classes"
                                     : "split log-normal (volume), continuous sampling") +
           (c.psd_as_number ? "; volume fractions used as number fractions (psd_as_number)"
                            : "; converted to numbers (fraction ~ volume / d^3)")},
      {"sigma_ln_below", std::log(c.d50_m / c.d10_m) / granule::insert::z90},
      {"sigma_ln_above", std::log(c.d90_m / c.d50_m) / granule::insert::z90},
      {"realised_d10_m", f.realised[0]},
      {"realised_d50_m", f.realised[1]},
      {"realised_d90_m", f.realised[2]},
      {"realised_real_d10_m", f.realised[0] / c.particle_scale},
      {"realised_real_d50_m", f.realised[1] / c.particle_scale},
      {"realised_real_d90_m", f.realised[2] / c.particle_scale},
      {"d_min_m", 2 * f.r_min},
      {"d_max_m", 2 * f.r_max},
      {"source", c.cloud_file.empty() ? "generated" : c.cloud_file}};
  json cl = json::array();
  for (const auto& s : f.classes)
    cl.push_back({{"d_m", s.diameter},
                  {"volume_fraction", s.volume_fraction},
                  {"number_fraction", s.number_fraction}});
  psd["classes"] = cl;
  j["psd"] = psd;
  j["time_step"] = {{"dt_s", f.dt},
                    {"rayleigh_time_s", f.t_rayleigh},
                    {"dt_over_rayleigh", f.dt / f.t_rayleigh},
                    {"young_pa", c.young_pa},
                    {"softened", c.young_pa < 1e11}};
  j["geometry_derived_m"] = {
      {"orifice_radius", g.r_orifice},  {"cone_height", g.h_cone},
      {"cylinder_height", g.h_cyl},     {"funnel_top_z", g.z_top},
      {"plate_z", g.z_plate},           {"count_plane_z", g.z_count},
      {"fill_region_top_m", g.fill_hi}, {"fill_region_grown_m", std::max(0.0, f.fill_grown)}};
  j["phase_end_s"] = {{"settle", nul(st.plug_open_s, st.plug_open_s >= 0)},
                      {"discharge", nul(st.discharge_end_s, st.discharge_end_s >= 0)},
                      {"end", st.end_s}};
  j["ke_per_particle_j"] = {{"at_plug_removal", st.settle_ke_per_particle},
                            {"at_end", st.final_ke_per_particle}};
  j["cost_us_per_particle_step"] =
      f.created > 0 && steps > 0
          ? cost.wall_s * 1e6 / (static_cast<double>(f.created) * static_cast<double>(steps))
          : 0.0;
  j["wall_seconds_per_simulated_second"] = t_sim > 0 ? cost.wall_s / t_sim : 0.0;
  j["cpu_seconds_per_simulated_second"] = t_sim > 0 ? cost.cpu_s / t_sim : 0.0;
  j["cpu_us_per_particle_step"] =
      f.created > 0 && steps > 0
          ? cost.cpu_s * 1e6 / (static_cast<double>(f.created) * static_cast<double>(steps))
          : 0.0;
  j["inputs"] = to_json(c);
  return j;
}

/// Writes summary.json, flow.csv (the flow record with rates between samples) and
/// final_particles.csv (positions, radii, velocities, ids) into the directory out, each
/// atomically (a temporary file renamed into place after checked writes and fsync); a write
/// error throws granule::Error naming the file.
inline void write_outputs(const std::string& out, const nlohmann::json& summary,
                          const RunState& st, const granule::ParticleStore& ps) {
  granule::io::write_file_atomically(out + "/summary.json", summary.dump(2) + "\n");
  {
    granule::io::CsvWriter w(out + "/flow.csv",
                             "time_s,mass_out_kg,count_out,mass_rate_kg_s,count_rate_per_s");
    for (std::size_t k = 0; k < st.flow.size(); ++k) {
      const auto& s = st.flow[k];
      double mr = 0, nr = 0;
      if (k > 0) {
        const auto& p = st.flow[k - 1];
        mr = (s.mass - p.mass) / (s.time - p.time);
        nr = static_cast<double>(s.count - p.count) / (s.time - p.time);
      }
      w.row({s.time, s.mass, static_cast<double>(s.count), mr, nr});
    }
    w.close();
  }
  {
    granule::io::CsvWriter w(out + "/final_particles.csv", "x,y,z,radius,vx,vy,vz,id");
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const auto xx = ps.position.get(i), v = ps.velocity.get(i);
      w.row({xx.x(), xx.y(), xx.z(), ps.radius[i], v.x(), v.y(), v.z(),
             static_cast<double>(ps.id[i])});
    }
    w.close();
  }
}

// ---- ParaView output -------------------------------------------------------------------------

/// Binary (the default) or ASCII VTK files (case key vtk_format).
inline granule::io::VtkEncoding vtk_encoding(const HallCase& c) {
  return c.vtk_format == "ascii" ? granule::io::VtkEncoding::ascii
                                 : granule::io::VtkEncoding::binary;
}

/// funnel.vtp (cone, cylinder, throat and base plate) and plug.vtp, for ParaView.
inline void write_surfaces(const std::string& out, const Geometry& g,
                           granule::io::VtkEncoding enc) {
  using granule::Vec3;
  granule::io::SurfaceMesh funnel, plug;
  const int nth = 72;
  funnel.add_revolved(Vec3::Zero(), Vec3::UnitZ(), g.r_orifice, 0.0, g.r_top, g.h_cone, nth,
                      0);
  if (g.h_cyl > 0)
    funnel.add_revolved(Vec3::Zero(), Vec3::UnitZ(), g.r_top, g.h_cone, g.r_top, g.z_top, nth,
                        1);
  if (g.throat > 0)
    funnel.add_revolved(Vec3::Zero(), Vec3::UnitZ(), g.r_orifice, g.z_exit, g.r_orifice, 0.0,
                        nth, 2);
  funnel.add_rectangle(0, 0, g.z_plate, g.plate_half, g.plate_half, 3);
  plug.add_revolved(Vec3::Zero(), Vec3::UnitZ(), 0.0, g.z_exit, g.r_plug, g.z_exit, nth, 4);
  granule::io::write_surface_vtp(out + "/funnel.vtp", funnel, enc);
  granule::io::write_surface_vtp(out + "/plug.vtp", plug, enc);
}

/// Writes the particles as snapshot `frame` (vtk/particles_NNNNN.vtu below out); returns the
/// file's name relative to out.
inline std::string write_particles_frame(const std::string& out, std::uint64_t frame,
                                         const granule::ParticleStore& ps,
                                         granule::io::VtkEncoding enc) {
  char name[64];
  std::snprintf(name, sizeof name, "vtk/particles_%05llu.vtu",
                static_cast<unsigned long long>(frame));
  granule::io::write_particles_vtu(out + "/" + name, ps, enc);
  return name;
}

/// particles.pvd: the ParaView collection of the snapshots in `frames`.
inline void write_collection(const std::string& out,
                             const std::vector<granule::io::PvdCollection::Entry>& frames) {
  granule::io::PvdCollection pvd(out + "/particles.pvd");
  pvd.restore(frames);
  pvd.write();
}

// ---- progress --------------------------------------------------------------------------------

/// Progress lines on stderr, one per progress_every_s of wall-clock time (and a final one), with
/// the time left of the current phase (eta.hpp): "ETA --" until the phase's rate is known from
/// RateWindow::kDefaultWindow progress intervals, then the estimate (discharge: particles in the
/// funnel / count rate), the bound (settle, heap: up to their time limits; they usually end
/// earlier, on the kinetic-energy criterion), or the time to a stop that comes first.
class ProgressReport {
 public:
  void start(std::chrono::steady_clock::time_point now) {
    last_ = t0_ = now;
    rate_.reset();
  }
  /// A resumed run's step count (the first line's steps/s counts from there).
  void resume_at(std::uint64_t steps) { last_steps_ = steps; }
  /// A stop (--stop-at) the run pauses at [s of simulated time]; 0: none.
  void set_pause_at(double t) { pause_at_ = t; }
  void print(bool final, const HallCase& c, const RunState& st, const SetupFacts& f,
             const Geometry& g, const granule::ParticleStore& ps, double t,
             std::uint64_t steps) {
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (!final && since < c.progress_every_s) return;
    const double steps_s = static_cast<double>(steps - last_steps_) / std::max(1e-9, since);
    last_ = now;
    last_steps_ = steps;
    if (st.phase != phase_) rate_.reset(), phase_ = st.phase;
    rate_.add(t, std::chrono::duration<double>(now - t0_).count());
    const std::uint64_t in_funnel = count_in_funnel(ps, g);
    std::string eta = "(finished)";
    if (!final) {
      PhaseLeft left;
      const double phase_t =
          static_cast<double>(steps - std::min(steps, st.phase_start_step)) * f.dt;
      switch (st.phase) {
        case Phase::settle:
          left.bound_s = c.settle_max_s - phase_t;
          break;
        case Phase::discharge: {
          left.bound_s = c.discharge_max_s - phase_t;
          left.awaits_estimate = true;
          // particles in the funnel over the count rate of the last 20 flow samples, once the
          // flow runs through all of them (not its start-up, which would predict far too long)
          const std::size_t n = st.flow.size();
          if (n > 20 && st.flow[n - 21].count > 0) {
            const auto &a = st.flow[n - 21], &b = st.flow.back();
            const double rate = static_cast<double>(b.count - a.count) / (b.time - a.time);
            if (rate > 0) left.estimate_s = static_cast<double>(in_funnel) / rate;
          }
          break;
        }
        case Phase::heap:
          left.bound_s = c.heap_max_s - phase_t;
          break;
        default:
          break;
      }
      double stop = c.stop_at_s > 0 ? c.stop_at_s : 0.0;
      if (pause_at_ > 0 && (stop == 0 || pause_at_ < stop)) stop = pause_at_;
      if (stop > 0) left.to_stop_s = stop - t;
      eta = eta_text(phase_eta(rate_.rate(), left));
    }
    std::fprintf(stderr,
                 "[%-9s] t = %.4f s  step %llu  %.0f steps/s  passed %llu/%zu  in funnel %llu  "
                 "lost %llu  %s\n",
                 phase_name(st.phase), t, static_cast<unsigned long long>(steps), steps_s,
                 static_cast<unsigned long long>(st.counter.count()), f.created,
                 static_cast<unsigned long long>(in_funnel),
                 static_cast<unsigned long long>(st.lost), eta.c_str());
  }

 private:
  std::chrono::steady_clock::time_point last_, t0_;
  std::uint64_t last_steps_ = 0;
  Phase phase_ = Phase::done;  // none yet: the first report starts the window
  RateWindow rate_;
  double pause_at_ = 0.0;
};

}  // namespace hall
