// SPDX-License-Identifier: MIT
#pragma once
// The Hall example's inputs: every key with its unit and meaning (one table drives --help, the
// README, JSON parsing, --set and the summary's echo of the inputs), the presets, and
// validation with one-line errors naming the bad key. parse_case() is the fuzzing entry point:
// for any input text it either returns a valid case or throws hall::CaseError.
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace hall {

/// A bad input. what() is one line: "<key> = <value>: <why>".
class CaseError : public std::runtime_error {
 public:
  CaseError(std::string key, const std::string& value, const std::string& why)
      : std::runtime_error(key + (value.empty() ? "" : " = " + value) + ": " + why),
        key_(std::move(key)) {}
  const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

/// Every input of a run (SI units unless the key says otherwise).
struct HallCase {
  std::string preset = "default";
  // geometry (z up; the orifice plane at z = 0; the cone's small end is the orifice)
  std::string geometry = "analytic";
  std::string rolling_model = "cdt";  ///< cdt | epsd
  std::string stl_dir;  ///< folder with funnel.stl and plug.stl (geometry = stl)
  double orifice_diameter_m = 9.0e-3;
  double cone_half_angle_deg = 30.0;
  double top_radius_m = 14.0e-3;
  double cylinder_height_m = 8.0e-3;
  double throat_length_m = 0.0;
  double plug_radius_m = 5.5e-3;
  double drop_height_m = 15.0e-3;
  double plate_half_width_m = 40.0e-3;
  double count_depth_m = 2.0e-3;
  double count_radius_m = 7.5e-3;
  double domain_half_width_m = 41.0e-3;
  double domain_margin_m = 1.5e-3;
  double geometry_scale = 1.0;
  // powder
  double d10_m = 8e-6, d50_m = 22e-6, d90_m = 45e-6;
  double particle_scale = 1.0e-3 / 22e-6;
  std::int64_t psd_classes = 5;
  double psd_q_min = 0.01, psd_q_max = 0.99;
  bool psd_as_number = false;
  std::int64_t particles = 12000;
  std::int64_t seed = 12345;
  std::string cloud_file;
  double cloud_overlap_max = 0.01;  ///< refuse a cloud_file overlapping beyond this x the smaller radius
  double fill_bottom_m = 0.0;
  double fill_top_m = 22.4e-3;
  // material and contact model (Hertz + Mindlin + CDT, LIGGGHTS 3.8 formulas)
  double young_pa = 1.0e7;
  double poisson = 0.267;
  double density_kg_m3 = 7980.0;
  double restitution = 0.3;
  double sliding = 0.5;
  double rolling = 0.5;
  std::optional<double> wall_restitution, wall_sliding, wall_rolling;
  bool limit_force = true;
  // numerics
  double dt_s = 5.0e-6;
  double dt_rayleigh_fraction = 0.15;
  double dt_warn_fraction = 0.2;
  double dt_error_fraction = 0.5;
  double skin_m = 0.2e-3;
  bool size_aware_cells = false;
  std::int64_t threads = 1;
  double gravity_m_s2 = 9.81;
  // phases and stop criteria
  double ke_stop_j = 1.0e-12;
  std::int64_t check_every_steps = 4000;
  double settle_max_s = 0.8;
  double discharge_max_s = 4.0;
  double heap_max_s = 0.3;
  double stop_at_s = 0.0;
  // measurements
  double flow_interval_s = 1.0e-3;
  double steady_lo = 0.2, steady_hi = 0.8;
  double beverloo_k = 1.5;
  double hall_orifice_m = 2.45e-3;
  double hall_mass_g = 50.0;
  double bulk_density_kg_m3 = 0.0;
  std::int64_t aor_sectors = 8;
  double aor_bin_d50 = 1.0;
  double aor_foot_d50 = 1.0;
  double aor_fit_lo = 0.2, aor_fit_hi = 0.8;
  double aor_r2_min = 0.5;  ///< a sector's slope fit with a lower r^2 is flagged in "warnings"
  // output
  double vtk_every_s = 0.02;
  std::string vtk_format = "binary";
  double progress_every_s = 2.0;
};

/// One input key: name, unit, meaning, and where it lives.
struct KeyDef {
  using Member = std::variant<double HallCase::*, std::int64_t HallCase::*, bool HallCase::*,
                              std::string HallCase::*, std::optional<double> HallCase::*>;
  const char* name;
  const char* unit;
  const char* help;
  Member member;
};

inline const std::vector<KeyDef>& keys() {
  using H = HallCase;
  static const std::vector<KeyDef> k = {
      {"geometry", "-",
       "wall model: analytic (cone, cylinder, disks) or stl (triangle-mesh funnel and plug read from "
       "stl_dir/funnel.stl and stl_dir/plug.stl, in metres; the shipped files are the hall-small "
       "anchor's, so they match the liggghts-hall-small geometry)",
       &H::geometry},
      {"stl_dir", "path", "folder of funnel.stl and plug.stl for geometry = stl", &H::stl_dir},
      {"orifice_diameter_m", "m",
       "orifice diameter D of the simulated funnel (before geometry_scale)",
       &H::orifice_diameter_m},
      {"cone_half_angle_deg", "deg", "cone half-angle from the axis (ASTM B213: 30)",
       &H::cone_half_angle_deg},
      {"top_radius_m", "m", "radius of the cone's top and of the cylinder above it",
       &H::top_radius_m},
      {"cylinder_height_m", "m", "height of the cylinder on top of the cone",
       &H::cylinder_height_m},
      {"throat_length_m", "m", "length of a cylindrical throat below the cone (0: sharp orifice)",
       &H::throat_length_m},
      {"plug_radius_m", "m", "radius of the flat plug closing the orifice", &H::plug_radius_m},
      {"drop_height_m", "m", "distance from the orifice exit down to the base plate",
       &H::drop_height_m},
      {"plate_half_width_m", "m", "half width of the square base plate", &H::plate_half_width_m},
      {"count_depth_m", "m", "counting plane depth below the orifice exit", &H::count_depth_m},
      {"count_radius_m", "m", "radius of the counting disc", &H::count_radius_m},
      {"domain_half_width_m", "m", "particles with |x| or |y| beyond this are deleted",
       &H::domain_half_width_m},
      {"domain_margin_m", "m",
       "particles more than this below the plate or above the funnel top are deleted",
       &H::domain_margin_m},
      {"geometry_scale", "-", "factor applied to every length of the geometry above",
       &H::geometry_scale},
      {"d10_m", "m", "real powder volume-based D10", &H::d10_m},
      {"d50_m", "m", "real powder volume-based D50", &H::d50_m},
      {"d90_m", "m", "real powder volume-based D90", &H::d90_m},
      {"particle_scale", "-", "factor applied to the real diameters for the simulation",
       &H::particle_scale},
      {"psd_classes", "-", "number of equal-volume size classes (0: continuous sampling)",
       &H::psd_classes},
      {"psd_q_min", "-", "continuous sampling: smallest volume quantile kept", &H::psd_q_min},
      {"psd_q_max", "-", "continuous sampling: largest volume quantile kept", &H::psd_q_max},
      {"psd_as_number", "bool",
       "use the volume distribution as a number distribution (no d^3 conversion: coarser, heavier; "
       "the paper's apparent choice)",
       &H::psd_as_number},
      {"particles", "-", "number of particles generated (ignored with cloud_file)", &H::particles},
      {"seed", "-", "random seed of the cloud generation", &H::seed},
      {"cloud_file", "path", "starting particles 'id x y z radius' [m] (empty: generate a cloud)",
       &H::cloud_file},
      {"cloud_overlap_max", "-",
       "refuse a cloud_file whose spheres overlap each other or a wall by more than this fraction "
       "of the smaller radius",
       &H::cloud_overlap_max},
      {"fill_bottom_m", "m",
       "cloud generation region: lowest centre height above the orifice (before geometry_scale)",
       &H::fill_bottom_m},
      {"fill_top_m", "m",
       "cloud generation region: highest centre height (grows into a taller cylinder if needed)",
       &H::fill_top_m},
      {"young_pa", "Pa", "Young's modulus (softened: SS316L is 208e9)", &H::young_pa},
      {"poisson", "-", "Poisson ratio", &H::poisson},
      {"density_kg_m3", "kg/m^3", "particle density", &H::density_kg_m3},
      {"restitution", "-", "coefficient of restitution, particle-particle", &H::restitution},
      {"sliding", "-", "sliding friction mu_s, particle-particle", &H::sliding},
      {"rolling", "-", "rolling friction mu_r, particle-particle", &H::rolling},
      {"rolling_model", "-",
       "rolling resistance law: cdt (constant directional torque, LIGGGHTS rolling_friction cdt) "
       "or epsd (elastic-plastic spring torque with history, LIGGGHTS epsd2: heaps come to rest)",
       &H::rolling_model},
      {"wall_restitution", "-", "restitution particle-wall (null: same as restitution)",
       &H::wall_restitution},
      {"wall_sliding", "-", "sliding friction particle-wall (null: same as sliding)",
       &H::wall_sliding},
      {"wall_rolling", "-", "rolling friction particle-wall (null: same as rolling)",
       &H::wall_rolling},
      {"limit_force", "bool", "clip the normal force at zero (LIGGGHTS limitForce on)",
       &H::limit_force},
      {"dt_s", "s", "time step (0: dt_rayleigh_fraction x Rayleigh time of the smallest particle)",
       &H::dt_s},
      {"dt_rayleigh_fraction", "-", "dt / Rayleigh time when dt_s = 0", &H::dt_rayleigh_fraction},
      {"dt_warn_fraction", "-", "warn when dt exceeds this fraction of the Rayleigh time",
       &H::dt_warn_fraction},
      {"dt_error_fraction", "-", "refuse to run when dt exceeds this fraction of the Rayleigh time",
       &H::dt_error_fraction},
      {"skin_m", "m", "neighbour-list skin", &H::skin_m},
      {"size_aware_cells", "bool",
       "size-aware neighbour cells (edge 2 r_mean + skin): faster list builds for a wide PSD; "
       "another pair order, so a round-off-different run",
       &H::size_aware_cells},
      {"threads", "-", "threads of the simulation core (used when the core supports it)",
       &H::threads},
      {"gravity_m_s2", "m/s^2", "gravitational acceleration (along -z)", &H::gravity_m_s2},
      {"ke_stop_j", "J",
       "settle and heap end when the translational kinetic energy per particle is below this",
       &H::ke_stop_j},
      {"check_every_steps", "-", "steps between stop-criterion checks (LIGGGHTS case: 4000)",
       &H::check_every_steps},
      {"settle_max_s", "s", "longest settling phase before the plug is removed anyway",
       &H::settle_max_s},
      {"discharge_max_s", "s", "longest discharge phase", &H::discharge_max_s},
      {"heap_max_s", "s", "longest heap-settling phase", &H::heap_max_s},
      {"stop_at_s", "s",
       "stop the run at this simulated time (0: run all phases), e.g. to measure cost",
       &H::stop_at_s},
      {"flow_interval_s", "s", "sampling interval of the orifice flow record", &H::flow_interval_s},
      {"steady_lo", "-", "steady window starts at this fraction of the total mass out",
       &H::steady_lo},
      {"steady_hi", "-", "steady window ends at this fraction of the total mass out",
       &H::steady_hi},
      {"beverloo_k", "-", "Beverloo k (C is fitted from the simulated flow)", &H::beverloo_k},
      {"hall_orifice_m", "m", "orifice of the real Hall funnel for the mapped Hall value",
       &H::hall_orifice_m},
      {"hall_mass_g", "g", "sample mass of the Hall value", &H::hall_mass_g},
      {"bulk_density_kg_m3", "kg/m^3", "bulk density in Beverloo (0: measured in the settled fill)",
       &H::bulk_density_kg_m3},
      {"aor_sectors", "-", "angular sectors of the angle of repose", &H::aor_sectors},
      {"aor_bin_d50", "d50", "radial bin width of the angle of repose, in simulated d50",
       &H::aor_bin_d50},
      {"aor_foot_d50", "d50", "heap foot: first bin whose median height is below this",
       &H::aor_foot_d50},
      {"aor_fit_lo", "-", "slope fit from this fraction of the foot radius", &H::aor_fit_lo},
      {"aor_fit_hi", "-", "slope fit to this fraction of the foot radius", &H::aor_fit_hi},
      {"aor_r2_min", "-",
       "a sector whose slope fit has a lower r^2 is listed in the summary's warnings (the angle "
       "is kept)",
       &H::aor_r2_min},
      {"vtk_every_s", "s", "simulated time between ParaView snapshots (0: none)", &H::vtk_every_s},
      {"vtk_format", "-", "binary or ascii", &H::vtk_format},
      {"progress_every_s", "s", "wall-clock seconds between progress lines (0: quiet)",
       &H::progress_every_s},
  };
  return k;
}

inline const KeyDef* find_key(std::string_view name) {
  for (const KeyDef& k : keys())
    if (name == k.name) return &k;
  return nullptr;
}

namespace detail {
inline std::string json_text(const nlohmann::json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}
/// Closest key by edit distance, for "did you mean".
inline std::string suggest(std::string_view name) {
  std::string best;
  std::size_t bd = 4;
  for (const KeyDef& k : keys()) {
    const std::string_view c = k.name;
    std::vector<std::size_t> row(c.size() + 1);
    for (std::size_t j = 0; j <= c.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= name.size(); ++i) {
      std::size_t prev = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= c.size(); ++j) {
        const std::size_t cur = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, prev + (name[i - 1] == c[j - 1] ? 0u : 1u)});
        prev = cur;
      }
    }
    if (row[c.size()] < bd) bd = row[c.size()], best = k.name;
  }
  return best;
}
}  // namespace detail

