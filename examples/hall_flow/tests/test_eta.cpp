// SPDX-License-Identifier: MIT
// The progress lines' time left (eta.hpp) on synthetic timings: no estimate before the rate
// window holds its intervals, the exact time left at a constant rate however irregular the
// reports, a steadier estimate than one interval's rate when the rate is noisy, convergence to a
// new rate after a step change (a packing bed slows the steps down), a new phase starting over,
// and the estimate / bound / stop choice of phase_eta().
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "../eta.hpp"

using namespace hall;

namespace {
/// Reports at irregular wall-clock intervals (2 s +- 40 %, as progress_every_s = 2 on a loaded
/// machine), the simulation advancing at rate(k) simulated s per wall s in interval k.
struct Timeline {
  double sim = 0.0, wall = 0.0;
  std::mt19937_64 rng{2024};
  std::uniform_real_distribution<double> u{0.0, 1.0};
  void advance(RateWindow& w, double rate) {
    const double dw = 2.0 * (0.6 + 0.8 * u(rng));
    wall += dw;
    sim += rate * dw;
    w.add(sim, wall);
  }
};
}  // namespace

TEST_CASE("no ETA until the window holds its intervals") {
  RateWindow w(5);
  Timeline tl;
  w.add(0.0, 0.0);  // the phase's first report
  PhaseLeft left;
  left.bound_s = 0.5;
  for (int k = 1; k < 5; ++k) {
    CAPTURE(k);
    tl.advance(w, 2e-3);
    CHECK(w.intervals() == static_cast<std::size_t>(k));
    CHECK(!w.rate().has_value());
    CHECK(eta_text(phase_eta(w.rate(), left)) == "ETA --");
  }
  tl.advance(w, 2e-3);  // the fifth interval
  REQUIRE(w.rate().has_value());
  CHECK(eta_text(phase_eta(w.rate(), left)) != "ETA --");
}

TEST_CASE("a constant rate gives the true time left, however irregular the reports") {
  RateWindow w(5);
  Timeline tl;
  w.add(0.0, 0.0);
  const double rate = 2.5e-3;  // simulated s per wall s
  for (int k = 0; k < 40; ++k) {
    tl.advance(w, rate);
    if (!w.rate()) continue;
    PhaseLeft left;
    left.bound_s = 0.3;
    left.estimate_s = 0.1;
    const Eta e = phase_eta(w.rate(), left);
    CHECK(e.kind == Eta::estimate);
    // 0.1 s simulated at 2.5e-3 s/s: 40 s; the ratio of sums is exact up to rounding (0.1 %)
    CHECK(std::abs(e.seconds - 40.0) < 0.04);
  }
}

TEST_CASE("a noisy rate: the window's ETA stays close and swings far less than one interval's") {
  // each interval's rate is the mean rate +-30 % (uniform), as steps/s on a shared machine
  RateWindow w(5), one(1);
  Timeline tl;
  std::mt19937_64 noise(7);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  w.add(0.0, 0.0), one.add(0.0, 0.0);
  const double rate = 2e-3, left_s = 0.1, truth = left_s / rate;  // 50 s
  PhaseLeft left;
  left.bound_s = left_s;
  std::vector<double> ew, e1;
  for (int k = 0; k < 200; ++k) {
    const double r = rate * (1 + u(noise));
    tl.advance(w, r);
    one.add(tl.sim, tl.wall);
    if (w.rate()) ew.push_back(phase_eta(w.rate(), left).seconds);
    if (one.rate()) e1.push_back(phase_eta(one.rate(), left).seconds);
  }
  REQUIRE(ew.size() > 150);
  auto rms = [&](const std::vector<double>& e) {
    double q = 0;
    for (double x : e) q += (x - truth) * (x - truth) / (truth * truth);
    return std::sqrt(q / static_cast<double>(e.size()));
  };
  std::size_t outside = 0;
  for (double e : ew) outside += std::abs(e - truth) > 0.2 * truth;
  CAPTURE(rms(ew));
  CAPTURE(rms(e1));
  CAPTURE(outside);
  // one interval's rate is off by 30 % / sqrt(3) = 17 % rms; the mean of 5 intervals by
  // 17 % / sqrt(5) = 7.7 % (a little more: the intervals' lengths weight it). So: rms below 10 %
  // and below 0.6 x one interval's, and at most 5 % of the reports off by more than 20 % (2.6
  // rms). The sequence is fixed (seeded), so the checks are deterministic.
  CHECK(rms(ew) < 0.10);
  CHECK(rms(ew) < 0.6 * rms(e1));
  CHECK(outside <= ew.size() / 20);
}

