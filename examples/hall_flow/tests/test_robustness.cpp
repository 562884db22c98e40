// SPDX-License-Identifier: MIT
// Hostile and careless input to the Hall example: nesting depth of case files, input files that
// are directories, empty, endless or too large, every key's documented range and the limits
// several keys set together, an analysis that fails without taking the other results with it,
// checkpoints bound to the inputs, build and thread count that wrote them, and run states read
// from a checkpoint that the run could never have produced.
#include <doctest/doctest.h>
#include <unistd.h>

#include <cstddef>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "../analysis.hpp"
#include "../case_file.hpp"
#include "../input_files.hpp"
#include "../run_binding.hpp"
#include "../run_state.hpp"

using namespace hall;

namespace {
std::string case_error(auto&& f) {
  try {
    f();
  } catch (const CaseError& e) {
    const std::string w = e.what();
    CHECK(w.find('\n') == std::string::npos);
    return w;
  }
  return "";
}
bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

std::string temp_dir() {
  const auto d = std::filesystem::temp_directory_path() /
                 ("hall_robustness_" + std::to_string(static_cast<long long>(::getpid())));
  std::filesystem::create_directories(d);
  return d.string();
}
}  // namespace

TEST_CASE("deeply nested case text is refused with one line, without recursing") {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::string e = case_error([&] { parse_case(deep); });
  CHECK(has(e, "nested deeper than"));
  CHECK(!json_depth_error(deep).empty());
  CHECK(!json_depth_error(std::string(kMaxJsonDepth + 1, '{')).empty());
  CHECK(json_depth_error(std::string(kMaxJsonDepth, '[') + std::string(kMaxJsonDepth, ']')).empty());
  // brackets inside strings (and escaped quotes) do not count
  CHECK(json_depth_error("{\"k\": \"" + std::string(1000, '[') + "\\\"[[[\"}").empty());
  // a deep --set value is kept as text, never parsed: the key then refuses it as a non-number
  const nlohmann::json v = parse_set_value(deep);
  REQUIRE(v.is_string());
  HallCase c = preset("default");
  CHECK(has(case_error([&] { set_key(c, "sliding", v); }), "sliding"));
}

