// Load and reference signals: values at known instants, continuity, and the analytic
// derivatives against central finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cats/scenario/scenario.hpp"
#include "cats/sim/closed_loop.hpp"
#include "cats/signal.hpp"
#include "support.hpp"

namespace cats {
namespace {

constexpr double kPi = std::numbers::pi;

// Central differences of the analytic lower derivative: d1 from value, d2 from d1, d3 from d2.
// Error O(h²·f⁽ⁿ⁺²⁾); h = 1e-5 s keeps round-off and truncation both below 1e-7 relative.
void expect_derivatives_match(const Signal& s, double t, double rel_tol = 1e-6) {
  constexpr double h = 1e-5;
  const SignalValue lo = s.eval(t - h);
  const SignalValue hi = s.eval(t + h);
  const SignalValue mid = s.eval(t);
  const double d1 = (hi.value - lo.value) / (2 * h);
  const double d2 = (hi.d1 - lo.d1) / (2 * h);
  const double d3 = (hi.d2 - lo.d2) / (2 * h);
  auto scale = [](double exact) { return std::abs(exact) + 1.0; };
  EXPECT_NEAR(mid.d1, d1, rel_tol * scale(mid.d1)) << s.describe() << " at t = " << t;
  EXPECT_NEAR(mid.d2, d2, rel_tol * scale(mid.d2)) << s.describe() << " at t = " << t;
  EXPECT_NEAR(mid.d3, d3, rel_tol * scale(mid.d3)) << s.describe() << " at t = " << t;
}

TEST(PaperLoad, ValuesOfEquation28AtKnownInstants) {
  const Signal f = Signal::paper_load();
  EXPECT_DOUBLE_EQ(f.eval(0.0).value, 0.0);
  EXPECT_NEAR(f.eval(0.5).value, 2e5, 1e-9);        // 2 − 2cos(π/2) = 2
  EXPECT_NEAR(f.eval(1.0).value, 4e5, 1e-9);        // 7 − 3sin(π/2) = 4
  EXPECT_NEAR(f.eval(2.0).value, 7e5, 1e-9);        // 7 − 3sin(π) = 7
  EXPECT_NEAR(f.eval(3.0).value, 10e5, 1e-9);       // 7 − 3sin(3π/2) = 10
  EXPECT_NEAR(f.eval(5.0).value, 4e5, 1e-9);        // 7 − 3sin(5π/2) = 4
  EXPECT_NEAR(f.eval(0.25).value, (2.0 - 2.0 * std::cos(kPi / 4)) * 1e5, 1e-9);
  EXPECT_NEAR(f.eval(7.3).value, (7.0 - 3.0 * std::sin(0.5 * kPi * 7.3)) * 1e5, 1e-8);
}

TEST(PaperLoad, ContinuousWithContinuousRateAtOneSecond) {
  const Signal f = Signal::paper_load();
  const double eps = 1e-9;
  const SignalValue before = f.eval(1.0 - eps);
  const SignalValue after = f.eval(1.0);
  // F is C¹ at t = 1 s: both pieces give 4e5 N and zero slope there.
  EXPECT_NEAR(before.value, after.value, 1e-3);
  EXPECT_NEAR(before.d1, 0.0, 1e-2);
  EXPECT_NEAR(after.d1, 0.0, 1e-9);
  // ... but not C²: d²F/dt² jumps from −2π²·1e5 to (3π²/4)·1e5 (the right-hand value is returned).
  EXPECT_NEAR(before.d2, -2.0 * kPi * kPi * 1e5, 1e-2);
  EXPECT_NEAR(after.d2, 0.75 * kPi * kPi * 1e5, 1e-6);
}

TEST(PaperLoad, DerivativesMatchFiniteDifferences) {
  const Signal f = Signal::paper_load();
  for (const double t : {0.1, 0.37, 0.5, 0.9, 1.2, 2.0, 3.3, 6.1, 9.9}) expect_derivatives_match(f, t);
}

TEST(SignalKinds, ConstantHasNoDerivatives) {
  const Signal c = Signal::constant(-3.25);
  for (const double t : {-1.0, 0.0, 1e3}) {
    const SignalValue v = c.eval(t);
    EXPECT_EQ(v.value, -3.25);
    EXPECT_EQ(v.d1, 0.0);
    EXPECT_EQ(v.d2, 0.0);
    EXPECT_EQ(v.d3, 0.0);
  }
}

TEST(SignalKinds, StepSwitchesAtItsTimeFromTheRight) {
  const Signal s(Signal::Step{1.0, 5.0, 0.4});
  EXPECT_EQ(s.eval(0.0).value, 1.0);
  EXPECT_EQ(s.eval(std::nextafter(0.4, 0.0)).value, 1.0);
  EXPECT_EQ(s.eval(0.4).value, 5.0);
  EXPECT_EQ(s.eval(9.0).value, 5.0);
  EXPECT_EQ(s.eval(0.4).d1, 0.0);  // the impulse is dropped
}

TEST(SignalKinds, RampRisesThenHolds) {
  const Signal r(Signal::Ramp{2.0, 0.5, 1.0, 3.0});
  EXPECT_EQ(r.eval(0.5).value, 2.0);
  EXPECT_EQ(r.eval(0.5).d1, 0.0);
  EXPECT_DOUBLE_EQ(r.eval(2.0).value, 2.5);
  EXPECT_DOUBLE_EQ(r.eval(2.0).d1, 0.5);
  EXPECT_DOUBLE_EQ(r.eval(3.0).value, 3.0);
  EXPECT_DOUBLE_EQ(r.eval(10.0).value, 3.0);  // held after end_s
  EXPECT_EQ(r.eval(10.0).d1, 0.0);
  // Continuous at both kinks.
  EXPECT_NEAR(r.eval(std::nextafter(1.0, 0.0)).value, r.eval(1.0).value, 1e-12);
  EXPECT_NEAR(r.eval(std::nextafter(3.0, 0.0)).value, r.eval(3.0).value, 1e-12);
  expect_derivatives_match(r, 2.2);
}

TEST(SignalKinds, SineValuesAndAnalyticDerivatives) {
  const Signal s(Signal::Sine{0.1, 2e-3, 0.5, 0.3});
  const double w = 2 * kPi * 0.5;
  EXPECT_NEAR(s.eval(0.0).value, 0.1 + 2e-3 * std::sin(0.3), 1e-15);
  EXPECT_NEAR(s.eval(1.0).value, 0.1 + 2e-3 * std::sin(w + 0.3), 1e-15);
  EXPECT_NEAR(s.eval(0.0).d1, 2e-3 * w * std::cos(0.3), 1e-15);
  // Periodic with period 1/f.
  EXPECT_NEAR(s.eval(0.7).value, s.eval(2.7).value, 1e-14);
  for (const double t : {0.0, 0.21, 0.5, 1.4, 3.9}) expect_derivatives_match(s, t);
  // Fast sine: derivatives grow like ω^n and must still agree.
  const Signal fast(Signal::Sine{0.0, 1.0, 7.0, -1.0});
  for (const double t : {0.013, 0.2, 0.77}) expect_derivatives_match(fast, t, 1e-5);
}

TEST(SignalKinds, TableIsPiecewiseLinearAndHeldOutside) {
  const Signal tab(Signal::Table{{0.5, 1.0, 3.0}, {2.0, 4.0, -1.0}});
  EXPECT_EQ(tab.eval(0.0).value, 2.0);
  EXPECT_EQ(tab.eval(0.0).d1, 0.0);
  EXPECT_EQ(tab.eval(0.5).value, 2.0);
  EXPECT_DOUBLE_EQ(tab.eval(0.75).value, 3.0);
  EXPECT_DOUBLE_EQ(tab.eval(0.75).d1, 4.0);
  EXPECT_DOUBLE_EQ(tab.eval(1.0).value, 4.0);
  EXPECT_DOUBLE_EQ(tab.eval(2.0).value, 1.5);
  EXPECT_DOUBLE_EQ(tab.eval(2.0).d1, -2.5);
  EXPECT_EQ(tab.eval(3.0).value, -1.0);
  EXPECT_EQ(tab.eval(50.0).value, -1.0);
  EXPECT_EQ(tab.eval(50.0).d1, 0.0);
  // Continuous at every knot.
  for (const double knot : {0.5, 1.0, 3.0}) {
    EXPECT_NEAR(tab.eval(std::nextafter(knot, 0.0)).value, tab.eval(knot).value, 1e-12) << knot;
  }
  // A one-point table is a constant.
  const Signal one(Signal::Table{{2.0}, {7.0}});
  EXPECT_EQ(one.eval(0.0).value, 7.0);
  EXPECT_EQ(one.eval(5.0).value, 7.0);
}

TEST(SignalKinds, CsvTimeSeriesInterpolatesLinearly) {
  const test::TempDir dir;
  const auto file = dir.write("load.csv", "t_s, force_n ,other\n0,0,9\n0.5,1000,9\n\n2.0,-500,9\n");
  const Signal s = load_csv_signal(file, "t_s", "force_n");
  EXPECT_EQ(s.eval(-1.0).value, 0.0);
  EXPECT_DOUBLE_EQ(s.eval(0.25).value, 500.0);
  EXPECT_DOUBLE_EQ(s.eval(0.25).d1, 2000.0);
  EXPECT_DOUBLE_EQ(s.eval(1.25).value, 250.0);
  EXPECT_DOUBLE_EQ(s.eval(1.25).d1, -1000.0);
  EXPECT_EQ(s.eval(3.0).value, -500.0);
  const Signal other = load_csv_signal(file, "t_s", "other");
  EXPECT_EQ(other.eval(1.0).value, 9.0);
}

TEST(SignalKinds, ReferenceCarriesThreeDerivatives) {
  // A tracking controller needs x_d, ẋ_d, ẍ_d and x_d⁽³⁾: for x_d = a·sin(ωt) they are
  // aω·cos, −aω²·sin and −aω³·cos.
  const double a = 1e-3;
  const double w = 2 * kPi * 0.8;
  const Signal s(Signal::Sine{0.0, a, 0.8, 0.0});
  for (const double t : {0.0, 0.11, 0.9}) {
    const Reference r = reference_at(s, t);
    EXPECT_NEAR(r.x_m, a * std::sin(w * t), 1e-18);
    EXPECT_NEAR(r.v_mps, a * w * std::cos(w * t), 1e-15);
    EXPECT_NEAR(r.a_mps2, -a * w * w * std::sin(w * t), 1e-14);
    EXPECT_NEAR(r.j_mps3, -a * w * w * w * std::cos(w * t), 1e-13);
  }
}

TEST(SignalKinds, DescribeNamesTheKind) {
  EXPECT_NE(Signal::paper_load().describe().find("28"), std::string::npos);
  EXPECT_NE(Signal(Signal::Step{0, 1, 2}).describe().find("step"), std::string::npos);
  EXPECT_NE(Signal(Signal::Table{{0.0, 1.0}, {0.0, 1.0}}).describe().find("2 points"), std::string::npos);
}

}  // namespace
}  // namespace cats
