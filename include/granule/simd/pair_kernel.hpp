// SPDX-License-Identifier: MIT
#pragma once
// The batched kernel's machinery: it evaluates simd::width sphere-sphere or sphere-wall contacts
// at once (or N x simd::width as one simd::Pack<N>) by loading the particles' state per lane
// from the packed records, building the geometry with the one generic formula of
// core/contact_geometry.hpp, moving the contacts' states between their stores and the lanes, and
// running the model's own evaluate() with the number type simd::Batch (or simd::Pack<N>). No
// physics is restated here: every force, torque and contact quantity comes from the laws and
// the geometry, which the scalar reference runs with T = double.
//
// A model runs here when it is a BatchedContactModel (core/concepts.hpp): its state is a
// template State<T> of numbers, so State<double> is K doubles per contact and State<Batch> K
// batches; load_states / store_states transpose between the two (with AVX-512 one masked load
// or store per lane and a register transpose).
#include <granule/contact/contact.hpp>
#include <granule/core/contact_geometry.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/concepts.hpp>
#include <granule/core/particles.hpp>
#include <granule/parallel/omp.hpp>
#include <granule/simd/batch.hpp>
#include <granule/simd/fast_math.hpp>
#include <granule/simd/pack.hpp>
#include <granule/simd/records.hpp>

#include <concepts>
#include <cstddef>
#include <new>
#include <type_traits>
#include <utility>

#if defined(__AVX512F__) || defined(__AVX2__)
#include <immintrin.h>
#endif

namespace granule::simd {

/// A batch from width scalars f(0), f(1), ... (built in registers: a store of scalars followed by
/// a wide load would stall on store forwarding).
template <class F, std::size_t... L>
inline Batch make_batch(F&& f, std::index_sequence<L...>) {
  return Batch{static_cast<double>(f(L))...};
}
template <class F>
inline Batch make_batch(F&& f) {
  return make_batch(f, std::make_index_sequence<width>{});
}


#if defined(__AVX512F__)
/// 8 x 8 transpose: out[l][c] = r_c[l] (two unpack stages then one cross-lane stage).
inline void transpose8(__m512d r0, __m512d r1, __m512d r2, __m512d r3, __m512d r4, __m512d r5,
                       __m512d r6, __m512d r7, __m512d* out) {
  // a01 = [r0_0 r1_0 r0_2 r1_2 r0_4 r1_4 r0_6 r1_6], b01 = the odd columns, etc.
  const __m512d a01 = _mm512_unpacklo_pd(r0, r1), b01 = _mm512_unpackhi_pd(r0, r1);
  const __m512d a23 = _mm512_unpacklo_pd(r2, r3), b23 = _mm512_unpackhi_pd(r2, r3);
  const __m512d a45 = _mm512_unpacklo_pd(r4, r5), b45 = _mm512_unpackhi_pd(r4, r5);
  const __m512d a67 = _mm512_unpacklo_pd(r6, r7), b67 = _mm512_unpackhi_pd(r6, r7);
  // columns (c, c + 2) of rows 0-3: [r0_c r1_c r2_c r3_c | r0_c+2 r1_c+2 r2_c+2 r3_c+2]
  const __m512i lo = _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11);
  const __m512i hi = _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15);
  const __m512d c02 = _mm512_permutex2var_pd(a01, lo, a23), c46 = _mm512_permutex2var_pd(a01, hi, a23);
  const __m512d c13 = _mm512_permutex2var_pd(b01, lo, b23), c57 = _mm512_permutex2var_pd(b01, hi, b23);
  const __m512d d02 = _mm512_permutex2var_pd(a45, lo, a67), d46 = _mm512_permutex2var_pd(a45, hi, a67);
  const __m512d d13 = _mm512_permutex2var_pd(b45, lo, b67), d57 = _mm512_permutex2var_pd(b45, hi, b67);
  // column c = first halves of c.. and d.. ; column c + 2 = second halves
  const __m512i first = _mm512_setr_epi64(0, 1, 2, 3, 8, 9, 10, 11);
  const __m512i second = _mm512_setr_epi64(4, 5, 6, 7, 12, 13, 14, 15);
  out[0] = _mm512_permutex2var_pd(c02, first, d02);
  out[2] = _mm512_permutex2var_pd(c02, second, d02);
  out[4] = _mm512_permutex2var_pd(c46, first, d46);
  out[6] = _mm512_permutex2var_pd(c46, second, d46);
  out[1] = _mm512_permutex2var_pd(c13, first, d13);
  out[3] = _mm512_permutex2var_pd(c13, second, d13);
  out[5] = _mm512_permutex2var_pd(c57, first, d57);
  out[7] = _mm512_permutex2var_pd(c57, second, d57);
}
#endif

