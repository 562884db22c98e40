// SPDX-License-Identifier: MIT
// A user History holding heap data (a std::vector) checkpoints through its own write_state /
// read_state: a run stopped and restarted ends where the uninterrupted one does, histories
// included. (Without them the checkpoint refuses it at compile time: compile_fail/
// history_not_storable.cpp.)
#include "recording_spring.hpp"

#include <granule/io/checkpoint.hpp>

#include <doctest/doctest.h>

#include <vector>

using namespace granule;

TEST_CASE("a History with heap data and its own serialisation is checkpointed exactly") {
  using Model = Contact<RecordingSpring<true>>;
  static_assert(!std::is_trivially_copyable_v<Model::History>);
  using Sim = Simulation<Model, VelocityVerlet, VerletList<CellGrid>>;
  const auto make = [] {
    Sim sim({.dt = 1e-6, .gravity = {0, 0, -9.81}, .timestep_warning = false, .kernel = KernelPolicy::scalar});
    const MaterialId m = sim.add_material({.young = 1e7, .poisson = 0.3, .density = 2500});
    sim.set_pair(m, m, {.restitution = 1.0});
    sim.add_wall(Plane{{0, 0, 0}, {0, 0, 1}}, m);
    // two spheres falling onto each other and the floor: pair and wall contacts from the start
    sim.add_particle({.position = {0, 0, 0.99e-3}, .radius = 1e-3, .material = m});
    sim.add_particle({.position = {0, 0, 2.97e-3}, .velocity = {0, 0, -0.05}, .radius = 1e-3, .material = m});
    return sim;
  };
  Sim a = make();
  a.run(3);
  REQUIRE(a.pair_histories().size() == 1);
  REQUIRE(a.wall_histories().entries().size() == 1);
  const std::vector<std::byte> image = checkpoint_bytes(a);
  Sim b = make();
  restore_checkpoint_bytes(b, image);
  a.run(4);
  b.run(4);
  CHECK(b.position(ParticleId{1}) == a.position(ParticleId{1}));
  CHECK(b.velocity(ParticleId{0}) == a.velocity(ParticleId{0}));
  // the recorded overlaps (3 steps before the checkpoint, 4 after) came through the restart
  const auto& ha = a.pair_histories().history(0).n.overlaps;
  CHECK(ha.size() == 7);
  CHECK(b.pair_histories().history(0).n.overlaps == ha);
  CHECK(b.wall_histories().entries()[0].history.n.overlaps == a.wall_histories().entries()[0].history.n.overlaps);
  CHECK(a.wall_histories().entries()[0].history.n.overlaps.size() == 7);
}
