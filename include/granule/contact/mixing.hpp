// SPDX-License-Identifier: MIT
#pragma once
// the mixing rules of material pairs (effective Young's modulus, ...) lives in core/ (the vocabulary every layer above uses); this header keeps the
// contact/ include path of earlier versions working.
#include <granule/core/mixing.hpp>