/// Deepest nesting of arrays and objects a case text may have (the JSON library's printing and
/// error reporting recurse once per level: deep nesting would exhaust the stack).
inline constexpr std::size_t kMaxJsonDepth = 64;

/// Empty when no array or object in `text` lies deeper than max_depth (strings and their
/// escapes skipped); else the one-line reason, with the byte offset where the limit is passed.
inline std::string json_depth_error(std::string_view text, std::size_t max_depth = kMaxJsonDepth) {
  std::size_t depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (in_string) {
      if (ch == '\\')
        ++i;
      else if (ch == '"')
        in_string = false;
    } else if (ch == '"') {
      in_string = true;
    } else if (ch == '[' || ch == '{') {
      if (++depth > max_depth)
        return "arrays and objects nested deeper than " + std::to_string(max_depth) +
               " levels (at byte " + std::to_string(i) + ")";
    } else if ((ch == ']' || ch == '}') && depth > 0) {
      --depth;
    }
  }
  return {};
}

/// Sets one key from a JSON value (type-checked; ranges are checked by validate()).
inline void set_key(HallCase& c, std::string_view name, const nlohmann::json& v) {
  const KeyDef* k = find_key(name);
  if (!k) {
    const std::string s = detail::suggest(name);
    throw CaseError(std::string(name), "",
                    "unknown key" + (s.empty() ? std::string() : " (did you mean " + s + "?)") +
                        "; hall_flow --help lists the keys");
  }
  const std::string key(name);
  std::visit(
      [&](auto m) {
        using T = std::remove_cvref_t<decltype(c.*m)>;
        if constexpr (std::is_same_v<T, double>) {
          if (!v.is_number()) throw CaseError(key, detail::json_text(v), "expected a number");
          c.*m = v.get<double>();
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          if (v.is_number_integer()) {
            c.*m = v.get<std::int64_t>();
          } else if (v.is_number_float() && std::floor(v.get<double>()) == v.get<double>() &&
                     std::abs(v.get<double>()) < 9e15) {
            c.*m = static_cast<std::int64_t>(v.get<double>());
          } else {
            throw CaseError(key, detail::json_text(v), "expected an integer");
          }
        } else if constexpr (std::is_same_v<T, bool>) {
          if (!v.is_boolean()) throw CaseError(key, detail::json_text(v), "expected true or false");
          c.*m = v.get<bool>();
        } else if constexpr (std::is_same_v<T, std::string>) {
          if (!v.is_string()) throw CaseError(key, detail::json_text(v), "expected a string");
          c.*m = v.get<std::string>();
        } else {
          if (v.is_null())
            c.*m = std::nullopt;
          else if (v.is_number())
            c.*m = v.get<double>();
          else
            throw CaseError(key, detail::json_text(v), "expected a number or null");
        }
      },
      k->member);
}