#if defined(__AVX512F__)
/// Eight rows of four doubles as four batches: out[c][l] = rows[l][c] (12 shuffles).
[[gnu::always_inline]] inline void transpose4x8(const __m256d* rows, __m512d* out) {
  const __m512d t0 = _mm512_insertf64x4(_mm512_castpd256_pd512(rows[0]), rows[4], 1);
  const __m512d t1 = _mm512_insertf64x4(_mm512_castpd256_pd512(rows[1]), rows[5], 1);
  const __m512d t2 = _mm512_insertf64x4(_mm512_castpd256_pd512(rows[2]), rows[6], 1);
  const __m512d t3 = _mm512_insertf64x4(_mm512_castpd256_pd512(rows[3]), rows[7], 1);
  // u0 = [a0 a1 c0 c1 | a4 a5 c4 c5], u1 = [b0 b1 d0 d1 | b4 b5 d4 d5] (columns a b c d), u2, u3
  // the same of rows 2 3 6 7
  const __m512d u0 = _mm512_unpacklo_pd(t0, t1), u1 = _mm512_unpackhi_pd(t0, t1);
  const __m512d u2 = _mm512_unpacklo_pd(t2, t3), u3 = _mm512_unpackhi_pd(t2, t3);
  const __m512i even = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13);
  const __m512i odd = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  out[0] = _mm512_permutex2var_pd(u0, even, u2);
  out[2] = _mm512_permutex2var_pd(u0, odd, u2);
  out[1] = _mm512_permutex2var_pd(u1, even, u3);
  out[3] = _mm512_permutex2var_pd(u1, odd, u3);
}
/// The inverse for four columns: rows[l] = [c0[l] c1[l] c2[l] c3[l]] (12 shuffles).
[[gnu::always_inline]] inline void transpose4x8_rows(__m512d c0, __m512d c1, __m512d c2, __m512d c3, __m256d* rows) {
  const __m512d u0 = _mm512_unpacklo_pd(c0, c1), u1 = _mm512_unpackhi_pd(c0, c1);  // [a0 b0 a2 b2 ..], [a1 b1 ..]
  const __m512d u2 = _mm512_unpacklo_pd(c2, c3), u3 = _mm512_unpackhi_pd(c2, c3);
  const __m512i lo = _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11);
  const __m512i hi = _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15);
  const __m512d p02 = _mm512_permutex2var_pd(u0, lo, u2), p46 = _mm512_permutex2var_pd(u0, hi, u2);
  const __m512d p13 = _mm512_permutex2var_pd(u1, lo, u3), p57 = _mm512_permutex2var_pd(u1, hi, u3);
  rows[0] = _mm512_castpd512_pd256(p02), rows[2] = _mm512_extractf64x4_pd(p02, 1);
  rows[4] = _mm512_castpd512_pd256(p46), rows[6] = _mm512_extractf64x4_pd(p46, 1);
  rows[1] = _mm512_castpd512_pd256(p13), rows[3] = _mm512_extractf64x4_pd(p13, 1);
  rows[5] = _mm512_castpd512_pd256(p57), rows[7] = _mm512_extractf64x4_pd(p57, 1);
}
/// The first four doubles of eight records (x y z r of kin records a[0..7]) as four batches:
/// out[c][l] = a[l][c]. Eight 256-bit loads and 12 shuffles in place of four gathers (gathers
/// are slow on current Intel microcode; the values are the same).
[[gnu::always_inline]] inline void load_transpose4x8(const double* const* a, __m512d* out) {
  __m256d rows[8];
  for (std::size_t l = 0; l < 8; ++l) rows[l] = _mm256_loadu_pd(a[l]);
  transpose4x8(rows, out);
}
#endif

