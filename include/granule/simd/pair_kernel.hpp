// SPDX-License-Identifier: MIT
#pragma once
// Batched evaluation of Contact<Normal, Tangential, Rolling> over simd::width sphere-sphere
// contacts at once: gather the two particles' state per lane from packed records, build the
// geometry as batches, run the laws instantiated with T = simd::Batch, return the results per
// lane. The scalar path (pair_geometry + Contact::evaluate) is the reference; the kinematics and
// the composition below restate contact/geometry.hpp and contact/contact.hpp step by step and
// are tested against them to round-off (tests/unit/test_fast_paths.cpp).
//
// A law with per-contact state cannot take a batch through its own `History&` (a struct of
// doubles), so BatchTangential<L> maps a tangential law to its batched form: stateless laws
// (NoFriction) use their own template force(); Mindlin gets the batched restatement of its
// five steps (increment, projection, spring, Coulomb test, damping when sticking).
#include <granule/contact/contact.hpp>
#include <granule/contact/geometry.hpp>
#include <granule/contact/hooke.hpp>
#include <granule/contact/mindlin.hpp>
#include <granule/contact/no_friction.hpp>
#include <granule/contact/no_rolling.hpp>
#include <granule/contact/results.hpp>
#include <granule/core/particles.hpp>
#include <granule/parallel/omp.hpp>
#include <granule/simd/batch.hpp>
#include <granule/simd/fast_math.hpp>
#include <granule/simd/pack.hpp>
#include <granule/simd/records.hpp>
#include <granule/contact/hertz.hpp>
#include <granule/contact/cdt.hpp>

