// SPDX-License-Identifier: MIT
// Case-file parsing and validation of examples/hall_flow (case_file.hpp): presets, precedence,
// and one-line errors that name the bad key.
#include <doctest/doctest.h>

#include <string>

#include "../case_file.hpp"

using namespace hall;

namespace {
std::string error_of(const std::string& text) {
  try {
    parse_case(text, preset("default"));
  } catch (const CaseError& e) {
    const std::string w = e.what();
    CHECK(w.find('\n') == std::string::npos);  // one line
    return w;
  }
  return "";
}
}  // namespace

TEST_CASE("presets exist and validate") {
  for (const auto& name : preset_names()) {
    CAPTURE(name);
    CHECK_NOTHROW(validate(preset(name)));
  }
  CHECK_THROWS_AS(preset("nope"), CaseError);
  const HallCase p = preset("paper");
  CHECK(p.particles == 30000);
  CHECK(p.particle_scale == 10.0);
  CHECK(p.dt_s == 1e-6);
  CHECK(p.young_pa < 208e9);  // softened
  const HallCase l = preset("liggghts-hall-small", "/x");
  CHECK(l.cloud_file == "/x/cloud12k.txt");
  CHECK(l.limit_force);
  CHECK(l.skin_m == 0.2e-3);
  CHECK(l.dt_s == 5e-6);
  CHECK(l.young_pa == 1e7);
}

TEST_CASE("case file overrides the preset, and names its preset") {
  const HallCase c =
      parse_case(R"({"sliding": 0.3, "psd_classes": 0, "wall_sliding": null})", preset("default"));
  CHECK(c.sliding == 0.3);
  CHECK(c.psd_classes == 0);
  CHECK_FALSE(c.wall_sliding.has_value());
  CHECK(c.particles == preset("default").particles);
  const HallCase p = parse_case(R"({"preset": "paper", "rolling": 0.2})");
  CHECK(p.particles == 30000);
  CHECK(p.rolling == 0.2);
  // --set values are JSON where they parse, else strings
  HallCase s = preset("default");
  set_key(s, "rolling", parse_set_value("0.25"));
  set_key(s, "cloud_file", parse_set_value("some/path.txt"));
  set_key(s, "limit_force", parse_set_value("false"));
  CHECK_FALSE(s.size_aware_cells);  // uniform cells unless asked (the reference trajectory)
  set_key(s, "size_aware_cells", parse_set_value("true"));
  CHECK(s.size_aware_cells);
  CHECK(s.rolling == 0.25);
  CHECK(s.cloud_file == "some/path.txt");
  CHECK_FALSE(s.limit_force);
}

TEST_CASE("bad input gives one-line errors naming the key") {
  CHECK(error_of(R"({"slidng": 0.3})").find("slidng") == 0);
  CHECK(error_of(R"({"slidng": 0.3})").find("did you mean sliding") != std::string::npos);
  CHECK(error_of(R"({"d50_m": -1e-6})").find("d50_m") == 0);
  CHECK(error_of(R"({"d10_m": 30e-6})").find("D10 must be smaller than D50") != std::string::npos);
  CHECK(error_of(R"({"orifice_diameter_m": 1e-3})").find("orifice_diameter_m") == 0);
  CHECK(error_of(R"({"particles": 2.5})").find("particles") == 0);
  CHECK(error_of(R"({"sliding": "high"})").find("expected a number") != std::string::npos);
  CHECK(error_of(R"({"geometry": "mesh"})").find("geometry") == 0);  // analytic or stl only
  CHECK(error_of(R"({"restitution": 0})").find("restitution") == 0);
  CHECK(error_of(R"([1, 2])").find("JSON object") != std::string::npos);
  CHECK(error_of(R"({"sliding": 0.3)").find("invalid JSON") != std::string::npos);
  CHECK(error_of("").find("invalid JSON") != std::string::npos);
  CHECK(error_of(R"({"preset": 3})").find("preset") == 0);
}

TEST_CASE("every key is listed with a unit and round-trips through JSON") {
  const HallCase d = preset("default");
  const auto j = to_json(d);
  for (const KeyDef& k : keys()) {
    CAPTURE(k.name);
    CHECK(std::string(k.unit).size() > 0);
    CHECK(j.contains(k.name));
  }
  nlohmann::json jj = j;
  jj.erase("preset");
  const HallCase back = parse_case(jj.dump());
  CHECK(to_json(back).dump() != "");
  jj["preset"] = "default";
  CHECK(to_json(parse_case(jj.dump())) == j);
}
