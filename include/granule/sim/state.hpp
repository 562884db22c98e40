// SPDX-License-Identifier: MIT
#pragma once
// The physical state of a Simulation in one object: what the next step depends on besides the
// policies (the walls and the neighbour search keep their own state) and the configuration.
// A checkpoint is this object, the walls, the search and Config's dt and gravity, read and
// written by one visitor (io/checkpoint.hpp: SimulationAccess::serialize). Everything else the
// host and its engines hold is a cache, rebuilt from this state (thread chunks, near lists,
// plane and revolved-wall lists, the kinematic records, the pair-parameter table).
#include <granule/core/contact_store.hpp>
#include <granule/core/materials.hpp>
#include <granule/core/pair_table.hpp>
#include <granule/core/particles.hpp>
#include <granule/sim/config.hpp>

#include <cstdint>
#include <vector>

namespace granule {

template <class History>
struct SimState {
  ParticleStore particles;
  MaterialTable materials;
  PairContactStore<History> pair_histories;
  WallContactStore<History> wall_histories;
  double time = 0.0;         ///< [s]
  double time_offset = 0.0;  ///< time = steps dt + time_offset (dt may change mid-run) [s]
  std::uint64_t steps = 0;
  std::uint64_t next_id = 0;  ///< the id the next add_particle hands out
  std::size_t pair_contacts = 0, wall_contacts = 0;  ///< contacts of the last force evaluation
  Domain domain{};
  bool has_domain = false;
  std::vector<LostParticle> lost;
  // what the next step must do first
  bool params_dirty = true;  ///< a material pair or wall was added: rebuild the pair table
  bool needs_setup = true;   ///< particles were added: the set-up force pass runs
  bool dt_checked = false;   ///< the time step was checked against the Rayleigh time
  bool warned = false;       ///< that check's warning was printed

  /// The flags in one byte (checkpoint layout: bit 0 params_dirty, 1 needs_setup, 2 dt_checked,
  /// 3 warned).
  std::uint8_t flags() const {
    return static_cast<std::uint8_t>((params_dirty ? 1 : 0) | (needs_setup ? 2 : 0) | (dt_checked ? 4 : 0) |
                                     (warned ? 8 : 0));
  }
  void set_flags(std::uint8_t f) {
    params_dirty = (f & 1) != 0, needs_setup = (f & 2) != 0, dt_checked = (f & 4) != 0, warned = (f & 8) != 0;
  }
};

/// What one force evaluation reads, handed by the host to its pair and wall engines.
template <class Model>
struct ForcePass {
  ParticleStore& ps;
  double* kin;       ///< the kinematic records (simd/records.hpp), simd::kin_stride per particle
  bool kin_packed;   ///< kin already holds the current state (written by the integrator's drift)
  const Model& model;
  const PairTable<typename Model::Params>& params;
  const Config& cfg;
  bool batched;      ///< the batched kernel runs (Simulation::kernel_in_use() == simd)
};

}  // namespace granule
