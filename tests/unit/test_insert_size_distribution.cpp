// SPDX-License-Identifier: MIT
// Size distributions of the insertion tools (insert/size_distribution.hpp): the volume-number
// conversion against the Hatch-Choate relations and against numerical integration of
// volume density / d^3, sampled volume quantiles against D10/D50/D90 within their sampling
// error, a tabulated CDF fed with a log-normal's table, discrete classes and their counts,
// truncation, and the input errors. Each case states its reference and why its tolerance holds.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

// In a namespace of this file's own: test batches (GRANULE_UNITY_TESTS) compile several files as
// one, and the using-directives must not reach the others (granule::insert::detail would make
// their `detail::` ambiguous).
namespace granule_insert_size_distribution_tests {

using namespace granule;
using namespace granule::insert;

namespace {

/// Composite Simpson rule of f over [a, b] with n (even) intervals.
template <class F>
double ins_simpson(F&& f, double a, double b, int n) {
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * f(a + i * h);
  return s * h / 3.0;
}

/// The other-basis CDF of a split log-normal by quadrature: ∫ phi(x/s)/s e^(k x) over (-inf, X],
/// X = ln(d / d50), s = sigma_lo below 0 and sigma_hi above, each half integrated with its own
/// spread (the density jumps at x = 0).
double ins_split_other_cdf(const SplitLogNormal& p, double k, double d) {
  auto half = [k](double s) {
    return [k, s](double x) { return std::exp(-0.5 * x * x / (s * s) + k * x) / (std::sqrt(2 * pi) * s); };
  };
  const auto f_lo = half(p.sigma_lo()), f_hi = half(p.sigma_hi());
  const double a = -14 * p.sigma_lo(), b = 14 * p.sigma_hi(), X = std::log(d / p.d50());
  const double lower = ins_simpson(f_lo, a, 0.0, 40000), upper = ins_simpson(f_hi, 0.0, b, 40000);
  const double part = X <= 0 ? ins_simpson(f_lo, a, X, 40000) : lower + ins_simpson(f_hi, 0.0, X, 40000);
  return part / (lower + upper);
}

}  // namespace

TEST_CASE("insert: Hatch-Choate, the number median of a log-normal is the volume median x exp(-3 sigma^2)") {
  // Reference: Hatch & Choate 1929 (J. Franklin Inst. 207:369); Allen, Particle Size
  // Measurement (1997) ch. 4: by volume ln d ~ N(ln d_v, s^2) gives by number ln d ~ N(ln d_v -
  // 3 s^2, s^2). Tolerances: the medians are one exp (1e-14); the CDFs are one erfc each
  // (round-off, 1e-13); quantiles go through the bisection normal_quantile (1e-14 in z, so 1e-13
  // relative in d).
  for (double sg : {1.2, 1.6, 2.5}) {
    const double s = std::log(sg), dv = 40e-6, dn = dv * std::exp(-3 * s * s);
    const auto v = LogNormal::from_median(dv, sg, Basis::volume);
    CHECK(v.sigma() == doctest::Approx(s).epsilon(1e-15));
    CHECK(v.number_median() == doctest::Approx(dn).epsilon(1e-14));
    const auto n = LogNormal::from_median(dn, sg, Basis::number);
    CHECK(n.volume_median() == doctest::Approx(dv).epsilon(1e-14));
    for (double d : {1e-6, 5e-6, 20e-6, 40e-6, 90e-6, 300e-6}) {
      CHECK(v.number_cdf(d) == doctest::Approx(normal_cdf(std::log(d / dn) / s)).epsilon(1e-13));
      CHECK(v.volume_cdf(d) == doctest::Approx(normal_cdf(std::log(d / dv) / s)).epsilon(1e-13));
      CHECK(n.volume_cdf(d) == doctest::Approx(v.volume_cdf(d)).epsilon(1e-13));
    }
    CHECK(v.number_quantile(0.5) == doctest::Approx(dn).epsilon(1e-13));
    CHECK(v.volume_quantile(0.9) == doctest::Approx(dv * std::exp(z90 * s)).epsilon(1e-13));
    // The split log-normal with equal spreads is this log-normal; its other basis comes from the
    // closed form e^(k^2 s^2/2) Phi((X - k s^2)/s) of each half, which must reproduce the
    // Hatch-Choate law (round-off of a few exp and erfc: 1e-12 absolute in the CDF, 1e-12
    // relative in the quantile).
    const SplitLogNormal sv(dv, s, s, Basis::volume), sn(dn, s, s, Basis::number);
    for (double d : {2e-6, 10e-6, 30e-6, 40e-6, 70e-6, 200e-6}) {
      CHECK(sv.number_cdf(d) == doctest::Approx(v.number_cdf(d)).epsilon(1e-12).scale(1e-12));
      CHECK(sn.volume_cdf(d) == doctest::Approx(v.volume_cdf(d)).epsilon(1e-12).scale(1e-12));
    }
    for (double q : {0.01, 0.1, 0.5, 0.9, 0.99}) {
      CHECK(sv.number_quantile(q) == doctest::Approx(v.number_quantile(q)).epsilon(1e-12));
      CHECK(sn.volume_quantile(q) == doctest::Approx(v.volume_quantile(q)).epsilon(1e-12));
    }
  }
}

TEST_CASE("insert: the split log-normal's other basis is the integral of its density / d^3 (or x d^3)") {
  // Reference: the definition q0 ∝ q3 / d^3 (Allen 1997 ch. 4; ISO 9276-2), integrated by
  // Simpson's rule over each half (40 000 intervals: error (b - a) h^4 max|f''''| / 180 < 1e-12;
  // the tails beyond 14 sigma hold < 1e-40). Tolerance 1e-9 on the CDF; the quantile must invert
  // the CDF to 1e-10 (bisection normal_quantile).
  for (Basis b : {Basis::volume, Basis::number}) {
    const auto p = SplitLogNormal::from_quantiles(8e-6, 22e-6, 45e-6, b);
    const double k = b == Basis::volume ? -3.0 : 3.0;
    for (double d : {3e-6, 8e-6, 15e-6, 22e-6, 30e-6, 45e-6, 80e-6}) {
      const double ref = ins_split_other_cdf(p, k, d);
      const double got = b == Basis::volume ? p.number_cdf(d) : p.volume_cdf(d);
      CHECK(got == doctest::Approx(ref).epsilon(1e-9).scale(1e-9));
      if (ref > 1e-6 && ref < 1 - 1e-6) {
        const double back = b == Basis::volume ? p.number_quantile(got) : p.volume_quantile(got);
        CHECK(back == doctest::Approx(d).epsilon(1e-10));
      }
    }
  }
  // by volume, the number fraction below D10 is far above 10 %: most particles are small
  const auto v = SplitLogNormal::from_quantiles(8e-6, 22e-6, 45e-6);
  CHECK(v.number_cdf(8e-6) > 0.5);
}

TEST_CASE("insert: sampled volume quantiles approach D10/D50/D90 within their sampling error") {
  // Reference: a sample quantile's asymptotic standard error sqrt(q (1 - q) / n) / f(x_q)
  // (Serfling 1980, Approximation Theorems of Mathematical Statistics, sec. 2.3.3), here of the
  // volume-weighted sample, so n is Kish's effective size (sum w)^2 / sum w^2 with w = d^3
  // (Kish 1965, Survey Sampling, sec. 11.7), f the volume density per unit ln d at the quantile
  // (at D50 the smaller of its two sides). Tolerance: 4 standard errors in ln d (a two-sided
  // 4-sigma band fails by chance with probability 6e-5; the seed is fixed).
  const auto p = SplitLogNormal::from_quantiles(8e-6, 22e-6, 45e-6);
  const double qs[] = {0.1, 0.5, 0.9}, ds[] = {8e-6, 22e-6, 45e-6};
  auto check_sample = [&](const std::vector<double>& d, bool expect_within) {
    double sw = 0, sw2 = 0;
    for (double x : d) sw += x * x * x, sw2 += x * x * x * x * x * x;
    const double n_eff = sw * sw / sw2;
    const auto real = volume_quantiles(d, qs);
    for (int i = 0; i < 3; ++i) {
      const double f = i == 1 ? 1.0 / (std::sqrt(2 * pi) * std::max(p.sigma_lo(), p.sigma_hi())) : p.density_ln(ds[i]);
      const double se = std::sqrt(qs[i] * (1 - qs[i]) / n_eff) / f;
      const double err = std::abs(std::log(real[i] / ds[i]));
      if (expect_within) {
        CHECK(err < 4 * se);
        CHECK(se < 0.02);  // the sample is large enough for the check to mean something
      } else if (i == 1) {
        CHECK(err > 4 * se);
      }
    }
  };
  Engine g(2024);
  check_sample(sample_diameters(p, 400000, g), true);
  // the check can fail: drawing the volume law as if it were the number law (no d^3 conversion)
  // realises a volume D50 far above 22 um
  std::vector<double> wrong(100000);
  for (double& x : wrong) x = p.volume_quantile(uniform_open01(g));
  check_sample(wrong, false);
}

TEST_CASE("insert: a tabulated CDF fed with a log-normal's table reproduces it in both bases") {
  // Reference: LogNormal (Hatch-Choate for the other basis). The table holds Q3 at n points in
  // z = ln(d / d_v) / s from -10 to 8; between points Q is linear in ln d, so its error is at
  // most h^2 / 8 max|d^2 Q / dz^2| = h^2 phi(1) / 8 (linear interpolation error bound; |z phi(z)|
  // <= phi(1)). The number basis integrates that piecewise density exactly, so its error is of
  // the same second order: halving h must divide it by about 4 (checked > 3).
  const double dv = 30e-6, sg = 1.5, s = std::log(sg);
  const auto ln = LogNormal::from_median(dv, sg, Basis::volume);
  auto table = [&](int n) {
    std::vector<double> d(n), q(n);
    for (int i = 0; i < n; ++i) {
      const double z = -10.0 + 18.0 * i / (n - 1);
      d[i] = dv * std::exp(s * z), q[i] = normal_cdf(z);
    }
    return TabulatedCdf(d, q, Basis::volume);
  };
  double err_n[2] = {0, 0};
  for (int r = 0; r < 2; ++r) {
    const int n = r == 0 ? 401 : 801;
    const double h = 18.0 / (n - 1);
    const TabulatedCdf t = table(n);
    double err_v = 0;
    for (int i = 0; i <= 1000; ++i) {
      const double d = dv * std::exp(s * (-4.0 + 8.0 * i / 1000));
      err_v = std::max(err_v, std::abs(t.volume_cdf(d) - ln.volume_cdf(d)));
      err_n[r] = std::max(err_n[r], std::abs(t.number_cdf(d) - ln.number_cdf(d)));
    }
    CHECK(err_v <= h * h * 0.24197072451914337 / 8 + 1e-15);
    for (double q : {0.1, 0.5, 0.9})  // the quantile's error: the CDF's over the density, < 1e-3
      CHECK(t.volume_quantile(q) == doctest::Approx(ln.volume_quantile(q)).epsilon(1e-3));
    CHECK(t.number_quantile(0.5) == doctest::Approx(ln.number_median()).epsilon(2e-3));
  }
  CHECK(err_n[0] < 1e-3);
  CHECK(err_n[1] < err_n[0] / 3);
  // a number-basis table of the number law gives back the volume median (Hatch-Choate inverse)
  std::vector<double> d(601), q(601);
  for (int i = 0; i < 601; ++i) {
    const double z = -10.0 + 20.0 * i / 600;
    d[i] = ln.number_median() * std::exp(s * z), q[i] = normal_cdf(z);
  }
  q.back() = 1.0;
  const TabulatedCdf tn(d, q, Basis::number);
  CHECK(tn.volume_quantile(0.5) == doctest::Approx(dv).epsilon(2e-3));
  CHECK(tn.number_quantile(0.5) == doctest::Approx(ln.number_median()).epsilon(1e-3));
}

TEST_CASE("insert: discrete classes convert their fractions and their counts sum to n") {
  // Reference: number fraction ∝ volume fraction / d^3 (exact arithmetic, 1e-14); counts by
  // largest remainder: sum exactly n, each within 1 of n x fraction.
  const DiscreteSizes v({40e-6, 10e-6, 20e-6}, {0.5, 0.2, 0.3}, Basis::volume);  // any order
  const auto& c = v.classes();
  REQUIRE(c.size() == 3);
  CHECK(c[0].diameter == 10e-6);
  CHECK(c[2].diameter == 40e-6);
  const double w[] = {0.2 / 1e-15, 0.3 / 8e-15, 0.5 / 64e-15}, sw = w[0] + w[1] + w[2];
  for (int i = 0; i < 3; ++i) CHECK(c[i].number_fraction == doctest::Approx(w[i] / sw).epsilon(1e-14));
  CHECK(v.volume_cdf(15e-6) == doctest::Approx(0.2).epsilon(1e-15));
  CHECK(v.volume_cdf(40e-6) == 1.0);
  CHECK(v.volume_cdf(5e-6) == 0.0);
  CHECK(v.volume_quantile(0.1) == 10e-6);
  CHECK(v.volume_quantile(0.2) == 10e-6);
  CHECK(v.volume_quantile(0.25) == 20e-6);
  CHECK(v.volume_quantile(0.9) == 40e-6);
  for (std::uint64_t n : {1ull, 2ull, 7ull, 1000ull, 12345ull, 999999ull}) {
    const auto k = class_counts(c, n);
    CHECK(std::accumulate(k.begin(), k.end(), std::uint64_t{0}) == n);
    for (int i = 0; i < 3; ++i) CHECK(std::abs(static_cast<double>(k[i]) - c[i].number_fraction * n) < 1.0);
  }
  // by number: volume fraction ∝ number fraction x d^3
  const DiscreteSizes nb({1e-3, 2e-3}, {0.8, 0.2}, Basis::number);
  CHECK(nb.classes()[1].volume_fraction == doctest::Approx(0.2 * 8 / (0.8 + 0.2 * 8)).epsilon(1e-14));
  // sampling by number: class frequencies within 5 binomial standard deviations
  Engine g(11);
  int big = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) big += sample_diameter(nb, g) == 2e-3;
  CHECK(std::abs(big - 0.2 * n) < 5 * std::sqrt(n * 0.2 * 0.8));
  // equal-volume classes of discrete sizes pick the class at each middle volume quantile
  const auto ev = equal_volume_classes(v, 10);  // quantiles 0.05 .. 0.95: 2 x 10 um, 3 x 20, 5 x 40
  int at[3] = {0, 0, 0};
  for (const auto& e : ev) at[e.diameter == 10e-6 ? 0 : e.diameter == 20e-6 ? 1 : 2]++;
  CHECK(at[0] == 2);
  CHECK(at[1] == 3);
  CHECK(at[2] == 5);
}

