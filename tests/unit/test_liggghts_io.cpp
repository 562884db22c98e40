// SPDX-License-Identifier: MIT
// LIGGGHTS files (io/liggghts.hpp): the settle-box LIGGGHTS 3.8 dumps and data file the project
// ships (bench/data/settle-box.tar.xz, unpacked by CMake into the build tree) read as their text
// says; columns by name in any order, scaled and triclinic boxes, several snapshots; write ->
// read round trips of dumps and data files that give the particles back exactly; the files
// LIGGGHTS 3.8 wrote after reading granule's data file and dump (tests/data/liggghts/README.md)
// read back to the particles granule wrote; add_particles with its type map, density check and
// id map; and every error naming the file and the line.
#include <doctest/doctest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <granule/granule.hpp>
#include <granule/io/liggghts.hpp>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#ifndef GRANULE_SETTLE_BOX_DIR
#define GRANULE_SETTLE_BOX_DIR ""
#endif
#ifndef GRANULE_LIGGGHTS_TEST_DATA
#define GRANULE_LIGGGHTS_TEST_DATA ""
#endif

using namespace granule;
namespace lg = granule::io::liggghts;

namespace {

using LioSim = Simulation<Contact<Hertz, Mindlin, Cdt>, VelocityVerlet, VerletList<CellGrid>>;

std::string lio_scratch() {
  const auto d = std::filesystem::temp_directory_path() /
                 ("granule_liggghts_io_" + std::to_string(static_cast<long long>(::getpid())));
  std::filesystem::create_directories(d);
  return d.string();
}

std::string lio_write_text(const std::string& name, const std::string& text) {
  const std::string path = lio_scratch() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

/// The message of the InputError f throws ("" when it throws none).
template <class F>
std::string lio_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool lio_has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// The particles the LIGGGHTS round-trip fixtures were made from: 27 spheres of two materials
/// (types 1 glass, 2 steel) on a jittered lattice in a 12 mm box, none touching, each with its
/// own velocity and spin (tests/data/liggghts/README.md).
LioSim lio_fixture_sim() {
  LioSim sim({.dt = 1e-6, .gravity = {0, 0, -9.81}, .timestep_warning = false});
  const MaterialId glass = sim.add_material({.young = 6.3e10, .poisson = 0.25, .density = 2500});
  const MaterialId steel = sim.add_material({.young = 2.0e11, .poisson = 0.3, .density = 7980});
  for (auto [a, b] : {std::pair{glass, glass}, std::pair{glass, steel}, std::pair{steel, steel}})
    sim.set_pair(a, b, {.restitution = 0.5, .sliding = 0.4, .rolling = 0.1});
  sim.set_domain({{0, 0, 0}, {0.012, 0.012, 0.012}});
  for (int k = 0; k < 27; ++k) {
    const double dk = k;
    const Vec3 x(2e-3 + 4e-3 * (k % 3) + 0.2e-3 * std::sin(1.7 * dk),
                 2e-3 + 4e-3 * ((k / 3) % 3) + 0.2e-3 * std::cos(2.3 * dk),
                 2e-3 + 4e-3 * (k / 9) + 0.2e-3 * std::sin(0.5 * dk + 1.0));
    const double frac = 0.618033988749895 * dk - std::floor(0.618033988749895 * dk);
    sim.add_particle({.position = x,
                      .velocity = {0.05 * std::sin(0.9 * dk), 0.05 * std::cos(1.1 * dk), -0.1 * std::sin(0.3 * dk + 0.2)},
                      .angular_velocity = {20 * std::cos(0.7 * dk), -15 * std::sin(1.9 * dk), 10 * std::sin(0.4 * dk + 1)},
                      .radius = 0.4e-3 + 0.6e-3 * frac,
                      .material = k % 3 == 0 ? steel : glass});
  }
  return sim;
}

/// Checks that `atoms` are exactly the simulation's particles (LIGGGHTS id = ParticleId + 1,
/// type = material + 1).
void lio_check_same(const LioSim& sim, const std::vector<lg::Atom>& atoms, bool spin = true) {
  REQUIRE(atoms.size() == sim.size());
  for (const lg::Atom& a : atoms) {
    REQUIRE(a.id >= 1);
    const ParticleId p{static_cast<std::uint64_t>(a.id - 1)};
    const Index i = sim.index(p);
    CHECK(a.type == static_cast<int>(sim.particles().material[i]) + 1);
    CHECK(a.position == sim.position(p));
    CHECK(a.velocity == sim.velocity(p));
    if (spin) CHECK(a.angular_velocity == sim.angular_velocity(p));
    CHECK(a.radius == sim.radius(p));
  }
}

const std::string lio_settle_dir = GRANULE_SETTLE_BOX_DIR;
const std::string lio_fixture_dir = GRANULE_LIGGGHTS_TEST_DATA;

}  // namespace

// ---- the files the project ships -------------------------------------------------------------

TEST_CASE("LIGGGHTS dump: the settle-box 10k bed (LIGGGHTS 3.8) reads as its text says") {
  const lg::Snapshot s = lg::read_dump(lio_settle_dir + "/box10000_settled.txt");
  CHECK(s.timestep == 80000);
  REQUIRE(s.atoms.size() == 10000);
  CHECK(s.columns == std::vector<std::string>{"id", "x", "y", "z", "vx", "vy", "vz", "radius"});
  CHECK(s.has_velocity);
  CHECK(!s.has_type);
  CHECK(!s.has_angular_velocity);
  CHECK(s.box.boundary == std::array<std::string, 3>{"ff", "ff", "ff"});
  CHECK(s.box.lo == Vec3(0, 0, 0));
  CHECK(s.box.hi == Vec3(0.012, 0.012, 0.0323958));
  // the first and last lines of the file:
  //   1 0.00368842 0.00459577 0.00285187 1.06949e-05 1.40947e-06 -4.85186e-05 0.00102273
  //   10000 0.00861015 0.00814005 0.00750403 -1.72589e-05 -2.78548e-05 -9.83435e-05 0.000181818
  const lg::Atom& a = s.atoms.front();
  CHECK(a.id == 1);
  CHECK(a.line == 10);
  CHECK(a.position == Vec3(0.00368842, 0.00459577, 0.00285187));
  CHECK(a.velocity == Vec3(1.06949e-05, 1.40947e-06, -4.85186e-05));
  CHECK(a.radius == 0.00102273);
  const lg::Atom& z = s.atoms.back();
  CHECK(z.id == 10000);
  CHECK(z.position == Vec3(0.00861015, 0.00814005, 0.00750403));
  CHECK(z.velocity == Vec3(-1.72589e-05, -2.78548e-05, -9.83435e-05));
  CHECK(z.radius == 0.000181818);
  // the five size classes (bench/data/README.md: 8064 / 1342 / 388 / 161 / 45)
  std::map<double, int> classes;
  for (const lg::Atom& b : s.atoms) ++classes[b.radius];
  CHECK(classes.size() == 5);
  CHECK(classes.begin()->second == 8064);
  CHECK(classes.rbegin()->second == 45);
  // settled in the box: the spheres' extent reaches the walls, overlapping them by 5-11 um, and
  // the bed's top is at 13.2 mm (of the 32.4 mm box)
  Vec3 lo = Vec3::Constant(1.0), hi = Vec3::Constant(-1.0);
  for (const lg::Atom& b : s.atoms) {
    lo = lo.cwiseMin(b.position - Vec3::Constant(b.radius));
    hi = hi.cwiseMax(b.position + Vec3::Constant(b.radius));
  }
  for (int k = 0; k < 3; ++k) {
    CHECK(lo[k] < s.box.lo[k]);
    CHECK(lo[k] > s.box.lo[k] - 2e-5);
  }
  for (int k = 0; k < 2; ++k) {
    CHECK(hi[k] > s.box.hi[k]);
    CHECK(hi[k] < s.box.hi[k] + 2e-5);
  }
  CHECK(hi[2] == doctest::Approx(0.0131836).epsilon(1e-6));
}

TEST_CASE("LIGGGHTS dump: the settle-box 50k bed, and a snapshot by index") {
  const std::string path = lio_settle_dir + "/box50000_settled.txt";
  const lg::Snapshot s = lg::read_dump(path, 0);
  CHECK(s.timestep == 30000);
  REQUIRE(s.atoms.size() == 50000);
  CHECK(s.box.hi == Vec3(0.02, 0.02, 0.0476137));
  CHECK(s.atoms[0].position == Vec3(0.00618094, 0.00767699, 0.0042909));
  CHECK(s.atoms[2].velocity == Vec3(-9.19251e-05, -5.03803e-06, -0.000262688));
  const std::string e = lio_error([&] { (void)lg::read_dump(path, 1); });
  CHECK(lio_has(e, path));
  CHECK(lio_has(e, "the file holds 1"));
}

TEST_CASE("LIGGGHTS data: the settle-box starting cloud (box10000.data) reads as its text says") {
  const lg::DataFile d = lg::read_data(lio_settle_dir + "/box10000.data");
  CHECK(lio_has(d.title, "settle-box N=10000"));
  CHECK(d.atom_types == 1);
  REQUIRE(d.atoms.size() == 10000);
  CHECK(d.box.lo == Vec3(0, 0, 0));
  CHECK(d.box.hi == Vec3(0.012, 0.012, 0.0323958028));
  CHECK(!d.has_velocities);
  CHECK(!d.has_image);
  // "1 1 0.00204545455 7980 0.00358367826 0.00442094027 0.00584943838" (line 12)
  CHECK(d.atoms[0].id == 1);
  CHECK(d.atoms[0].line == 12);
  CHECK(d.atoms[0].radius == 0.5 * 0.00204545455);
  CHECK(d.atoms[0].density == 7980);
  CHECK(d.atoms[0].position == Vec3(0.00358367826, 0.00442094027, 0.00584943838));
  // "10000 1 0.000363636364 7980 0.00812756089 0.00825407803 0.0188078013"
  CHECK(d.atoms.back().id == 10000);
  CHECK(d.atoms.back().radius == 0.5 * 0.000363636364);
  CHECK(d.atoms.back().position == Vec3(0.00812756089, 0.00825407803, 0.0188078013));
  for (const lg::Atom& a : d.atoms) {
    CHECK((a.position.array() >= d.box.lo.array()).all());
    CHECK((a.position.array() < d.box.hi.array()).all());
  }
  // into a Simulation: the file's density is the material's
  LioSim sim({.dt = 1e-6, .timestep_warning = false});
  const MaterialId steel = sim.add_material({.young = 1e7, .poisson = 0.267, .density = 7980});
  sim.set_domain(lg::domain_of(d.box));
  const auto ids = lg::add_particles(sim, d, {{1, steel}});
  REQUIRE(ids.size() == 10000);
  CHECK(sim.size() == 10000);
  CHECK(ids[0].liggghts == 1);
  CHECK(sim.position(ids[0].particle) == d.atoms[0].position);
  CHECK(sim.mass(ids[9999].particle) ==
        doctest::Approx(4.0 / 3.0 * pi * std::pow(0.5 * 0.000363636364, 3) * 7980).epsilon(1e-14));
  // the same file against a material of another density
  LioSim glass_sim({.dt = 1e-6, .timestep_warning = false});
  const MaterialId glass = glass_sim.add_material({.young = 1e7, .poisson = 0.25, .density = 2500});
  const std::string e = lio_error([&] { (void)lg::add_particles(glass_sim, d, {{1, glass}}); });
  CHECK(lio_has(e, "box10000.data"));
  CHECK(lio_has(e, "line 12 (atom 1, type 1)"));
  CHECK(lio_has(e, "density 7980"));
  CHECK(lio_has(e, "2500"));
  CHECK(glass_sim.size() == 0);
}

// ---- columns, boxes, snapshots ---------------------------------------------------------------

TEST_CASE("LIGGGHTS dump: columns by name in any order, diameter, extra columns, CRLF, TIME") {
  const std::string text =
      "ITEM: UNITS\r\nsi\r\nITEM: TIME\r\n0.25\r\nITEM: TIMESTEP\r\n500\r\nITEM: NUMBER OF ATOMS\r\n2\r\n"
      "ITEM: BOX BOUNDS pp pp ff\r\n-1 1\r\n-2 2\r\n0 3\r\n"
      "ITEM: ATOMS omegaz c_ke vz type diameter z omegax vx y id x vy omegay fz fy fx density\r\n"
      "3 abc 0.3 2 0.002 0.5 1 0.1 -0.5 7 0.25 0.2 2 -1e-3 0 0 2500\r\n"
      "6 xyz 0.6 1 0.004 1.5 4 0.4 0.5 3 -0.25 0.5 5 -2e-3 0 0 7980\r\n";
  std::istringstream in(text);
  lg::DumpReader r(in, "crlf.dump");
  lg::Snapshot s;
  REQUIRE(r.next(s));
  CHECK(s.timestep == 500);
  CHECK(s.time == 0.25);
  CHECK(s.box.boundary == std::array<std::string, 3>{"pp", "pp", "ff"});
  CHECK(s.box.lo == Vec3(-1, -2, 0));
  CHECK(s.box.hi == Vec3(1, 2, 3));
  REQUIRE(s.atoms.size() == 2);
  CHECK(s.has_type);
  CHECK(s.has_velocity);
  CHECK(s.has_angular_velocity);
  CHECK(s.has_force);
  CHECK(s.has_density);
  const lg::Atom& a = s.atoms[0];
  CHECK(a.id == 7);
  CHECK(a.type == 2);
  CHECK(a.position == Vec3(0.25, -0.5, 0.5));
  CHECK(a.velocity == Vec3(0.1, 0.2, 0.3));
  CHECK(a.angular_velocity == Vec3(1, 2, 3));
  CHECK(a.force == Vec3(0, 0, -1e-3));
  CHECK(a.radius == 0.001);
  CHECK(a.density == 2500);
  CHECK(s.atoms[1].id == 3);
  CHECK(s.atoms[1].angular_velocity == Vec3(4, 5, 6));
  CHECK(s.atoms[1].line == 15);
  CHECK(!r.next(s));
  CHECK(r.count() == 1);
}

TEST_CASE("LIGGGHTS dump: scaled coordinates, orthogonal and triclinic boxes") {
  // orthogonal: x = lo + xs (hi - lo)
  std::istringstream a(
      "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n1 3\n-1 1\n0 10\n"
      "ITEM: ATOMS id type xs ys zs radius\n1 1 0.25 0.5 0.75 0.1\n");
  lg::Snapshot s;
  REQUIRE(lg::DumpReader(a, "scaled.dump").next(s));
  CHECK(s.atoms[0].position == Vec3(1.5, 0.0, 7.5));
  // triclinic: the file holds the bounding box (xlo_bound = xlo + min(0, xy, xz, xy + xz), ...);
  // box xlo 0 xhi 2, ylo 0 yhi 4, zlo 0 zhi 8, tilts xy 1, xz -0.5, yz 2
  std::istringstream b(
      "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS xy xz yz pp pp pp\n"
      "-0.5 3 1\n0 6 -0.5\n0 8 2\nITEM: ATOMS id xs ys zs radius\n1 0.5 0.25 0.5 0.1\n");
  REQUIRE(lg::DumpReader(b, "tri.dump").next(s));
  CHECK(s.box.triclinic);
  CHECK(s.box.lo == Vec3(0, 0, 0));
  CHECK(s.box.hi == Vec3(2, 4, 8));
  CHECK(s.box.tilt == Vec3(1, -0.5, 2));
  CHECK(s.box.bound_lo() == Vec3(-0.5, 0, 0));
  CHECK(s.box.bound_hi() == Vec3(3, 6, 8));
  // x = 0 + 0.5*2 + 0.25*1 + 0.5*(-0.5) = 1, y = 0 + 0.25*4 + 0.5*2 = 2, z = 0.5*8 = 4
  CHECK(s.atoms[0].position.isApprox(Vec3(1, 2, 4), 1e-15));
  CHECK(!s.has_type);
  CHECK(s.atoms[0].type == 1);
}

TEST_CASE("LIGGGHTS dump: several snapshots, the last, the n-th, or one after the other") {
  std::string text;
  for (int k = 0; k < 3; ++k)
    text += "ITEM: TIMESTEP\n" + std::to_string(100 * k) + "\nITEM: NUMBER OF ATOMS\n" +
            std::to_string(k + 1) + "\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z radius\n" +
            [&] {
              std::string lines;
              for (int i = 0; i <= k; ++i)
                lines += std::to_string(i + 1) + " 0." + std::to_string(k + 1) + " 0.5 0.5 0.01\n";
              return lines;
            }();
  const std::string path = lio_write_text("three.dump", text);
  const lg::Snapshot last = lg::read_dump(path);
  CHECK(last.timestep == 200);
  CHECK(last.atoms.size() == 3);
  CHECK(last.atoms[2].position.x() == 0.3);
  CHECK(last.source == path);
  const lg::Snapshot second = lg::read_dump(path, 1);
  CHECK(second.timestep == 100);
  CHECK(second.atoms.size() == 2);
  CHECK(second.atoms[1].line == 21);
  lg::DumpReader r(path);
  lg::Snapshot s;
  std::vector<std::int64_t> steps;
  while (r.next(s)) steps.push_back(s.timestep);
  CHECK(steps == std::vector<std::int64_t>{0, 100, 200});
  const std::string e = lio_error([&] { (void)lg::read_dump(path, 3); });
  CHECK(lio_has(e, path));
  CHECK(lio_has(e, "the file holds 3"));
}

// ---- round trips -----------------------------------------------------------------------------

TEST_CASE("LIGGGHTS dump round trip: write_dump -> read_dump gives the particles back exactly") {
  LioSim sim = lio_fixture_sim();
  sim.run(50);  // forces, moved positions: numbers of all 17 digits
  const std::string path = lio_scratch() + "/roundtrip.dump";
  lg::write_dump(path, sim);
  const lg::Snapshot s = lg::read_dump(path);
  CHECK(s.timestep == 50);
  CHECK(s.columns == std::vector<std::string>{"id", "type", "x", "y", "z", "vx", "vy", "vz", "fx", "fy",
                                              "fz", "omegax", "omegay", "omegaz", "radius"});
  CHECK(s.box.lo == Vec3(0, 0, 0));  // the domain
  CHECK(s.box.hi == Vec3(0.012, 0.012, 0.012));
  lio_check_same(sim, s.atoms);
  for (const lg::Atom& a : s.atoms) {
    const ParticleId p{static_cast<std::uint64_t>(a.id - 1)};
    CHECK(a.force == sim.force(p));
    CHECK(a.force.z() < 0);  // gravity
  }
  for (std::size_t k = 1; k < s.atoms.size(); ++k) CHECK(s.atoms[k - 1].id < s.atoms[k].id);
  // and into a new Simulation: the same state
  LioSim again({.dt = 1e-6, .gravity = {0, 0, -9.81}, .timestep_warning = false});
  const MaterialId g = again.add_material({.young = 6.3e10, .poisson = 0.25, .density = 2500});
  const MaterialId st = again.add_material({.young = 2.0e11, .poisson = 0.3, .density = 7980});
  const auto ids = lg::add_particles(again, s, {{1, g}, {2, st}});
  REQUIRE(ids.size() == sim.size());
  for (const lg::IdPair& ip : ids) {
    const ParticleId p{static_cast<std::uint64_t>(ip.liggghts - 1)};
    CHECK(again.position(ip.particle) == sim.position(p));
    CHECK(again.angular_velocity(ip.particle) == sim.angular_velocity(p));
    CHECK(again.mass(ip.particle) == sim.mass(p));
  }
  // written again with the LIGGGHTS ids and types of the map: the same text
  const std::string path2 = lio_scratch() + "/roundtrip2.dump";
  lg::Snapshot s2 = lg::snapshot_of(again, {.types = {{g, 1}, {st, 2}}, .ids = ids});
  s2.timestep = 50;
  for (lg::Atom& a : s2.atoms) a.force = s.atoms[static_cast<std::size_t>(a.id - 1)].force;
  lg::write_dump(path2, s2);
  std::ifstream f1(path), f2(path2);
  std::stringstream t1, t2;
  t1 << f1.rdbuf();
  t2 << f2.rdbuf();
  CHECK(t1.str().substr(t1.str().find("ITEM: ATOMS")) == t2.str().substr(t2.str().find("ITEM: ATOMS")));
}

TEST_CASE("LIGGGHTS dump: a DumpWriter's snapshots read back one after the other") {
  LioSim sim = lio_fixture_sim();
  const std::string path = lio_scratch() + "/series.dump";
  {
    lg::DumpWriter w(path);
    w.add(sim);
    sim.run(10);
    w.add(sim);
    w.close();
  }
  lg::DumpReader r(path);
  lg::Snapshot s;
  REQUIRE(r.next(s));
  CHECK(s.timestep == 0);
  REQUIRE(r.next(s));
  CHECK(s.timestep == 10);
  lio_check_same(sim, s.atoms);
  CHECK(!r.next(s));
}

TEST_CASE("LIGGGHTS data round trip: write_data -> read_data gives the particles back exactly") {
  LioSim sim = lio_fixture_sim();
  sim.run(20);
  const std::string path = lio_scratch() + "/roundtrip.data";
  lg::write_data(path, sim);
  const lg::DataFile d = lg::read_data(path);
  CHECK(d.atom_types == 2);
  CHECK(d.has_velocities);
  CHECK(d.box.lo == Vec3(0, 0, 0));
  CHECK(d.box.hi == Vec3(0.012, 0.012, 0.012));
  lio_check_same(sim, d.atoms);
  for (const lg::Atom& a : d.atoms) CHECK(a.density == (a.type == 2 ? 7980 : 2500));
  // without a domain the box is the spheres' extent
  LioSim free_sim({.dt = 1e-6, .timestep_warning = false});
  const MaterialId m = free_sim.add_material({.young = 1e7, .poisson = 0.3, .density = 1000});
  free_sim.add_particle({.position = {1, 2, 3}, .radius = 0.5, .material = m});
  free_sim.add_particle({.position = {2, 2, 5}, .radius = 0.25, .material = m});
  const lg::DataFile b = lg::data_of(free_sim);
  CHECK(b.box.lo == Vec3(0.5, 1.5, 2.5));
  CHECK(b.box.hi == Vec3(2.25, 2.5, 5.25));
  const lg::DataFile c = lg::read_data(lio_write_text("open.data", lg::data_text(b)));
  CHECK(c.atoms.size() == 2);
  CHECK(c.atoms[1].position == Vec3(2, 2, 5));
  CHECK(c.atoms[1].radius == 0.25);
}

// ---- LIGGGHTS 3.8 read granule's files (tests/data/liggghts) ---------------------------------

TEST_CASE("LIGGGHTS 3.8 read granule's data file and dump; its output reads back to the same particles") {
  // GRANULE_WRITE_LIGGGHTS_FIXTURES=DIR writes granule's two input files for LIGGGHTS there
  // (tests/data/liggghts/README.md says how the LIGGGHTS output was made from them)
  LioSim sim = lio_fixture_sim();
  LioSim moved = lio_fixture_sim();
  moved.run(100);
  if (const char* dir = std::getenv("GRANULE_WRITE_LIGGGHTS_FIXTURES")) {
    lg::write_data(std::string(dir) + "/granule_spheres.data", sim);
    lg::write_dump(std::string(dir) + "/granule_spheres.dump", moved);
  }
  // granule's files as committed are this set-up (the LIGGGHTS output below was made from them)
  lio_check_same(sim, lg::read_data(lio_fixture_dir + "/granule_spheres.data").atoms);
  lio_check_same(moved, lg::read_dump(lio_fixture_dir + "/granule_spheres.dump").atoms);
  // LIGGGHTS' read_data of granule's data file, written back by LIGGGHTS' write_dump (17 digits)
  const lg::Snapshot a = lg::read_dump(lio_fixture_dir + "/liggghts_from_data.dump");
  CHECK(a.timestep == 0);
  CHECK(a.box.lo == Vec3(0, 0, 0));
  CHECK(a.box.hi == Vec3(0.012, 0.012, 0.012));
  CHECK(a.has_density);
  lio_check_same(sim, a.atoms);
  for (const lg::Atom& at : a.atoms) {
    CHECK(at.density == doctest::Approx(at.type == 2 ? 7980.0 : 2500.0).epsilon(1e-14));
    const ParticleId p{static_cast<std::uint64_t>(at.id - 1)};
    CHECK(at.mass == doctest::Approx(sim.mass(p)).epsilon(1e-14));
  }
  // ... and by LIGGGHTS' write_data
  const lg::DataFile d = lg::read_data(lio_fixture_dir + "/liggghts_from_data.data");
  CHECK(d.atom_types == 2);
  CHECK(d.has_velocities);
  lio_check_same(sim, d.atoms);
  LioSim back({.dt = 1e-6, .timestep_warning = false});
  const MaterialId g = back.add_material({.young = 6.3e10, .poisson = 0.25, .density = 2500});
  const MaterialId st = back.add_material({.young = 2.0e11, .poisson = 0.3, .density = 7980});
  CHECK(lg::add_particles(back, d, {{1, g}, {2, st}}).size() == 27);
  // LIGGGHTS' read_dump of granule's dump (after 100 steps), written back by its write_dump
  const lg::Snapshot b = lg::read_dump(lio_fixture_dir + "/liggghts_from_dump.dump");
  lio_check_same(moved, b.atoms);
}

// ---- add_particles ---------------------------------------------------------------------------

TEST_CASE("LIGGGHTS add_particles: type map, ids, file velocities, all or nothing") {
  const std::string path = lio_write_text(
      "two_types.data",
      "two types\n\n4 atoms\n2 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n"
      "Masses\n\n1 1.0\n2 2.0\n\nAtoms # sphere\n\n"
      "10 1 0.1 2500 0.1 0.1 0.1\n20 2 0.1 7980 0.3 0.1 0.1 # a comment\n"
      "30 1 0.2 2500 0.5 0.5 0.5\n40 2 0.2 7980.0000001 0.8 0.8 0.8\n\n"
      "Velocities\n\n40 1 2 3 4 5 6\n10 0 0 -1 0 0 0\n20 0 0 0 0 0 0\n30 0 0 0 0 0 0\n");
  const lg::DataFile d = lg::read_data(path);
  CHECK(d.atoms[3].velocity == Vec3(1, 2, 3));
  CHECK(d.atoms[3].angular_velocity == Vec3(4, 5, 6));
  LioSim sim({.dt = 1e-6, .timestep_warning = false});
  const MaterialId glass = sim.add_material({.young = 1e7, .poisson = 0.25, .density = 2500});
  const MaterialId steel = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 7980});
  const auto ids = lg::add_particles(sim, d, {{1, glass}, {2, steel}});
  REQUIRE(ids.size() == 4);
  CHECK(ids[3].liggghts == 40);
  CHECK(sim.velocity(ids[3].particle) == Vec3(1, 2, 3));
  CHECK(sim.angular_velocity(ids[3].particle) == Vec3(4, 5, 6));
  CHECK(sim.particles().material[sim.index(ids[1].particle)] == to_underlying(steel));
  CHECK(sim.radius(ids[2].particle) == 0.1);
  // without the file's velocities
  LioSim still({.dt = 1e-6, .timestep_warning = false});
  const MaterialId g2 = still.add_material({.young = 1e7, .poisson = 0.25, .density = 2500});
  const MaterialId s2 = still.add_material({.young = 1e7, .poisson = 0.3, .density = 7980});
  const auto ids2 = lg::add_particles(still, d, {{1, g2}, {2, s2}}, {.velocities = false, .angular_velocities = false});
  CHECK(still.velocity(ids2[3].particle) == Vec3::Zero());
  CHECK(still.angular_velocity(ids2[3].particle) == Vec3::Zero());
  // a type without a material: nothing is added
  LioSim one({.dt = 1e-6, .timestep_warning = false});
  const MaterialId only = one.add_material({.young = 1e7, .poisson = 0.25, .density = 2500});
  std::string e = lio_error([&] { (void)lg::add_particles(one, d, {{1, only}}); });
  CHECK(lio_has(e, path));
  CHECK(lio_has(e, "line 17 (atom 20, type 2)"));
  CHECK(lio_has(e, "atom type 2 has no material in the type map"));
  CHECK(one.size() == 0);
  // add_particle refuses the third atom (outside the domain): the first two are taken back
  one.set_domain({{0, 0, 0}, {0.4, 1, 1}});
  const MaterialId heavy = one.add_material({.young = 1e7, .poisson = 0.3, .density = 7980});
  e = lio_error([&] { (void)lg::add_particles(one, d, {{1, only}, {2, heavy}}); });
  CHECK(lio_has(e, "line 18 (atom 30, type 1)"));
  CHECK(lio_has(e, "outside the simulation domain"));
  CHECK(one.size() == 0);
  // a map to a material the simulation lacks
  e = lio_error([&] { (void)lg::add_particles(one, d, {{1, only}, {2, MaterialId{7}}}); });
  CHECK(lio_has(e, "material 7, which the simulation lacks"));
  // the tolerance: 7980.0000001 passes the default (1e-5), not a tight one
  e = lio_error([&] { (void)lg::add_particles(one, d, {{1, only}, {2, heavy}}, {.density_tolerance = 1e-12}); });
  CAPTURE(e);
  CHECK(lio_has(e, "line 19 (atom 40, type 2)"));
  CHECK(lio_has(e, "density 7980.00000009"));
  CHECK(lio_has(e, "differs from material 1's 7980 kg/m^3"));
}

