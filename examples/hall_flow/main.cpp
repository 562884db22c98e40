// SPDX-License-Identifier: MIT
// hall_flow: the virtual Hall flow meter (ASTM B213 funnel) on granule.
//   hall_flow --preset NAME --out DIR [--case FILE] [--set key=value ...]
// Precedence: preset < case file < --set. Exit status: 0 success; 2 bad input or usage (one
// line naming the key or path; also: the output directory is locked by another run, or holds a
// checkpoint a fresh run would orphan, or a checkpoint bound to other inputs); 3 the powder
// clogged (outputs are still written); 1 any other failure (a write error naming the file, an
// analysis that failed after the other outputs were written); 128 + N after signal N (SIGINT,
// SIGTERM, SIGHUP, SIGPIPE: a final checkpoint is written, continue with --resume).
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "case_file.hpp"
#include "hall_run.hpp"
#include "input_files.hpp"
#include "plots.hpp"
#include "run_binding.hpp"

#ifndef HALL_FLOW_DATA_DIR
#define HALL_FLOW_DATA_DIR "data"
#endif
#ifndef HALL_FLOW_SCRIPTS_DIR
#define HALL_FLOW_SCRIPTS_DIR "scripts"
#endif

namespace {

volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_signal(int sig) { g_signal = sig; }

std::string key_table() {
  std::string s = "Keys for --set key=value and case files (JSON object of the same keys):\n";
  const hall::HallCase d = hall::preset("default", HALL_FLOW_DATA_DIR);
  for (const hall::KeyDef& k : hall::keys()) {
    char line[768], range[96] = "";
    if (const auto r = hall::key_range(k.name))
      std::snprintf(range, sizeof range, "; range %g to %g", r->lo, r->hi);
    std::snprintf(line, sizeof line, "  %-22s [%s] %s (default: %s%s)\n", k.name, k.unit, k.help,
                  hall::get_key(d, k).dump().c_str(), range);
    s += line;
  }
  s += "Presets: default (4000 particles, minutes), paper (30 k, x10 particles, dt 1e-6 s),\n"
       "  liggghts-hall-small (the LIGGGHTS 3.8 hall-small reference case, 12 000 particles).\n"
       "Exit status: 0 success, 2 bad input, 3 clogged (outputs written), 1 other failure.\n";
  return s;
}

/// The reason a null result of the summary has (its key in "reasons"), or "".
std::string reason_of(const nlohmann::json& s, const char* key) {
  if (!s.contains("reasons") || !s["reasons"].is_object() || !s["reasons"].contains(key) ||
      !s["reasons"][key].is_string())
    return "";
  return s["reasons"][key].get<std::string>();
}

/// The warnings of a summary, one line each, below the result table (codes starting with
/// `prefix` only, when given).
void print_warnings(const nlohmann::json& s, const std::string& prefix = "") {
  if (!s.contains("warnings") || !s["warnings"].is_array()) return;
  for (const nlohmann::json& w : s["warnings"]) {
    const std::string code = w.value("code", ""), msg = w.value("message", "");
    if (code.rfind(prefix, 0) != 0) continue;
    std::printf("  warning              %s\n", msg.c_str());
  }
}

void print_table(const nlohmann::json& s) {
  auto num = [&](const nlohmann::json& v, const char* fmt) {
    if (v.is_null()) return std::string("n/a");
    char b[64];
    std::snprintf(b, sizeof b, fmt, v.get<double>());
    return std::string(b);
  };
  // a value, or "n/a (why)"
  auto val = [&](const nlohmann::json& v, const char* fmt, const char* key) {
    if (!v.is_null()) return num(v, fmt);
    const std::string why = reason_of(s, key);
    return why.empty() ? std::string("n/a") : "n/a (" + why + ")";
  };
  const auto& in = s["inputs"];
  std::printf("\n== virtual Hall flow meter: %s ==\n", in["preset"].get<std::string>().c_str());
  std::printf("  particles            %llu (lost %llu), total %.4g g\n",
              s["particles"].get<unsigned long long>(),
              s["particles_lost"].get<unsigned long long>(),
              s["mass_total_kg"].get<double>() * 1e3);
  std::printf("  realised D10/D50/D90 %.3g / %.3g / %.3g um (real powder scale)\n",
              s["psd"]["realised_real_d10_m"].get<double>() * 1e6,
              s["psd"]["realised_real_d50_m"].get<double>() * 1e6,
              s["psd"]["realised_real_d90_m"].get<double>() * 1e6);
  std::printf(
      "  Young's modulus      %.3g Pa%s; dt %.3g s = %.3f Rayleigh time\n",
      in["young_pa"].get<double>(), s["time_step"]["softened"].get<bool>() ? " (softened)" : "",
      s["time_step"]["dt_s"].get<double>(), s["time_step"]["dt_over_rayleigh"].get<double>());
  std::printf("  friction             sliding %.3g, rolling %.3g (%s)\n", in["sliding"].get<double>(),
              in["rolling"].get<double>(), in["rolling_model"].get<std::string>().c_str());
  std::printf("  plug removed at      %s\n", val(s["plug_open_s"], "%.4f s", "plug_open_s").c_str());
  std::printf("  funnel empty after   %s%s\n", val(s["flow_end_s"], "%.4f s", "flow_end_s").c_str(),
              s["clogged"].get<bool>() ? " (CLOGGED)" : "");
  if (s["mass_flow_rate_g_s"].is_null())
    std::printf("  steady mass flow     %s\n",
                val(s["mass_flow_rate_g_s"], "", "mass_flow_rate_g_s").c_str());
  else
    std::printf("  steady mass flow     %.3f g/s (20-80 %% of the mass: %zu samples, r2 %.5f)\n",
                s["mass_flow_rate_g_s"].get<double>(), s["steady_flow"]["samples"].get<std::size_t>(),
                s["steady_flow"]["r2"].get<double>());
  const auto& bev = s["beverloo"];
  std::printf("  Beverloo             C = %s (k = %.2f, bulk density %s)\n",
              num(bev["C"], "%.4f").c_str(), bev["k"].get<double>(),
              num(bev["bulk_density_kg_m3"], "%.0f kg/m3").c_str());
  if (bev["C"].is_null() && !reason_of(s, "beverloo.C").empty())
    std::printf("                       C n/a: %s\n", reason_of(s, "beverloo.C").c_str());
  char hall_unit[64];
  std::snprintf(hall_unit, sizeof hall_unit, "%%.2f s/%g g", in["hall_mass_g"].get<double>());
  std::printf("  Hall value           %s (D = %.3g mm, d50 = %.3g um)\n",
              val(s["hall_s_per_50g"], hall_unit, "hall_s_per_50g").c_str(),
              in["hall_orifice_m"].get<double>() * 1e3, in["d50_m"].get<double>() * 1e6);
  if (s["aor_deg"]["mean"].is_null())
    std::printf("  angle of repose      %s\n", val(s["aor_deg"]["mean"], "", "aor_deg").c_str());
  else
    std::printf("  angle of repose      %.2f deg (min %.2f, max %.2f; %lld sectors)\n",
                s["aor_deg"]["mean"].get<double>(), s["aor_deg"]["min"].get<double>(),
                s["aor_deg"]["max"].get<double>(), in["aor_sectors"].get<long long>());
  const auto segments = s.value("wall_time_segments", 1ULL);
  std::printf(
      "  simulated            %.4f s in %llu steps; wall %.1f s, CPU %.1f s (%.3g us/particle-step "
      "CPU)%s\n",
      s["sim_time_s"].get<double>(), s["steps"].get<unsigned long long>(),
      s["wall_time_s"].get<double>(), s["cpu_time_s"].get<double>(),
      s["cpu_us_per_particle_step"].get<double>(),
      segments > 1 ? (" over " + std::to_string(segments) + " segments").c_str() : "");
  std::printf("  status               %s\n", s["status"].get<std::string>().c_str());
  if (s.contains("warnings") && s["warnings"].empty())
    std::printf("  warnings             none\n");
  print_warnings(s);
}

/// Makes the run's plots (plots.hpp) into DIR, records the outcome in the summary and rewrites
/// DIR/summary.json; prints a line for a missing Python or matplotlib and for each failed plot.
/// Never throws for a plot: a write error of summary.json does (as for the other outputs).
hall::PlotOutcome plot_run(const std::string& dir, nlohmann::json& summary,
                           const std::string& skip_reason) {
  const hall::PlotOutcome o = hall::make_plots(dir, summary, HALL_FLOW_SCRIPTS_DIR, skip_reason);
  o.record(summary);
  granule::io::write_file_atomically(dir + "/summary.json", summary.dump(2) + "\n");
  for (const std::string& m : o.messages) std::fprintf(stderr, "%s\n", m.c_str());
  return o;
}

/// The table's line of the plots made.
void print_plots(const std::string& dir, const hall::PlotOutcome& o) {
  if (o.made.empty()) return;
  std::string files;
  for (const auto& [name, file] : o.made.items())
    files += (files.empty() ? "" : ", ") + file.get<std::string>();
  std::printf("  plots                %s/{%s}\n", dir.c_str(), files.c_str());
}

/// --reanalyse DIR: the angle of repose of a finished run, with its own inputs plus --set.
int reanalyse_heap(const std::string& dir, const std::vector<std::string>& sets, bool no_plots) {
  try {
    if (!std::filesystem::exists(dir + "/summary.json"))
      throw hall::CaseError("--reanalyse", dir, "no summary.json in this directory");
    const hall::OutputLock lock(dir);
    const std::string text =
        hall::read_input_file("--reanalyse", dir + "/summary.json", hall::kMaxCloudBytes);
    if (!hall::json_depth_error(text).empty())
      throw hall::CaseError("--reanalyse", dir, "summary.json is not a hall_flow summary");
    nlohmann::json s = nlohmann::json::parse(text, nullptr, false);
    if (s.is_discarded() || !s.contains("inputs"))
      throw hall::CaseError("--reanalyse", dir, "summary.json is not a hall_flow summary");
    hall::HallCase c = hall::preset(s["inputs"].value("preset", "default"), HALL_FLOW_DATA_DIR);
    hall::apply_json(c, s["inputs"]);
    for (const std::string& kv : sets) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0)
        throw hall::CaseError("--set", kv, "expected key=value");
      hall::set_key(c, kv.substr(0, eq), hall::parse_set_value(kv.substr(eq + 1)));
    }
    hall::validate(c);
    hall::Geometry g = hall::Geometry::from(c);
    if (s.contains("geometry_derived_m"))
      g.z_plate = s["geometry_derived_m"].value("plate_z", g.z_plate);
    const auto outcome =
        hall::guarded_heap_angle(c, g, hall::read_particles_csv(dir + "/final_particles.csv"));
    const auto& aor = outcome.result;
    s["analysis_errors"] = nlohmann::json::object();
    if (!outcome.error.empty()) s["analysis_errors"]["angle_of_repose"] = outcome.error;
    auto nul = [](double v, bool ok) { return ok ? nlohmann::json(v) : nlohmann::json(nullptr); };
    s["aor_deg"] = {{"min", nul(aor.min_deg, aor.valid)},
                    {"mean", nul(aor.mean_deg, aor.valid)},
                    {"max", nul(aor.max_deg, aor.valid)}};
    s["aor_detail"]["sectors_deg"] = aor.sector_deg;
    s["aor_detail"]["sectors_r2"] = aor.sector_r2;
    s["aor_detail"]["foot_radius_m"] = aor.foot_radius;
    s["aor_detail"]["heap_height_m"] = aor.height;
    s["aor_detail"]["particles"] = aor.particles;
    // the angle's reason and warnings replace the earlier ones (those of the run stay)
    if (!s.contains("reasons") || !s["reasons"].is_object()) s["reasons"] = nlohmann::json::object();
    s["reasons"].erase("aor_deg");
    if (!aor.valid) s["reasons"]["aor_deg"] = hall::aor_reason(outcome);
    nlohmann::json warnings = nlohmann::json::array();
    if (s.contains("warnings") && s["warnings"].is_array())
      for (const nlohmann::json& w : s["warnings"])
        if (w.value("code", "").rfind("aor_", 0) != 0) warnings.push_back(w);
    hall::add_aor_warnings(warnings, c, aor);
    s["warnings"] = warnings;
    for (const char* k :
         {"aor_sectors", "aor_bin_d50", "aor_foot_d50", "aor_fit_lo", "aor_fit_hi", "aor_r2_min"})
      s["inputs"][k] = hall::get_key(c, *hall::find_key(k));
    granule::io::write_file_atomically(dir + "/summary.json", s.dump(2) + "\n");
    const hall::PlotOutcome plots = plot_run(dir, s, no_plots ? "--no-plots" : "");
    if (!outcome.error.empty()) {
      std::fprintf(stderr, "hall_flow: failed: %s (summary.json lists it under analysis_errors)\n",
                   outcome.error.c_str());
      return 1;
    }
    if (aor.valid)
      std::printf("%s: angle of repose %.2f deg (min %.2f, max %.2f), foot radius %.4g m\n",
                  dir.c_str(), aor.mean_deg, aor.min_deg, aor.max_deg, aor.foot_radius);
    else
      std::printf("%s: no angle of repose: %s\n", dir.c_str(), hall::aor_reason(outcome).c_str());
    print_warnings(s, "aor_");
    print_plots(dir, plots);
    return 0;
  } catch (const hall::CaseError& e) {
    std::fprintf(stderr, "hall_flow: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hall_flow: failed: %s\n", e.what());
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hall_flow: virtual Hall flow meter (ASTM B213) with granule"};
  std::string preset_name, out_dir, case_file;
  std::vector<std::string> sets;
  app.add_option("--preset", preset_name,
                 "default | paper | liggghts-hall-small (default: default)");
  auto* out_opt = app.add_option("--out", out_dir, "output directory (created)");
  app.add_option("--case", case_file, "JSON case file (keys below)");
  app.add_option("--set", sets, "key=value override (repeatable)")->take_all();
  int threads = 0;
  std::string reanalyse;
  app.add_option(
      "--reanalyse", reanalyse,
      "re-measure the angle of repose of a finished run DIR (its final_particles.csv and the "
      "inputs in its summary.json, plus any --set aor_* keys) and update DIR/summary.json");
  app.add_option("--threads", threads, "threads of the core (same as --set threads=N)");
  double checkpoint_every = 0.0, stop_at = 0.0;
  std::string resume_dir;
  app.add_option("--checkpoint-every", checkpoint_every,
                 "write DIR/checkpoint.bin every this much simulated time [s] (0 = never)");
  app.add_option("--stop-at", stop_at,
                 "stop after the first step reaching this simulated time [s] (from the start of "
                 "the run), leave a checkpoint and status \"stopped\"; continue with --resume");
  app.add_option("--resume", resume_dir,
                 "continue the run in DIR from DIR/checkpoint.bin (same build and thread count), "
                 "to its end or to the next --stop-at");
  bool force = false, accept_thread_change = false;
  app.add_flag("--force", force,
               "start a fresh run in --out DIR even when DIR holds a checkpoint.bin of an earlier "
               "run (the checkpoint is removed)");
  app.add_flag("--accept-thread-change", accept_thread_change,
               "with --resume: continue although --threads differs from the thread count that "
               "wrote the checkpoint (the run then does not end bit for bit where an "
               "uninterrupted run ends)");
  bool no_plots = false;
  app.add_flag("--no-plots", no_plots,
               "do not make the plots (DIR/flow.png, DIR/heap.png with scripts/plot_flow.py and "
               "plot_heap.py, run by $GRANULE_PYTHON or /usr/bin/python3) at the end of the run "
               "or of --reanalyse");
  app.footer(key_table());
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "hall_flow: error: %s (hall_flow --help)\n", e.what());
    return 2;
  }
  if (!reanalyse.empty()) return reanalyse_heap(reanalyse, sets, no_plots);
  if (!resume_dir.empty()) {
    if (out_opt->count() != 0 || !preset_name.empty() || !case_file.empty() || !sets.empty()) {
      std::fprintf(stderr, "hall_flow: error: --resume DIR takes its inputs from DIR/case.json; "
                           "only --stop-at, --checkpoint-every, --threads, --accept-thread-change "
                           "and --no-plots may be given\n");
      return 2;
    }
    out_dir = resume_dir;
    case_file = resume_dir + "/case.json";
    if (!std::filesystem::exists(resume_dir + "/checkpoint.bin")) {
      std::fprintf(stderr, "hall_flow: error: --resume = %s: no checkpoint.bin in this directory\n",
                   resume_dir.c_str());
      return 2;
    }
  }
  if (out_dir.empty()) {
    std::fprintf(stderr, "hall_flow: error: --out is required (hall_flow --help)\n");
    return 2;
  }
  hall::HallCase c;
  try {
    std::string name = preset_name.empty() ? "default" : preset_name;
    std::string text;
    if (!case_file.empty()) {
      text = hall::read_input_file("--case", case_file, hall::kMaxCaseBytes);
      if (const std::string deep = hall::json_depth_error(text); !deep.empty())
        throw hall::CaseError("--case", case_file, "invalid JSON: " + deep);
      const auto j = nlohmann::json::parse(text, nullptr, false);
      if (preset_name.empty() && j.is_object() && j.contains("preset") && j["preset"].is_string())
        name = j["preset"].get<std::string>();
    }
    c = hall::preset(name, HALL_FLOW_DATA_DIR);
    if (!text.empty()) {
      nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
      if (j.is_discarded()) hall::parse_case(text);  // throws the parse error with its position
      hall::apply_json(c, j);
    }
    for (const std::string& kv : sets) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0)
        throw hall::CaseError("--set", kv, "expected key=value");
      hall::set_key(c, kv.substr(0, eq), hall::parse_set_value(kv.substr(eq + 1)));
    }
    if (threads > 0) c.threads = threads;
    hall::validate(c);
  } catch (const hall::CaseError& e) {
    std::fprintf(stderr, "hall_flow: error: %s\n", e.what());
    return 2;
  }
  // signals stop the run at the next step with a final checkpoint (installed before anything
  // is written, so a signal at any later moment is handled)
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) std::signal(sig, on_signal);
  const std::string ckpt = out_dir + "/checkpoint.bin";
  hall::OutputLock lock;
  try {
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    if (ec || !std::filesystem::is_directory(out_dir))
      throw hall::CaseError("--out", out_dir,
                            "cannot create the directory" + (ec ? " (" + ec.message() + ")" : ""));
    lock = hall::OutputLock(out_dir);
    if (resume_dir.empty() && std::filesystem::exists(ckpt)) {
      if (!force)
        throw hall::CaseError("--out", out_dir,
                              "holds checkpoint.bin of an earlier run: --resume " + out_dir +
                                  " continues it, --force starts afresh and removes it");
      std::filesystem::remove(ckpt);
    }
    if (!resume_dir.empty()) {
      const std::string why = hall::binding_mismatch(hall::read_binding(ckpt), hall::make_binding(c),
                                                     accept_thread_change);
      if (!why.empty()) throw hall::CaseError("--resume", resume_dir, why);
    }
  } catch (const hall::CaseError& e) {
    std::fprintf(stderr, "hall_flow: error: %s\n", e.what());
    return 2;
  } catch (const granule::CheckpointError& e) {
    std::fprintf(stderr, "hall_flow: error: --resume = %s: %s\n", resume_dir.c_str(), e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    std::fprintf(stderr, "hall_flow: error: --out = %s: %s\n", out_dir.c_str(), e.what());
    return 2;
  }
  try {
    // the rolling law is a type: one instantiation per choice
    auto execute = [&](auto& run) -> int {
      run.set_stop_check([] { return g_signal != 0; });
      try {
        run.setup();  // writes nothing
      } catch (const hall::Interrupted& e) {
        std::fprintf(stderr, "hall_flow: %s by signal %d (nothing written)\n", e.what(), static_cast<int>(g_signal));
        return 128 + static_cast<int>(g_signal);
      }
      if (!resume_dir.empty()) {
        run.load_checkpoint(ckpt);  // validated; only then are outputs touched
        std::fprintf(stderr, "hall_flow: resumed %s at t = %.6g s (step %llu)\n", out_dir.c_str(),
                     run.sim().time(), static_cast<unsigned long long>(run.sim().steps()));
      } else {
        granule::io::write_file_atomically(out_dir + "/case.json", hall::to_json(c).dump(2) + "\n");
        run.start_outputs();
      }
      run.set_pause_at(stop_at);
      const double dt = run.sim().dt();
      double next_ckpt = checkpoint_every > 0
                             ? (std::floor(run.sim().time() / checkpoint_every + 1e-9) + 1) * checkpoint_every
                             : 0.0;
      std::string status;  // empty: the run went to its end
      while (run.advance()) {
        const double t = run.sim().time();
        if (g_signal != 0) {
          status = "interrupted";
          break;
        }
        if (stop_at > 0 && t >= stop_at - 0.5 * dt) {
          status = "stopped";
          break;
        }
        if (checkpoint_every > 0 && t >= next_ckpt - 0.5 * dt) {
          run.save_checkpoint(ckpt);
          next_ckpt += checkpoint_every;
        }
      }
      // this segment's wall time, once: the checkpoint and the summary count the same
      const double wall = run.wall_seconds();
      if (!status.empty()) run.save_checkpoint(ckpt, wall);
      auto summary = run.summary(run.cost(wall));
      if (!status.empty()) summary["status"] = status;
      summary["checkpoint"] = {{"file", status.empty() ? nlohmann::json(nullptr) : nlohmann::json(ckpt)},
                               {"every_s", checkpoint_every},
                               {"resumed", !resume_dir.empty()}};
      // the plots read summary.json: made after it is written, then recorded in it
      const std::string plot_skip =
          no_plots                 ? "--no-plots"
          : status == "stopped"    ? "the run is stopped (--stop-at): the plots are made when it ends"
          : status == "interrupted" ? "the run was interrupted: the plots are made when it ends"
                                    : "";
      hall::PlotOutcome plots = hall::make_plots(
          out_dir, summary, HALL_FLOW_SCRIPTS_DIR,
          plot_skip.empty() ? "being made: summary.json is rewritten when they are done" : plot_skip);
      plots.record(summary);
      run.write_outputs(summary);
      if (plot_skip.empty()) plots = plot_run(out_dir, summary, plot_skip);
      if (status == "interrupted") {
        std::fprintf(stderr, "hall_flow: interrupted by signal %d at t = %.6g s; checkpoint %s "
                             "(continue with --resume %s)\n",
                     static_cast<int>(g_signal), run.sim().time(), ckpt.c_str(), out_dir.c_str());
        return 128 + static_cast<int>(g_signal);
      }
      if (!summary["analysis_errors"].empty()) {
        for (const nlohmann::json& why : summary["analysis_errors"]) {
          const std::string text = why.is_string() ? why.get<std::string>() : why.dump();
          std::fprintf(stderr, "hall_flow: failed: %s (the other outputs are written; summary.json "
                               "lists it under analysis_errors)\n",
                       text.c_str());
        }
        return 1;
      }
      if (status == "stopped") {
        std::printf("hall_flow: stopped at t = %.6g s (step %llu); checkpoint %s; continue with "
                    "--resume %s\n",
                    run.sim().time(), static_cast<unsigned long long>(run.sim().steps()), ckpt.c_str(),
                    out_dir.c_str());
        return 0;
      }
      print_table(summary);
      std::printf("  outputs              %s/{summary.json, flow.csv, final_particles.csv%s}\n",
                  out_dir.c_str(), c.vtk_every_s > 0 ? ", particles.pvd, funnel.vtp, plug.vtp" : "");
      print_plots(out_dir, plots);
      return run.state().clogged ? 3 : 0;
    };
    if (c.rolling_model == "epsd") {
      hall::HallRunT<granule::Epsd> run(c, out_dir);
      return execute(run);
    }
    hall::HallRunT<granule::Cdt> run(c, out_dir);
    return execute(run);
  } catch (const hall::CaseError& e) {
    std::fprintf(stderr, "hall_flow: error: %s\n", e.what());
    return 2;
  } catch (const granule::InputError& e) {
    std::fprintf(stderr, "hall_flow: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hall_flow: failed: %s\n", e.what());
    return 1;
  }
}
