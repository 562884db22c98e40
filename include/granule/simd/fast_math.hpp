// SPDX-License-Identifier: MIT
#pragma once
// Reciprocal and reciprocal square root of a batch without the divider: the pair kernel is
// otherwise bound by vsqrtpd/vdivpd (6 square roots and 7 divisions per contact batch, each
// 16-32 cycles per zmm on current Intel cores: bench/README.md). With AVX-512 the
// 14-bit hardware estimates (vrcp14pd, vrsqrt14pd) are refined by two Newton-Raphson steps:
// the relative error goes 2^-14 -> 2^-28 -> 2^-53 (quadratic convergence), i.e. the result is
// within a few ulps of 1/x and 1/sqrt(x), not correctly rounded. Other ISAs compute 1/x and
// 1/sqrt(x) exactly. The scalar laws are the reference; the batched kernel that uses these is
// tested against them to 1e-11 (tests/unit/test_fast_paths.cpp; the kernels' round-off is ~1e-13).
// Arguments must be finite and > 0 (sqrt_nonneg: >= 0; callers guard zeros with select()).
#include <granule/simd/batch.hpp>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace granule::simd {

namespace detail {
#if defined(__AVX512F__)
inline __m512d rcp_nr(__m512d v) {
  const __m512d one = _mm512_set1_pd(1.0);
  __m512d y = _mm512_rcp14_pd(v);
  for (int it = 0; it < 2; ++it) {
    const __m512d e = _mm512_fnmadd_pd(v, y, one);  // 1 - x y
    y = _mm512_fmadd_pd(y, e, y);                   // y (1 + e) = y (2 - x y)
  }
  return y;
}
inline __m512d rsqrt_nr(__m512d v) {
  const __m512d half_x = _mm512_mul_pd(v, _mm512_set1_pd(0.5));
  const __m512d three_halves = _mm512_set1_pd(1.5);
  __m512d y = _mm512_rsqrt14_pd(v);
  for (int it = 0; it < 2; ++it) {
    const __m512d yy = _mm512_mul_pd(y, y);
    y = _mm512_mul_pd(y, _mm512_fnmadd_pd(half_x, yy, three_halves));  // y (3/2 - x y^2 / 2)
  }
  return y;
}
#endif
// The estimates treat subnormal inputs as zero (infinite results); inputs below 2^-900 are
// scaled by an exact power of two first and the result scaled back (e.g. the squared
// tangential displacement of a particle at rest, ~1e-309 m^2, occurs in settled beds).
inline constexpr double tiny = 0x1p-900;
}  // namespace detail

/// ~1 / x for x > 0 (a few ulps; +inf where 1/x overflows).
inline Batch rcp(const Batch& x) {
#if defined(__AVX512F__)
  if constexpr (width == 8) {
    const auto small = x < Batch(detail::tiny);
    const Batch xs = xsimd::select(small, x * Batch(0x1p1000), x);
    const Batch y = Batch(detail::rcp_nr(xs));
    return xsimd::select(small, y * Batch(0x1p500) * Batch(0x1p500), y);
  }
#endif
  return Batch(1.0) / x;
}

/// ~a / b for b > 0 (a few ulps): a * rcp(b), with both scaled when b is tiny, so that a
/// quotient that is finite stays finite (0 / tiny = 0).
inline Batch divide(const Batch& a, const Batch& b) {
#if defined(__AVX512F__)
  if constexpr (width == 8) {
    const auto small = b < Batch(detail::tiny);
    const Batch bs = xsimd::select(small, b * Batch(0x1p900), b);
    const Batch as = xsimd::select(small, a * Batch(0x1p900), a);
    return as * Batch(detail::rcp_nr(bs));
  }
#endif
  return a / b;
}

/// ~1 / sqrt(x) for x > 0 (a few ulps).
inline Batch rsqrt(const Batch& x) {
#if defined(__AVX512F__)
  if constexpr (width == 8) {
    const auto small = x < Batch(detail::tiny);
    const Batch xs = xsimd::select(small, x * Batch(0x1p1000), x);
    const Batch y = Batch(detail::rsqrt_nr(xs));
    return xsimd::select(small, y * Batch(0x1p500), y);
  }
#endif
  return Batch(1.0) / xsimd::sqrt(x);
}

/// sqrt(x) for x >= 0 (a few ulps) as x / sqrt(x); 0 for x = 0.
inline Batch sqrt_nonneg(const Batch& x) {
#if defined(__AVX512F__)
  if constexpr (width == 8) return xsimd::select(x > Batch(0.0), x * rsqrt(x), Batch(0.0));
#endif
  return xsimd::sqrt(x);
}

}  // namespace granule::simd
