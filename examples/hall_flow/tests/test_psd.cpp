// SPDX-License-Identifier: MIT
// Size distribution of examples/hall_flow (psd.hpp): the split log-normal passes through the
// three volume quantiles, and the 5 equal-volume classes reproduce the hall-small anchor's table
// (d = 8.000, 14.543, 22.000, 29.485, 45.000 um; number fractions 0.806361, 0.134229, 0.038773,
// 0.016107, 0.004531) to the 6 digits it prints.
#include <doctest/doctest.h>

#include <random>

#include "../psd.hpp"

using namespace hall;

TEST_CASE("split log-normal passes through D10, D50, D90") {
  const auto p = SplitLogNormal::from_quantiles(8e-6, 22e-6, 45e-6);
  CHECK(p.volume_quantile(0.1) == doctest::Approx(8e-6).epsilon(1e-10));
  CHECK(p.volume_quantile(0.5) == doctest::Approx(22e-6).epsilon(1e-12));
  CHECK(p.volume_quantile(0.9) == doctest::Approx(45e-6).epsilon(1e-10));
  CHECK(p.volume_cdf(8e-6) == doctest::Approx(0.1).epsilon(1e-10));
  // the spreads of D10/D50/D90 = 8/22/45 um: 0.79 below the median, 0.56 above (ln units)
  CHECK(p.sigma_lo == doctest::Approx(0.7894).epsilon(1e-3));
  CHECK(p.sigma_hi == doctest::Approx(0.5589).epsilon(1e-3));
}

TEST_CASE("five equal-volume classes match the anchor's table") {
  const auto c = equal_volume_classes(SplitLogNormal::from_quantiles(8e-6, 22e-6, 45e-6), 5);
  const double d[] = {8.000e-6, 14.543e-6, 22.000e-6, 29.485e-6, 45.000e-6};
  const double nf[] = {0.806361, 0.134229, 0.038773, 0.016107, 0.004531};
  for (int i = 0; i < 5; ++i) {
    CHECK(c[i].diameter == doctest::Approx(d[i]).epsilon(5e-5));  // table rounded to 5 digits
    CHECK(c[i].number_fraction == doctest::Approx(nf[i]).epsilon(2e-5));
  }
  // counts of the anchor's 12 000-particle cloud: 9676 / 1611 / 465 / 193 / 55
  const auto n = class_counts(c, 12000);
  CHECK(n == std::vector<std::uint64_t>{9676, 1611, 465, 193, 55});
}

TEST_CASE("continuous sampling realises the volume quantiles") {
  // 200 000 samples truncated at volume quantiles 0.001-0.999: the realised volume-based
  // D10/D50/D90 must lie within 2 % of 8/22/45 um (sampling noise of the volume-weighted tail
  // is ~1 %; truncation moves the quantiles by < 0.3 %).
  const auto p = SplitLogNormal::from_quantiles(8e-6, 22e-6, 45e-6);
  ContinuousSampler s(p, 0.001, 0.999);
  std::mt19937_64 rng(3);
  std::vector<double> d(200000);
  for (auto& v : d) v = s(rng);
  const double q[] = {0.1, 0.5, 0.9};
  const auto r = volume_quantiles(d, q);
  CHECK(r[0] == doctest::Approx(8e-6).epsilon(0.02));
  CHECK(r[1] == doctest::Approx(22e-6).epsilon(0.02));
  CHECK(r[2] == doctest::Approx(45e-6).epsilon(0.02));
}
