// SPDX-License-Identifier: MIT
// The CSV and VTK writers (io/csv.hpp, io/vtk.hpp, io/output_file.hpp) under write errors: a
// full device (/dev/full) and a file-size limit (RLIMIT_FSIZE, the same errors a full disk gives)
// must throw an Error naming the file, and an atomic write that fails must leave the previous
// complete file in place and no temporary file behind. Also: the angle of repose refuses a polar
// grid larger than ReposeOptions::max_cells before allocating it.
#include <doctest/doctest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <granule/analysis/angle_of_repose.hpp>
#include <granule/granule.hpp>
#include <granule/io/csv.hpp>
#include <granule/io/output_file.hpp>
#include <granule/io/vtk.hpp>
#include <sstream>
#include <string>
#include <vector>

using namespace granule;

namespace {
std::string error_of(auto&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
std::string scratch() {
  const auto d = std::filesystem::temp_directory_path() /
                 ("granule_io_writers_" + std::to_string(static_cast<long long>(::getpid())));
  std::filesystem::create_directories(d);
  return d.string();
}
/// Runs f with the process's file-size limit at `bytes` (writes beyond it fail with EFBIG).
template <class F>
void with_file_size_limit(rlim_t bytes, F&& f) {
  rlimit old{};
  getrlimit(RLIMIT_FSIZE, &old);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit lim = old;
  lim.rlim_cur = bytes;
  REQUIRE(setrlimit(RLIMIT_FSIZE, &lim) == 0);
  try {
    f();
  } catch (...) {
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, old_handler);
    throw;
  }
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, old_handler);
}
}  // namespace

TEST_CASE("CsvWriter on a full device: the error names the file") {
  const std::string e = error_of([] {
    io::CsvWriter w("/dev/full", "a,b", io::OutputFile::Mode::direct);
    for (int i = 0; i < 10000; ++i) w.row({1.5 * i, 2.0});
    w.close();
  });
  CHECK(e.find("/dev/full") != std::string::npos);
  CHECK(e.find("No space left") != std::string::npos);
}

TEST_CASE("an atomic CSV that cannot be completed leaves the previous file, and no temporary") {
  const std::string dir = scratch(), path = dir + "/table.csv";
  {
    io::CsvWriter w(path, "a,b");
    w.row({1, 2});
    w.close();
  }
  const std::string before = slurp(path);
  CHECK(before == "a,b\n1,2\n");
  std::string e;
  with_file_size_limit(4096, [&] {
    e = error_of([&] {
      io::CsvWriter w(path, "a,b");
      for (int i = 0; i < 5000; ++i) w.row({0.1 * i, 0.3 * i});
      w.close();
    });
  });
  CHECK(e.find(path) != std::string::npos);
  CHECK(slurp(path) == before);  // not truncated, not replaced
  CHECK(!std::filesystem::exists(io::OutputFile::temp_name(path)));
  std::filesystem::remove_all(dir);
}

TEST_CASE("VTK files and the collection: write errors name the file, previous files stay") {
  const std::string dir = scratch();
  ParticleStore ps;
  for (int i = 0; i < 2000; ++i)
    ps.push_back(ParticleId{static_cast<std::uint64_t>(i)}, Vec3(1e-3 * i, 0, 0), Vec3::Zero(),
                 Vec3::Zero(), 5e-4, 1, 0);
  const std::string vtu = dir + "/p.vtu";
  io::write_particles_vtu(vtu, ps);
  const std::string before = slurp(vtu);
  CHECK(before.find("</VTKFile>") != std::string::npos);
  std::string e1, e2;
  with_file_size_limit(4096, [&] {
    e1 = error_of([&] { io::write_particles_vtu(vtu, ps, io::VtkEncoding::ascii); });
    io::PvdCollection pvd(dir + "/c.pvd");
    for (int k = 0; k < 200; ++k) pvd.restore(std::vector<io::PvdCollection::Entry>(
                                      200, {0.01 * k, "vtk/particles_00000.vtu", 0}));
    e2 = error_of([&] { pvd.write(); });
  });
  CHECK(e1.find(vtu) != std::string::npos);
  CHECK(slurp(vtu) == before);
  CHECK(e2.find("c.pvd") != std::string::npos);
  CHECK(!std::filesystem::exists(dir + "/c.pvd"));
  CHECK(!std::filesystem::exists(io::OutputFile::temp_name(vtu)));
  std::filesystem::remove_all(dir);
}

TEST_CASE("an OutputFile destroyed without commit leaves nothing behind") {
  const std::string dir = scratch(), path = dir + "/x.txt";
  {
    io::OutputFile f(path);
    f.write("partial");
  }
  CHECK(!std::filesystem::exists(path));
  CHECK(!std::filesystem::exists(io::OutputFile::temp_name(path)));
  io::write_file_atomically(path, "whole\n");
  CHECK(slurp(path) == "whole\n");
  std::filesystem::remove_all(dir);
}

TEST_CASE("the angle of repose refuses a grid beyond max_cells before allocating it") {
  std::vector<double> x, y, z, r;
  for (int i = 0; i < 100; ++i) {
    x.push_back(1e-3 * (i % 10)), y.push_back(1e-3 * (i / 10)), z.push_back(1e-3), r.push_back(5e-4);
  }
  ReposeOptions o;
  o.bin = 1e-15;  // 1e13 bins of the 1 cm heap
  CHECK_THROWS_AS(angle_of_repose(x, y, z, r, 0.0, o), InputError);
  o.bin = 1e-3;
  o.max_cells = 10;  // 8 sectors x 13 bins
  CHECK_THROWS_AS(angle_of_repose(x, y, z, r, 0.0, o), InputError);
  o.max_cells = 1e8;
  CHECK_NOTHROW(angle_of_repose(x, y, z, r, 0.0, o));
}
