// SPDX-License-Identifier: MIT
#pragma once
// Particle size distributions for insertion (as LIGGGHTS `fix particledistribution/discrete`,
// with continuous laws too): split log-normal through D10/D50/D90, log-normal, tabulated CDF,
// discrete classes. Each gives its cumulative distribution and quantile by volume and by number,
// draws diameters by number (inverse transform, sample_diameter) and cuts itself into K
// equal-volume classes (equal_volume_classes).
//
// Notation (ISO 9276-1:1998, ISO 9276-2:2014): Q0(d) is the cumulative distribution by number
// (type r = 0), Q3(d) by volume (r = 3, mass at constant density; what laser diffraction and
// sieving report). D10/D50/D90 are the Q3 quantiles. A distribution is given in one of the two
// bases (Basis) and converted to the other by
//     q0(d) ∝ q3(d) / d^3        (number density ∝ volume density / d^3, densities per unit d
//                                 or per unit ln d alike: the factor d of the change of variable
//                                 cancels in the normalisation)
//     Q0(d) = ∫_0^d q3(s) s^-3 ds / ∫_0^∞ q3(s) s^-3 ds,  and back with d^+3
// (Allen, Particle Size Measurement, 5th ed. 1997, vol. 1, ch. 4; ISO 9276-2 sec. 4). For a
// log-normal law the conversion keeps the spread and moves the median (Hatch & Choate 1929,
// J. Franklin Inst. 207:369; Allen ch. 4):
//     number median = volume median * exp(-3 sigma^2),  sigma = ln(geometric standard deviation).
// With x = ln(d / d50) the integrals are closed forms: for a normal law of x with spread s,
//     ∫_-∞^X φ(x/s)/s e^(k x) dx = e^(k^2 s^2 / 2) Φ((X - k s^2) / s),   k = -3 or +3,
// which gives the other basis of the log-normal and of each half of the split log-normal
// exactly; a tabulated CDF is linear in ln d between its points, so its other basis integrates
// e^(k x) over each piece exactly.
//
// Laws:
//  - SplitLogNormal: ln d normal with spread s_lo below the median and s_hi above, each half
//    carrying half of its basis (a single log-normal cannot pass through D10, D50 and D90 when
//    ln(D50/D10) != ln(D90/D50)): s_lo = ln(D50/D10)/z90, s_hi = ln(D90/D50)/z90, z90 = Φ^-1(0.9).
//  - LogNormal: median and geometric standard deviation sigma_g = exp(sigma), in either basis.
//  - TabulatedCdf: points (d_i, Q_i) in either basis, Q linear in ln d between them.
//  - DiscreteSizes: diameters with fractions by number or by volume (only those diameters).
//  - Truncated<D>: any of them cut to [d_lo, d_hi] and renormalised (bounded sizes keep the
//    smallest particle, and so the time step, bounded).
// Equal-volume classes (equal_volume_classes): K classes of volume fraction 1/K, each represented
// by the diameter at its middle volume quantile Q3^-1((i + 1/2)/K); number fraction
// ∝ (1/K) / d_i^3, normalised. class_counts turns fractions into integer counts summing to n by
// largest-remainder rounding. Sampling (sample_diameter) returns Q0^-1(u), u uniform in (0, 1)
// from insert/random.hpp, so draws are reproducible with any standard library.
#include <granule/core/error.hpp>
#include <granule/core/types.hpp>
#include <granule/insert/random.hpp>

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <numeric>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace granule::insert {

/// The basis a distribution is given in: by number (Q0) or by volume (Q3, = mass).
enum class Basis { number, volume };

inline const char* to_string(Basis b) { return b == Basis::number ? "number" : "volume"; }

/// Standard normal quantile z_p for p = 0.9 (D90 = median * exp(1.2816 sigma)).
inline constexpr double z90 = 1.2815515655446004;

/// Standard normal CDF Φ(z).
inline double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

/// Φ^-1(p) for p in (0, 1) by bisection on [-40, 40] to an interval below 1e-14 (deterministic,
/// accurate to about 1e-14 in z, enough for size quantiles).
inline double normal_quantile(double p) {
  if (!(p > 0 && p < 1)) throw InputError("p", granule::detail::to_text(p), "a normal quantile needs 0 < p < 1");
  double lo = -40, hi = 40;
  for (int it = 0; it < 200 && hi - lo > 1e-14; ++it) {
    const double mid = 0.5 * (lo + hi);
    (normal_cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// A size class: diameter [m], volume and number fractions [-].
struct SizeClass {
  double diameter = 0, volume_fraction = 0, number_fraction = 0;
};

/// What every distribution provides: cumulative fractions finer than d [m] and their inverses
/// (q in [0, 1]; 0 and 1 give the smallest and largest diameter, 0 and infinity for unbounded
/// laws), by volume and by number.
template <class D>
concept SizeDistribution = requires(const D& s, double x) {
  { s.volume_cdf(x) } -> std::convertible_to<double>;
  { s.volume_quantile(x) } -> std::convertible_to<double>;
  { s.number_cdf(x) } -> std::convertible_to<double>;
  { s.number_quantile(x) } -> std::convertible_to<double>;
};

namespace detail {

inline void check_fraction(const char* field, double q) {
  if (!(q >= 0.0 && q <= 1.0))
    throw InputError(field, granule::detail::to_text(q), "a cumulative fraction must lie in [0, 1]");
}
inline void check_diameter(const char* field, double d) {
  if (!(std::isfinite(d) && d > 0.0))
    throw InputError(field, granule::detail::to_text(d), "a diameter must be finite and > 0 [m]");
}

/// e^(k^2 s^2 / 2 - c) Φ(a): the weights of the closed forms, c keeping the exponent bounded.
inline double weighted_cdf(double k, double s, double c, double a) {
  return std::exp(0.5 * k * k * s * s - c) * normal_cdf(a);
}

/// A split normal law of x = ln(d / d50) (spread lo below 0, hi above, half the mass on each
/// side) in its own basis, and its other basis by the weight e^(k x).
struct SplitNormal {
  double lo = 1, hi = 1, k = -3;
  double c = 0, w_lo = 0.5, w_hi = 0.5;  // other-basis masses of the two halves (scaled by e^-c)
  SplitNormal(double s_lo, double s_hi, double k_) : lo(s_lo), hi(s_hi), k(k_) {
    c = 0.5 * k * k * std::max(lo, hi) * std::max(lo, hi);
    w_lo = weighted_cdf(k, lo, c, -k * lo);  // ∫_-∞^0
    w_hi = weighted_cdf(k, hi, c, k * hi);   // ∫_0^∞ = e^(..) (1 - Φ(-k hi))
  }
  double own_cdf(double x) const { return normal_cdf(x / (x < 0 ? lo : hi)); }
  double own_quantile(double q) const {
    const double z = normal_quantile(q);
    return z * (z < 0 ? lo : hi);
  }
  double other_cdf(double x) const {
    const double m = w_lo + w_hi;
    if (x <= 0) return weighted_cdf(k, lo, c, (x - k * lo * lo) / lo) / m;
    return 1.0 - weighted_cdf(k, hi, c, -(x - k * hi * hi) / hi) / m;  // the upper tail
  }
  double other_quantile(double q) const {
    const double m = w_lo + w_hi;
    if (q * m <= w_lo) {
      const double p = q * m / std::exp(0.5 * k * k * lo * lo - c);
      return lo * normal_quantile(std::clamp(p, 1e-300, 1.0 - 1e-16)) + k * lo * lo;
    }
    const double t = (1.0 - q) * m / std::exp(0.5 * k * k * hi * hi - c);
    return k * hi * hi - hi * normal_quantile(std::clamp(t, 1e-300, 1.0 - 1e-16));
  }
};

}  // namespace detail

/// Split log-normal: ln d normal around ln d50 with spread sigma_lo below and sigma_hi above,
/// each half holding half of the distribution in its basis (Basis::volume: the D10/D50/D90 of
/// laser diffraction).
class SplitLogNormal {
 public:
  SplitLogNormal() = default;
  /// Median d50 [m] and the two spreads (ln units, > 0) in basis b.
  SplitLogNormal(double d50, double sigma_lo, double sigma_hi, Basis b = Basis::volume)
      : d50_(d50), sigma_lo_(sigma_lo), sigma_hi_(sigma_hi), basis_(b) {
    detail::check_diameter("d50", d50);
    for (double s : {sigma_lo, sigma_hi})
      if (!(std::isfinite(s) && s > 0))
        throw InputError("sigma", granule::detail::to_text(s), "a log-normal spread must be finite and > 0");
    law_ = detail::SplitNormal(sigma_lo, sigma_hi, b == Basis::volume ? -3.0 : 3.0);
  }
  /// Through the quantiles D10 < D50 < D90 [m] of basis b: sigma_lo = ln(D50/D10)/z90,
  /// sigma_hi = ln(D90/D50)/z90.
  static SplitLogNormal from_quantiles(double d10, double d50, double d90, Basis b = Basis::volume) {
    detail::check_diameter("d10", d10);
    detail::check_diameter("d50", d50);
    detail::check_diameter("d90", d90);
    if (!(d10 < d50))
      throw InputError("d10", granule::detail::to_text(d10),
                       "D10 must be smaller than D50 (" + granule::detail::to_text(d50) + ")");
    if (!(d50 < d90))
      throw InputError("d90", granule::detail::to_text(d90),
                       "D90 must be larger than D50 (" + granule::detail::to_text(d50) + ")");
    return {d50, std::log(d50 / d10) / z90, std::log(d90 / d50) / z90, b};
  }
  double d50() const { return d50_; }
  double sigma_lo() const { return sigma_lo_; }
  double sigma_hi() const { return sigma_hi_; }
  Basis basis() const { return basis_; }

  double volume_cdf(double d) const { return cdf(d, basis_ == Basis::volume); }
  double volume_quantile(double q) const { return quantile(q, basis_ == Basis::volume); }
  double number_cdf(double d) const { return cdf(d, basis_ == Basis::number); }
  double number_quantile(double q) const { return quantile(q, basis_ == Basis::number); }
  /// Density of the own basis per unit ln d (discontinuous at d50 when the spreads differ).
  double density_ln(double d) const {
    const double x = std::log(d / d50_);
    const double s = x < 0 ? sigma_lo_ : sigma_hi_;
    return std::exp(-0.5 * x * x / (s * s)) / (std::sqrt(2 * pi) * s);
  }

 private:
  double cdf(double d, bool own) const {
    if (!(d > 0)) return 0.0;
    if (std::isinf(d)) return 1.0;
    const double x = std::log(d / d50_);
    return own ? law_.own_cdf(x) : law_.other_cdf(x);
  }
  double quantile(double q, bool own) const {
    detail::check_fraction("q", q);
    if (q == 0.0) return 0.0;
    if (q == 1.0) return std::numeric_limits<double>::infinity();
    if (own) {  // d50 exp(z s): the formula of the examples' earlier versions, kept bit for bit
      const double z = normal_quantile(q);
      return d50_ * std::exp(z * (z < 0 ? sigma_lo_ : sigma_hi_));
    }
    return d50_ * std::exp(law_.other_quantile(q));
  }
  double d50_ = 1, sigma_lo_ = 1, sigma_hi_ = 1;
  Basis basis_ = Basis::volume;
  detail::SplitNormal law_{1, 1, -3};
};

/// Log-normal law: ln d ~ N(ln median, sigma^2) in its basis; the other basis is log-normal with
/// the same sigma and the median moved by exp(±3 sigma^2) (Hatch-Choate).
class LogNormal {
 public:
  LogNormal() = default;
  /// Median [m] and geometric standard deviation sigma_g = exp(sigma) > 1 of basis b.
  static LogNormal from_median(double median, double geometric_sd, Basis b = Basis::volume) {
    detail::check_diameter("median", median);
    if (!(std::isfinite(geometric_sd) && geometric_sd > 1.0))
      throw InputError("geometric_sd", granule::detail::to_text(geometric_sd),
                       "a geometric standard deviation must be finite and > 1");
    LogNormal l;
    l.sigma_ = std::log(geometric_sd);
    const double shift = std::exp(3.0 * l.sigma_ * l.sigma_);
    l.volume_median_ = b == Basis::volume ? median : median * shift;
    l.number_median_ = b == Basis::number ? median : median / shift;
    return l;
  }
  double sigma() const { return sigma_; }
  double geometric_sd() const { return std::exp(sigma_); }
  double volume_median() const { return volume_median_; }
  double number_median() const { return number_median_; }

  double volume_cdf(double d) const { return cdf(d, volume_median_); }
  double number_cdf(double d) const { return cdf(d, number_median_); }
  double volume_quantile(double q) const { return quantile(q, volume_median_); }
  double number_quantile(double q) const { return quantile(q, number_median_); }

 private:
  double cdf(double d, double median) const {
    if (!(d > 0)) return 0.0;
    if (std::isinf(d)) return 1.0;
    return normal_cdf(std::log(d / median) / sigma_);
  }
  double quantile(double q, double median) const {
    detail::check_fraction("q", q);
    if (q == 0.0) return 0.0;
    if (q == 1.0) return std::numeric_limits<double>::infinity();
    return median * std::exp(sigma_ * normal_quantile(q));
  }
  double sigma_ = 0.5, volume_median_ = 1, number_median_ = 1;
};

/// A tabulated cumulative distribution: points (d_i, Q_i), d strictly increasing, Q
/// non-decreasing from 0 to 1, in basis b; Q is linear in ln d between the points (and 0 below
/// d_0, 1 above d_last). The other basis integrates e^(±3 x) over each piece exactly.
class TabulatedCdf {
 public:
  TabulatedCdf() = default;
  /// Diameters [m] and cumulative fractions [-] (first 0, last 1, within 1e-9).
  TabulatedCdf(const std::vector<double>& diameters, std::vector<double> cumulative, Basis b) {
    std::vector<double> x;
    x.reserve(diameters.size());
    for (double d : diameters) {
      detail::check_diameter("diameter", d);
      x.push_back(std::log(d));
    }
    init(std::move(x), std::move(cumulative), b);
  }
  /// The table given in x = ln(d / 1 m) directly (no rounding through exp and log).
  static TabulatedCdf from_log_diameters(std::vector<double> ln_d, std::vector<double> cumulative,
                                         Basis b) {
    TabulatedCdf t;
    t.init(std::move(ln_d), std::move(cumulative), b);
    return t;
  }
  Basis basis() const { return basis_; }
  std::size_t size() const { return x_.size(); }
  double d_min() const { return std::exp(x_.front()); }
  double d_max() const { return std::exp(x_.back()); }

  double volume_cdf(double d) const { return basis_ == Basis::volume ? own_cdf(d) : other_cdf(d); }
  double number_cdf(double d) const { return basis_ == Basis::number ? own_cdf(d) : other_cdf(d); }
  double volume_quantile(double q) const {
    return basis_ == Basis::volume ? own_quantile(q) : other_quantile(q);
  }
  double number_quantile(double q) const {
    return basis_ == Basis::number ? own_quantile(q) : other_quantile(q);
  }

 private:
  void init(std::vector<double> x, std::vector<double> f, Basis b) {
    using granule::detail::to_text;
    if (x.size() != f.size())
      throw InputError("cumulative", std::to_string(f.size()) + " values",
                       "needs one per diameter (" + std::to_string(x.size()) + ")");
    if (x.size() < 2) throw InputError("diameters", std::to_string(x.size()), "a table needs at least 2 points");
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!std::isfinite(x[i])) throw InputError("diameter", to_text(std::exp(x[i])), "must be finite and > 0 [m]");
      if (!std::isfinite(f[i])) throw InputError("cumulative", to_text(f[i]), "must be finite");
      if (i > 0 && !(x[i] > x[i - 1]))
        throw InputError("diameter", to_text(std::exp(x[i])),
                         "diameters must increase strictly (after " + to_text(std::exp(x[i - 1])) + ")");
      if (i > 0 && f[i] < f[i - 1])
        throw InputError("cumulative", to_text(f[i]),
                         "cumulative fractions must not decrease (after " + to_text(f[i - 1]) + ")");
    }
    if (std::abs(f.front()) > 1e-9 || std::abs(f.back() - 1.0) > 1e-9)
      throw InputError("cumulative", to_text(f.front()) + " .. " + to_text(f.back()),
                       "a cumulative distribution must run from 0 to 1 (fractions, not percent)");
    f.front() = 0.0;
    f.back() = 1.0;
    x_ = std::move(x);
    f_ = std::move(f);
    basis_ = b;
    // the other basis: per piece the own density g_i = dQ/dx is constant, so the other mass is
    // g_i ∫ e^(k (x - x_ref)) dx; x_ref at the end where the exponent is largest (no overflow)
    k_ = b == Basis::volume ? -3.0 : 3.0;
    xref_ = k_ > 0 ? x_.back() : x_.front();
    g_.assign(x_.size() - 1, 0.0);
    c_.assign(x_.size(), 0.0);
    for (std::size_t i = 0; i + 1 < x_.size(); ++i) {
      g_[i] = (f_[i + 1] - f_[i]) / (x_[i + 1] - x_[i]);
      c_[i + 1] = c_[i] + g_[i] * (e(x_[i + 1]) - e(x_[i])) / k_;
    }
    if (!(c_.back() > 0)) throw InputError("cumulative", "all equal", "the table holds no particles");
  }
  double e(double x) const { return std::exp(k_ * (x - xref_)); }
  double own_cdf(double d) const {
    if (!(d > 0)) return 0.0;
    const double x = std::log(d);
    if (x <= x_.front()) return 0.0;
    if (x >= x_.back()) return 1.0;
    const std::size_t i = static_cast<std::size_t>(std::upper_bound(x_.begin(), x_.end(), x) - x_.begin()) - 1;
    return f_[i] + (f_[i + 1] - f_[i]) * (x - x_[i]) / (x_[i + 1] - x_[i]);
  }
  /// The inverse of the piecewise-linear Q: the piece where Q first exceeds q (flat pieces
  /// skipped), linear in ln d within it.
  double own_quantile(double q) const {
    detail::check_fraction("q", q);
    const auto it = std::upper_bound(f_.begin(), f_.end(), q);
    const std::size_t i =
        std::clamp<std::size_t>(static_cast<std::size_t>(it - f_.begin()), 1, f_.size() - 1);
    const double t = (q - f_[i - 1]) / std::max(1e-300, f_[i] - f_[i - 1]);
    return std::exp(x_[i - 1] + t * (x_[i] - x_[i - 1]));
  }
  double other_cdf(double d) const {
    if (!(d > 0)) return 0.0;
    const double x = std::log(d);
    if (x <= x_.front()) return 0.0;
    if (x >= x_.back()) return 1.0;
    const std::size_t i = static_cast<std::size_t>(std::upper_bound(x_.begin(), x_.end(), x) - x_.begin()) - 1;
    return (c_[i] + g_[i] * (e(x) - e(x_[i])) / k_) / c_.back();
  }
  double other_quantile(double q) const {
    detail::check_fraction("q", q);
    const double target = q * c_.back();
    auto it = std::upper_bound(c_.begin(), c_.end(), target);
    std::size_t i = std::clamp<std::size_t>(static_cast<std::size_t>(it - c_.begin()), 1, c_.size() - 1) - 1;
    while (i + 1 < g_.size() && g_[i] == 0.0) ++i;  // a flat piece holds nothing
    if (g_[i] == 0.0) return std::exp(x_[i + 1]);
    const double v = e(x_[i]) + k_ * (target - c_[i]) / g_[i];
    const double x = xref_ + std::log(std::max(v, 1e-300)) / k_;
    return std::exp(std::clamp(x, x_[i], x_[i + 1]));
  }
  std::vector<double> x_{0.0, 1.0}, f_{0.0, 1.0}, g_{1.0}, c_{0.0, 1.0};
  double k_ = -3, xref_ = 0;
  Basis basis_ = Basis::volume;
};

/// Discrete sizes: diameters [m] with their fractions by number or by volume (fractions >= 0
/// summing to 1 within 1e-6; they are normalised exactly). The CDFs are steps; a quantile is the
/// smallest diameter whose cumulative fraction reaches q.
class DiscreteSizes {
 public:
  DiscreteSizes() = default;
  DiscreteSizes(std::vector<double> diameters, std::vector<double> fractions, Basis b) {
    using granule::detail::to_text;
    if (diameters.empty()) throw InputError("diameters", "0 classes", "needs at least one size class");
    if (diameters.size() != fractions.size())
      throw InputError("fractions", std::to_string(fractions.size()) + " values",
                       "needs one per diameter (" + std::to_string(diameters.size()) + ")");
    std::vector<std::size_t> order(diameters.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t c) { return diameters[a] < diameters[c]; });
    double sum = 0;
    for (std::size_t i = 0; i < diameters.size(); ++i) {
      detail::check_diameter("diameter", diameters[i]);
      if (!(std::isfinite(fractions[i]) && fractions[i] >= 0))
        throw InputError("fraction", to_text(fractions[i]), "a fraction must be finite and >= 0");
      sum += fractions[i];
    }
    for (std::size_t i = 1; i < order.size(); ++i)
      if (diameters[order[i]] == diameters[order[i - 1]])
        throw InputError("diameter", to_text(diameters[order[i]]), "appears twice");
    if (std::abs(sum - 1.0) > 1e-6)
      throw InputError("fractions", to_text(sum), std::string("the ") + to_string(b) + " fractions must sum to 1");
    classes_.clear();
    double other = 0;
    for (std::size_t i : order) {
      SizeClass c;
      c.diameter = diameters[i];
      const double f = fractions[i] / sum, d3 = c.diameter * c.diameter * c.diameter;
      if (b == Basis::volume)
        c.volume_fraction = f, c.number_fraction = f / d3;
      else
        c.number_fraction = f, c.volume_fraction = f * d3;
      other += b == Basis::volume ? c.number_fraction : c.volume_fraction;
      classes_.push_back(c);
    }
    for (SizeClass& c : classes_) (b == Basis::volume ? c.number_fraction : c.volume_fraction) /= other;
    cum_v_.assign(1, 0.0);
    cum_n_.assign(1, 0.0);
    for (const SizeClass& c : classes_) {
      cum_v_.push_back(cum_v_.back() + c.volume_fraction);
      cum_n_.push_back(cum_n_.back() + c.number_fraction);
    }
  }
  const std::vector<SizeClass>& classes() const { return classes_; }

  double volume_cdf(double d) const { return cdf(d, cum_v_); }
  double number_cdf(double d) const { return cdf(d, cum_n_); }
  double volume_quantile(double q) const { return quantile(q, cum_v_); }
  double number_quantile(double q) const { return quantile(q, cum_n_); }

 private:
  double cdf(double d, const std::vector<double>& cum) const {
    const auto it = std::upper_bound(classes_.begin(), classes_.end(), d,
                                     [](double v, const SizeClass& c) { return v < c.diameter; });
    const std::size_t n = static_cast<std::size_t>(it - classes_.begin());
    return n == classes_.size() ? 1.0 : cum[n];
  }
  double quantile(double q, const std::vector<double>& cum) const {
    detail::check_fraction("q", q);
    for (std::size_t i = 0; i < classes_.size(); ++i)
      if (cum[i + 1] >= q * cum.back() && cum[i + 1] > cum[i]) return classes_[i].diameter;
    return classes_.back().diameter;
  }
  std::vector<SizeClass> classes_{SizeClass{1.0, 1.0, 1.0}};
  std::vector<double> cum_v_{0.0, 1.0}, cum_n_{0.0, 1.0};
};

/// A distribution cut to [d_lo, d_hi] and renormalised in both bases. Its number quantile is the
/// base's at p_lo + q (p_hi - p_lo), p the base's number CDF at the bounds.
template <SizeDistribution D>
class Truncated {
 public:
  /// Between the diameters d_lo < d_hi [m].
  Truncated(D base, double d_lo, double d_hi) : base_(std::move(base)), d_lo_(d_lo), d_hi_(d_hi) {
    detail::check_diameter("d_lo", d_lo);
    if (!(d_hi > d_lo)) throw InputError("d_hi", granule::detail::to_text(d_hi), "needs d_lo < d_hi");
    v_lo_ = base_.volume_cdf(d_lo), v_hi_ = base_.volume_cdf(d_hi);
    n_lo_ = base_.number_cdf(d_lo), n_hi_ = base_.number_cdf(d_hi);
    check();
  }
  /// Between the base's volume quantiles q_lo < q_hi.
  static Truncated by_volume_quantiles(D base, double q_lo, double q_hi) {
    check_range(q_lo, q_hi);
    Truncated t(std::move(base));
    t.v_lo_ = q_lo, t.v_hi_ = q_hi;
    t.d_lo_ = t.base_.volume_quantile(q_lo), t.d_hi_ = t.base_.volume_quantile(q_hi);
    t.n_lo_ = t.base_.number_cdf(t.d_lo_), t.n_hi_ = t.base_.number_cdf(t.d_hi_);
    t.check();
    return t;
  }
  /// Between the base's number quantiles p_lo < p_hi.
  static Truncated by_number_quantiles(D base, double p_lo, double p_hi) {
    check_range(p_lo, p_hi);
    Truncated t(std::move(base));
    t.n_lo_ = p_lo, t.n_hi_ = p_hi;
    t.d_lo_ = t.base_.number_quantile(p_lo), t.d_hi_ = t.base_.number_quantile(p_hi);
    t.v_lo_ = t.base_.volume_cdf(t.d_lo_), t.v_hi_ = t.base_.volume_cdf(t.d_hi_);
    t.check();
    return t;
  }
  const D& base() const { return base_; }
  double d_min() const { return d_lo_; }
  double d_max() const { return d_hi_; }

  double volume_cdf(double d) const { return renorm(base_.volume_cdf(std::clamp(d, d_lo_, d_hi_)), v_lo_, v_hi_, d); }
  double number_cdf(double d) const { return renorm(base_.number_cdf(std::clamp(d, d_lo_, d_hi_)), n_lo_, n_hi_, d); }
  double volume_quantile(double q) const {
    detail::check_fraction("q", q);
    return std::clamp(base_.volume_quantile(q * (v_hi_ - v_lo_) + v_lo_), d_lo_, d_hi_);
  }
  double number_quantile(double q) const {
    detail::check_fraction("q", q);
    return std::clamp(base_.number_quantile(q * (n_hi_ - n_lo_) + n_lo_), d_lo_, d_hi_);
  }

 private:
  explicit Truncated(D base) : base_(std::move(base)) {}
  static void check_range(double lo, double hi) {
    if (!(lo >= 0 && lo < hi && hi <= 1))
      throw InputError("quantiles", granule::detail::to_text(lo) + " .. " + granule::detail::to_text(hi),
                       "a truncation needs 0 <= lo < hi <= 1");
  }
  void check() const {
    if (!(v_hi_ > v_lo_ && n_hi_ > n_lo_))
      throw InputError("truncation", granule::detail::to_text(d_lo_) + " .. " + granule::detail::to_text(d_hi_),
                       "holds none of the distribution");
  }
  double renorm(double f, double lo, double hi, double d) const {
    if (d < d_lo_) return 0.0;
    if (d >= d_hi_) return 1.0;
    return std::clamp((f - lo) / (hi - lo), 0.0, 1.0);
  }
  D base_;
  double d_lo_ = 0, d_hi_ = 0, v_lo_ = 0, v_hi_ = 1, n_lo_ = 0, n_hi_ = 1;
};

/// One diameter drawn by number: Q0^-1(u), u uniform in (0, 1) (insert/random.hpp).
template <SizeDistribution D, class G>
double sample_diameter(const D& dist, G& g) {
  return dist.number_quantile(uniform_open01(g));
}

/// n diameters drawn by number (in draw order).
template <SizeDistribution D, class G>
std::vector<double> sample_diameters(const D& dist, std::size_t n, G& g) {
  std::vector<double> d(n);
  for (double& v : d) v = sample_diameter(dist, g);
  return d;
}

/// K equal-volume classes: class i holds the volume fraction 1/K and is represented by the
/// diameter at its middle volume quantile Q3^-1((i + 1/2)/K); number fraction ∝ (1/K) / d_i^3,
/// normalised.
template <SizeDistribution D>
std::vector<SizeClass> equal_volume_classes(const D& dist, int k) {
  if (k < 1) throw InputError("classes", std::to_string(k), "needs at least one class");
  std::vector<SizeClass> c(static_cast<std::size_t>(k));
  double norm = 0;
  for (int i = 0; i < k; ++i) {
    c[i].diameter = dist.volume_quantile((i + 0.5) / k);
    c[i].volume_fraction = 1.0 / k;
    c[i].number_fraction = c[i].volume_fraction / std::pow(c[i].diameter, 3);
    norm += c[i].number_fraction;
  }
  for (auto& s : c) s.number_fraction /= norm;
  return c;
}

/// Integer counts per class summing to n: floor(n x number fraction), then one more for the
/// classes with the largest remainders (ties to the lower index).
inline std::vector<std::uint64_t> class_counts(std::span<const SizeClass> c, std::uint64_t n) {
  if (c.empty()) throw InputError("classes", "0 classes", "needs at least one size class");
  double total = 0;
  for (const SizeClass& s : c) {
    if (!(std::isfinite(s.number_fraction) && s.number_fraction >= 0))
      throw InputError("number_fraction", granule::detail::to_text(s.number_fraction), "must be finite and >= 0");
    total += s.number_fraction;
  }
  if (std::abs(total - 1.0) > 1e-6)
    throw InputError("number fractions", granule::detail::to_text(total), "must sum to 1");
  std::vector<std::uint64_t> cnt(c.size());
  std::vector<std::pair<double, std::size_t>> rem;
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double x = c[i].number_fraction * static_cast<double>(n);
    cnt[i] = static_cast<std::uint64_t>(std::floor(x));
    sum += cnt[i];
    rem.push_back({x - std::floor(x), i});
  }
  std::sort(rem.begin(), rem.end(), [](auto a, auto b) {
    return a.first > b.first || (a.first == b.first && a.second < b.second);
  });
  while (sum > n) {  // round-off may floor above n when the fractions sum to slightly above 1
    for (auto it = rem.rbegin(); it != rem.rend() && sum > n; ++it)
      if (cnt[it->second] > 0) --cnt[it->second], --sum;
  }
  for (std::size_t k = 0; sum < n; ++k, ++sum) ++cnt[rem[k % rem.size()].second];
  return cnt;
}

/// Volume quantiles of a set of spheres (diameters [m]): for each q the smallest diameter at
/// which the cumulative volume (diameters ascending) reaches q of the total (0 for no spheres).
inline std::vector<double> volume_quantiles(std::vector<double> d, std::span<const double> q) {
  std::sort(d.begin(), d.end());
  std::vector<double> cum(d.size());
  double s = 0;
  for (std::size_t i = 0; i < d.size(); ++i) cum[i] = (s += d[i] * d[i] * d[i]);
  std::vector<double> out;
  for (double p : q) {
    const auto it = std::lower_bound(cum.begin(), cum.end(), p * s);
    out.push_back(d.empty() ? 0.0 : d[std::min<std::size_t>(static_cast<std::size_t>(it - cum.begin()), d.size() - 1)]);
  }
  return out;
}

}  // namespace granule::insert