/// The value of a key as JSON (for the summary and --help).
inline nlohmann::json get_key(const HallCase& c, const KeyDef& k) {
  return std::visit(
      [&](auto m) -> nlohmann::json {
        const auto& v = c.*m;
        using T = std::remove_cvref_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::optional<double>>)
          return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
        else
          return nlohmann::json(v);
      },
      k.member);
}

inline nlohmann::json to_json(const HallCase& c) {
  nlohmann::json j = nlohmann::json::object();
  j["preset"] = c.preset;
  for (const KeyDef& k : keys()) j[k.name] = get_key(c, k);
  return j;
}

inline std::vector<std::string> preset_names() {
  return {"default", "paper", "liggghts-hall-small"};
}

/// The named preset. `data_dir` is where data/cloud12k.txt lives.
inline HallCase preset(std::string_view name, const std::string& data_dir = "") {
  HallCase c;  // the struct defaults are the hall-small anchor's geometry, material and phases
  c.preset = std::string(name);
  c.stl_dir = (data_dir.empty() ? std::string("data") : data_dir) + "/geom";
  if (name == "liggghts-hall-small") {
    // the LIGGGHTS 3.8 hall-small reference case: the very same 12 000 starting spheres, 9 mm orifice, 5 classes.
    c.cloud_file = (data_dir.empty() ? std::string("data") : data_dir) + "/cloud12k.txt";
    c.particles = 12000;
    c.hall_orifice_m = 2.5e-3;  // the anchor maps to D = 2.5 mm
    c.vtk_every_s = 0.05;
  } else if (name == "default") {
    // A few thousand particles of the same powder (5 classes, d50 1 mm), generated without
    // overlap in a smaller funnel with the same 9 mm orifice (D/d50 = 9) and 30 deg cone.
    c.particles = 4000;
    c.top_radius_m = 10.0e-3;
    c.cylinder_height_m = 8.0e-3;
    c.fill_bottom_m = 1.0e-3;
    c.fill_top_m = 22.0e-3;
    c.drop_height_m = 12.0e-3;
    c.plate_half_width_m = 30.0e-3;
    c.domain_half_width_m = 31.0e-3;
    c.seed = 2024;
    c.vtk_every_s = 0.05;
  } else if (name == "paper") {
    // The reference paper's case: 30 k particles at x10 diameter (d50 220 um, 5 classes), a
    // 2.45 mm orifice (D/d50 = 11.1) in the 60 deg ASTM B213 cone, dt 1e-6 s with E = 1e7 Pa.
    c.particles = 30000;
    c.particle_scale = 10.0;
    c.orifice_diameter_m = 2.45e-3;
    c.top_radius_m = 6.0e-3;
    c.cylinder_height_m = 6.0e-3;
    c.throat_length_m = 0.0;
    c.plug_radius_m = 1.8e-3;
    c.drop_height_m = 4.0e-3;
    c.plate_half_width_m = 12.0e-3;
    c.count_depth_m = 0.5e-3;
    c.count_radius_m = 2.0e-3;
    c.domain_half_width_m = 12.5e-3;
    c.domain_margin_m = 0.5e-3;
    c.fill_bottom_m = 0.3e-3;
    c.fill_top_m = 12.0e-3;
    c.dt_s = 1.0e-6;
    c.skin_m = 0.05e-3;
    c.check_every_steps = 20000;
    c.vtk_every_s = 0.05;
  } else {
    std::string list;
    for (const auto& p : preset_names()) list += (list.empty() ? "" : ", ") + p;
    throw CaseError("preset", std::string(name), "unknown preset (known: " + list + ")");
  }
  return c;
}