/// Doubles per contact of a state S = M::State<double> (0 for a stateless model).
template <class S>
inline constexpr std::size_t state_doubles = std::is_empty_v<S> ? 0 : sizeof(S) / sizeof(double);

/// out[k] = src[l][k] lane by lane for k < K (lanes >= count repeat lane 0): the states of
/// width contacts, K doubles each, as K batches.
template <std::size_t K>
[[gnu::always_inline]] inline void load_states(const double* const* src, std::size_t count, Batch* out) {
#if defined(__AVX512F__)
  if constexpr (width == 8) {
    for (std::size_t c0 = 0; c0 < K; c0 += 8) {  // eight doubles of each state at a time
      constexpr auto mask_of = [](std::size_t n) { return static_cast<__mmask8>((1u << (n < 8 ? n : 8)) - 1u); };
      const std::size_t n = K - c0 < 8 ? K - c0 : 8;
      if (n <= 4) {  // one masked 256-bit load per lane, a 4 x 8 transpose
        __m256d rows[8];
        for (std::size_t l = 0; l < 8; ++l) rows[l] = _mm256_maskz_loadu_pd(mask_of(n), src[l < count ? l : 0] + c0);
        __m512d c[4];
        transpose4x8(rows, c);
        for (std::size_t k = 0; k < n; ++k) out[c0 + k] = Batch(c[k]);
      } else {
        __m512d r[8], c[8];
        for (std::size_t l = 0; l < 8; ++l) r[l] = _mm512_maskz_loadu_pd(mask_of(n), src[l < count ? l : 0] + c0);
        transpose8(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], c);
        for (std::size_t k = 0; k < n; ++k) out[c0 + k] = Batch(c[k]);
      }
    }
    return;
  }
#endif
  for (std::size_t k = 0; k < K; ++k) out[k] = make_batch([&](std::size_t l) { return src[l < count ? l : 0][k]; });
}

/// dst[l][k] = in[k] lane l, for lanes l < count and k < K (the inverse of load_states).
template <std::size_t K>
[[gnu::always_inline]] inline void store_states(const Batch* in, double* const* dst, std::size_t count) {
#if defined(__AVX512F__)
  if constexpr (width == 8) {
    for (std::size_t c0 = 0; c0 < K; c0 += 8) {
      constexpr auto mask_of = [](std::size_t n) { return static_cast<__mmask8>((1u << (n < 8 ? n : 8)) - 1u); };
      const std::size_t n = K - c0 < 8 ? K - c0 : 8;
      const auto col = [&](std::size_t k) { return k < n ? __m512d(in[c0 + k]) : _mm512_setzero_pd(); };
      if (n <= 4) {  // transposed to rows, one masked store of n doubles each
        __m256d rows[8];
        transpose4x8_rows(col(0), col(1), col(2), col(3), rows);
        for (std::size_t l = 0; l < count; ++l) _mm256_mask_storeu_pd(dst[l] + c0, mask_of(n), rows[l]);
      } else {
        __m512d rows[8];
        transpose8(col(0), col(1), col(2), col(3), col(4), col(5), col(6), col(7), rows);
        for (std::size_t l = 0; l < count; ++l) _mm512_mask_storeu_pd(dst[l] + c0, mask_of(n), rows[l]);
      }
    }
    return;
  }
#endif
  alignas(64) double c[K > 0 ? K : 1][width];
  for (std::size_t k = 0; k < K; ++k) in[k].store_aligned(c[k]);
  for (std::size_t l = 0; l < count; ++l)
    for (std::size_t k = 0; k < K; ++k) dst[l][k] = c[k][l];
}

