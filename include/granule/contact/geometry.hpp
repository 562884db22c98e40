// SPDX-License-Identifier: MIT
#pragma once
// the contact geometry (ContactGeometry, pair_geometry, wall_geometry) lives in core/ (the vocabulary every layer above uses); this header keeps the
// contact/ include path of earlier versions working.
#include <granule/core/contact_geometry.hpp>
