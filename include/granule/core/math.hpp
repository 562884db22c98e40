// SPDX-License-Identifier: MIT
#pragma once
// The number vocabulary of the laws. A law is written once, as a template on its number type T,
// and the library runs the same body with T = double (the scalar reference), T = simd::Batch
// (simd::width contacts at once) and T = simd::Pack<N> (N batches interleaved). The body may use
// +, -, *, /, comparisons, Eigen's Vec3T<T> algebra and the functions below, called unqualified
// (inside namespace granule; elsewhere bring them in with using-declarations, e.g.
// `using granule::abs, granule::sqrt;`: with `using namespace granule;` alone, sqrt, abs, pow, exp
// and log of a double are ambiguous with the C library's ::sqrt ...):
//   select(c, a, b)   c ? a : b lane by lane (never `if` on a comparison of T values)
//   sqrt_nonneg(x)    sqrt(x) for x >= 0 (0 for x <= 0)
//   rsqrt(x), rcp(x)  1/sqrt(x), 1/x for x > 0
//   abs, min, max, sqrt, pow(x, double), exp, log
// For double these are the exact library functions. For batches sqrt_nonneg, rsqrt and rcp are
// within a few ulps (with AVX-512 the divider-free estimates of simd/fast_math.hpp, refined by
// Newton steps; elsewhere exact), so a law written with rsqrt instead of a division or a root
// runs without the divider on every instruction set. The other functions are xsimd's.
#include <granule/simd/batch.hpp>
#include <granule/simd/fast_math.hpp>
#include <granule/simd/pack.hpp>

#include <algorithm>
#include <cmath>

namespace granule {

// ---- T = double ---------------------------------------------------------------------------
/// select(c, a, b) = c ? a : b, without a branch on a T comparison in generic code.
inline double select(bool c, double a, double b) { return c ? a : b; }
inline double sqrt_nonneg(double x) { return x > 0.0 ? std::sqrt(x) : 0.0; }
inline double rsqrt(double x) { return 1.0 / std::sqrt(x); }
inline double rcp(double x) { return 1.0 / x; }
inline double abs(double x) { return std::abs(x); }
inline double sqrt(double x) { return std::sqrt(x); }
inline double min(double a, double b) { return std::min(a, b); }
inline double max(double a, double b) { return std::max(a, b); }
inline double pow(double x, double e) { return std::pow(x, e); }
inline double exp(double x) { return std::exp(x); }
inline double log(double x) { return std::log(x); }

// ---- T = simd::Batch (non-templates: preferred over xsimd's templates found by ADL) ---------
inline simd::Batch select(const simd::BatchBool& c, const simd::Batch& a, const simd::Batch& b) {
  return xsimd::select(c, a, b);
}
inline simd::Batch sqrt_nonneg(const simd::Batch& x) { return simd::sqrt_nonneg(x); }
inline simd::Batch rsqrt(const simd::Batch& x) { return simd::rsqrt(x); }
inline simd::Batch rcp(const simd::Batch& x) { return simd::rcp(x); }
inline simd::Batch abs(const simd::Batch& x) { return xsimd::abs(x); }
inline simd::Batch sqrt(const simd::Batch& x) { return xsimd::sqrt(x); }
inline simd::Batch min(const simd::Batch& a, const simd::Batch& b) { return xsimd::min(a, b); }
inline simd::Batch max(const simd::Batch& a, const simd::Batch& b) { return xsimd::max(a, b); }
inline simd::Batch pow(const simd::Batch& x, double e) { return simd::batch_pow(x, e); }
inline simd::Batch log(const simd::Batch& x) { return simd::batch_log(x); }
inline simd::Batch exp(const simd::Batch& x) { return xsimd::exp(x); }

// T = simd::Pack<N>: the same names in granule::simd (pack.hpp), found by argument-dependent
// lookup.
using simd::Pack;

}  // namespace granule
