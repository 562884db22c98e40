// SPDX-License-Identifier: MIT
// The results of a Hall run and their explanations (results.hpp, outputs.hpp: summary_json):
// the Hall value needs no bulk density (it cancels in the Beverloo mapping); every null result
// of a summary has its reason, in runs stopped while settling, a shallow fill, a clog, and none
// in a complete run; the angle of repose of a synthetic heap with a sector rising outward is
// flagged, a clean cone is not; a flat layer gets its reason; the solid fraction of a simple
// cubic lattice is pi/6 and a shallow fill's is refused with its reason.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "../outputs.hpp"
#include "../results.hpp"

using namespace hall;

namespace {

/// A flow record of a discharge at a constant q [kg/s] from the plug removal at t0 for `secs`,
/// sampled every 1 ms, then flat (the funnel empty).
RunState discharged(double q, double t0, double secs, std::size_t particles = 4000) {
  RunState st;
  st.plug_open_s = t0;
  st.plug_open_step = 32000;
  st.phase = Phase::done;
  st.discharge_end_s = t0 + secs + 0.02;
  st.empty_s = t0 + secs;
  st.end_s = t0 + secs + 0.1;
  for (int k = 0; k <= static_cast<int>(std::lround((secs + 0.05) / 1e-3)); ++k) {
    const double t = t0 + 1e-3 * k, m = q * std::min(1e-3 * k, secs);
    const auto n = static_cast<std::uint64_t>(std::llround(m / 8e-7));
    st.flow.push_back({t, m, n, particles - std::min<std::uint64_t>(n, particles)});
  }
  return st;
}

SetupFacts facts(std::size_t n) {
  SetupFacts f;
  f.dt = 5e-6;
  f.t_rayleigh = 2.8e-5;
  f.mass0 = 3.2e-3;
  f.created = n;
  f.realised = {0.36e-3, 1e-3, 2.05e-3};
  f.r_min = 0.18e-3;
  f.r_max = 1e-3;
  return f;
}

/// Every null value of a summary (outside the echo of the inputs and the per-sector lists, whose
/// gaps the warnings name) must have its reason under "reasons", keyed by its dotted path (the
/// angle of repose's min/mean/max share "aor_deg").
void check_every_null_explained(const nlohmann::json& s) {
  std::vector<std::string> unexplained;
  auto walk = [&](auto&& self, const nlohmann::json& v, const std::string& path) -> void {
    if (path == "inputs" || path == "aor_detail.sectors_deg" || path == "aor_detail.sectors_r2" ||
        path == "reasons" || path == "warnings")
      return;
    if (v.is_object()) {
      for (const auto& [k, x] : v.items()) self(self, x, path.empty() ? k : path + "." + k);
    } else if (v.is_null()) {
      const std::string key = path.rfind("aor_deg.", 0) == 0 ? "aor_deg" : path;
      if (!s["reasons"].contains(key) || s["reasons"][key].get<std::string>().empty())
        unexplained.push_back(path);
    }
  };
  walk(walk, s, "");
  CAPTURE(s["reasons"].dump(1));
  for (const std::string& p : unexplained) FAIL_CHECK("null without a reason: " << p);
  // and no reason for a value that is there
  for (const auto& [k, why] : s["reasons"].items()) {
    CAPTURE(k);
    nlohmann::json v = s;
    std::size_t at = 0;
    while (at != std::string::npos) {
      const std::size_t dot = k.find('.', at);
      v = v.at(k.substr(at, dot == std::string::npos ? std::string::npos : dot - at));
      at = dot == std::string::npos ? dot : dot + 1;
    }
    CHECK((v.is_null() || (k == "aor_deg" && v["mean"].is_null())));
  }
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

struct Heap {
  std::vector<Sphere> s;
};
/// Spheres of radius 0.5 mm filling a 3 mm layer under the surface z_plate + H - rho tan(deg)
/// (in sector 0, phi in [0, 45) deg: z_plate + h0 + rho tan(rise_deg), rising outward), out to
/// the cone's foot.
Heap make_heap(double z_plate, double height, double deg, double rise_deg, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Heap h;
  const double r = 0.5e-3, rfoot = height / std::tan(deg * granule::pi / 180.0);
  for (int k = 0; k < 120000; ++k) {
    const double rho = rfoot * std::sqrt(u(rng)), phi = 2 * granule::pi * u(rng);
    const bool rising = rise_deg > 0 && phi < granule::pi / 4;
    const double surface = rising ? 2e-3 + rho * std::tan(rise_deg * granule::pi / 180.0)
                                  : height - rho * std::tan(deg * granule::pi / 180.0);
    const double top = surface - 3e-3 * u(rng);
    if (top - 2 * r < 0) continue;
    h.s.push_back({rho * std::cos(phi), rho * std::sin(phi), z_plate + top - r, r});
  }
  return h;
}

/// A store of spheres of radius r at x (not inlined: GCC's -Wstringop-overflow misreads the
/// inlined growth of the store, as in tests/unit/test_hall_mass_flow.cpp).
[[gnu::noinline]] granule::ParticleStore make_store(const std::vector<granule::Vec3>& x, double r) {
  granule::ParticleStore ps;
  for (std::size_t i = 0; i < x.size(); ++i)
    ps.push_back(granule::ParticleId{i}, x[i], granule::Vec3::Zero(), granule::Vec3::Zero(), r,
                 4e-6, 0);
  return ps;
}

}  // namespace

TEST_CASE("the Hall value needs no bulk density; C does") {
  const HallCase c = preset("default");
  const Geometry g = Geometry::from(c);
  RunState st = discharged(38e-3, 0.16, 0.08);
  st.solid_fraction = 0.0;
  st.solid_fraction_reason = "the settled fill is too shallow: ...";
  const FlowResults a = flow_results(c, g, st, st.end_s);
  REQUIRE(a.q.has_value());
  CHECK(*a.q == doctest::Approx(38e-3).epsilon(1e-9));
  REQUIRE(a.hall.has_value());
  CHECK(!a.rho_b.has_value());
  CHECK(!a.C.has_value());
  CHECK(has(a.C_reason, "no bulk density"));
  CHECK(has(a.C_reason, "too shallow"));
  CHECK(has(a.rho_reason, "too shallow"));
  // the same run with a measured fill: the same Hall value, and C by the Beverloo law
  st.solid_fraction = 0.614;
  const FlowResults b = flow_results(c, g, st, st.end_s);
  REQUIRE(b.C.has_value());
  REQUIRE(b.hall.has_value());
  CHECK(*b.hall == doctest::Approx(*a.hall).epsilon(1e-12));
  const double rho = 0.614 * c.density_kg_m3, sg = std::sqrt(c.gravity_m_s2);
  const double geo_sim = std::pow(2 * g.r_orifice - c.beverloo_k * c.d50_m * c.particle_scale, 2.5);
  const double geo_real = std::pow(c.hall_orifice_m - c.beverloo_k * c.d50_m, 2.5);
  CHECK(*b.C == doctest::Approx(38e-3 / (rho * sg * geo_sim)).epsilon(1e-12));
  // the former route: Q_real = C rho_b sqrt(g) (D - k d)^2.5, Hall = 50 g / Q_real
  CHECK(*b.hall == doctest::Approx(50e-3 / (*b.C * rho * sg * geo_real)).epsilon(1e-12));
}

TEST_CASE("a null flow result says why") {
  const HallCase c = preset("default");
  const Geometry g = Geometry::from(c);
  RunState settling;  // the plug never opened
  FlowResults r = flow_results(c, g, settling, 0.05);
  CHECK(!r.q.has_value());
  CHECK(has(r.q_reason, "plug has not been removed"));
  CHECK(has(r.hall_reason, "no steady mass flow: the plug"));
  RunState sparse = discharged(38e-3, 0.16, 0.08);
  sparse.flow = {sparse.flow.front(), sparse.flow[40], sparse.flow.back()};  // 3 samples
  r = flow_results(c, g, sparse, sparse.end_s);
  CAPTURE(r.q_reason);
  CHECK(!r.q.has_value());
  CHECK(has(r.q_reason, "only 1 flow sample(s) lie between steady_lo = 0.2 and steady_hi = 0.8"));
  RunState nothing = discharged(0.0, 0.16, 0.08);
  r = flow_results(c, g, nothing, nothing.end_s);
  CHECK(has(r.q_reason, "no particle has crossed the counting disc"));
  HallCase coarse = c;
  coarse.beverloo_k = 10;  // k d50 = 10 mm > D = 9 mm
  r = flow_results(coarse, g, discharged(38e-3, 0.16, 0.08), 0.3);
  CHECK(r.q.has_value());
  CHECK(!r.hall.has_value());
  CHECK(has(r.hall_reason, "is not larger than beverloo_k x d50"));
}

TEST_CASE("every null result of a summary has its reason") {
  const HallCase c = preset("default");
  const Geometry g = Geometry::from(c);
  const RunCost cost{.wall_s = 10, .wall_segment_s = 4, .cpu_s = 9, .cpu_segment_s = 3,
                     .segments = 2};
  AnalysisOutcome no_heap;
  no_heap.result = granule::ReposeResult{};
  no_heap.result.reason = "only 0 particles in the heap (at least 10 needed)";
  SUBCASE("stopped while settling") {
    RunState st;
    st.stopped_early = true;
    const auto s = summary_json(c, g, st, facts(4000), no_heap, 0.05, 10000, cost);
    check_every_null_explained(s);
    CHECK(has(s["reasons"]["hall_s_per_50g"].get<std::string>(), "plug has not been removed"));
    CHECK(s["wall_time_s"] == 10.0);
    CHECK(s["wall_time_this_segment_s"] == 4.0);
    CHECK(s["wall_time_segments"] == 2);
  }
  SUBCASE("1000 particles: a fill too shallow for the solid fraction, a flat layer") {
    RunState st = discharged(39.7e-3, 0.16, 0.02, 1000);
    st.solid_fraction_reason = "the settled fill is too shallow: ...";
    AnalysisOutcome flat;
    flat.result.reason = "no slope to fit: ... (a flat layer, or a ring around a low centre)";
    flat.result.particles = 1000;
    const auto s = summary_json(c, g, st, facts(1000), flat, 0.36, 72000, cost);
    check_every_null_explained(s);
    CHECK(s["hall_s_per_50g"].is_number());  // was null: the bulk density does not enter it
    CHECK(s["beverloo"]["C"].is_null());
    CHECK(s["beverloo"]["bulk_density_kg_m3"].is_null());
    CHECK(has(s["reasons"]["beverloo.C"].get<std::string>(), "no bulk density: the settled fill"));
    CHECK(has(s["reasons"]["aor_deg"].get<std::string>(), "a flat layer, or a ring"));
  }
  SUBCASE("clogged") {
    RunState st = discharged(38e-3, 0.16, 0.05);
    st.empty_s = -1;
    st.clogged = true;
    st.flow.back().inside = 812;
    const auto s = summary_json(c, g, st, facts(4000), no_heap, 0.4, 80000, cost);
    check_every_null_explained(s);
    CHECK(has(s["reasons"]["flow_end_s"].get<std::string>(), "clogged: 812 particles"));
  }
  SUBCASE("a complete run has no null result and no reason") {
    RunState st = discharged(38e-3, 0.16, 0.08);
    st.solid_fraction = 0.61;
    const Heap h = make_heap(g.z_plate, 8e-3, 25.0, 0.0, 3);
    const AnalysisOutcome aor = guarded_heap_angle(c, g, h.s);
    REQUIRE(aor.result.valid);
    const auto s = summary_json(c, g, st, facts(4000), aor, 0.4, 80000, cost);
    check_every_null_explained(s);
    CHECK(s["reasons"].empty());
    CHECK(s["warnings"].empty());
    CHECK(s["status"] == "complete");
  }
}

TEST_CASE("a sector rising outward is flagged; a clean cone is not") {
  HallCase c = preset("default");
  const Geometry g = Geometry::from(c);
  // a 25 deg cone whose sector 0 rises outward at 15 deg (a ring of powder against a wall)
  const Heap bad = make_heap(g.z_plate, 8e-3, 25.0, 15.0, 5);
  const AnalysisOutcome o = guarded_heap_angle(c, g, bad.s);
  REQUIRE(o.result.valid);
  REQUIRE(o.result.sector_deg.size() == 8u);
  CAPTURE(nlohmann::json(o.result.sector_deg).dump());
  CHECK(o.result.sector_deg[0] < 0);   // the analysis reports it as a negative angle
  CHECK(o.result.sector_deg[4] > 20);  // the opposite sector is the cone's
  nlohmann::json w = nlohmann::json::array();
  add_aor_warnings(w, c, o.result);
  REQUIRE(w.size() >= 1u);
  CHECK(w[0]["code"] == "aor_sector_out_of_range");
  CHECK(w[0]["field"] == "aor_deg");
  CHECK(has(w[0]["message"].get<std::string>(), "sector(s) 0 ("));
  // in the summary: status unchanged, the warning listed
  RunState st = discharged(38e-3, 0.16, 0.08);
  st.solid_fraction = 0.6;
  const auto s = summary_json(c, g, st, facts(4000), o, 0.4, 80000, RunCost{});
  CHECK(s["status"] == "complete");
  bool listed = false;
  for (const auto& x : s["warnings"]) listed = listed || x["code"] == "aor_sector_out_of_range";
  CHECK(listed);
  // the clean cone: straight sector profiles (r^2 near 1), no warning
  const Heap good = make_heap(g.z_plate, 8e-3, 25.0, 0.0, 5);
  const AnalysisOutcome k = guarded_heap_angle(c, g, good.s);
  REQUIRE(k.result.valid);
  for (double r2 : k.result.sector_r2) CHECK(r2 > 0.9);
  nlohmann::json none = nlohmann::json::array();
  add_aor_warnings(none, c, k.result);
  CHECK(none.empty());
  // the same cone with the r^2 threshold above its fits: every sector flagged as a poor fit
  c.aor_r2_min = 0.9999;
  add_aor_warnings(none, c, k.result);
  REQUIRE(none.size() == 1u);
  CHECK(none[0]["code"] == "aor_sector_poor_fit");
}

TEST_CASE("warnings from a hand-made angle: range, poor fit, missing sectors") {
  const HallCase c = preset("default");
  granule::ReposeResult r;
  r.valid = true;
  r.sector_deg = {25.0, -18.7, 26.0, 24.0, std::nan(""), 91.0, 25.0, 25.5};
  r.sector_r2 = {0.95, 0.9, 0.2, 0.97, std::nan(""), 0.9, 0.49, 0.51};
  nlohmann::json w = nlohmann::json::array();
  add_aor_warnings(w, c, r);
  REQUIRE(w.size() == 3u);
  CHECK(w[0]["code"] == "aor_sector_out_of_range");
  CHECK(has(w[0]["message"].get<std::string>(), "1 (-18.7 deg), 5 (91.0 deg)"));
  CHECK(w[1]["code"] == "aor_sector_poor_fit");
  CHECK(has(w[1]["message"].get<std::string>(), "2 (r^2 0.20"));
  CHECK(has(w[1]["message"].get<std::string>(), "6 (r^2 0.49"));
  CHECK(!has(w[1]["message"].get<std::string>(), "7 (r^2"));
  CHECK(w[2]["code"] == "aor_sector_no_fit");
  CHECK(has(w[2]["message"].get<std::string>(), "sector(s) 4 without a fit"));
  r.valid = false;  // no angle: nothing to flag (the reason says why)
  nlohmann::json none = nlohmann::json::array();
  add_aor_warnings(none, c, r);
  CHECK(none.empty());
}

TEST_CASE("a flat layer and too few particles: no angle, and why") {
  const HallCase c = preset("default");
  const Geometry g = Geometry::from(c);
  std::vector<Sphere> layer;  // one layer of 0.4 mm spheres: lower than the foot height (1 d50)
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j)
      layer.push_back({0.8e-3 * i, 0.8e-3 * j, g.z_plate + 0.4e-3, 0.4e-3});
  AnalysisOutcome o = guarded_heap_angle(c, g, layer);
  CAPTURE(aor_reason(o));
  CHECK(!o.result.valid);
  CHECK(has(aor_reason(o), "a flat layer, or a ring"));
  CHECK(has(aor_reason(o), "bin centre(s), at least 2 needed"));
  layer.resize(5);
  o = guarded_heap_angle(c, g, layer);
  CHECK(has(aor_reason(o), "only 5 particles in the heap"));
}

