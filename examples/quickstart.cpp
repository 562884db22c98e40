// SPDX-License-Identifier: MIT
// Quick start: 400 steel spheres poured into a cylinder; the time step from the Rayleigh time,
// ParaView output every 5 ms (quickstart_out/particles_NNN.vtu), the kinetic energy printed.
#include <granule/granule.hpp>

#include <cstdio>
#include <filesystem>

int main() {
  using namespace granule;
  using Model = Contact<Hertz, Mindlin, Cdt>;  // normal, tangential, rolling law
  Simulation<Model, VelocityVerlet, VerletList<CellGrid>> sim({.dt = 1e-6, .gravity = {0, 0, -9.81}});
  // a softened steel (E 1e7 Pa instead of 2e11, as DEM calibrations do: a 140x longer time step)
  const MaterialId steel = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 7980});
  sim.set_pair(steel, steel, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.1});
  sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, steel);  // the floor
  sim.add_wall(Cylinder{.base = {0, 0, 0}, .axis = {0, 0, 1}, .radius = 0.01, .length = 0.05}, steel);
  // a loose lattice of spheres of 0.6-0.9 mm radius above the floor
  int n = 0;
  for (int k = 0; k < 16; ++k)
    for (int j = -3; j <= 3; ++j)
      for (int i = -3; i <= 3; ++i) {
        if (i * i + j * j > 10 || n == 400) continue;
        const int size_class = ((i + 2 * j + 3 * k) % 4 + 4) % 4;  // four sizes, mixed
        const double r = 0.6e-3 + 0.1e-3 * size_class;
        sim.add_particle({.position = {2.2e-3 * i, 2.2e-3 * j, 2e-3 + 2.2e-3 * k}, .radius = r, .material = steel});
        ++n;
      }
  // the time step: a fifth of the Rayleigh time of the smallest sphere (LIGGGHTS' rule of thumb)
  sim.set_dt(0.2 * sim.rayleigh_time());
  std::printf("%zu spheres, Rayleigh time %.3g s, dt %.3g s\n", sim.size(), sim.rayleigh_time(), sim.dt());

  std::filesystem::create_directories("quickstart_out");
  const auto every = static_cast<std::uint64_t>(5e-3 / sim.dt());
  for (int frame = 0; frame <= 40; ++frame) {  // 0.2 s
    char name[64];
    std::snprintf(name, sizeof name, "quickstart_out/particles_%03d.vtu", frame);
    io::write_particles_vtu(name, sim.particles());  // open the series in ParaView
    if (frame % 8 == 0)
      std::printf("t = %.3f s  kinetic energy %.3e J  contacts %zu\n", sim.time(), kinetic_energy(sim.particles()),
                  sim.pair_contact_count() + sim.wall_contact_count());
    sim.run(every);
  }
  std::printf("settled: highest sphere top at %.2f mm; frames in quickstart_out/\n", [&] {
    double top = 0;
    for (std::size_t i = 0; i < sim.size(); ++i)
      top = std::max(top, sim.particles().position.get(i).z() + sim.particles().radius[i]);
    return top * 1e3;
  }());
}
