// SPDX-License-Identifier: MIT
#pragma once
// granule: a header-only, policy-based C++20 library for the discrete element method on spheres.
// This umbrella header includes every public header, layer by layer (tests/layers/check_layers.py
// checks that none is missing). The headers that only forward an earlier include path to its
// new place (contact/geometry.hpp, contact/math.hpp, contact/mixing.hpp, contact/results.hpp,
// core/simulation.hpp, integrate/fused_drift.hpp) are left out: their targets are here.
// A program that wants less compile time includes the headers it uses instead (a contact law
// and the Simulation: <granule/contact/hertz.hpp>, <granule/sim/simulation.hpp>, ...).
#include <granule/version.hpp>

// numbers and threads
#include <granule/parallel/omp.hpp>
#include <granule/simd/batch.hpp>
#include <granule/simd/fast_math.hpp>
#include <granule/simd/pack.hpp>

// vocabulary: types, fields, particles, materials, contact geometry and results, concepts
#include <granule/core/concepts.hpp>
#include <granule/core/contact_geometry.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/contact_store.hpp>
#include <granule/core/error.hpp>
#include <granule/core/field.hpp>
#include <granule/core/fused_drift.hpp>
#include <granule/core/materials.hpp>
#include <granule/core/math.hpp>
#include <granule/core/mixing.hpp>
#include <granule/core/pair_table.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/timestep.hpp>
#include <granule/core/types.hpp>
#include <granule/simd/kernel_policy.hpp>
#include <granule/simd/records.hpp>

// contact laws
#include <granule/contact/cdt.hpp>
#include <granule/contact/contact.hpp>
#include <granule/contact/epsd.hpp>
#include <granule/contact/hertz.hpp>
#include <granule/contact/hooke.hpp>
#include <granule/contact/jkr.hpp>
#include <granule/contact/mindlin.hpp>
#include <granule/contact/no_cohesion.hpp>
#include <granule/contact/no_friction.hpp>
#include <granule/contact/no_rolling.hpp>
#include <granule/contact/sjkr.hpp>
#include <granule/io/stl.hpp>

// policies: integrators, neighbour searches, walls, the batched kernels
#include <granule/geometry/cone_frustum.hpp>
#include <granule/geometry/cylinder.hpp>
#include <granule/geometry/disk.hpp>
#include <granule/geometry/mesh.hpp>
#include <granule/geometry/plane.hpp>
#include <granule/geometry/revolved_segment.hpp>
#include <granule/geometry/wall_contact.hpp>
#include <granule/geometry/wall_set.hpp>
#include <granule/integrate/symplectic_euler.hpp>
#include <granule/integrate/velocity_verlet.hpp>
#include <granule/neighbour/brute_force.hpp>
#include <granule/neighbour/cell_grid.hpp>
#include <granule/neighbour/spatial_order.hpp>
#include <granule/neighbour/verlet_list.hpp>
#include <granule/simd/narrow_phase.hpp>
#include <granule/simd/pair_kernel.hpp>

// the host: Simulation and its engines
#include <granule/sim/config.hpp>
#include <granule/sim/force_buffers.hpp>
#include <granule/sim/guards.hpp>
#include <granule/sim/pair_engine.hpp>
#include <granule/sim/simulation.hpp>
#include <granule/sim/state.hpp>
#include <granule/sim/wall_engine.hpp>

// tools: checkpoints, output files, measurements
#include <granule/analysis/angle_of_repose.hpp>
#include <granule/analysis/energy.hpp>
#include <granule/analysis/mass_flow.hpp>
#include <granule/io/checkpoint.hpp>
#include <granule/io/csv.hpp>
#include <granule/io/liggghts.hpp>
#include <granule/io/output_file.hpp>
#include <granule/io/vtk.hpp>

// tools: particle insertion (size distributions, regions, packing, rate insertion)
#include <granule/insert/mesh_region.hpp>
#include <granule/insert/pack.hpp>
#include <granule/insert/random.hpp>
#include <granule/insert/rate.hpp>
#include <granule/insert/region.hpp>
#include <granule/insert/size_distribution.hpp>