/// The states of N x width contacts (all lanes full) as a State<Pack<N>>: number k of batch q
/// is Batch k N + q of the packed state (a Pack<N> is N consecutive batches).
template <std::size_t K, std::size_t N>
[[gnu::always_inline]] inline void load_states_packed(const double* const* src, Batch* out) {
  for (std::size_t q = 0; q < N; ++q) {
    Batch one[K > 0 ? K : 1];
    load_states<K>(src + width * q, width, one);
    for (std::size_t k = 0; k < K; ++k) out[k * N + q] = one[k];
  }
}
template <std::size_t K, std::size_t N>
[[gnu::always_inline]] inline void store_states_packed(const Batch* in, double* const* dst) {
  for (std::size_t q = 0; q < N; ++q) {
    Batch one[K > 0 ? K : 1];
    for (std::size_t k = 0; k < K; ++k) one[k] = in[k * N + q];
    store_states<K>(one, dst + width * q, width);
  }
}

/// Room for a State<B> of the batched kernel, left uninitialised: the states are loaded into it
/// number by number (a State is an aggregate of numbers, so its object is created implicitly
/// by the byte array; initialising it first, as `State<B> st;` would, adds stores that the
/// loads overwrite: bench/README.md, "Design decisions, measured").
template <class S>
struct StateBuffer {
  alignas(S) unsigned char bytes[sizeof(S)];
  S& state() { return *std::launder(reinterpret_cast<S*>(bytes)); }
  Batch* numbers() { return std::launder(reinterpret_cast<Batch*>(bytes)); }
};

/// The concepts under their kernel names: a model the batched kernel runs, and one it runs
/// two batches at a time (core/concepts.hpp).
template <class M>
concept SimdContactModel = BatchedContactModel<M>;
template <class M>
concept PackedContactModel = InterleavedContactModel<M>;

/// Results of one batch, lane by lane (SoA, aligned): force on i, torques on i and j.
struct BatchResult {
  alignas(64) double force[3][width];
  alignas(64) double torque_i[3][width];
  alignas(64) double torque_j[3][width];
};



/// Record offsets (kin_stride * index) of the lanes, for gather().
struct LaneOffsets {
  alignas(64) std::int32_t off[width < 8 ? 8 : width];
};
inline void lane_offsets(const Index* idx, LaneOffsets& o) {
  for (std::size_t l = 0; l < width; ++l) o.off[l] = static_cast<std::int32_t>(kin_stride * idx[l]);
}

/// Field f of the lanes' records: a hardware gather on AVX-512 / AVX2, else scalar loads.
inline Batch gather(const double* kin, const LaneOffsets& o, std::size_t f) {
#if defined(GRANULE_NO_HW_GATHER)
  return make_batch([&](std::size_t l) { return kin[static_cast<std::size_t>(o.off[l]) + f]; });
#elif defined(__AVX512F__)
  static_assert(width == 8);
  const __m256i vi = _mm256_load_si256(reinterpret_cast<const __m256i*>(o.off));
  return Batch(_mm512_i32gather_pd(vi, kin + f, 8));
#elif defined(__AVX2__)
  static_assert(width == 4);
  const __m128i vi = _mm_load_si128(reinterpret_cast<const __m128i*>(o.off));
  return Batch(_mm256_i32gather_pd(kin + f, vi, 8));
#else
  return make_batch([&](std::size_t l) { return kin[static_cast<std::size_t>(o.off[l]) + f]; });
#endif
}

#if defined(__AVX512F__) && !defined(GRANULE_NO_HW_GATHER)
/// The records of eight particles as batches: t[c][l] = field c (x y z r vx vy vz m) and
/// w[c][l] = wx wy wz (c < 3) of particle idx[l]: three 256-bit loads per record and three
/// 4 x 8 transposes in place of 11 gathers (gathers are slow on current Intel microcode). A
/// record is 96 bytes, so its thirds never cross a cache line where a 512-bit load of its first
/// eight doubles crosses one for every other particle; and the upper rows enter the transposes
/// as memory operands of vinsertf64x4, which need not run on the one 512-bit shuffle port.
// always_inline: as a call, the 16 transposed registers go through memory.
[[gnu::always_inline]] inline void load_records(const double* kin, const Index* idx, __m512d* t, __m512d* w) {
  static_assert(width == 8 && kin_stride == 12);
  const double* a[8];
  for (std::size_t l = 0; l < 8; ++l) a[l] = kin + kin_stride * idx[l];
  __m256d rows[8];
  for (std::size_t l = 0; l < 8; ++l) rows[l] = _mm256_loadu_pd(a[l]);
  transpose4x8(rows, t);
  for (std::size_t l = 0; l < 8; ++l) rows[l] = _mm256_loadu_pd(a[l] + 4);
  transpose4x8(rows, t + 4);
  for (std::size_t l = 0; l < 8; ++l) rows[l] = _mm256_loadu_pd(a[l] + 8);
  transpose4x8(rows, w);  // w[3] is the records' padding, unused
}
#endif

