// SPDX-License-Identifier: MIT
#pragma once
// simd::Pack<N>: N batches that every operation applies to one after the other, so that the
// batched kernel can evaluate N batches of contacts as one. Why: a batch of contacts is one long
// dependent chain (record transposes, five reciprocal-root chains, the laws, the history), about
// three times longer in cycles than its share of the vector ports, and the out-of-order window
// of a current core holds about half a batch's instructions, so consecutive batches hardly
// overlap. Written as a Pack<2>, the two batches' chains sit side by side in the instruction
// stream and the core runs them at once (software pipelining by construction; see
// PairEngine::batches and bench/README.md for the measurement).
//
// Each lane sees the operations it would see in a single Batch, in the same order, so a Pack
// evaluation gives its N batches' results to round-off: the same bits unless the compiler
// contracts a multiply and an add into one FMA in one instruction stream and not in the other
// (it does not for the stock Hertz + Mindlin + Cdt, where the bits are tested equal). Eigen sees a Pack as
// a real scalar (as batch.hpp does for Batch), so Vec3T<Pack<N>> works in the laws' algebra.
#include <granule/simd/batch.hpp>
#include <granule/simd/fast_math.hpp>

#include <cstddef>

namespace granule::simd {

template <std::size_t N>
struct PackBool {
  BatchBool v[N];
};

template <std::size_t N>
struct Pack {
  Batch v[N];
  Pack() = default;
  // implicit, as for Batch: the laws write T(0.0) and mix doubles into their expressions
  Pack(double x) {  // NOLINT(google-explicit-constructor)
    for (auto& b : v) b = Batch(x);
  }
  Pack& operator+=(const Pack& o) {
    for (std::size_t q = 0; q < N; ++q) v[q] += o.v[q];
    return *this;
  }
  Pack& operator-=(const Pack& o) {
    for (std::size_t q = 0; q < N; ++q) v[q] -= o.v[q];
    return *this;
  }
  Pack& operator*=(const Pack& o) {
    for (std::size_t q = 0; q < N; ++q) v[q] *= o.v[q];
    return *this;
  }
  Pack& operator/=(const Pack& o) {
    for (std::size_t q = 0; q < N; ++q) v[q] /= o.v[q];
    return *this;
  }
};

/// Applies f batch by batch: r.v[q] = f(a.v[q], ...).
template <std::size_t N, class F, class... P>
inline Pack<N> pack_map(F&& f, const P&... a) {
  Pack<N> r;
  for (std::size_t q = 0; q < N; ++q) r.v[q] = f(a.v[q]...);
  return r;
}

#define GRANULE_PACK_BINARY(op)                                                                      \
  template <std::size_t N>                                                                           \
  inline Pack<N> operator op(const Pack<N>& a, const Pack<N>& b) {                                   \
    return pack_map<N>([](const Batch& x, const Batch& y) { return x op y; }, a, b);                 \
  }                                                                                                  \
  template <std::size_t N>                                                                           \
  inline Pack<N> operator op(const Pack<N>& a, double b) {                                           \
    return pack_map<N>([b](const Batch& x) { return x op Batch(b); }, a);                            \
  }                                                                                                  \
  template <std::size_t N>                                                                           \
  inline Pack<N> operator op(double a, const Pack<N>& b) {                                           \
    return pack_map<N>([a](const Batch& y) { return Batch(a) op y; }, b);                            \
  }
GRANULE_PACK_BINARY(+)
GRANULE_PACK_BINARY(-)
GRANULE_PACK_BINARY(*)
GRANULE_PACK_BINARY(/)
#undef GRANULE_PACK_BINARY

template <std::size_t N>
inline Pack<N> operator-(const Pack<N>& a) {
  return pack_map<N>([](const Batch& x) { return -x; }, a);
}

#define GRANULE_PACK_COMPARE(op)                                          \
  template <std::size_t N>                                                \
  inline PackBool<N> operator op(const Pack<N>& a, const Pack<N>& b) {    \
    PackBool<N> r;                                                        \
    for (std::size_t q = 0; q < N; ++q) r.v[q] = a.v[q] op b.v[q];        \
    return r;                                                             \
  }                                                                       \
  template <std::size_t N>                                                \
  inline PackBool<N> operator op(const Pack<N>& a, double b) {            \
    return a op Pack<N>(b);                                               \
  }                                                                       \
  template <std::size_t N>                                                \
  inline PackBool<N> operator op(double a, const Pack<N>& b) {            \
    return Pack<N>(a) op b;                                               \
  }
GRANULE_PACK_COMPARE(<)
GRANULE_PACK_COMPARE(>)
GRANULE_PACK_COMPARE(<=)
GRANULE_PACK_COMPARE(>=)
GRANULE_PACK_COMPARE(==)
GRANULE_PACK_COMPARE(!=)
#undef GRANULE_PACK_COMPARE

#define GRANULE_PACK_LOGIC(op)                                                  \
  template <std::size_t N>                                                      \
  inline PackBool<N> operator op(const PackBool<N>& a, const PackBool<N>& b) {  \
    PackBool<N> r;                                                              \
    for (std::size_t q = 0; q < N; ++q) r.v[q] = a.v[q] op b.v[q];              \
    return r;                                                                   \
  }
GRANULE_PACK_LOGIC(&&)
GRANULE_PACK_LOGIC(||)
GRANULE_PACK_LOGIC(&)
GRANULE_PACK_LOGIC(|)
#undef GRANULE_PACK_LOGIC
template <std::size_t N>
inline PackBool<N> operator!(const PackBool<N>& a) {
  PackBool<N> r;
  for (std::size_t q = 0; q < N; ++q) r.v[q] = !a.v[q];
  return r;
}

template <std::size_t N>
inline Pack<N> select(const PackBool<N>& c, const Pack<N>& a, const Pack<N>& b) {
  Pack<N> r;
  for (std::size_t q = 0; q < N; ++q) r.v[q] = xsimd::select(c.v[q], a.v[q], b.v[q]);
  return r;
}
template <std::size_t N>
inline Pack<N> abs(const Pack<N>& a) {
  return pack_map<N>([](const Batch& x) { return xsimd::abs(x); }, a);
}
template <std::size_t N>
inline Pack<N> rsqrt(const Pack<N>& a) {
  return pack_map<N>([](const Batch& x) { return rsqrt(x); }, a);
}
template <std::size_t N>
inline Pack<N> rcp(const Pack<N>& a) {
  return pack_map<N>([](const Batch& x) { return rcp(x); }, a);
}
template <std::size_t N>
inline Pack<N> sqrt_nonneg(const Pack<N>& a) {
  return pack_map<N>([](const Batch& x) { return sqrt_nonneg(x); }, a);
}
template <std::size_t N>
inline Pack<N> sqrt(const Pack<N>& a) {
  return pack_map<N>([](const Batch& x) { return xsimd::sqrt(x); }, a);
}
template <std::size_t N>
inline Pack<N> min(const Pack<N>& a, const Pack<N>& b) {
  return pack_map<N>([](const Batch& x, const Batch& y) { return xsimd::min(x, y); }, a, b);
}
template <std::size_t N>
inline Pack<N> max(const Pack<N>& a, const Pack<N>& b) {
  return pack_map<N>([](const Batch& x, const Batch& y) { return xsimd::max(x, y); }, a, b);
}
template <std::size_t N>
inline Pack<N> pow(const Pack<N>& a, double e) {
  return pack_map<N>([e](const Batch& x) { return batch_pow(x, e); }, a);
}
template <std::size_t N>
inline Pack<N> exp(const Pack<N>& a) {
  return pack_map<N>([](const Batch& x) { return xsimd::exp(x); }, a);
}
template <std::size_t N>
inline Pack<N> log(const Pack<N>& a) {
  return pack_map<N>([](const Batch& x) { return batch_log(x); }, a);
}

/// Batch q of a value: the value itself for a Batch, its q-th batch for a Pack.
inline const Batch& part(const Batch& x, std::size_t) { return x; }
template <std::size_t N>
inline const Batch& part(const Pack<N>& x, std::size_t q) {
  return x.v[q];
}

/// Batches per value: 1 for Batch, N for Pack<N>.
template <class B>
inline constexpr std::size_t parts = 1;
template <std::size_t N>
inline constexpr std::size_t parts<Pack<N>> = N;

}  // namespace granule::simd

namespace Eigen {

template <std::size_t N>
struct NumTraits<granule::simd::Pack<N>> : granule::simd::detail::LaneNumTraits<granule::simd::Pack<N>> {};
template <std::size_t N, class Op>
struct ScalarBinaryOpTraits<granule::simd::Pack<N>, double, Op> {
  using ReturnType = granule::simd::Pack<N>;
};
template <std::size_t N, class Op>
struct ScalarBinaryOpTraits<double, granule::simd::Pack<N>, Op> {
  using ReturnType = granule::simd::Pack<N>;
};

}  // namespace Eigen