#include <concepts>
#include <cstddef>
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
/// The inverse for three columns: rows[l] = [c0[l] c1[l] c2[l] 0] (12 shuffles).
[[gnu::always_inline]] inline void transpose3x8_rows(__m512d c0, __m512d c1, __m512d c2, __m256d* rows) {
  const __m512d zero = _mm512_setzero_pd();
  const __m512d u0 = _mm512_unpacklo_pd(c0, c1), u1 = _mm512_unpackhi_pd(c0, c1);  // [a0 b0 a2 b2 ..], [a1 b1 ..]
  const __m512d u2 = _mm512_unpacklo_pd(c2, zero), u3 = _mm512_unpackhi_pd(c2, zero);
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

/// Batched form of a tangential law: History (batched), load/store per lane, force().
template <class L>
struct BatchTangential;

template <class L>
  requires(!has_history_v<L>) &&
          requires(const L& law, const ContactGeometry<Batch>& g, const typename L::Params& p,
                   const NormalForce<Batch>& fn, NoHistory& h) {
            { law.force(g, p, fn, h) } -> std::same_as<TangentialForce<Batch>>;
          }
struct BatchTangential<L> {
  using History = NoHistory;
  template <class B>
  using HistoryOf = NoHistory;
  template <class H>
  static void load(History&, H* const*, std::size_t = 0) {}
  template <class H>
  static void store(const History&, H* const*, std::size_t = 0) {}
  template <class B>
  static TangentialForce<B> force(const L& law, const ContactGeometry<B>& g, const typename L::Params& p,
                                  const NormalForce<B>& fn, History& h) {
    return law.force(g, p, fn, h);
  }
};

/// Mindlin (LIGGGHTS tangential history), batched: the same steps as Mindlin::force.
template <>
struct BatchTangential<Mindlin> {
  template <class B>
  struct HistoryOf {
    Vec3T<B> displacement;
  };
  using History = HistoryOf<Batch>;
  /// The same for a Pack: N loads of width lanes each (all lanes full).
  template <class H, std::size_t N>
  static void load(HistoryOf<Pack<N>>& b, H* const* h) {
    for (std::size_t q = 0; q < N; ++q) {
      History one;
      load(one, h + width * q, width);
      for (Eigen::Index k = 0; k < 3; ++k) b.displacement[k].v[q] = one.displacement[k];
    }
  }
  template <class H, std::size_t N>
  static void store(const HistoryOf<Pack<N>>& b, H* const* h) {
    for (std::size_t q = 0; q < N; ++q) {
      History one;
      for (Eigen::Index k = 0; k < 3; ++k) one.displacement[k] = b.displacement[k].v[q];
      store(one, h + width * q, width);
    }
  }
  /// h[l]->displacement for lanes l < count (the others repeat lane 0).
  template <class H>
  static void load(History& b, H* const* h, std::size_t count);
  template <class H>
  static void store(const History& b, H* const* h, std::size_t count) {
#if defined(__AVX512F__)
    if constexpr (width == 8) {  // transposed to rows, one masked store of three doubles each
      __m256d rows[8];
      transpose3x8_rows(b.displacement[0], b.displacement[1], b.displacement[2], rows);
      for (std::size_t l = 0; l < count; ++l) _mm256_mask_storeu_pd(h[l]->displacement.data(), 0x7, rows[l]);
      return;
    }
#endif
    alignas(64) double c[3][width];
    for (int k = 0; k < 3; ++k) b.displacement[k].store_aligned(c[k]);
    for (std::size_t l = 0; l < count; ++l) h[l]->displacement = Vec3(c[0][l], c[1][l], c[2][l]);
  }
  template <class B>
  static TangentialForce<B> force(const Mindlin&, const ContactGeometry<B>& g, const Mindlin::Params& p,
                                  const NormalForce<B>& fn, HistoryOf<B>& h) {
    using xsimd::abs;
    Vec3T<B>& s = h.displacement;
    s += g.tangential_velocity * g.dt;
    s -= s.dot(g.normal) * g.normal;
    // |F_shear| > F_friction compared as squares, and F_friction / |F_shear| as one rsqrt of
    // (kt |s|)^2: one dependent root-and-divide chain fewer than sqrt then divide
    const B f_shear2 = (fn.kt * fn.kt) * s.squaredNorm();
    const B f_friction = p.sliding * abs(fn.total);
    const Vec3T<B> spring = -fn.kt * s;
    const auto sliding = f_shear2 > f_friction * f_friction;  // then f_shear2 > 0
    const B ratio = select(sliding, f_friction * rsqrt(select(sliding, f_shear2, B(1.0))), B(1.0));
    const B damping = select(sliding, B(0.0), fn.gamma_t);
    s *= ratio;
    return {ratio * spring - damping * g.tangential_velocity};
  }
};

template <class H>
void BatchTangential<Mindlin>::load(History& b, H* const* h, std::size_t count) {
#if defined(__AVX512F__)
  if constexpr (width == 8) {  // one masked load of three doubles per lane, transposed
    __m256d rows[8];
    for (std::size_t l = 0; l < 8; ++l) rows[l] = _mm256_maskz_loadu_pd(0x7, h[l < count ? l : 0]->displacement.data());
    __m512d c[4];
    transpose4x8(rows, c);
    for (Eigen::Index k = 0; k < 3; ++k) b.displacement[k] = Batch(c[k]);
    return;
  }
#endif
  for (int k = 0; k < 3; ++k)
    b.displacement[k] = make_batch([&](std::size_t l) { return h[l < count ? l : 0]->displacement[k]; });
}

/// Batched form of a normal law: its own template force() by default (what a user's law gets);
/// Hertz has a restatement with the divider-free square roots of fast_math.hpp.
template <class L>
struct BatchNormal {
  template <class B>
  static NormalForce<B> force(const L& law, const ContactGeometry<B>& g, const typename L::Params& p) {
    return law.force(g, p);
  }
};
/// Hertz, batched: the formulas of Hertz::force with sqrt(x) = x / sqrt(x) from rsqrt, and
/// sqrt(St m*) = sqrt(4 G*/E*) sqrt(Sn m*) (St / Sn = 4 G*/E*), one root fewer.
template <>
struct BatchNormal<Hertz> {
  template <class B>
  static NormalForce<B> force(const Hertz& law, const ContactGeometry<B>& g, const Hertz::Params& p) {
    constexpr double sqrt_5_6 = 0.91287092917527685576;  // sqrt(5/6)
    const B sqrtval = sqrt_nonneg(g.r_eff * g.overlap);
    const B sn = (2.0 * p.young_eff) * sqrtval;
    const B st = (8.0 * p.shear_eff) * sqrtval;
    const B kn = ((4.0 / 3.0) * p.young_eff) * sqrtval;
    const B root_sn_m = sqrt_nonneg(sn * g.m_eff);
    const B gamma_n = (-2.0 * sqrt_5_6 * p.beta) * root_sn_m;
    const B gamma_t = law.tangential_damping
                          ? B((-2.0 * sqrt_5_6 * p.beta * std::sqrt(4.0 * p.shear_eff / p.young_eff)) * root_sn_m)
                          : B(0.0);
    const B elastic = kn * g.overlap;
    B total = elastic - gamma_n * g.normal_velocity;
    if (law.limit_force) total = select(total < B(0.0), B(0.0), total);
    return {total, elastic, kn, st, gamma_n, gamma_t};
  }
};

/// Batched form of a stateless rolling law: its own template torque() by default; Cdt has a
/// restatement with rsqrt (scale = mu_r kn dn R_r / |w_rel|).
template <class L>
struct BatchRolling {
  template <class B>
  static Vec3T<B> torque(const L& law, const ContactGeometry<B>& g, const typename L::Params& p,
                         const NormalForce<B>& fn) {
    NoHistory nh;
    return law.torque(g, p, fn, nh);
  }
};
template <>
struct BatchRolling<Cdt> {
  template <class B>
  static Vec3T<B> torque(const Cdt& law, const ContactGeometry<B>& g, const Cdt::Params& p,
                         const NormalForce<B>& fn) {
    const Vec3T<B>& w = g.relative_angular_velocity;
    const B w2 = w.squaredNorm();
    const auto spinning = w2 > B(0.0);
    const B inv = rsqrt(select(spinning, w2, B(1.0)));
    const B scale = select(spinning, p.rolling * fn.elastic * g.rolling_radius * inv, B(0.0));
    Vec3T<B> tau = scale * w;
    if (!law.torsion_torque) tau -= tau.dot(g.normal) * g.normal;
    return -tau;
  }
};

namespace detail {
template <class M>
struct contact_parts {
  static constexpr bool is_contact = false;
};
template <class N, class T, class R>
struct contact_parts<Contact<N, T, R>> {
  static constexpr bool is_contact = true;
  using normal = N;
  using tangential = T;
  using rolling = R;
};
}  // namespace detail

/// Opt-out for laws whose template body does not compile with T = Batch (a concept checks only
/// the declaration). Hooke calls pow(batch, double), which xsimd 8.1 lacks (pow(x, T(0.2))
/// would work), so it runs through the scalar kernel.
template <class L>
inline constexpr bool batch_disabled = false;
template <>
inline constexpr bool batch_disabled<Hooke> = true;

/// A normal law whose force() instantiates with T = Batch (stateless).
template <class L>
concept SimdNormalLaw = !batch_disabled<L> && !has_history_v<L> && requires(const L& law, const ContactGeometry<Batch>& g,
                                                      const typename L::Params& p) {
  { law.force(g, p) } -> std::same_as<NormalForce<Batch>>;
};
/// A rolling law whose torque() instantiates with T = Batch (stateless).
template <class L>
concept SimdRollingLaw =
    !has_history_v<L> && requires(const L& law, const ContactGeometry<Batch>& g,
                                  const typename L::Params& p, const NormalForce<Batch>& fn,
                                  NoHistory& h) {
      { law.torque(g, p, fn, h) } -> std::same_as<Vec3T<Batch>>;
    };
template <class L>
concept SimdTangentialLaw = requires { typename BatchTangential<L>::History; };

/// A contact model the batched kernel can evaluate: Contact<N, T, R> with batch-capable laws.
template <class M>
concept SimdContactModel = detail::contact_parts<M>::is_contact &&
                           SimdNormalLaw<typename detail::contact_parts<M>::normal> &&
                           SimdTangentialLaw<typename detail::contact_parts<M>::tangential> &&
                           SimdRollingLaw<typename detail::contact_parts<M>::rolling>;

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
// always_inline: as a call, the 16 transposed registers go through memory (measured 3 % slower).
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

/// The two particles' state of the lanes of a sphere-sphere batch, as read from the records.
template <class B>
struct PairInputs {
  Vec3T<B> d, vr, wi, wj;  ///< x_i - x_j, v_i - v_j, w_i, w_j
  B ri, rj, mi, mj;
};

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

/// Geometry of sphere-sphere contacts from their inputs, as pair_geometry does for one:
/// n = (x_i - x_j)/|x_i - x_j|, overlap = r_i + r_j - |d|, R* and m* harmonic, arms
/// r - overlap/2, v_t = v_r - v_n n - (a_i w_i + a_j w_j) x n.
template <class B>
inline ContactGeometry<B> pair_kinematics(const PairInputs<B>& in, double dt) {
  ContactGeometry<B> g;
  // 1/|d| once (touching pairs: |d| > 0), then n = d / |d| and |d| = d.d / |d|
  const B d2 = in.d.squaredNorm();
  const B inv_dist = rsqrt(d2);
  const B dist = d2 * inv_dist;
  g.normal = in.d * inv_dist;
  g.overlap = in.ri + in.rj - dist;
  g.r_eff = in.ri * in.rj * rcp(in.ri + in.rj);
  g.m_eff = in.mi * in.mj * rcp(in.mi + in.mj);
  g.arm_i = in.ri - 0.5 * g.overlap;
  g.arm_j = in.rj - 0.5 * g.overlap;
  g.rolling_radius = g.r_eff;
  g.normal_velocity = in.vr.dot(g.normal);
  g.tangential_velocity =
      in.vr - g.normal_velocity * g.normal - (g.arm_i * in.wi + g.arm_j * in.wj).cross(g.normal);
  g.relative_angular_velocity = in.wi - in.wj;
  g.dt = dt;
  return g;
}

/// Geometry of `width` sphere-sphere contacts (lanes' particles ii, jj) from packed records.
inline ContactGeometry<Batch> pair_geometry(const double* kin, const Index* ii, const Index* jj,
                                            double dt) {
  PairInputs<Batch> in;
  load_pair_inputs(kin, ii, jj, in);
  return pair_kinematics(in, dt);
}

/// Geometry of `width` sphere-wall contacts (particles ii, packed records), as wall_geometry
/// does for one, given the wall's normal, overlap and velocity per lane as batches.
inline ContactGeometry<Batch> wall_geometry(const double* kin, const Index* ii, const Vec3T<Batch>& normal,
                                            Batch overlap, const Vec3T<Batch>& wall_velocity, double dt) {
  ContactGeometry<Batch> g;
  Vec3T<Batch> vr, wi;
  Batch ri, mi;
  g.normal = normal;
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
  g.overlap = overlap;
  g.r_eff = ri;
  g.m_eff = mi;
  g.arm_i = ri - 0.5 * g.overlap;
  g.arm_j = Batch(0.0);
  g.rolling_radius = g.arm_i;
  g.normal_velocity = vr.dot(g.normal);
  g.tangential_velocity = vr - g.normal_velocity * g.normal - (g.arm_i * wi).cross(g.normal);
  g.relative_angular_velocity = wi;
  g.dt = dt;
  return g;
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

/// The laws and their composition on a batch (or Pack) of contacts of geometry g, with the
/// tangential history th (advanced in place): force on i, torques on i and j.
template <class Model, class B, class TH>
inline ContactResult<B> evaluate_laws(const Model& model, const typename Model::Params& p,
                                      const ContactGeometry<B>& g, TH& th) {
  using Parts = detail::contact_parts<Model>;
  const NormalForce<B> fn = BatchNormal<typename Parts::normal>::force(model.normal, g, p.n);
  const TangentialForce<B> ft =
      BatchTangential<typename Parts::tangential>::force(model.tangential, g, p.t, fn, th);
  const Vec3T<B> tr = BatchRolling<typename Parts::rolling>::torque(model.rolling, g, p.r, fn);
  const Vec3T<B> n_x_ft = g.normal.cross(ft.force);
  return {fn.total * g.normal + ft.force, -g.arm_i * n_x_ft + tr, -g.arm_j * n_x_ft - tr};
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

/// Evaluates the laws on a batch of `count` <= width contacts of geometry g (lanes >= count are
/// padding: neither stored nor meaningful), with uniform params and history h[l]. With Commit
/// the history is advanced, else it is only read (the set-up pass).
template <bool Commit, class Model>
  requires SimdContactModel<Model>
void evaluate_geometry(const Model& model, const typename Model::Params& p,
                       const ContactGeometry<Batch>& g, typename Model::History* const* h,
                       std::size_t count, BatchResult& out) {
  using Tang = BatchTangential<typename detail::contact_parts<Model>::tangential>;
  using TangHistory = std::remove_reference_t<decltype(std::declval<typename Model::History&>().t)>;
  TangHistory* tp[width];
  for (std::size_t l = 0; l < width; ++l) tp[l] = &h[l < count ? l : 0]->t;
  typename Tang::History th;
  Tang::load(th, tp, count);
  const ContactResult<Batch> r = evaluate_laws(model, p, g, th);
  if constexpr (Commit) Tang::store(th, tp, count);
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

/// Laws whose batched form (BatchNormal / BatchTangential / BatchRolling) is written for any
/// batch type B, so that a Pack<N> of batches runs through it (see pack.hpp). A user's law is
/// not, unless it opts in here: its template body is only known to compile with T = Batch.
template <class L>
inline constexpr bool packable = false;
template <>
inline constexpr bool packable<Hertz> = true;
template <>
inline constexpr bool packable<Mindlin> = true;
template <>
inline constexpr bool packable<Cdt> = true;
template <>
inline constexpr bool packable<NoFriction> = true;
template <>
inline constexpr bool packable<NoRolling> = true;

/// A contact model whose laws are all packable: the kernel can evaluate N batches as one.
template <class M>
concept PackedContactModel = SimdContactModel<M> && packable<typename detail::contact_parts<M>::normal> &&
                             packable<typename detail::contact_parts<M>::tangential> &&
                             packable<typename detail::contact_parts<M>::rolling>;

/// Evaluates N full batches of sphere-sphere contacts as one Pack<N> (lanes l of batch q are
/// contacts width q + l: particles ii, jj, history h; uniform params); out[q] gets batch q's
/// results. Every lane's arithmetic is that of evaluate_pairs, so the results are the same
/// bits; only the order of the instructions differs (the N batches' chains interleaved).
template <bool Commit, std::size_t N, class Model>
  requires PackedContactModel<Model>
[[gnu::flatten]] void evaluate_pairs_packed(const Model& model, const typename Model::Params& p, const double* kin,
                           const Index* ii, const Index* jj, typename Model::History* const* h,
                           double dt, BatchResult (&out)[N]) {
  using Tang = BatchTangential<typename detail::contact_parts<Model>::tangential>;
  using TangHistory = std::remove_reference_t<decltype(std::declval<typename Model::History&>().t)>;
  TangHistory* tp[N * width];
  for (std::size_t l = 0; l < N * width; ++l) tp[l] = &h[l]->t;
  PairInputs<Pack<N>> in;
  load_pair_inputs(kin, ii, jj, in);
  typename Tang::template HistoryOf<Pack<N>> th;
  Tang::load(th, tp);
  const ContactResult<Pack<N>> r = evaluate_laws(model, p, pair_kinematics(in, dt), th);
  if constexpr (Commit) Tang::store(th, tp);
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