/// The inputs of `width` sphere-sphere contacts (lanes' particles ii, jj) from packed records.
inline void load_pair_inputs(const double* kin, const Index* ii, const Index* jj, PairInputs<Batch>& in) {
#if defined(__AVX512F__) && !defined(GRANULE_NO_HW_GATHER)
  // 256-bit loads and 4 x 8 transposes instead of 22 gathers (gathers are slow on current Intel
  // microcode; the values are the same)
  __m512d ta[8], tb[8], wa[8], wb[8];
  load_records(kin, ii, ta, wa);
  load_records(kin, jj, tb, wb);
  for (Eigen::Index k = 0; k < 3; ++k) {
    in.d[k] = Batch(ta[k]) - Batch(tb[k]);
    in.vr[k] = Batch(ta[4 + k]) - Batch(tb[4 + k]);
    in.wi[k] = Batch(wa[k]);
    in.wj[k] = Batch(wb[k]);
  }
  in.ri = Batch(ta[3]), in.rj = Batch(tb[3]), in.mi = Batch(ta[7]), in.mj = Batch(tb[7]);
#else
  LaneOffsets oi, oj;
  lane_offsets(ii, oi);
  lane_offsets(jj, oj);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto e = static_cast<Eigen::Index>(k);
    in.d[e] = gather(kin, oi, k) - gather(kin, oj, k);
    in.vr[e] = gather(kin, oi, 4 + k) - gather(kin, oj, 4 + k);
    in.wi[e] = gather(kin, oi, 8 + k);
    in.wj[e] = gather(kin, oj, 8 + k);
  }
  in.ri = gather(kin, oi, 3), in.rj = gather(kin, oj, 3);
  in.mi = gather(kin, oi, 7), in.mj = gather(kin, oj, 7);
#endif
}

/// The inputs of N * width contacts as a Pack<N>: batch q from lanes [width q, width (q + 1)).
template <std::size_t N>
inline void load_pair_inputs(const double* kin, const Index* ii, const Index* jj, PairInputs<Pack<N>>& in) {
  for (std::size_t q = 0; q < N; ++q) {
    PairInputs<Batch> one;
    load_pair_inputs(kin, ii + width * q, jj + width * q, one);
    for (Eigen::Index k = 0; k < 3; ++k) {
      in.d[k].v[q] = one.d[k], in.vr[k].v[q] = one.vr[k];
      in.wi[k].v[q] = one.wi[k], in.wj[k].v[q] = one.wj[k];
    }
    in.ri.v[q] = one.ri, in.rj.v[q] = one.rj, in.mi.v[q] = one.mi, in.mj.v[q] = one.mj;
  }
}

/// Geometry of `width` sphere-sphere contacts (lanes' particles ii, jj) from packed records.
inline ContactGeometry<Batch> pair_geometry(const double* kin, const Index* ii, const Index* jj,
                                            double dt) {
  PairInputs<Batch> in;
  load_pair_inputs(kin, ii, jj, in);
  return granule::pair_geometry(in, dt);
}