TEST_CASE("LIGGGHTS add_particles: a dump's zero radius, its mass column, its missing velocities") {
  LioSim sim({.dt = 1e-6, .timestep_warning = false});
  const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.25, .density = 1000});
  const std::string head =
      "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n";
  std::string e = lio_error([&] {
    (void)lg::add_particles(sim, lg::read_dump(lio_write_text("r0.dump", head + "ITEM: ATOMS id x y z radius\n1 0.5 0.5 0.5 0.1\n2 0.2 0.2 0.2 0\n")), {{1, m}});
  });
  CHECK(lio_has(e, "r0.dump"));
  CHECK(lio_has(e, "line 11 (atom 2, type 1)"));
  CHECK(lio_has(e, "radius > 0"));
  // mass = 4/3 pi r^3 rho of 1000 kg/m^3 for the first atom, of 2000 for the second
  const double m1 = 4.0 / 3.0 * pi * 1e-3 * 1000, m2 = 4.0 / 3.0 * pi * 1e-3 * 2000;
  const std::string masses = head + "ITEM: ATOMS id x y z radius mass\n1 0.5 0.5 0.5 0.1 " + detail::to_text(m1) +
                             "\n2 0.2 0.2 0.2 0.1 " + detail::to_text(m2) + "\n";
  e = lio_error([&] { (void)lg::add_particles(sim, lg::read_dump(lio_write_text("mass.dump", masses)), {{1, m}}); });
  CHECK(lio_has(e, "line 11 (atom 2, type 1)"));
  CHECK(lio_has(e, "density from its mass"));
  CHECK(sim.size() == 0);
  const auto ids = lg::add_particles(sim, lg::read_dump(lio_write_text("still.dump", head +
                                     "ITEM: ATOMS id x y z radius\n5 0.5 0.5 0.5 0.1\n6 0.2 0.2 0.2 0.1\n")), {{1, m}});
  CHECK(sim.velocity(ids[1].particle) == Vec3::Zero());
  CHECK(ids[1].liggghts == 6);
}

