// SPDX-License-Identifier: MIT
#pragma once
// KernelPolicy: which pair and wall kernel a Simulation runs. `scalar` is the reference (one
// contact at a time through Model::evaluate with T = double); `simd` evaluates simd::width
// contacts at once through the same evaluate with T = simd::Batch, taken when the model is a
// BatchedContactModel (core/concepts.hpp; otherwise the scalar kernel runs, with a one-time
// warning, and Simulation::kernel_in_use() says so). Both give the same contacts and forces to
// round-off (tests/unit/test_batched_laws.cpp, test_fast_paths.cpp).
#include <string_view>

namespace granule {

enum class KernelPolicy { scalar, simd };

/// "scalar" or "simd" (for logs and reports: `to_string(sim.kernel_in_use())`).
constexpr std::string_view to_string(KernelPolicy k) { return k == KernelPolicy::simd ? "simd" : "scalar"; }

}  // namespace granule
