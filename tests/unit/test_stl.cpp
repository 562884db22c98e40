// SPDX-License-Identifier: MIT
// STL reader (io/stl.hpp): ASCII and binary, units, and the error for every kind of bad file.
#include <granule/granule.hpp>
#include <granule/io/stl.hpp>

#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using namespace granule;

namespace {

std::filesystem::path temp_dir() {
  auto d = std::filesystem::temp_directory_path() / "granule_test_stl";
  std::filesystem::create_directories(d);
  return d;
}

std::string write_file(const std::string& name, const std::string& bytes) {
  const auto p = temp_dir() / name;
  std::ofstream(p, std::ios::binary) << bytes;
  return p.string();
}

const char* two_facets =
    "solid square\n"
    " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 1 1 0\n"
    "  endloop\n endfacet\n"
    " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 1 0\n   vertex 0 1 0\n"
    "  endloop\n endfacet\n"
    "endsolid square\n";

std::string binary_stl(const std::vector<std::array<std::array<float, 3>, 3>>& tris,
                       const std::string& header, std::size_t drop_bytes = 0) {
  std::string b(80, '\0');
  std::memcpy(b.data(), header.data(), std::min<std::size_t>(80, header.size()));
  const auto n = static_cast<std::uint32_t>(tris.size());
  b.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : tris) {
    const float normal[3] = {0, 0, 1};
    b.append(reinterpret_cast<const char*>(normal), 12);
    for (const auto& v : t) b.append(reinterpret_cast<const char*>(v.data()), 12);
    b.append(2, '\0');
  }
  b.resize(b.size() - drop_bytes);
  return b;
}

// The message of the InputError thrown by f (empty when nothing is thrown).
template <class F>
std::string stl_error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    CHECK(e.field() == "stl");
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("ASCII STL: vertices in file order, scaled to metres, solid name kept") {
  const auto path = write_file("square.stl", two_facets);
  const TriangleSoup s = read_stl(path, 1e-3);
  REQUIRE(s.triangles.size() == 2);
  CHECK(s.name == "square");
  CHECK(s.triangles[0][1] == Vec3(1e-3, 0, 0));
  CHECK(s.triangles[1][2] == Vec3(0, 1e-3, 0));
  // several solids in one file are concatenated
  const auto two = write_file("two.stl", std::string(two_facets) + two_facets);
  CHECK(read_stl(two).triangles.size() == 4);
}

TEST_CASE("binary STL, also with a header starting with 'solid'") {
  const std::vector<std::array<std::array<float, 3>, 3>> tris = {
      {{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}}, {{{0, 0, 1}, {2, 0, 1}, {0, 2, 1.5f}}}};
  for (const std::string header : {"granule binary test", "solid pretending to be ascii"}) {
    const TriangleSoup s = read_stl(write_file("bin.stl", binary_stl(tris, header)), 0.5);
    REQUIRE(s.triangles.size() == 2);
    CHECK(s.triangles[0][1] == Vec3(1, 0, 0));
    CHECK(s.triangles[1][2] == Vec3(0, 1, 0.75));
    CHECK(s.name == header);
  }
}