TEST_CASE("insert: equal-volume classes of a continuous law, and truncation") {
  // Reference: the definitions (class i at Q3^-1((i + 1/2)/K), number fraction ∝ 1 / d^3;
  // Truncated renormalises the base between its bounds). Exact up to round-off (1e-12).
  const auto p = SplitLogNormal::from_quantiles(8e-6, 22e-6, 45e-6);
  const auto c = equal_volume_classes(p, 5);
  double sn = 0;
  for (int i = 0; i < 5; ++i) {
    CHECK(c[i].diameter == p.volume_quantile((i + 0.5) / 5));
    CHECK(c[i].volume_fraction == 0.2);
    sn += c[i].number_fraction;
  }
  CHECK(sn == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(c[0].number_fraction / c[4].number_fraction ==
        doctest::Approx(std::pow(c[4].diameter / c[0].diameter, 3)).epsilon(1e-12));
  const auto t = Truncated<SplitLogNormal>::by_volume_quantiles(p, 0.1, 0.9);
  CHECK(t.d_min() == doctest::Approx(8e-6).epsilon(1e-10));
  CHECK(t.d_max() == doctest::Approx(45e-6).epsilon(1e-10));
  CHECK(t.volume_quantile(0.5) == doctest::Approx(22e-6).epsilon(1e-12));
  CHECK(t.volume_cdf(22e-6) == doctest::Approx(0.5).epsilon(1e-12));
  CHECK(t.volume_cdf(7e-6) == 0.0);
  CHECK(t.number_cdf(50e-6) == 1.0);
  Engine g(5);
  for (int i = 0; i < 10000; ++i) {
    const double d = sample_diameter(t, g);
    REQUIRE(d >= t.d_min());
    REQUIRE(d <= t.d_max());
  }
  const auto tn = Truncated<SplitLogNormal>::by_number_quantiles(p, 0.2, 0.7);
  CHECK(tn.number_quantile(0.0) == doctest::Approx(p.number_quantile(0.2)).epsilon(1e-12));
  CHECK(tn.number_cdf(p.number_quantile(0.45)) == doctest::Approx(0.5).epsilon(1e-9));
}

TEST_CASE("insert: size distribution inputs are checked (InputError)") {
  CHECK_THROWS_AS(SplitLogNormal::from_quantiles(22e-6, 22e-6, 45e-6), InputError);  // D10 = D50
  CHECK_THROWS_AS(SplitLogNormal::from_quantiles(8e-6, 50e-6, 45e-6), InputError);   // D90 < D50
  CHECK_THROWS_AS(SplitLogNormal::from_quantiles(0.0, 22e-6, 45e-6), InputError);
  CHECK_THROWS_AS(SplitLogNormal::from_quantiles(-1e-6, 22e-6, 45e-6), InputError);
  CHECK_THROWS_AS(SplitLogNormal::from_quantiles(std::nan(""), 22e-6, 45e-6), InputError);
  try {
    SplitLogNormal::from_quantiles(30e-6, 22e-6, 45e-6);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.field() == "d10");
  }
  CHECK_THROWS_AS(SplitLogNormal(22e-6, 0.0, 0.5), InputError);
  CHECK_THROWS_AS(LogNormal::from_median(0.0, 1.5), InputError);
  CHECK_THROWS_AS(LogNormal::from_median(1e-5, 1.0), InputError);  // no spread
  CHECK_THROWS_AS(LogNormal::from_median(1e-5, 0.5), InputError);
  // tables
  CHECK_THROWS_AS(TabulatedCdf({1e-6, 2e-6, 2e-6}, {0, 0.5, 1}, Basis::volume), InputError);  // not increasing
  CHECK_THROWS_AS(TabulatedCdf({1e-6, 2e-6, 3e-6}, {0, 0.6, 0.5}, Basis::volume), InputError);  // Q decreasing
  CHECK_THROWS_AS(TabulatedCdf({1e-6, 2e-6, 3e-6}, {0, 50, 100}, Basis::volume), InputError);  // percent
  CHECK_THROWS_AS(TabulatedCdf({1e-6, 2e-6, 3e-6}, {0.1, 0.5, 1}, Basis::volume), InputError);  // not from 0
  CHECK_THROWS_AS(TabulatedCdf({1e-6, 2e-6}, {0, 0.5, 1}, Basis::volume), InputError);  // sizes differ
  CHECK_THROWS_AS(TabulatedCdf({1e-6}, {1}, Basis::volume), InputError);
  CHECK_THROWS_AS(TabulatedCdf({0.0, 2e-6}, {0, 1}, Basis::volume), InputError);
  // discrete
  CHECK_THROWS_AS(DiscreteSizes({1e-3, 2e-3}, {0.5, 0.4}, Basis::volume), InputError);  // sum 0.9
  try {
    DiscreteSizes({1e-3, 2e-3}, {0.5, 0.6}, Basis::number);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.field() == "fractions");
  }
  CHECK_THROWS_AS(DiscreteSizes({1e-3, 2e-3}, {1.2, -0.2}, Basis::volume), InputError);
  CHECK_THROWS_AS(DiscreteSizes({0.0, 2e-3}, {0.5, 0.5}, Basis::volume), InputError);
  CHECK_THROWS_AS(DiscreteSizes({1e-3, 1e-3}, {0.5, 0.5}, Basis::volume), InputError);
  CHECK_THROWS_AS(DiscreteSizes({}, {}, Basis::volume), InputError);
  // quantiles, classes, counts, truncation
  const auto p = SplitLogNormal::from_quantiles(8e-6, 22e-6, 45e-6);
  CHECK_THROWS_AS(p.volume_quantile(1.5), InputError);
  CHECK_THROWS_AS(p.number_quantile(-0.1), InputError);
  CHECK_THROWS_AS(normal_quantile(1.0), InputError);
  CHECK_THROWS_AS(equal_volume_classes(p, 0), InputError);
  const std::vector<SizeClass> bad{{1e-3, 0.5, 0.5}, {2e-3, 0.5, 0.6}};
  CHECK_THROWS_AS(class_counts(bad, 10), InputError);
  CHECK_THROWS_AS(Truncated<SplitLogNormal>::by_volume_quantiles(p, 0.9, 0.1), InputError);
  CHECK_THROWS_AS(Truncated<SplitLogNormal>(p, 10e-6, 5e-6), InputError);
}

}  // namespace granule_insert_size_distribution_tests