TEST_CASE("input files: directory, empty, endless, too large, missing") {
  const std::string dir = temp_dir();
  CHECK(has(case_error([&] { read_input_file("--case", dir, kMaxCaseBytes); }), "is a directory"));
  CHECK(has(case_error([&] { read_input_file("--case", dir, kMaxCaseBytes); }), dir));
  CHECK(has(case_error([&] { read_input_file("--case", "/dev/null", kMaxCaseBytes); }), "is empty"));
  CHECK(has(case_error([&] { read_input_file("--case", "/dev/zero", kMaxCaseBytes); }),
            "larger than the limit of 1 MiB"));
  const std::string empty = dir + "/empty.json", big = dir + "/big.txt";
  std::ofstream(empty).close();
  std::ofstream(big) << std::string(5000, 'x');
  CHECK(has(case_error([&] { read_input_file("cloud_file", empty, 100); }), "cloud_file = " + empty));
  CHECK(has(case_error([&] { read_input_file("cloud_file", big, 100); }), "larger than the limit"));
  CHECK(read_input_file("cloud_file", big, 5000).size() == 5000);
  CHECK(has(case_error([&] { read_input_file("--case", dir + "/missing.json", 100); }),
            "cannot open"));
  CHECK(has(case_error([&] { check_input_file("stl_dir", dir, 100); }), "is a directory"));
  CHECK(has(case_error([&] { check_input_file("stl_dir", empty, 100); }), "is empty"));
  CHECK(has(case_error([&] { check_input_file("stl_dir", big, 100); }), "larger than the limit"));
  CHECK(has(case_error([&] { check_input_file("stl_dir", "/dev/zero", 100); }), "not a regular file"));
  if (::geteuid() != 0) {  // root reads any file
    std::filesystem::permissions(big, std::filesystem::perms::none);
    CHECK(has(case_error([&] { read_input_file("cloud_file", big, 1 << 20); }), "cannot"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("a second lock on an output directory is refused") {
  const std::string dir = temp_dir();
  {
    OutputLock first(dir);
    CHECK(first.locked());
    CHECK(has(case_error([&] { OutputLock second(dir); }), "another hall_flow run"));
  }
  OutputLock again(dir);  // released with the first
  CHECK(again.locked());
  std::filesystem::remove_all(dir);
}

TEST_CASE("every numeric key has a documented range, and values outside it are refused") {
  const HallCase d = preset("default");
  for (const KeyDef& k : keys()) {
    CAPTURE(k.name);
    const bool numeric = !std::holds_alternative<bool HallCase::*>(k.member) &&
                         !std::holds_alternative<std::string HallCase::*>(k.member);
    CHECK(key_range(k.name).has_value() == numeric);
    if (!numeric) continue;
    const KeyRange r = *key_range(k.name);
    CHECK(r.lo <= r.hi);
    if (r.hi >= 1e18) continue;  // seed: any integer
    HallCase c = d;
    const bool integer = std::holds_alternative<std::int64_t HallCase::*>(k.member);
    const double above = r.hi > 0 ? r.hi * 10 : 1.0;
    set_key(c, k.name, integer ? nlohmann::json(static_cast<std::int64_t>(above)) : nlohmann::json(above));
    CHECK_THROWS_AS(validate(c), CaseError);
    c = d;
    const double below = r.lo > 0 ? r.lo / 10 : r.lo - 1;
    set_key(c, k.name, integer ? nlohmann::json(static_cast<std::int64_t>(std::floor(below))) : nlohmann::json(below));
    CHECK_THROWS_AS(validate(c), CaseError);
  }
  for (const auto& name : preset_names()) {  // the presets lie inside every range
    CAPTURE(name);
    CHECK_NOTHROW(validate(preset(name)));
  }
}

TEST_CASE("limits that several keys set together: no value makes an allocation explode") {
  HallCase c = preset("default");
  c.aor_bin_d50 = 1e-7;  // was accepted (> 0) and made the angle of repose allocate ~1e10 cells
  CHECK(case_error([&] { validate(c); }).find("aor_bin_d50") == 0);
  c = preset("default");
  c.aor_bin_d50 = 0.05;  // inside its own range, but with a huge domain of tiny particles
  c.domain_half_width_m = 1.0;
  c.plate_half_width_m = 1.0;
  c.aor_sectors = 360;
  CHECK(has(case_error([&] { validate(c); }), "angle-of-repose grid"));
  c = preset("default");
  c.flow_interval_s = 1e-7;
  c.discharge_max_s = 100;
  CHECK(case_error([&] { validate(c); }).find("flow_interval_s") == 0);
  c = preset("default");
  c.vtk_every_s = 1e-6;
  CHECK(case_error([&] { validate(c); }).find("vtk_every_s") == 0);
  c = preset("default");
  c.particles = 50'000'000;
  CHECK(case_error([&] { validate(c); }).find("particles") == 0);
}

TEST_CASE("a failing angle of repose comes back as an error, not an exception") {
  HallCase c = preset("default");
  c.aor_bin_d50 = 1e-12;  // not validated: what validate() would refuse
  const Geometry g = Geometry::from(c);
  std::vector<Sphere> heap;
  for (int i = 0; i < 200; ++i)
    heap.push_back({1e-3 * (i % 20) - 0.01, 1e-3 * (i / 20) - 0.005, g.z_plate + 1e-3, 5e-4});
  AnalysisOutcome o;
  CHECK_NOTHROW(o = guarded_heap_angle(c, g, heap));
  CHECK(has(o.error, "angle of repose failed"));
  CHECK(!o.result.valid);
  c.aor_bin_d50 = 1.0;  // the same heap with the default bins: no error
  o = guarded_heap_angle(c, g, heap);
  CHECK(o.error.empty());
}

TEST_CASE("a checkpoint's binding: inputs, arithmetic and threads, named when they differ") {
  HallCase c = preset("default");
  const RunBinding a = make_binding(c);
  CHECK(binding_mismatch(a, make_binding(c), false).empty());
  CHECK(a.digest.size() == 16);
  CHECK(has(a.arithmetic, "simd "));
  HallCase other = c;
  other.sliding = 0.3;
  const std::string why = binding_mismatch(a, make_binding(other), false);
  CHECK(has(why, "inputs differ"));
  CHECK(has(why, "sliding (checkpoint 0.5, now 0.3)"));
  HallCase threads = c;
  threads.threads = 2;
  CHECK(make_binding(threads).digest == a.digest);  // the thread count is checked on its own
  CHECK(has(binding_mismatch(a, make_binding(threads), false), "--accept-thread-change"));
  CHECK(binding_mismatch(a, make_binding(threads), true).empty());
  RunBinding build = a;
  build.arithmetic = "simd sse2; fast-math on";
  CHECK(has(binding_mismatch(build, a, true), "other arithmetic"));

  // the binding rides at the end of the user section, readable from the file's tail
  std::vector<std::byte> user = state_bytes(RunState{});
  const std::size_t state_size = user.size();
  append_binding(user, a);
  const auto [state, b] = split_binding(user);
  CHECK(state.size() == state_size);
  REQUIRE(b.has_value());
  CHECK(b->inputs == a.inputs);
  CHECK(b->threads == 1);
  const std::string dir = temp_dir(), file = dir + "/fake.bin";
  {
    std::vector<std::byte> f(100, std::byte{7});  // stands for the library's header and payload
    f.insert(f.end(), user.begin(), user.end());
    f.insert(f.end(), 8, std::byte{0});  // the trailing checksum
    std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(f.data()),
                                                static_cast<std::streamsize>(f.size()));
  }
  CHECK(read_binding(file).digest == a.digest);
  std::ofstream(file, std::ios::binary) << std::string(200, 'x');
  CHECK_THROWS_AS(read_binding(file), granule::CheckpointError);
  CHECK(!split_binding(state_bytes(RunState{})).second.has_value());
  std::filesystem::remove_all(dir);
}

TEST_CASE("a run state the run could not have produced is refused") {
  RunState s;
  CHECK_NOTHROW(validate_state(s, 0, 0.0, 100));
  // a crafted phase value: read back fine, refused by validate_state
  std::vector<std::byte> bytes = state_bytes(s);
  const int crafted = 7;
  std::memcpy(bytes.data(), &crafted, sizeof crafted);
  RunState r;
  read_state(bytes, r);
  CHECK(static_cast<int>(r.phase) == 7);
  try {
    validate_state(r, 1000, 0.01, 100);
    FAIL("accepted phase 7");
  } catch (const granule::CheckpointError& e) {
    CHECK(has(e.what(), "phase 7"));
  }
  RunState t;
  t.phase_start_step = 5000;
  CHECK_THROWS_AS(validate_state(t, 4000, 0.02, 100), granule::CheckpointError);
  t = RunState{};
  t.lost = 3;  // the list holds none
  CHECK_THROWS_AS(validate_state(t, 4000, 0.02, 100), granule::CheckpointError);
  t = RunState{};
  t.phase = Phase::discharge;  // the plug never opened
  CHECK_THROWS_AS(validate_state(t, 4000, 0.02, 100), granule::CheckpointError);
  t = RunState{};
  t.pvd = {{0.0, "../../elsewhere\"/>", 0}};
  t.vtk_frames = 1;
  CHECK_THROWS_AS(validate_state(t, 4000, 0.02, 100), granule::CheckpointError);
  t = RunState{};
  t.flow = {{0.5, 0.0, 0, 0}};  // a sample after the checkpoint's time
  CHECK_THROWS_AS(validate_state(t, 4000, 0.02, 100), granule::CheckpointError);
  t = RunState{};
  t.wall_before_s = -3.0;  // the earlier segments' wall time
  CHECK_THROWS_AS(validate_state(t, 4000, 0.02, 100), granule::CheckpointError);
  t = RunState{};
  t.cpu_before_s = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(validate_state(t, 4000, 0.02, 100), granule::CheckpointError);
}