TEST_CASE("bad STL files give an InputError naming the problem") {
  const auto facet = [](const char* v3) {
    return std::string(" facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n vertex ") +
           v3 + "\n endloop\n endfacet\n";
  };
  CHECK(stl_error_of([&] { read_stl(write_file("empty.stl", "")); }).find("empty file") != std::string::npos);
  CHECK(stl_error_of([&] { read_stl(write_file("blank.stl", "  \n\n ")); }).find("empty") != std::string::npos);
  CHECK(stl_error_of([&] { read_stl((temp_dir() / "does_not_exist.stl").string()); })
            .find("cannot open") != std::string::npos);
  CHECK(stl_error_of([&] { read_stl(write_file("none.stl", "solid x\nendsolid x\n")); })
            .find("no triangle") != std::string::npos);
  // truncated: the file stops inside a facet, or before endsolid
  std::string cut = two_facets;
  cut.resize(cut.find("vertex 1 1 0\n  endloop") + 9);
  CHECK(stl_error_of([&] { read_stl(write_file("cut.stl", cut)); }).find("end of file") != std::string::npos);
  std::string noend = two_facets;
  noend.resize(noend.find("endsolid"));
  CHECK(stl_error_of([&] { read_stl(write_file("noend.stl", noend)); }).find("no 'endsolid'") !=
        std::string::npos);
  // malformed: a bad number, a misspelt keyword (the line number is reported)
  const std::string bad_num = stl_error_of(
      [&] { read_stl(write_file("num.stl", "solid a\n" + facet("1 1 x") + "endsolid a\n")); });
  CHECK(bad_num.find("'x' is not a number") != std::string::npos);
  CHECK(bad_num.find("line 6") != std::string::npos);  // "vertex 1 1 x" is line 6
  std::string typo = two_facets;
  typo.replace(typo.find("outer"), 5, "outre");
  CHECK(stl_error_of([&] { read_stl(write_file("typo.stl", typo)); }).find("expected 'outer'") !=
        std::string::npos);
  CHECK(stl_error_of([&] { read_stl(write_file("junk.stl", "hello")); }).find("neither") != std::string::npos);
  CHECK(stl_error_of([&] { read_stl(write_file("nan.stl", "solid a\n" + facet("1 nan 0") + "endsolid a\n")); })
            .find("non-finite") != std::string::npos);
  // binary: size not matching the facet count
  const std::vector<std::array<std::array<float, 3>, 3>> tris = {
      {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}, {{{0, 0, 0}, {1, 0, 0}, {0, 1, 1}}}};
  CHECK(stl_error_of([&] { read_stl(write_file("trunc.stl", binary_stl(tris, "bin", 7))); })
            .find("truncated") != std::string::npos);
  // degenerate: collinear vertices, a repeated vertex
  const std::string degenerate = "solid a\n" + facet("1 1 0") + facet("2 0 0") + "endsolid a\n";
  CHECK(stl_error_of([&] { read_stl(write_file("degen.stl", degenerate)); }).find("degenerate") !=
        std::string::npos);
  StlOptions skip;
  skip.skip_degenerate = true;
  const TriangleSoup s = read_stl(write_file("degen.stl", degenerate), skip);
  CHECK(s.triangles.size() == 1);
  CHECK(s.skipped_degenerate == 1);
  CHECK(stl_error_of([&] {
          read_stl(write_file("alldegen.stl", "solid a\n" + facet("0 0 0") + "endsolid a\n"), skip);
        }).find("every facet is degenerate") != std::string::npos);
  CHECK_THROWS_AS(read_stl(write_file("square.stl", two_facets), -1.0), InputError);
}

TEST_CASE("the LIGGGHTS reference case's funnel.stl and plug.stl read with their documented extent") {
  // the hall-small reference case (examples/hall_flow/README.md): cone from r 4.5 mm at z = 0 to r 14 mm at
  // z = 16.454 mm, then a cylinder to z = 24.454 mm; plug: disc of radius 5.5 mm at z = 0.
  const std::string dir = std::string(GRANULE_TEST_DATA_DIR) + "/geom/";  // copies of the LIGGGHTS reference case's
  REQUIRE(std::filesystem::exists(dir + "funnel.stl"));
  const TriangleSoup f = read_stl(dir + "funnel.stl");
  CHECK(f.triangles.size() == 1872);
  double zmin = 1, zmax = -1, rmax = 0;
  for (const auto& t : f.triangles)
    for (const Vec3& v : t) {
      zmin = std::min(zmin, v.z());
      zmax = std::max(zmax, v.z());
      rmax = std::max(rmax, std::hypot(v.x(), v.y()));
    }
  CHECK(zmin == doctest::Approx(0.0));
  CHECK(zmax == doctest::Approx(0.0244544827).epsilon(1e-8));
  CHECK(rmax == doctest::Approx(0.014).epsilon(1e-8));
  CHECK(read_stl(dir + "plug.stl").triangles.size() == 360);
}
