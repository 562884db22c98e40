// SPDX-License-Identifier: MIT
#pragma once
// SIMD vocabulary: simd::Batch (an xsimd 8.1 batch of doubles for the architecture the code is
// compiled for: sse2 by default, avx2/avx512 with GRANULE_NATIVE), its integer index batch, and
// the Eigen traits that make Eigen::Matrix<Batch, 3, 1> work (so laws generic in T instantiate
// with T = Batch). Laws must stay branch-free in T: use select(), never `if` on a comparison.
#include <Eigen/Core>
#include <xsimd/xsimd.hpp>

#include <cstddef>
#include <cstdint>

namespace granule::simd {

using Batch = xsimd::batch<double>;
using BatchBool = xsimd::batch_bool<double>;
using IndexBatch = xsimd::batch<std::int64_t>;
/// Lanes per batch (2 for sse2, 4 for avx2, 8 for avx512).
inline constexpr std::size_t width = Batch::size;

/// x^e and ln x of a batch: xsimd's (batch_pow, batch_log).
#if defined(__AVX512BW__) && !defined(__OPTIMIZE__)
// xsimd 8.1's pow and log instantiate its AVX-512BW integer select, whose byte-blend intrinsics
// g++ defines as macros without optimisation and which then do not compile: an unoptimised
// -march=native build on an AVX-512BW machine takes them from the AVX-512F architecture (the
// same register, the same results: translation units built at other levels can be mixed).
namespace detail {
using MathBatch = xsimd::batch<double, xsimd::avx512f>;
inline MathBatch to_math(const Batch& x) { return MathBatch(static_cast<__m512d>(x)); }
inline Batch from_math(const MathBatch& x) { return Batch(static_cast<__m512d>(x)); }
}  // namespace detail
inline Batch batch_pow(const Batch& x, double e) {
  return detail::from_math(xsimd::pow(detail::to_math(x), detail::MathBatch(e)));
}
inline Batch batch_log(const Batch& x) { return detail::from_math(xsimd::log(detail::to_math(x))); }
#else
inline Batch batch_pow(const Batch& x, double e) { return xsimd::pow(x, Batch(e)); }
inline Batch batch_log(const Batch& x) { return xsimd::log(x); }
#endif

}  // namespace granule::simd

namespace granule::simd::detail {
/// Eigen's custom-scalar traits (doc/CustomizingEigen_CustomScalar.dox) of a type that holds
/// doubles lane by lane (an xsimd batch; a simd::Pack of batches).
template <class R>
struct LaneNumTraits : Eigen::GenericNumTraits<double> {
  using Real = R;
  using NonInteger = Real;
  using Nested = Real;
  using Literal = double;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = 1,
    MulCost = 1
  };
  static Real epsilon() { return Real(Eigen::GenericNumTraits<double>::epsilon()); }
  static Real dummy_precision() { return Real(1e-12); }
  static Real highest() { return Real(Eigen::GenericNumTraits<double>::highest()); }
  static Real lowest() { return Real(Eigen::GenericNumTraits<double>::lowest()); }
  static int digits10() { return Eigen::GenericNumTraits<double>::digits10(); }
};
}  // namespace granule::simd::detail

namespace Eigen {

/// Eigen sees an xsimd batch of doubles as a real scalar type.
template <class A>
struct NumTraits<xsimd::batch<double, A>> : granule::simd::detail::LaneNumTraits<xsimd::batch<double, A>> {};

/// double x Matrix<batch> and Matrix<batch> x double (e.g. a velocity times dt).
template <class A, class Op>
struct ScalarBinaryOpTraits<xsimd::batch<double, A>, double, Op> {
  using ReturnType = xsimd::batch<double, A>;
};
template <class A, class Op>
struct ScalarBinaryOpTraits<double, xsimd::batch<double, A>, Op> {
  using ReturnType = xsimd::batch<double, A>;
};

}  // namespace Eigen