/// Applies the keys of a JSON object onto `c` (type checks only).
inline void apply_json(HallCase& c, const nlohmann::json& j) {
  if (!j.is_object())
    throw CaseError("case", detail::json_text(j), "a case file must be a JSON object");
  for (const auto& [k, v] : j.items()) {
    if (k == "preset") continue;  // handled by the caller (a case file may name its preset)
    set_key(c, k, v);
  }
}

/// Parses a `--set key=value` value: JSON if it parses (numbers, true, null, "quoted"), else a
/// plain string.
inline nlohmann::json parse_set_value(std::string_view text) {
  if (!json_depth_error(text).empty()) return nlohmann::json(std::string(text));  // never parsed
  nlohmann::json v = nlohmann::json::parse(text, nullptr, false);
  if (v.is_discarded()) return nlohmann::json(std::string(text));
  return v;
}

/// The documented range of a numeric key: lo <= value <= hi (for an optional key, when set).
/// Every numeric key has one (tests/test_case_file.cpp checks it): physical bounds wide enough
/// for any powder and funnel of the lab, narrow enough that no value makes the run allocate more
/// than a machine has (the limits derived from several keys are in validate()).
struct KeyRange {
  double lo, hi;
};
inline std::optional<KeyRange> key_range(std::string_view name) {
  struct Row {
    const char* name;
    KeyRange r;
  };
  static const Row rows[] = {
      {"orifice_diameter_m", {1e-5, 1.0}},  {"cone_half_angle_deg", {0.1, 89.9}},
      {"top_radius_m", {1e-5, 1.0}},        {"cylinder_height_m", {0.0, 1.0}},
      {"throat_length_m", {0.0, 1.0}},      {"plug_radius_m", {1e-5, 1.0}},
      {"drop_height_m", {1e-5, 1.0}},       {"plate_half_width_m", {1e-5, 1.0}},
      {"count_depth_m", {1e-7, 1.0}},       {"count_radius_m", {1e-7, 1.0}},
      {"domain_half_width_m", {1e-5, 1.0}}, {"domain_margin_m", {0.0, 1.0}},
      {"geometry_scale", {1e-3, 1e3}},      {"d10_m", {1e-8, 0.1}},
      {"d50_m", {1e-8, 0.1}},               {"d90_m", {1e-8, 0.1}},
      {"particle_scale", {1e-3, 1e6}},      {"psd_classes", {0, 1000}},
      {"psd_q_min", {0.0, 1.0}},            {"psd_q_max", {0.0, 1.0}},
      {"particles", {1, 1e7}},              {"seed", {-9.2e18, 9.2e18}},
      {"fill_bottom_m", {0.0, 1.0}},        {"fill_top_m", {1e-6, 1.0}},
      {"young_pa", {1e3, 1e13}},            {"poisson", {-0.999, 0.499}},
      {"density_kg_m3", {1.0, 1e5}},        {"restitution", {1e-6, 1.0}},
      {"sliding", {0.0, 10.0}},             {"rolling", {0.0, 10.0}},
      {"wall_restitution", {1e-6, 1.0}},    {"wall_sliding", {0.0, 10.0}},
      {"wall_rolling", {0.0, 10.0}},        {"dt_s", {0.0, 1e-2}},
      {"dt_rayleigh_fraction", {0.0, 1.0}}, {"dt_warn_fraction", {1e-6, 10.0}},
      {"dt_error_fraction", {1e-6, 10.0}},  {"skin_m", {1e-9, 0.1}},
      {"threads", {1, 1024}},               {"gravity_m_s2", {1e-3, 1e4}},
      {"ke_stop_j", {1e-40, 1.0}},          {"check_every_steps", {1, 1e9}},
      {"settle_max_s", {0.0, 100.0}},       {"discharge_max_s", {0.0, 100.0}},
      {"heap_max_s", {0.0, 100.0}},         {"stop_at_s", {0.0, 1000.0}},
      {"flow_interval_s", {1e-7, 1.0}},     {"steady_lo", {0.0, 1.0}},
      {"steady_hi", {0.0, 1.0}},            {"beverloo_k", {0.0, 10.0}},
      {"hall_orifice_m", {1e-5, 1.0}},      {"hall_mass_g", {1e-3, 1e4}},
      {"bulk_density_kg_m3", {0.0, 1e5}},   {"aor_sectors", {1, 360}},
      {"aor_bin_d50", {0.05, 100.0}},       {"aor_foot_d50", {0.0, 100.0}},
      {"aor_fit_lo", {0.0, 1.0}},           {"aor_fit_hi", {0.0, 1.0}},
      {"aor_r2_min", {0.0, 1.0}},
      {"vtk_every_s", {0.0, 1000.0}},       {"progress_every_s", {0.0, 1e6}},
      {"cloud_overlap_max", {0.0, 1.0}},
  };
  for (const Row& r : rows)
    if (name == r.name) return r.r;
  return std::nullopt;
}

