// SPDX-License-Identifier: MIT
#pragma once
// The narrow phase of the pair loop: which candidate pairs of a neighbour list touch
// (|x_i - x_j| < r_i + r_j), compacted into a list of candidate numbers. Branch-free: about half
// the candidates of a dense bed touch, so a branch on it would be mispredicted. With AVX-512 the
// test runs 8 candidates at a time (loads of the packed records transposed to batches,
// compress-store of the touching ones); otherwise one at a time. Both give the same list (same
// comparison, same order).
//
// The same test with a margin (|x_i - x_j| < r_i + r_j + margin) builds the near lists the pair
// engine keeps between Verlet-list builds (sim/pair_engine.hpp) and finds the contacts of a
// ranged law (margin = its reach): a margin of 0 is the contact test itself, bit for bit
// (rs + 0.0 == rs).
#include <granule/core/types.hpp>
#include <granule/simd/pair_kernel.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#endif

namespace granule::simd {

/// Tests the pairs pairs[p], p in [begin, end): writes the number of each pair that satisfies
/// |x_i - x_j| < r_i + r_j + margin to out (room for end - begin), in ascending p, and returns
/// their count; calls gap(number) for every other pair. A pair's number is numbers[p], or p itself
/// when `numbers` is null. `kin` holds the packed records (kin_stride doubles: x y z r first).
template <class Gap>
std::size_t close_pairs(const PairIndex* pairs, const std::uint32_t* numbers, std::size_t begin,
                        std::size_t end, const double* kin, double margin, std::uint32_t* out,
                        Gap&& gap) {
  std::size_t cnt = 0, k = begin;
#if defined(__AVX512F__) && defined(__AVX512VL__)
  static_assert(sizeof(PairIndex) == 8 && kin_stride == 12);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m512d vmargin = _mm512_set1_pd(margin);
  for (; k + 8 <= end; k += 8) {
    // the records of the candidates two iterations ahead: a j particle lies anywhere in memory
    for (std::size_t q = k + 16; q < std::min(end, k + 24); ++q) {
      const double* rj = kin + kin_stride * pairs[q].j;
      __builtin_prefetch(rj);
      __builtin_prefetch(rj + 8);
    }
    const double* ra[8];
    const double* rb[8];
    for (std::size_t l = 0; l < 8; ++l) {
      ra[l] = kin + kin_stride * pairs[k + l].i;
      rb[l] = kin + kin_stride * pairs[k + l].j;
    }
    __m512d a[4], b[4];
    load_transpose4x8(ra, a);  // x y z r of the i and the j particles
    load_transpose4x8(rb, b);
    const __m512d dx = _mm512_sub_pd(a[0], b[0]);
    const __m512d dy = _mm512_sub_pd(a[1], b[1]);
    const __m512d dz = _mm512_sub_pd(a[2], b[2]);
    const __m512d rs = _mm512_add_pd(_mm512_add_pd(a[3], b[3]), vmargin);
    // same operation order as the scalar test: (dx*dx + dy*dy) + dz*dz < rs*rs
    const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                     _mm512_mul_pd(dz, dz));
    const __mmask8 touch = _mm512_cmp_pd_mask(d2, _mm512_mul_pd(rs, rs), _CMP_LT_OQ);
    const __m256i ks = numbers != nullptr
                           ? _mm256_loadu_si256(reinterpret_cast<const __m256i*>(numbers + k))
                           : _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), lane);
    _mm256_mask_compressstoreu_epi32(out + cnt, touch, ks);
    cnt += static_cast<std::size_t>(__builtin_popcount(touch));
    for (unsigned gaps = static_cast<unsigned>(~touch) & 0xffu; gaps != 0; gaps &= gaps - 1) {
      const std::size_t q = k + static_cast<std::size_t>(__builtin_ctz(gaps));
      gap(numbers != nullptr ? numbers[q] : static_cast<std::uint32_t>(q));
    }
  }
#endif
  for (; k < end; ++k) {
    const double* a = kin + kin_stride * pairs[k].i;
    const double* b = kin + kin_stride * pairs[k].j;
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    const double rs = a[3] + b[3] + margin;
    const bool touching = dx * dx + dy * dy + dz * dz < rs * rs;
    const auto number = numbers != nullptr ? numbers[k] : static_cast<std::uint32_t>(k);
    out[cnt] = number;
    cnt += touching ? 1 : 0;
    if (!touching) gap(number);
  }
  return cnt;
}

/// The contact test over candidates [begin, end) of a list: close_pairs with margin 0, numbered
/// by position (kept for callers of the first version).
template <class Gap>
std::size_t touching_pairs(const PairIndex* pairs, std::size_t begin, std::size_t end,
                           const double* kin, std::uint32_t* out, Gap&& gap) {
  return close_pairs(pairs, nullptr, begin, end, kin, 0.0, out, static_cast<Gap&&>(gap));
}

}  // namespace granule::simd