/// Geometry of `width` sphere-wall contacts (particles ii, packed records), as wall_geometry
/// does for one (the one formula: wall_geometry_relative), given the wall's normal, overlap and velocity per lane as batches.
inline ContactGeometry<Batch> wall_geometry(const double* kin, const Index* ii, const Vec3T<Batch>& normal,
                                            Batch overlap, const Vec3T<Batch>& wall_velocity, double dt) {
  Vec3T<Batch> vr, wi;
  Batch ri, mi;
#if defined(__AVX512F__) && !defined(GRANULE_NO_HW_GATHER)
  __m512d t[8], w[8];
  load_records(kin, ii, t, w);
  for (Eigen::Index k = 0; k < 3; ++k) {
    vr[k] = Batch(t[4 + k]) - wall_velocity[k];
    wi[k] = Batch(w[k]);
  }
  ri = Batch(t[3]), mi = Batch(t[7]);
#else
  LaneOffsets oi;
  lane_offsets(ii, oi);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto e = static_cast<Eigen::Index>(k);
    vr[e] = gather(kin, oi, 4 + k) - wall_velocity[e];
    wi[e] = gather(kin, oi, 8 + k);
  }
  ri = gather(kin, oi, 3), mi = gather(kin, oi, 7);
#endif
  return wall_geometry_relative(normal, overlap, vr, wi, ri, mi, dt);
}
/// The same with the normal, overlap and velocity per lane in arrays (SoA, lanes >= count
/// repeat lane 0: the caller fills them).
inline ContactGeometry<Batch> wall_geometry(const double* kin, const Index* ii,
                                            const double (&normal)[3][width],
                                            const double (&overlap)[width],
                                            const double (&wall_velocity)[3][width], double dt) {
  Vec3T<Batch> n, v;
  for (Eigen::Index k = 0; k < 3; ++k) {
    n[k] = Batch::load_aligned(normal[k]);
    v[k] = Batch::load_aligned(wall_velocity[k]);
  }
  return wall_geometry(kin, ii, n, Batch::load_aligned(overlap), v, dt);
}

/// Stores batch q of r into out.
template <class B>
inline void store_result(const ContactResult<B>& r, std::size_t q, BatchResult& out) {
  for (Eigen::Index k = 0; k < 3; ++k) {
    part(r.force[k], q).store_aligned(out.force[k]);
    part(r.torque_i[k], q).store_aligned(out.torque_i[k]);
    part(r.torque_j[k], q).store_aligned(out.torque_j[k]);
  }
}

/// Evaluates the model on a batch of `count` <= width contacts of geometry g (lanes >= count are
/// padding: neither stored nor meaningful), with uniform params and history h[l]. With Commit
/// the history is advanced, else it is only read (the set-up pass).
template <bool Commit, class Model>
  requires SimdContactModel<Model>
void evaluate_geometry(const Model& model, const typename Model::Params& p,
                       ContactGeometry<Batch> g, typename Model::History* const* h,
                       std::size_t count, BatchResult& out) {
  constexpr std::size_t K = state_doubles<typename Model::History>;
  StateBuffer<typename Model::template State<Batch>> st;
  // (g by value: the callers pass a temporary, so no copy of its 17 batches is made)
  g.update_history = Commit;  // the set-up pass: LIGGGHTS shearupdate = 0
  double* hp[width];
  for (std::size_t l = 0; l < width; ++l) hp[l] = reinterpret_cast<double*>(h[l < count ? l : 0]);
  if constexpr (K > 0) load_states<K>(hp, count, st.numbers());
  const ContactResult<Batch> r = model.evaluate(g, p, st.state());
  if constexpr (Commit && K > 0) store_states<K>(st.numbers(), hp, count);
  store_result(r, 0, out);
}

/// Evaluates `count` <= width sphere-sphere contacts (particles ii[l], jj[l], history h[l]) with
/// uniform params; lanes >= count repeat lane 0 and are neither stored nor returned.
template <bool Commit, class Model>
  requires SimdContactModel<Model>
void evaluate_pairs(const Model& model, const typename Model::Params& p, const double* kin,
                    const Index* ii, const Index* jj, typename Model::History* const* h,
                    std::size_t count, double dt, BatchResult& out) {
  Index ia[width], ja[width];
  for (std::size_t l = 0; l < width; ++l) {
    const std::size_t s = l < count ? l : 0;
    ia[l] = ii[s];
    ja[l] = jj[s];
  }
  evaluate_geometry<Commit>(model, p, pair_geometry(kin, ia, ja, dt), h, count, out);
}