// ---- errors name the file and the line -------------------------------------------------------

TEST_CASE("LIGGGHTS dump errors name the file and the line") {
  const std::string head = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n";
  struct Case {
    const char* name;
    std::string text;
    const char* line;
    const char* what;
  };
  const std::vector<Case> cases = {
      {"malformed.dump", head + "ITEM: ATOMS id x y z radius\n1 0.5 0.5 0.5 0.1\n2 0.5 0.5q 0.5 0.1\n",
       "line 11", "column 'y': '0.5q' is not a number"},
      {"nan.dump", head + "ITEM: ATOMS id x y z radius\n1 0.5 0.5 nan 0.1\n2 0.5 0.5 0.5 0.1\n", "line 10",
       "column 'z': 'nan' is not finite"},
      {"inf.dump", head + "ITEM: ATOMS id x y z radius\n1 0.5 0.5 0.5 0.1\n2 0.5 0.5 0.5 inf\n", "line 11",
       "column 'radius': 'inf' is not finite"},
      {"range.dump", head + "ITEM: ATOMS id x y z radius\n1 0.5 1e400 0.5 0.1\n2 0.5 0.5 0.5 0.1\n", "line 10",
       "column 'y': '1e400' is out of range"},
      {"negative.dump", head + "ITEM: ATOMS id x y z radius\n1 0.5 0.5 0.5 -0.1\n2 0.5 0.5 0.5 0.1\n",
       "line 10", "column 'radius': '-0.1' is negative"},
      {"negdia.dump", head + "ITEM: ATOMS id x y z diameter\n1 0.5 0.5 0.5 0.1\n2 0.5 0.5 0.5 -2\n",
       "line 11", "column 'diameter': '-2' is negative"},
      {"noradius.dump", head + "ITEM: ATOMS id x y z\n1 0.5 0.5 0.5\n2 0.5 0.5 0.5\n", "line 9",
       "no column 'radius' (or 'diameter')"},
      {"noid.dump", head + "ITEM: ATOMS type x y z radius\n1 0.5 0.5 0.5 0.1\n", "line 9", "no column 'id'"},
      {"nopos.dump", head + "ITEM: ATOMS id radius\n1 0.1\n", "line 9", "no positions"},
      {"nopos2.dump", head + "ITEM: ATOMS id x y radius\n1 0.5 0.5 0.1\n", "line 9", "some of the columns x y z but not all"},
      {"partial.dump", head + "ITEM: ATOMS id x y z vx vy radius\n1 0.5 0.5 0.5 0 0 0.1\n", "line 9",
       "vx vy vz but not all three"},
      {"twice.dump", head + "ITEM: ATOMS id x y z radius x\n1 0.5 0.5 0.5 0.1 0.5\n", "line 9",
       "column 'x' twice"},
      {"fewer.dump", head + "ITEM: ATOMS id x y z radius\n1 0.5 0.5 0.5 0.1\n", "line 10",
       "ITEM: NUMBER OF ATOMS says 2, but the ITEM: ATOMS section (line 9) holds 1 atom lines"},
      {"fewer2.dump", head + "ITEM: ATOMS id x y z radius\n1 0.5 0.5 0.5 0.1\n" + head, "line 11",
       "NUMBER OF ATOMS says 2, but the ITEM: ATOMS section (line 9) holds 1"},
      {"more.dump", head + "ITEM: ATOMS id x y z radius\n1 0.5 0.5 0.5 0.1\n2 0.5 0.5 0.5 0.1\n3 0.5 0.5 0.5 0.1\n",
       "line 12", "more atom lines than ITEM: NUMBER OF ATOMS says (2"},
      {"values.dump", head + "ITEM: ATOMS id x y z radius\n1 0.5 0.5 0.5 0.1\n2 0.5 0.5 0.5\n", "line 11",
       "4 values, but ITEM: ATOMS names 5 columns"},
      {"dupid.dump", head + "ITEM: ATOMS id x y z radius\n4 0.5 0.5 0.5 0.1\n4 0.2 0.2 0.2 0.1\n", "line 11",
       "atom id 4 appears twice (also on line 10)"},
      {"badid.dump", head + "ITEM: ATOMS id x y z radius\n1.5 0.5 0.5 0.5 0.1\n2 0.5 0.5 0.5 0.1\n", "line 10",
       "column 'id': '1.5' is not an integer"},
      {"type0.dump", head + "ITEM: ATOMS id type x y z radius\n1 0 0.5 0.5 0.5 0.1\n2 1 0.5 0.5 0.5 0.1\n",
       "line 10", "atom types start at 1"},
      {"noitem.dump", "ITEM: TIMESTEP\n0\nhello\n", "line 3", "expected an 'ITEM:' line, found 'hello'"},
      {"unknown.dump", "ITEM: TIMESTEP\n0\nITEM: BONDS\n", "line 3", "unknown item 'BONDS'"},
      {"nobox.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n0\nITEM: ATOMS id x y z radius\n", "line 5",
       "ITEM: ATOMS before ITEM: BOX BOUNDS"},
      {"box.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 x1\n",
       "line 7", "yhi: 'x1' is not a number"},
      {"boxflag.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS ff pq ff\n", "line 5",
       "boundary flag 'pq'"},
      {"boxorder.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n2 1\n",
       "line 8", "zlo > zhi"},
      {"count.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n-3\n", "line 4",
       "number of atoms: '-3' is not an integer"},
      {"huge.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n99999999999999\n", "line 4",
       "exceeds the limit of 1000000000"},
      {"toobig.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n99999999999999999999999\n", "line 4",
       "is out of range"},
      {"again.dump", "ITEM: TIMESTEP\n0\nITEM: TIMESTEP\n1\n", "line 3", "a second ITEM: TIMESTEP"},
      {"ends.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n", "line 3", "ITEM: NUMBER OF ATOMS is not followed by its value"},
  };
  for (const Case& c : cases) {
    CAPTURE(std::string(c.name));
    const std::string path = lio_write_text(c.name, c.text);
    const std::string e = lio_error([&] { (void)lg::read_dump(path); });
    CAPTURE(e);
    CHECK(lio_has(e, "liggghts dump = " + path));
    CHECK(lio_has(e, std::string(c.line) + ":"));
    CHECK(lio_has(e, c.what));
  }
  // an empty file, a missing file, an over-long line
  CHECK(lio_has(lio_error([&] { (void)lg::read_dump(lio_write_text("empty.dump", "\n\n")); }), "no snapshot in the file"));
  CHECK(lio_has(lio_error([] { (void)lg::read_dump("/nonexistent/granule.dump"); }),
                "/nonexistent/granule.dump: cannot open"));
  const std::string longline = lio_write_text("long.dump", "ITEM: TIMESTEP\n" + std::string(5000, '1') + "\n");
  const std::string e = lio_error([&] { (void)lg::read_dump(longline, lg::ReadLimits{.max_line = 4096}); });
  CHECK(lio_has(e, "long.dump: line 2: longer than 4096 characters"));
}

