// SPDX-License-Identifier: MIT
#pragma once
// FusedDrift and DriftExtent are part of the vocabulary (core/fused_drift.hpp): the
// FusedDriftIntegrator capability of core/concepts.hpp names them.
#include <granule/core/fused_drift.hpp>
