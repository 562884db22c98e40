// SPDX-License-Identifier: MIT
// Particle insertion (granule/insert): a cylinder filled to a solid fraction of 0.3 from a
// split log-normal size distribution, then fed from above at 1 g/s; prints what was inserted.
#include <granule/granule.hpp>

#include <cstdio>

int main() {
  using namespace granule;
  Simulation<Contact<Hertz, Mindlin, Cdt>, VelocityVerlet, VerletList<CellGrid>> sim(
      {.dt = 1.5e-5, .gravity = {0, 0, -9.81}});
  const MaterialId steel = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 7980});
  sim.set_pair(steel, steel, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.1});
  sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, steel);
  sim.add_wall(Cylinder{.base = {0, 0, 0}, .axis = {0, 0, 1}, .radius = 5e-3, .length = 0.04}, steel);

  // README "Inserting particles": from here
  using namespace granule::insert;
  const auto psd = SplitLogNormal::from_quantiles(1.5e-3, 2e-3, 2.8e-3);  // D10/D50/D90 by volume
  const auto classes = equal_volume_classes(psd, 5);                        // d, volume and number fractions
  const auto sizes = Truncated<SplitLogNormal>::by_volume_quantiles(psd, 0.01, 0.99);
  const auto fill = pack_fraction(CylinderRegion{.radius = 5e-3, .length = 0.02}, sizes, 0.3,
                                  {.seed = 1, .gap = 1.001}, spheres_of(sim));  // avoids sim's particles
  add_to(sim, fill.spheres, steel);
  RateInserter feed(BoxRegion{{-3e-3, -3e-3, 0.025}, {3e-3, 3e-3, 0.035}}, sizes,
                    {.mass_rate = 1e-3, .every = 1000, .velocity = {0, 0, -0.2}, .material = steel, .seed = 2});
  sim.run(10000, feed);  // a packet every 1000 steps; feed.deficit() if the region was full
  // to here

  std::printf("%zu classes; packed %zu spheres; after %.2f s: %zu particles\n", classes.size(), fill.spheres.size(),
              sim.time(), sim.size());
}