/// Evaluates N full batches of sphere-sphere contacts as one Pack<N> (lanes l of batch q are
/// contacts width q + l: particles ii, jj, history h; uniform params); out[q] gets batch q's
/// results. Every lane's arithmetic is that of evaluate_pairs and only the order of the
/// instructions differs (the N batches' chains interleaved), so the results are the same to
/// round-off (FMA contraction may differ, pack.hpp; for the stock model, the same bits).
template <bool Commit, std::size_t N, class Model>
  requires PackedContactModel<Model>
[[gnu::flatten]] void evaluate_pairs_packed(const Model& model, const typename Model::Params& p, const double* kin,
                           const Index* ii, const Index* jj, typename Model::History* const* h,
                           double dt, BatchResult (&out)[N]) {
  constexpr std::size_t K = state_doubles<typename Model::History>;
  double* hp[N * width];
  for (std::size_t l = 0; l < N * width; ++l) hp[l] = reinterpret_cast<double*>(h[l]);
  PairInputs<Pack<N>> in;
  load_pair_inputs(kin, ii, jj, in);
  StateBuffer<typename Model::template State<Pack<N>>> st;
  if constexpr (K > 0) load_states_packed<K, N>(hp, st.numbers());
  ContactGeometry<Pack<N>> g = granule::pair_geometry(in, dt);
  g.update_history = Commit;  // the set-up pass: LIGGGHTS shearupdate = 0
  const ContactResult<Pack<N>> r = model.evaluate(g, p, st.state());
  if constexpr (Commit && K > 0) store_states_packed<K, N>(st.numbers(), hp);
  for (std::size_t q = 0; q < N; ++q) store_result(r, q, out[q]);
}

/// Adds lanes [0, count) of a batch's results to the accumulation records (acc_stride doubles
/// per particle): f_i += F, t_i += T_i, f_j -= F, t_j += T_j, lane by lane in order (so a
/// particle in several lanes gets its sums in the same order as one contact at a time; and
/// b - F == b + (-F) exactly, so the sums equal the scalar accumulation bit for bit).
/// With AVX-512 the SoA results are transposed to one 8-double row per lane (24 shuffles), and
/// each record gets one vector add; otherwise 12 scalar adds per lane.
inline void accumulate_batch(double* acc, const Index* ii, const Index* jj, const BatchResult& out,
                             std::size_t count) {
  static_assert(acc_stride == 8);
#if defined(__AVX512F__)
  if constexpr (width == 8) {
    const __m512d zero = _mm512_setzero_pd();
    const __m512d f0 = _mm512_load_pd(out.force[0]), f1 = _mm512_load_pd(out.force[1]),
                  f2 = _mm512_load_pd(out.force[2]);
    __m512d rows_i[8], rows_j[8];
    transpose8(f0, f1, f2, _mm512_load_pd(out.torque_i[0]), _mm512_load_pd(out.torque_i[1]),
               _mm512_load_pd(out.torque_i[2]), zero, zero, rows_i);
    transpose8(_mm512_sub_pd(zero, f0), _mm512_sub_pd(zero, f1), _mm512_sub_pd(zero, f2),
               _mm512_load_pd(out.torque_j[0]), _mm512_load_pd(out.torque_j[1]),
               _mm512_load_pd(out.torque_j[2]), zero, zero, rows_j);
    for (std::size_t l = 0; l < count; ++l) {
      double* a = acc + acc_stride * ii[l];
      _mm512_store_pd(a, _mm512_add_pd(_mm512_load_pd(a), rows_i[l]));
      double* b = acc + acc_stride * jj[l];
      _mm512_store_pd(b, _mm512_add_pd(_mm512_load_pd(b), rows_j[l]));
    }
    return;
  }
#endif
  for (std::size_t l = 0; l < count; ++l) {
    double* a = acc + acc_stride * ii[l];
    double* b = acc + acc_stride * jj[l];
    for (int c = 0; c < 3; ++c) {
      a[c] += out.force[c][l];
      b[c] -= out.force[c][l];
      a[3 + c] += out.torque_i[c][l];
      b[3 + c] += out.torque_j[c][l];
    }
  }
}

