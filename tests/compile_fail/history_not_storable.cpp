// SPDX-License-Identifier: MIT
// A History holding heap data (std::vector) without write_state/read_state: a checkpoint would
// store its pointer bytes, so checkpointing a simulation of it must not compile, with a sentence.
#include "../extension/recording_spring.hpp"

#include <granule/io/checkpoint.hpp>

int main() {
  granule::Simulation<granule::Contact<RecordingSpring<false>>, granule::VelocityVerlet,
                      granule::VerletList<granule::CellGrid>>
      sim({.dt = 1e-6});
  (void)granule::checkpoint_bytes(sim);
}
