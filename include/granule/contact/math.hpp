// SPDX-License-Identifier: MIT
#pragma once
// the laws' number vocabulary (select, sqrt_nonneg, rsqrt, ...) lives in core/ (the vocabulary every layer above uses); this header keeps the
// contact/ include path of earlier versions working.
#include <granule/core/math.hpp>
