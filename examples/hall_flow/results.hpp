// SPDX-License-Identifier: MIT
#pragma once
// The results a Hall run derives from its record, each with the reason when it has no value, and
// the warnings of results outside a physical or trustworthy range:
//   flow_results()   steady mass flow Q (20-80 % rule), bulk density, Beverloo C, the real
//                    funnel's flow and the Hall value; a missing value comes with its reason
//   aor_reason()     why the angle of repose has no value
//   aor_warnings()   sector angles outside [0, 90] deg, sector fits with r^2 < aor_r2_min,
//                    sectors without a fit
//   run_warnings()   phases ended by their time limit, a steady window of few samples or poor
//                    linearity, mass lost from the domain, a time step above dt_warn_fraction
// A warning never changes a result or the status: it is listed in summary.json under "warnings"
// ({"field", "code", "message"}) and printed below the result table.
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <granule/analysis/angle_of_repose.hpp>
#include <granule/analysis/mass_flow.hpp>
#include <nlohmann/json.hpp>
#include <limits>
#include <optional>
#include <string>

#include "analysis.hpp"
#include "case_file.hpp"
#include "geometry.hpp"
#include "run_state.hpp"

namespace hall {

/// Warning thresholds of the steady flow window and the lost mass (see the README, "Warnings").
inline constexpr std::size_t kSteadyMinSamples = 10;  ///< fewer samples in the 20-80 % window
inline constexpr double kSteadyMinR2 = 0.95;           ///< cumulative mass less linear than this
inline constexpr double kLostMassWarnFraction = 0.01;  ///< more of the mass deleted than this

#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
inline std::string format(const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

/// The flow results of a run and, for each one without a value, why.
struct FlowResults {
  granule::SteadyFlow steady;
  std::optional<double> q;            ///< steady mass flow of the simulation [kg/s]
  std::optional<double> number_rate;  ///< particle count rate over the same window [1/s]
  std::optional<double> rho_b;        ///< bulk density used by Beverloo [kg/m^3]
  std::optional<double> solid_fraction;
  std::optional<double> C;       ///< Beverloo C fitted from q
  std::optional<double> q_real;  ///< the real funnel's flow, mapped through Beverloo [kg/s]
  std::optional<double> hall;    ///< Hall value [s per hall_mass_g]
  std::string q_reason, rho_reason, C_reason, hall_reason;
};

/// Why the plug-removal time, and everything measured from it, has no value yet (empty: removed).
inline std::string plug_reason(const RunState& st, double t) {
  if (st.plug_open_s >= 0) return {};
  return format("the plug has not been removed: the run ended or was stopped during the settling "
                "phase, at t = %.4g s",
                t);
}

/// Q, bulk density, C and the Hall value of a run at simulated time t.
/// The Hall value maps Q to the real funnel through Beverloo with the same C and bulk density:
/// Q_real = Q ((D_real - k d_real) / (D_sim - k d_sim))^2.5, which needs neither C nor the bulk
/// density (they cancel); C itself needs the bulk density.
inline FlowResults flow_results(const HallCase& c, const Geometry& g, const RunState& st,
                                double t) {
  FlowResults r;
  r.steady = granule::steady_rate(st.flow, c.steady_lo, c.steady_hi);
  const double total = st.flow.empty() ? 0.0 : st.flow.back().mass;
  if (st.plug_open_s < 0) {
    r.q_reason = plug_reason(st, t);
  } else if (!(total > 0)) {
    r.q_reason = format("no particle has crossed the counting disc (%.3g m below the exit, radius "
                        "%.3g m) since the plug removal at %.4g s",
                        c.count_depth_m * c.geometry_scale, g.r_count, st.plug_open_s);
  } else if (r.steady.samples < 2) {
    std::size_t in_window = 0;  // steady_rate reports 0 samples when it has fewer than 2
    for (const auto& s : st.flow)
      in_window += s.mass >= c.steady_lo * total && s.mass <= c.steady_hi * total;
    r.q_reason = format("only %zu flow sample(s) lie between steady_lo = %g and steady_hi = %g of "
                        "the %.4g g out (at least 2 needed; the record holds %zu samples of "
                        "flow_interval_s = %g s)",
                        in_window, c.steady_lo, c.steady_hi, total * 1e3, st.flow.size(),
                        c.flow_interval_s);
  } else if (!(r.steady.rate > 0) || !std::isfinite(r.steady.rate)) {
    r.q_reason = "the cumulative mass does not rise over the steady window";
  } else {
    r.q = r.steady.rate;
    const double n = number_rate(st.flow, c.steady_lo, c.steady_hi);
    if (std::isfinite(n)) r.number_rate = n;
  }
  // bulk density: the key, or the solid fraction of the settled fill x the particle density
  if (st.solid_fraction > 0) r.solid_fraction = st.solid_fraction;
  const std::string sf_reason =
      st.plug_open_s < 0 ? "measured in the settled fill at the plug removal: " + plug_reason(st, t)
      : st.solid_fraction_reason.empty() ? std::string("the solid fraction was not measured")
                                         : st.solid_fraction_reason;
  if (c.bulk_density_kg_m3 > 0)
    r.rho_b = c.bulk_density_kg_m3;
  else if (r.solid_fraction)
    r.rho_b = *r.solid_fraction * c.density_kg_m3;
  else
    r.rho_reason = sf_reason;
  // Beverloo: C from the simulated funnel, Q_real and the Hall value for the real one
  const double d_sim = c.d50_m * c.particle_scale, D_sim = 2 * g.r_orifice;
  const double k = c.beverloo_k;
  std::string geometry_reason;
  if (!(D_sim > k * d_sim))
    geometry_reason = format("the simulated orifice D = %.4g m is not larger than beverloo_k x d50 "
                             "= %.4g m, so Beverloo's (D - k d)^2.5 has no value",
                             D_sim, k * d_sim);
  const double geo_sim = std::pow(D_sim - k * d_sim, 2.5);
  const double geo_real = std::pow(c.hall_orifice_m - k * c.d50_m, 2.5);
  if (!r.q)
    r.hall_reason = "no steady mass flow: " + r.q_reason;
  else if (!geometry_reason.empty())
    r.hall_reason = geometry_reason;
  else if (!(geo_real > 0))
    r.hall_reason = "hall_orifice_m is not larger than beverloo_k x d50_m";
  else {
    r.q_real = *r.q * geo_real / geo_sim;
    r.hall = c.hall_mass_g * 1e-3 / *r.q_real;
  }
  if (!r.q)
    r.C_reason = r.hall_reason;
  else if (!geometry_reason.empty())
    r.C_reason = geometry_reason;
  else if (!r.rho_b)
    r.C_reason = "no bulk density: " + r.rho_reason;
  else
    r.C = *r.q / (*r.rho_b * std::sqrt(c.gravity_m_s2) * geo_sim);
  return r;
}

/// Why an angle-of-repose outcome has no angle (empty: it has one).
inline std::string aor_reason(const AnalysisOutcome& o) {
  if (o.result.valid) return {};
  if (!o.error.empty()) return o.error;
  return o.result.reason.empty() ? std::string("no slope could be fitted") : o.result.reason;
}

inline nlohmann::json warning(const std::string& field, const std::string& code,
                              const std::string& message) {
  return {{"field", field}, {"code", code}, {"message", message}};
}

/// Warnings of an angle of repose: sector angles outside [0, 90] deg (a surface rising outward
/// is a ring or a crater, not a heap's slope; atan keeps angles below 90, so only negative ones
/// occur), sector fits with r^2 below aor_r2_min, and sectors without a fit. Codes start with
/// "aor_" (--reanalyse replaces exactly these).
inline void add_aor_warnings(nlohmann::json& list, const HallCase& c,
                             const granule::ReposeResult& aor) {
  if (!aor.valid) return;
  std::string out, poor, none;
  for (std::size_t s = 0; s < aor.sector_deg.size(); ++s) {
    const double deg = aor.sector_deg[s];
    const double r2 =
        s < aor.sector_r2.size() ? aor.sector_r2[s] : std::numeric_limits<double>::quiet_NaN();
    if (std::isnan(deg)) {
      none += (none.empty() ? "" : ", ") + std::to_string(s);
      continue;
    }
    if (!(deg >= 0.0 && deg <= 90.0)) out += format("%s%zu (%.1f deg)", out.empty() ? "" : ", ", s, deg);
    if (std::isfinite(r2) && r2 < c.aor_r2_min)
      poor += format("%s%zu (r^2 %.2f, %.1f deg)", poor.empty() ? "" : ", ", s, r2, deg);
  }
  if (!out.empty())
    list.push_back(warning("aor_deg", "aor_sector_out_of_range",
                           "angle of repose: sector(s) " + out +
                               " outside the physical range [0, 90] deg (the surface rises "
                               "outward there: a ring or a crater, not a heap's slope); min/mean/"
                               "max include them"));
  if (!poor.empty())
    list.push_back(warning("aor_deg", "aor_sector_poor_fit",
                           "angle of repose: sector(s) " + poor + " fitted with r^2 below "
                               "aor_r2_min = " + format("%g", c.aor_r2_min) +
                               " (a profile that is not a straight slope)"));
  if (!none.empty())
    list.push_back(warning("aor_deg", "aor_sector_no_fit",
                           "angle of repose: sector(s) " + none +
                               " without a fit (fewer than 2 filled bins in the fit window); "
                               "min/mean/max are over the others"));
}

/// Warnings of the run itself (codes not starting with "aor_").
inline void add_run_warnings(nlohmann::json& list, const HallCase& c, const RunState& st,
                             const SetupFacts& f, const FlowResults& r) {
  if (st.settle_timeout)
    list.push_back(warning(
        "plug_open_s", "settle_timeout",
        format("settle_max_s = %g s ended the settling before the kinetic energy per particle "
               "fell below ke_stop_j = %g J (it was %.3g J): the plug was removed from a fill "
               "still moving",
               c.settle_max_s, c.ke_stop_j, st.settle_ke_per_particle)));
  if (st.discharge_timeout)
    list.push_back(warning("flow_end_s", "discharge_timeout",
                           format("discharge_max_s = %g s ended the discharge with particles "
                                  "still in the funnel",
                                  c.discharge_max_s)));
  if (st.heap_timeout)
    list.push_back(warning(
        "aor_deg", "heap_timeout",
        format("heap_max_s = %g s ended the heap phase before the kinetic energy per particle "
               "fell below ke_stop_j = %g J (it was %.3g J): the angle of repose is that of a "
               "heap still moving",
               c.heap_max_s, c.ke_stop_j, st.final_ke_per_particle)));
  if (r.q && r.steady.samples < kSteadyMinSamples)
    list.push_back(warning("mass_flow_rate_g_s", "steady_few_samples",
                           format("the steady mass flow is the slope of only %zu flow samples "
                                  "(fewer than %zu): more particles or a shorter flow_interval_s "
                                  "give a better-defined rate",
                                  r.steady.samples, kSteadyMinSamples)));
  if (r.q && r.steady.r2 < kSteadyMinR2)
    list.push_back(warning("mass_flow_rate_g_s", "steady_not_linear",
                           format("the cumulative mass between steady_lo and steady_hi is not a "
                                  "straight line (r^2 %.4f < %.2f): the flow was not steady",
                                  r.steady.r2, kSteadyMinR2)));
  double lost_mass = 0.0;
  for (const auto& l : st.lost_list) lost_mass += l.mass;
  if (f.mass0 > 0 && lost_mass > kLostMassWarnFraction * f.mass0)
    list.push_back(warning("particles_lost", "mass_lost",
                           format("%llu particles (%.2g %% of the mass) left the domain and were "
                                  "deleted (more than %.0f %%)",
                                  static_cast<unsigned long long>(st.lost),
                                  100 * lost_mass / f.mass0, 100 * kLostMassWarnFraction)));
  if (f.t_rayleigh > 0 && f.dt > c.dt_warn_fraction * f.t_rayleigh)
    list.push_back(warning("time_step", "dt_above_warn_fraction",
                           format("dt = %.4g s is %.2f x the Rayleigh time %.4g s of the smallest "
                                  "particle, above dt_warn_fraction = %g",
                                  f.dt, f.dt / f.t_rayleigh, f.t_rayleigh, c.dt_warn_fraction)));
}

}  // namespace hall