/// Upper bounds on what several keys together make the run allocate (validate() refuses more).
inline constexpr double kMaxAorCells = 1e7;      ///< angle-of-repose grid: sectors x radial bins
inline constexpr double kMaxFlowSamples = 1e7;   ///< flow record entries
inline constexpr double kMaxVtkFrames = 1e5;     ///< ParaView snapshots of one run

/// Range and consistency checks; throws CaseError naming the first bad key.
inline void validate(const HallCase& c) {
  auto num = [](double v) {
    char b[64];
    std::snprintf(b, sizeof b, "%.6g", v);
    return std::string(b);
  };
  auto positive = [&](const char* k, double v) {
    if (!(std::isfinite(v) && v > 0)) throw CaseError(k, num(v), "must be a finite number > 0");
  };
  auto non_negative = [&](const char* k, double v) {
    if (!(std::isfinite(v) && v >= 0)) throw CaseError(k, num(v), "must be a finite number >= 0");
  };
  auto fraction = [&](const char* k, double v) {
    if (!(std::isfinite(v) && v >= 0 && v <= 1)) throw CaseError(k, num(v), "must lie in [0, 1]");
  };
  if (c.rolling_model != "cdt" && c.rolling_model != "epsd")
    throw CaseError("rolling_model", c.rolling_model, "must be cdt or epsd");
  if (c.geometry != "analytic" && c.geometry != "stl") throw CaseError("geometry", c.geometry, "must be analytic or stl");
  for (auto [k, v] : {std::pair{"orifice_diameter_m", c.orifice_diameter_m},
                      {"top_radius_m", c.top_radius_m},
                      {"plug_radius_m", c.plug_radius_m},
                      {"drop_height_m", c.drop_height_m},
                      {"plate_half_width_m", c.plate_half_width_m},
                      {"count_depth_m", c.count_depth_m},
                      {"count_radius_m", c.count_radius_m},
                      {"domain_half_width_m", c.domain_half_width_m},
                      {"geometry_scale", c.geometry_scale},
                      {"d10_m", c.d10_m},
                      {"d50_m", c.d50_m},
                      {"d90_m", c.d90_m},
                      {"particle_scale", c.particle_scale},
                      {"young_pa", c.young_pa},
                      {"density_kg_m3", c.density_kg_m3},
                      {"skin_m", c.skin_m},
                      {"flow_interval_s", c.flow_interval_s},
                      {"hall_orifice_m", c.hall_orifice_m},
                      {"hall_mass_g", c.hall_mass_g},
                      {"ke_stop_j", c.ke_stop_j},
                      {"dt_warn_fraction", c.dt_warn_fraction},
                      {"dt_error_fraction", c.dt_error_fraction},
                      {"aor_bin_d50", c.aor_bin_d50},
                      {"gravity_m_s2", c.gravity_m_s2}})
    positive(k, v);
  for (auto [k, v] : {std::pair{"cylinder_height_m", c.cylinder_height_m},
                      {"throat_length_m", c.throat_length_m},
                      {"domain_margin_m", c.domain_margin_m},
                      {"fill_bottom_m", c.fill_bottom_m},
                      {"dt_s", c.dt_s},
                      {"settle_max_s", c.settle_max_s},
                      {"discharge_max_s", c.discharge_max_s},
                      {"heap_max_s", c.heap_max_s},
                      {"stop_at_s", c.stop_at_s},
                      {"sliding", c.sliding},
                      {"rolling", c.rolling},
                      {"beverloo_k", c.beverloo_k},
                      {"bulk_density_kg_m3", c.bulk_density_kg_m3},
                      {"aor_foot_d50", c.aor_foot_d50},
                      {"vtk_every_s", c.vtk_every_s},
                      {"progress_every_s", c.progress_every_s}})
    non_negative(k, v);
  for (auto [k, v] : {std::pair{"steady_lo", c.steady_lo},
                      {"steady_hi", c.steady_hi},
                      {"aor_fit_lo", c.aor_fit_lo},
                      {"aor_fit_hi", c.aor_fit_hi},
                      {"aor_r2_min", c.aor_r2_min},
                      {"psd_q_min", c.psd_q_min},
                      {"psd_q_max", c.psd_q_max}})
    fraction(k, v);
  if (c.wall_sliding && !(std::isfinite(*c.wall_sliding) && *c.wall_sliding >= 0))
    throw CaseError("wall_sliding", num(*c.wall_sliding), "must be a finite number >= 0");
  if (c.wall_rolling && !(std::isfinite(*c.wall_rolling) && *c.wall_rolling >= 0))
    throw CaseError("wall_rolling", num(*c.wall_rolling), "must be a finite number >= 0");
  if (!(c.restitution > 0 && c.restitution <= 1))
    throw CaseError("restitution", num(c.restitution), "must lie in (0, 1]");
  if (c.wall_restitution && !(*c.wall_restitution > 0 && *c.wall_restitution <= 1))
    throw CaseError("wall_restitution", num(*c.wall_restitution), "must lie in (0, 1]");
  if (!(c.poisson > -1 && c.poisson < 0.5))
    throw CaseError("poisson", num(c.poisson), "must lie in (-1, 0.5)");
  if (!(c.cone_half_angle_deg > 0 && c.cone_half_angle_deg < 90))
    throw CaseError("cone_half_angle_deg", num(c.cone_half_angle_deg), "must lie in (0, 90)");
  if (!(c.d10_m < c.d50_m))
    throw CaseError("d10_m", num(c.d10_m), "D10 must be smaller than D50 (" + num(c.d50_m) + ")");
  if (!(c.d50_m < c.d90_m))
    throw CaseError("d90_m", num(c.d90_m), "D90 must be larger than D50 (" + num(c.d50_m) + ")");
  if (c.psd_classes < 0 || c.psd_classes > 1000)
    throw CaseError("psd_classes", std::to_string(c.psd_classes), "must lie in [0, 1000]");
  if (c.psd_classes == 0 && !(c.psd_q_min > 0 && c.psd_q_min < c.psd_q_max && c.psd_q_max < 1))
    throw CaseError("psd_q_min", num(c.psd_q_min),
                    "continuous sampling needs 0 < psd_q_min < psd_q_max < 1");
  if (c.particles < 1 || c.particles > 10'000'000)
    throw CaseError("particles", std::to_string(c.particles), "must lie in [1, 1e7]");
  if (c.threads < 1 || c.threads > 1024)
    throw CaseError("threads", std::to_string(c.threads), "must lie in [1, 1024]");
  if (c.check_every_steps < 1)
    throw CaseError("check_every_steps", std::to_string(c.check_every_steps), "must be >= 1");
  if (c.aor_sectors < 1 || c.aor_sectors > 360)
    throw CaseError("aor_sectors", std::to_string(c.aor_sectors), "must lie in [1, 360]");
  if (!(c.top_radius_m > c.orifice_diameter_m / 2))
    throw CaseError("top_radius_m", num(c.top_radius_m), "must exceed the orifice radius");
  if (!(c.plug_radius_m >= c.orifice_diameter_m / 2))
    throw CaseError("plug_radius_m", num(c.plug_radius_m),
                    "the plug must cover the orifice (radius >= D/2)");
  if (!(c.fill_top_m > c.fill_bottom_m))
    throw CaseError("fill_top_m", num(c.fill_top_m), "must exceed fill_bottom_m");
  if (!(c.steady_lo < c.steady_hi))
    throw CaseError("steady_lo", num(c.steady_lo), "must be smaller than steady_hi");
  if (!(c.aor_fit_lo < c.aor_fit_hi))
    throw CaseError("aor_fit_lo", num(c.aor_fit_lo), "must be smaller than aor_fit_hi");
  if (!(c.dt_warn_fraction <= c.dt_error_fraction))
    throw CaseError("dt_warn_fraction", num(c.dt_warn_fraction),
                    "must not exceed dt_error_fraction");
  if (c.dt_s == 0 && !(c.dt_rayleigh_fraction > 0 && c.dt_rayleigh_fraction <= c.dt_error_fraction))
    throw CaseError("dt_rayleigh_fraction", num(c.dt_rayleigh_fraction),
                    "must lie in (0, dt_error_fraction]");
  if (c.vtk_format != "binary" && c.vtk_format != "ascii")
    throw CaseError("vtk_format", c.vtk_format, "must be binary or ascii");
  const double d90_sim = c.d90_m * c.particle_scale;
  if (!(c.hall_orifice_m > c.beverloo_k * c.d50_m))
    throw CaseError("hall_orifice_m", num(c.hall_orifice_m), "must exceed beverloo_k x d50_m");
  // The largest particle must pass the orifice (checked again against the realised sizes).
  if (!(c.orifice_diameter_m * c.geometry_scale > d90_sim))
    throw CaseError(
        "orifice_diameter_m", num(c.orifice_diameter_m),
        "orifice (x geometry_scale) is smaller than the simulated D90 " + num(d90_sim) + " m");
  // every numeric key within its documented range (key_range)
  for (const KeyDef& k : keys()) {
    const std::optional<KeyRange> r = key_range(k.name);
    if (!r) continue;
    std::optional<double> v;
    std::visit(
        [&](auto m) {
          using T = std::remove_cvref_t<decltype(c.*m)>;
          if constexpr (std::is_same_v<T, double>)
            v = c.*m;
          else if constexpr (std::is_same_v<T, std::int64_t>)
            v = static_cast<double>(c.*m);
          else if constexpr (std::is_same_v<T, std::optional<double>>)
            v = c.*m;
        },
        k.member);
    if (v && !(std::isfinite(*v) && *v >= r->lo && *v <= r->hi))
      throw CaseError(k.name, num(*v), "must lie in [" + num(r->lo) + ", " + num(r->hi) + "]");
  }
  // what several keys together make the run allocate
  const double d50_sim = c.d50_m * c.particle_scale;
  // particles stay within |x|, |y| <= the domain half width (others are deleted): no heap
  // particle lies farther than the square's diagonal from the heap's axis
  const double heap_reach = 2 * std::sqrt(2.0) * c.domain_half_width_m * c.geometry_scale;
  const double aor_cells =
      static_cast<double>(c.aor_sectors) * (heap_reach / (c.aor_bin_d50 * d50_sim) + 1);
  if (!(aor_cells <= kMaxAorCells))
    throw CaseError("aor_bin_d50", num(c.aor_bin_d50),
                    "the angle-of-repose grid would have " + num(aor_cells) +
                        " cells (aor_sectors x heap reach / bin), more than " + num(kMaxAorCells) +
                        "; use wider bins or fewer sectors");
  const double samples = (c.discharge_max_s + c.heap_max_s) / c.flow_interval_s;
  if (!(samples <= kMaxFlowSamples))
    throw CaseError("flow_interval_s", num(c.flow_interval_s),
                    "the flow record would hold up to " + num(samples) + " samples, more than " +
                        num(kMaxFlowSamples) + "; use a longer interval");
  const double frames =
      c.vtk_every_s > 0
          ? (c.settle_max_s + c.discharge_max_s + c.heap_max_s) / c.vtk_every_s + 2
          : 0.0;
  if (!(frames <= kMaxVtkFrames))
    throw CaseError("vtk_every_s", num(c.vtk_every_s),
                    "up to " + num(frames) + " ParaView snapshots, more than " +
                        num(kMaxVtkFrames) + "; use a longer interval (or 0: none)");
}

/// Parses and validates a JSON case text on top of `base` (default: the struct defaults, or the
/// preset the text names). Throws CaseError with a one-line message on any bad input.
inline HallCase parse_case(std::string_view json_text,
                           std::optional<HallCase> base = std::nullopt) {
  if (const std::string deep = json_depth_error(json_text); !deep.empty())
    throw CaseError("case", "", "invalid JSON: " + deep);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    std::string w = e.what();
    if (const auto p = w.find("] "); p != std::string::npos) w = w.substr(p + 2);
    throw CaseError("case", "", "invalid JSON: " + w);
  }
  HallCase c;
  if (base) c = *base;
  if (j.is_object() && j.contains("preset")) {
    if (!j["preset"].is_string())
      throw CaseError("preset", detail::json_text(j["preset"]), "expected a string");
    if (!base) c = preset(j["preset"].get<std::string>());
  }
  apply_json(c, j);
  validate(c);
  return c;
}

}  // namespace hall
