// SPDX-License-Identifier: MIT
// simd::rcp / rsqrt / divide / sqrt_nonneg (simd/fast_math.hpp) against exact double
// arithmetic over the whole positive range, subnormals included. Tolerance: 4 ulps relative
// (two Newton steps from a 14-bit estimate leave ~2^-53 plus the rounding of ~6 operations);
// a missing Newton step would be off by ~2^-28, a wrong scaling of tiny inputs by orders of
// magnitude or NaN. Without AVX-512 the functions are exact and the checks hold trivially.
#include <granule/simd/fast_math.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

using namespace granule;

namespace {
constexpr double eps = std::numeric_limits<double>::epsilon();
template <class F>
double lane(const simd::Batch& b, std::size_t l, F&&) {
  alignas(64) double a[simd::width];
  b.store_aligned(a);
  return a[l];
}
double rel(double got, double want) { return std::abs(got - want) / std::abs(want); }
}  // namespace

TEST_CASE("fast rcp, rsqrt, divide and sqrt agree with exact arithmetic to a few ulps") {
  std::vector<double> xs = {5e-324, 1e-320, 2.2e-308, 1e-309, 0x1p-900, 0x1.0000001p-900, 0x1p-901,
                            1e-200, 1e-30, 0.5, 1.0, 2.0, 3.0, 1e10, 1e200, 1e300};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> expo(-1070, 1020), mant(1.0, 2.0);
  for (int k = 0; k < 4000; ++k) xs.push_back(std::ldexp(mant(rng), static_cast<int>(expo(rng))));
  double worst_rcp = 0, worst_rsqrt = 0, worst_sqrt = 0, worst_div = 0;
  for (std::size_t q = 0; q + simd::width <= xs.size(); q += simd::width) {
    alignas(64) double in[simd::width];
    for (std::size_t l = 0; l < simd::width; ++l) in[l] = xs[q + l];
    const simd::Batch x = simd::Batch::load_aligned(in);
    const simd::Batch r = simd::rcp(x), s = simd::rsqrt(x), t = simd::sqrt_nonneg(x);
    const simd::Batch d = simd::divide(x * 0.75, x);  // a / b with a < b: 0.75
    const simd::Batch z = simd::divide(simd::Batch(0.0), x);
    for (std::size_t l = 0; l < simd::width; ++l) {
      CAPTURE(in[l]);
      const double want_rcp = 1.0 / in[l];
      if (std::isfinite(want_rcp)) {
        worst_rcp = std::max(worst_rcp, rel(lane(r, l, 0), want_rcp));
      } else {
        CHECK(std::isinf(lane(r, l, 0)));
      }
      worst_rsqrt = std::max(worst_rsqrt, rel(lane(s, l, 0), 1.0 / std::sqrt(in[l])));
      worst_sqrt = std::max(worst_sqrt, rel(lane(t, l, 0), std::sqrt(in[l])));
      if (in[l] * 0.75 > 0x1p-1000)  // (0.75 x itself rounds for subnormal x)
        worst_div = std::max(worst_div, rel(lane(d, l, 0), (in[l] * 0.75) / in[l]));
      CHECK(lane(z, l, 0) == 0.0);  // 0 / tiny stays 0, never NaN
    }
  }
  MESSAGE("worst relative error / eps: rcp " << worst_rcp / eps << ", rsqrt " << worst_rsqrt / eps
                                             << ", sqrt " << worst_sqrt / eps << ", divide " << worst_div / eps);
  CHECK(worst_rcp < 4 * eps);
  CHECK(worst_rsqrt < 4 * eps);
  CHECK(worst_sqrt < 4 * eps);
  CHECK(worst_div < 4 * eps);
  CHECK(lane(simd::sqrt_nonneg(simd::Batch(0.0)), 0, 0) == 0.0);
}