TEST_CASE("LIGGGHTS data errors name the file and the line") {
  const std::string head = "title\n\n3 atoms\n1 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms\n\n";
  const std::string a1 = "1 1 0.1 2500 0.1 0.1 0.1\n", a2 = "2 1 0.1 2500 0.5 0.5 0.5\n",
                    a3 = "3 1 0.1 2500 0.8 0.8 0.8\n";
  struct Case {
    const char* name;
    std::string text;
    const char* line;
    const char* what;
  };
  const std::vector<Case> cases = {
      {"malformed.data", head + a1 + "2 1 0.1 2500 0.5 0,5 0.5\n" + a3, "line 12", "y: '0,5' is not a number"},
      {"nan.data", head + a1 + a2 + "3 1 0.1 nan 0.8 0.8 0.8\n", "line 13", "density: 'nan' is not finite"},
      {"inf.data", head + a1 + a2 + "3 1 0.1 2500 0.8 -inf 0.8\n", "line 13", "y: '-inf' is not finite"},
      {"negative.data", head + a1 + "2 1 -0.1 2500 0.5 0.5 0.5\n" + a3, "line 12", "diameter: '-0.1' is negative"},
      {"density.data", head + a1 + "2 1 0.1 0 0.5 0.5 0.5\n" + a3, "line 12", "density: '0' must be > 0"},
      {"fewer.data", head + a1 + a2 + "\nVelocities\n\n", "line 13",
       "blank line in the Atoms section after 2 of 3 lines (the header says 3 atoms"},
      {"eof.data", head + a1 + a2, "line 12", "the file ends in the Atoms section after 2 of 3 lines"},
      {"more.data", head + a1 + a2 + a3 + "4 1 0.1 2500 0.3 0.3 0.3\n", "line 14",
       "more lines than the header announces (3 atoms)"},
      {"columns.data", head + a1 + "2 1 0.1 2500 0.5 0.5\n" + a3, "line 12", "has 7 values"},
      {"images.data", head + "1 1 0.1 2500 0.1 0.1 0.1 0 0 0\n" + a2 + a3, "line 12", "image flags on some atom lines only"},
      {"type.data", head + a1 + "2 3 0.1 2500 0.5 0.5 0.5\n" + a3, "line 12", "atom-type 3 outside 1..1"},
      {"id.data", head + a1 + "1 1 0.1 2500 0.5 0.5 0.5\n" + a3, "line 12", "atom-ID 1 appears twice (also on line 11)"},
      {"id0.data", head + "0 1 0.1 2500 0.5 0.5 0.5\n" + a2 + a3, "line 11", "atom-ID must be > 0"},
      {"blank.data", "title\n\n3 atoms\n1 atom types\n\nAtoms\n1 1 0.1 2500 0.1 0.1 0.1\n", "line 7",
       "the line after 'Atoms' must be blank"},
      {"notypes.data", "title\n\n3 atoms\n\nAtoms\n\n", "line 5", "no 'atom types' line"},
      {"header.data", "title\n\n3 atoms\n1 atom types\n0 1 xlo xhi extra\n", "line 5", "unknown header line '0 1 xlo xhi extra'"},
      {"box.data", "title\n\n3 atoms\n1 atom types\n1 0 xlo xhi\n", "line 5", "'xlo xhi' needs lo < hi"},
      {"bonds.data", "title\n\n3 atoms\n2 bonds\n", "line 4", "granule reads atom_style sphere/granular data files"},
      {"section.data", head + a1 + a2 + a3 + "\nBonds\n\n1 1 1 2\n", "line 15", "section 'Bonds' is not read by granule"},
      {"style.data", "title\n\n3 atoms\n1 atom types\n\nAtoms # atomic\n\n", "line 6", "atom style 'atomic'"},
      {"velocity.data", head + a1 + a2 + a3 + "\nVelocities\n\n1 0 0 0 0 0 0\n7 0 0 0 0 0 0\n", "line 18",
       "velocity of atom 7, which the Atoms section lacks"},
      {"velocity2.data", head + a1 + a2 + a3 + "\nVelocities\n\n1 0 0 0 0 0 0\n1 0 0 0 0 0 0\n", "line 18",
       "a second velocity line for atom 1"},
      {"vfirst.data", "title\n\n3 atoms\n1 atom types\n\nVelocities\n\n", "line 6", "Velocities section before the Atoms section"},
      {"noatoms.data", "title\n\n3 atoms\n1 atom types\n\nMasses\n\n1 2500\n", "",
       "the header says 3 atoms, but there is no Atoms section"},
      {"huge.data", "title\n\n99999999999999 atoms\n", "line 3", "exceed the limit of 1000000000"},
  };
  for (const Case& c : cases) {
    CAPTURE(std::string(c.name));
    const std::string path = lio_write_text(c.name, c.text);
    const std::string e = lio_error([&] { (void)lg::read_data(path); });
    CAPTURE(e);
    CHECK(lio_has(e, "liggghts data = " + path));
    CHECK(lio_has(e, std::string(c.line) + ":"));
    CHECK(lio_has(e, c.what));
  }
  CHECK(lio_has(lio_error([] { (void)lg::read_data("/nonexistent/granule.data"); }),
                "/nonexistent/granule.data: cannot open"));
  // accepted: comments, Masses, zero topology counts, blank lines, image flags, a triclinic box
  const lg::DataFile d = lg::read_data(lio_write_text(
      "ok.data", "# title\n\n 2 atoms # count\n0 bonds\n1 atom types\n0 2 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n"
                 "0.5 0 0 xy xz yz\n\n\nMasses\n\n1 1.0\n\n\nAtoms\n\n1 1 0.1 2500 0.1 0.1 0.1 0 0 1\n"
                 "2 1 0.1 2500 0.5 0.5 0.5 0 -1 0\n\n"));
  CHECK(d.atoms.size() == 2);
  CHECK(d.has_image);
  CHECK(d.atoms[0].image == std::array<int, 3>{0, 0, 1});
  CHECK(d.box.triclinic);
  CHECK(d.box.tilt == Vec3(0.5, 0, 0));
  CHECK(d.box.hi == Vec3(2, 1, 1));
}

TEST_CASE("LIGGGHTS writers: an unmapped material or particle is an error") {
  LioSim sim = lio_fixture_sim();
  std::string e = lio_error([&] { (void)lg::snapshot_of(sim, {.types = {{MaterialId{0}, 1}}}); });
  CHECK(lio_has(e, "material 1 has no LIGGGHTS atom type"));
  const std::vector<lg::IdPair> few = {{5, ParticleId{0}}};
  e = lio_error([&] { (void)lg::data_of(sim, {.ids = few}); });
  CHECK(lio_has(e, "particle 1 has no LIGGGHTS id"));
  // types from the map: the data file announces the largest
  const lg::DataFile d = lg::data_of(sim, {.types = {{MaterialId{0}, 3}, {MaterialId{1}, 5}}});
  CHECK(d.atom_types == 5);
}
