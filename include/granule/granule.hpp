// SPDX-License-Identifier: MIT
#pragma once
// granule: a header-only, policy-based C++20 library for the discrete element method on spheres.
// This umbrella header includes every public header.
#include <granule/version.hpp>

#include <granule/core/concepts.hpp>
#include <granule/core/contact_store.hpp>
#include <granule/core/error.hpp>
#include <granule/core/field.hpp>
#include <granule/core/materials.hpp>
#include <granule/core/pair_table.hpp>
#include <granule/core/particles.hpp>
#include <granule/sim/simulation.hpp>
#include <granule/core/timestep.hpp>
#include <granule/core/types.hpp>

#include <granule/contact/cdt.hpp>
#include <granule/contact/contact.hpp>
#include <granule/contact/epsd.hpp>
#include <granule/core/contact_geometry.hpp>
#include <granule/contact/hertz.hpp>
#include <granule/contact/hooke.hpp>
#include <granule/contact/mindlin.hpp>
#include <granule/core/mixing.hpp>
#include <granule/contact/no_friction.hpp>
#include <granule/contact/no_rolling.hpp>
#include <granule/core/contact_results.hpp>

#include <granule/integrate/symplectic_euler.hpp>
#include <granule/integrate/velocity_verlet.hpp>

#include <granule/neighbour/brute_force.hpp>
#include <granule/neighbour/cell_grid.hpp>
#include <granule/neighbour/verlet_list.hpp>

#include <granule/geometry/cone_frustum.hpp>
#include <granule/geometry/cylinder.hpp>
#include <granule/geometry/disk.hpp>
#include <granule/geometry/mesh.hpp>
#include <granule/geometry/plane.hpp>
#include <granule/geometry/wall_contact.hpp>
#include <granule/geometry/wall_set.hpp>

#include <granule/analysis/energy.hpp>

#include <granule/insert/mesh_region.hpp>
#include <granule/insert/pack.hpp>
#include <granule/insert/random.hpp>
#include <granule/insert/rate.hpp>
#include <granule/insert/region.hpp>
#include <granule/insert/size_distribution.hpp>

#include <granule/io/stl.hpp>