TEST_CASE("solid fraction: pi/6 of a simple cubic lattice; a shallow fill says why") {
  const HallCase c = preset("default");
  const Geometry g = Geometry::from(c);
  const double r = 0.5e-3, d50 = c.d50_m * c.particle_scale;  // d50 1 mm
  auto lattice = [&](double top) {  // a box of it around the funnel: the walls play no part
    std::vector<granule::Vec3> x;
    for (double z = r; z <= top; z += 2 * r)
      for (double px = -g.r_top; px <= g.r_top; px += 2 * r)
        for (double py = -g.r_top; py <= g.r_top; py += 2 * r) x.push_back({px, py, z});
    return make_store(x, r);
  };
  // points are sampled in the funnel's interior, every one inside the lattice: the covered
  // fraction is pi/6 up to the Monte-Carlo error of 40000 points, sqrt(p (1 - p) / 40000) =
  // 0.0025 (tolerance 0.0125: 5 of them)
  const SolidFraction deep = measure_solid_fraction(lattice(12e-3), g, d50, 9);
  CHECK(deep.reason.empty());
  CHECK(std::abs(deep.value - granule::pi / 6) < 0.0125);
  const SolidFraction shallow = measure_solid_fraction(lattice(2.6e-3), g, d50, 9);
  CHECK(shallow.value == 0.0);
  CHECK(has(shallow.reason, "too shallow"));
  CHECK(has(shallow.reason, "roughly"));
  CHECK(has(shallow.reason, "bulk_density_kg_m3"));
  std::vector<granule::Vec3> few_x;
  for (int i = 0; i < 50; ++i) few_x.push_back({1e-3 * (i % 7), 1e-3 * (i / 7), 1e-3});
  const SolidFraction few = measure_solid_fraction(make_store(few_x, r), g, d50, 9);
  CHECK(has(few.reason, "at least 100 needed"));
}
