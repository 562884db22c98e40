// SPDX-License-Identifier: MIT
// settle_box: the LIGGGHTS settle-box speed reference (LIGGGHTS 3.8 reference run, bench/data/README.md) as a plain
// program. Reads the settled bed's LIGGGHTS text dump (dump custom, columns by name: id x y z vx vy vz radius),
// starts from those positions and velocities (zero spin, no contact history), puts the five
// plane walls of the box (x = 0, x = L, y = 0, y = L, z = 0), runs M steps of the anchor's model
// (Hertz limitForce on + Mindlin + CDT, tangential damping on; E 1e7 Pa, nu 0.267, rho 7980,
// e 0.3, mu 0.5, mu_r 0.5; dt 5e-6 s, skin 0.2 mm, g 9.81 along -z) and prints
//   particles=N steps=M threads=T us_per_particle_step=X coordination=Z
// X = wall time of the M steps / (N M); Z = 2 x sphere-sphere contacts / N at the end.
// Extra diagnostics (energies, wall contacts, list builds, peak memory) go to stderr.
//
// usage: settle_box --data FILE [--steps M] [--threads T] [--reorder K] [--scalar] [--uniform-cells]
//                   [--near F] [--tile]
// --tile: the bed tiled 2 x 2 in x and y, mirrored across the seams (bench_step's 200k bed is
// box50000_settled.txt tiled so), in a box twice as wide and deep.
#include <granule/granule.hpp>

#include "bench_support.hpp"

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using granule::bench::Atom;
using granule::bench::Dump;

/// The dump reader shared with the benchmarks (the library's, io/liggghts.hpp: it names the file
/// and line of what it cannot read), plus refusing an empty bed.
Dump read_dump(const std::string& path) {
  Dump d = granule::bench::read_dump(path);
  if (d.atoms.empty()) throw std::runtime_error("no atoms in " + path);
  return d;
}

long peak_rss_kib() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  return -1;
}

/// CPU time of the whole process (all threads) [s].
double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace granule;
  std::string data;
  long steps = 2000;
  int threads = 1;
  int reorder = -1;
  bool scalar = false;
  bool uniform_cells = false;
  double near = -1.0;
  bool tile = false;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto next = [&]() -> std::string {
      if (a + 1 >= argc) throw std::runtime_error(arg + " needs a value");
      return argv[++a];
    };
    if (arg == "--data")
      data = next();
    else if (arg == "--steps")
      steps = std::stol(next());
    else if (arg == "--threads")
      threads = std::stoi(next());
    else if (arg == "--reorder")
      reorder = std::stoi(next());
    else if (arg == "--scalar")
      scalar = true;
    else if (arg == "--uniform-cells")
      uniform_cells = true;
    else if (arg == "--near")
      near = std::stod(next());
    else if (arg == "--tile")
      tile = true;
    else {
      std::fprintf(stderr,
                   "usage: settle_box --data FILE [--steps M] [--threads T] [--reorder K] "
                   "[--scalar] [--uniform-cells] [--near F] [--tile]\n");
      return 2;
    }
  }
  if (data.empty()) {
    std::fprintf(stderr, "settle_box: --data FILE is required\n");
    return 2;
  }
  Dump d;
  try {
    d = read_dump(data);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "settle_box: %s\n", e.what());
    return 1;
  }
  if (tile) granule::bench::tile_mirrored(d);  // bench_step's 200k bed from the 50k dump

  using Model = Contact<Hertz, Mindlin, Cdt>;
  Model model;
  model.normal.limit_force = true;         // limitForce on
  model.normal.tangential_damping = true;  // LIGGGHTS default
  Config cfg{.dt = 5.0e-6, .gravity = {0, 0, -9.81}};
  cfg.threads = threads;
  if (reorder >= 0) cfg.reorder_interval = reorder;
  if (near >= 0.0) cfg.near_fraction = near;
  cfg.kernel = scalar ? KernelPolicy::scalar : KernelPolicy::simd;
  CellGrid grid;
  grid.size_aware = !uniform_cells;  // same pairs, built faster for the 1:5.6 PSD
  Simulation<Model, VelocityVerlet, VerletList<CellGrid>> sim(cfg, model, {},
                                                              VerletList<CellGrid>(0.2e-3, grid));
  const MaterialId steel = sim.add_material({.young = 1.0e7, .poisson = 0.267, .density = 7980});
  sim.set_pair(steel, steel, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.5});
  const double lx = d.hi[0], ly = d.hi[1];
  sim.add_wall(Plane{{d.lo[0], 0, 0}, {1, 0, 0}}, steel);
  sim.add_wall(Plane{{lx, 0, 0}, {-1, 0, 0}}, steel);
  sim.add_wall(Plane{{0, d.lo[1], 0}, {0, 1, 0}}, steel);
  sim.add_wall(Plane{{0, ly, 0}, {0, -1, 0}}, steel);
  sim.add_wall(Plane{{0, 0, d.lo[2]}, {0, 0, 1}}, steel);
  for (const Atom& a : d.atoms)
    sim.add_particle({.position = {a.x, a.y, a.z}, .velocity = {a.vx, a.vy, a.vz},
                      .angular_velocity = {0, 0, 0}, .radius = a.r, .material = steel});

  const double c0 = cpu_seconds();
  const auto t0 = std::chrono::steady_clock::now();
  sim.run(static_cast<std::uint64_t>(steps));
  const auto t1 = std::chrono::steady_clock::now();
  const double cpu = cpu_seconds() - c0;
  const double secs = std::chrono::duration<double>(t1 - t0).count();
  const double n = static_cast<double>(sim.size());
  const double us = secs * 1e6 / (n * static_cast<double>(steps));
  const double z = 2.0 * static_cast<double>(sim.pair_contact_count()) / n;
  std::printf("particles=%zu steps=%ld threads=%d us_per_particle_step=%.4f coordination=%.3f\n",
              sim.size(), steps, threads, us, z);
  std::fprintf(stderr,
               "settle_box: ke=%.6e rke=%.6e wall_contacts=%zu candidate_pairs=%zu "
               "list_builds=%zu near_pairs=%zu near_builds=%zu peak_rss_kib=%ld wall_s=%.3f "
               "cpu_s=%.3f\n",
               translational_kinetic_energy(sim.particles()),
               rotational_kinetic_energy(sim.particles()), sim.wall_contact_count(),
               sim.search().pairs().size(), sim.search().builds(), sim.near_pair_count(),
               sim.near_list_builds(), peak_rss_kib(), secs, cpu);
  return 0;
}