TEST_CASE("after a step change of the rate the ETA converges to the new rate in one window") {
  RateWindow w(5);
  Timeline tl;
  w.add(0.0, 0.0);
  const double r1 = 4e-3, r2 = 1e-3;  // the bed packs: steps 4x slower
  for (int k = 0; k < 10; ++k) tl.advance(w, r1);
  REQUIRE(w.rate().has_value());
  CHECK(std::abs(*w.rate() / r1 - 1) < 1e-9);
  double prev = *w.rate();
  for (int k = 1; k <= 5; ++k) {
    CAPTURE(k);
    tl.advance(w, r2);
    const double r = *w.rate();
    CHECK(r < prev);  // moves towards the new rate at each report
    CHECK(r >= r2 * (1 - 1e-9));
    prev = r;
  }
  CHECK(std::abs(prev / r2 - 1) < 1e-9);  // a window of new intervals only: the new rate
}

TEST_CASE("a new phase starts without a rate") {
  RateWindow w(3);
  Timeline tl;
  w.add(0.0, 0.0);
  for (int k = 0; k < 5; ++k) tl.advance(w, 1e-3);
  REQUIRE(w.rate().has_value());
  w.reset();
  w.add(tl.sim, tl.wall);
  for (int k = 0; k < 2; ++k) {
    tl.advance(w, 1e-3);
    CHECK(!w.rate().has_value());
  }
  tl.advance(w, 1e-3);
  CHECK(w.rate().has_value());
  // a clock that does not advance gives no rate rather than an infinite one
  RateWindow z(1);
  z.add(0.0, 1.0);
  z.add(0.01, 1.0);
  CHECK(!z.rate().has_value());
}

TEST_CASE("phase_eta: an estimate, a bound, or the time to a stop that comes first") {
  const double rate = 2e-3;
  PhaseLeft settle;
  settle.bound_s = 0.5;  // settle_max_s left: the phase usually ends earlier, on kinetic energy
  Eta e = phase_eta(rate, settle);
  CHECK(e.kind == Eta::bound);
  CHECK(e.seconds == doctest::Approx(250.0));
  CHECK(eta_text(e) == "phase ETA <= 250 s");
  PhaseLeft discharge;
  discharge.bound_s = 3.9;
  discharge.estimate_s = 0.03;
  e = phase_eta(rate, discharge);
  CHECK(e.kind == Eta::estimate);
  CHECK(eta_text(e) == "phase ETA ~15 s");
  discharge.to_stop_s = 0.01;  // --stop-at before the funnel is empty
  e = phase_eta(rate, discharge);
  CHECK(e.kind == Eta::to_stop);
  CHECK(eta_text(e) == "ETA ~5 s to the stop");
  PhaseLeft starting;  // the discharge before its flow rate is measured: no ETA, not its limit
  starting.bound_s = 3.99;
  starting.awaits_estimate = true;
  CHECK(eta_text(phase_eta(rate, starting)) == "ETA --");
  starting.to_stop_s = 0.01;  // unless a stop comes first
  CHECK(eta_text(phase_eta(rate, starting)) == "ETA ~5 s to the stop");
  settle.to_stop_s = 1.0;  // a stop after the phase's limit: the phase's bound
  CHECK(phase_eta(rate, settle).kind == Eta::bound);
  CHECK(eta_text(phase_eta(std::nullopt, settle)) == "ETA --");
  PhaseLeft over;  // past its limit (the check every check_every_steps ends it): 0, not negative
  over.bound_s = -0.001;
  CHECK(phase_eta(rate, over).seconds == 0.0);
}