/// One contact's result added to the accumulation records as accumulate_batch adds a lane
/// (the scalar kernel's route; the same sums bit for bit).
inline void accumulate_pair(double* acc, Index i, Index j, const ContactResult<double>& res) {
  double* a = acc + acc_stride * i;
  double* b = acc + acc_stride * j;
  for (int c = 0; c < 3; ++c) {
    a[c] += res.force[c];
    b[c] -= res.force[c];
    a[3 + c] += res.torque_i[c];
    b[3 + c] += res.torque_j[c];
  }
}

#if defined(__AVX512F__)
/// Eight accumulation records from a as columns (c[k][l] = a[acc_stride l + k]; c[6], c[7] the
/// padding), the records cleared for the next step.
[[gnu::always_inline]] inline void take_records8(double* a, __m512d* c) {
  transpose8(_mm512_load_pd(a), _mm512_load_pd(a + 8), _mm512_load_pd(a + 16), _mm512_load_pd(a + 24),
             _mm512_load_pd(a + 32), _mm512_load_pd(a + 40), _mm512_load_pd(a + 48), _mm512_load_pd(a + 56), c);
  const __m512d zero = _mm512_setzero_pd();
  for (std::size_t l = 0; l < 8; ++l) _mm512_store_pd(a + 8 * l, zero);
}
#endif

/// The force sums' three passes over particles [lo, hi) and the six columns (fx fy fz tx ty tz):
/// add: cols += the accumulation records; set: cols = the body terms, m g + base for k < 3 and
/// base for k >= 3 (base: external forces and torques); set_add: both in one pass, cols = body
/// + records. The records read are cleared. One add per value and the body's product and add
/// as one FMA where the build contracts them (with AVX-512 explicitly): every mode gives the
/// same bits as set, then add.
enum class SumMode { add, set, set_add };
template <SumMode Mode>
inline void sum_columns(double* acc, std::size_t lo, std::size_t hi, double* const* cols,
                        const double* const* base = nullptr, const double* m = nullptr,
                        const double* g = nullptr) {
  static_assert(acc_stride == 8);
  constexpr bool set = Mode != SumMode::add, add = Mode != SumMode::set;
  std::size_t i = lo;
#if defined(__AVX512F__)
  if constexpr (width == 8) {
    for (; i + 8 <= hi; i += 8) {
      __m512d c[8];
      if constexpr (add) take_records8(acc + acc_stride * i, c);
      const __m512d mi = set ? _mm512_loadu_pd(m + i) : _mm512_setzero_pd();
      for (std::size_t k = 0; k < 6; ++k) {
        __m512d v;
        if constexpr (set) {
          v = _mm512_loadu_pd(base[k] + i);
          if (k < 3) v = _mm512_fmadd_pd(mi, _mm512_set1_pd(g[k]), v);
        } else {
          v = _mm512_loadu_pd(cols[k] + i);
        }
        if constexpr (add) v = _mm512_add_pd(v, c[k]);
        _mm512_storeu_pd(cols[k] + i, v);
      }
    }
  }
#endif
  for (; i < hi; ++i) {
    for (std::size_t k = 0; k < 6; ++k) {
      double v;
      if constexpr (set) {
        v = k < 3 ? m[i] * g[k] + base[k][i] : base[k][i];
      } else {
        v = cols[k][i];
      }
      if constexpr (add) {
        double* q = acc + acc_stride * i;
        v += q[k];
        q[k] = 0.0;
      }
      cols[k][i] = v;
    }
  }
}

/// cols += the accumulation records of particles [lo, hi), which are cleared (sum_columns).
inline void drain_accumulators(double* acc, std::size_t lo, std::size_t hi, double* const* cols) {
  sum_columns<SumMode::add>(acc, lo, hi, cols);
}
/// cols = m g + base (k < 3), base (k >= 3), plus the records, which are cleared: the body terms
/// and the first buffer in one pass (sum_columns).
inline void set_and_drain(double* acc, std::size_t lo, std::size_t hi, double* const* cols,
                          const double* const* base, const double* m, const double (&g)[3]) {
  sum_columns<SumMode::set_add>(acc, lo, hi, cols, base, m, g);
}

}  // namespace granule::simd
