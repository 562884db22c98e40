// SPDX-License-Identifier: MIT
#pragma once
// Simulation and its engines live in sim/ (the host layer above core/, contact/, the walls, the
// searches and the kernels). This header keeps the include path of earlier versions working; it
// is the one header of core/ that includes upward (tests/layers/check_layers.py allows it by name).
#include <granule/sim/simulation.hpp>
