// Figures of merit on trajectories whose statistics are known in closed form.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "cats/run.hpp"
#include "cats/sim/metrics.hpp"
#include "cats/sim/sampling.hpp"

namespace cats {
namespace {

// Columns as simulate() writes them, plus one controller signal "s".
Trajectory make(double t_end, double dt, double (*error)(double), double (*u)(double)) {
  Trajectory tr;
  tr.columns = {"t_s", "xd_m", "x_m", "v_mps", "p1_pa", "p2_pa", "u_v", "load_torque_nm", "error_m", "s"};
  const auto n = static_cast<int>(std::lround(t_end / dt));
  for (int k = 0; k <= n; ++k) {
    const double t = k * dt;
    for (double v : {t, 0.0, error(t), 0.0, 5e5, 5e5, u(t), 0.0, error(t), 2.0 * error(t)}) tr.values.push_back(v);
  }
  return tr;
}

TEST(Metrics, SineErrorHasAmplitudeOverRootTwoRms) {
  // e = a·sin(2πt) sampled over whole periods: max |e| = a, rms = a/√2 (exact for a uniform grid).
  const Trajectory tr = make(
      2.0, 1e-3, [](double t) { return 1e-4 * std::sin(2 * std::numbers::pi * t); }, [](double) { return -3.0; });
  const Metrics m = compute_metrics(tr, kBaseColumns, SimulationSettings{});
  EXPECT_NEAR(metric(m, "max_abs_error_m"), 1e-4, 1e-10);
  // The grid has 2001 points: the duplicated end point (e = 0) lowers the mean square by 1/2001.
  EXPECT_NEAR(metric(m, "rms_error_m"), 1e-4 / std::sqrt(2.0) * std::sqrt(2000.0 / 2001.0), 1e-12);
  EXPECT_EQ(metric(m, "max_abs_u_v"), 3.0);
  EXPECT_DOUBLE_EQ(metric(m, "rms_u_v"), 3.0);
  EXPECT_NEAR(metric(m, "max_abs_s"), 2e-4, 1e-10);
}

TEST(Metrics, SettledFiguresIgnoreTheFirstPointThreeSeconds) {
  // A large error before 0.3 s, a small one after.
  const Trajectory tr = make(
      1.0, 1e-2, [](double t) { return t < 0.3 ? 5e-3 : -1e-5; }, [](double) { return 0.0; });
  const Metrics m = compute_metrics(tr, kBaseColumns, SimulationSettings{});
  EXPECT_EQ(metric(m, "max_abs_error_m"), 5e-3);
  EXPECT_EQ(metric(m, "max_abs_error_after_0p3s_m"), 1e-5);
  EXPECT_DOUBLE_EQ(metric(m, "rms_error_after_0p3s_m"), 1e-5);
  EXPECT_EQ(metric(m, "max_abs_s_after_0p3s"), 2e-5);
  EXPECT_THROW((void)metric(m, "no_such_metric"), std::out_of_range);
}

// A run that stopped before 0.3 s used to report max_abs_error_after_0p3s_m = 0, i.e. perfect
// tracking, for an interval it never reached.
TEST(Metrics, RunEndingBeforeSettleTimeHasNoSettledFigures) {
  const Trajectory tr = make(
      0.15, 0.05, [](double) { return 2e-3; }, [](double) { return 10.0; });
  const Metrics m = compute_metrics(tr, kBaseColumns, SimulationSettings{});
  EXPECT_EQ(metric(m, "max_abs_error_m"), 2e-3);
  EXPECT_TRUE(std::isnan(metric(m, "max_abs_error_after_0p3s_m")));
  EXPECT_TRUE(std::isnan(metric(m, "rms_error_after_0p3s_m")));
  EXPECT_TRUE(std::isnan(metric(m, "max_abs_s_after_0p3s")));
}

// u = 10·sin(2πt/P) clipped at ±c: the fraction of time with |u| = c (the limit) is
// 1 − (2/π)·asin(c/10), and the RMS of the clipped sine is known in closed form. On a fine uniform
// grid over whole periods the left-endpoint rule is within a few output periods of it.
TEST(Metrics, SaturatedFractionAndRmsOfAClippedSine) {
  SimulationSettings settings;
  settings.command_limit_v = 6.0;
  static constexpr double kLimit = 6.0;
  const Trajectory tr = make(
      2.0, 1e-5, [](double) { return 0.0; },
      [](double t) { return std::clamp(10.0 * std::sin(2 * std::numbers::pi * 5.0 * t), -kLimit, kLimit); });
  const Metrics m = compute_metrics(tr, kBaseColumns, settings);
  const double theta = std::asin(kLimit / 10.0);  // the phase at which the sine reaches the limit
  const double fraction = 1.0 - 2.0 / std::numbers::pi * theta;
  EXPECT_NEAR(metric(m, "saturated_fraction"), fraction, 1e-4);
  // Mean square over a quarter period: ∫0^θ 100 sin² + ∫θ^{π/2} c², divided by π/2.
  const double mean_sq = (100.0 * (theta / 2.0 - std::sin(2.0 * theta) / 4.0) + kLimit * kLimit * (std::numbers::pi / 2.0 - theta)) /
                         (std::numbers::pi / 2.0);
  EXPECT_NEAR(metric(m, "rms_u_v"), std::sqrt(mean_sq), 1e-4);
  EXPECT_EQ(metric(m, "max_abs_u_v"), kLimit);
}

// Time, not samples: a command at the limit on [0, 0.25) s and free after, logged on an uneven
// grid (dense while saturated) is saturated for a quarter of the time, though for most samples.
TEST(Metrics, SaturatedFractionWeighsEachSampleByTheTimeItIsHeld) {
  Trajectory tr;
  tr.columns = {"t_s", "xd_m", "x_m", "v_mps", "p1_pa", "p2_pa", "u_v", "load_torque_nm", "error_m"};
  std::vector<double> times;
  for (int k = 0; k < 250; ++k) times.push_back(k * 1e-3);
  for (int k = 0; k <= 75; ++k) times.push_back(0.25 + k * 1e-2);
  for (double t : times) {
    const double u = t < 0.25 ? -10.0 : 3.0;
    for (double v : {t, 0.0, 0.0, 0.0, 5e5, 5e5, u, 0.0, 0.0}) tr.values.push_back(v);
  }
  const Metrics m = compute_metrics(tr, kBaseColumns, SimulationSettings{});
  EXPECT_NEAR(metric(m, "saturated_fraction"), 0.25, 1e-12);
  EXPECT_NEAR(metric(m, "rms_u_v"), std::sqrt((250 * 100.0 + 76 * 9.0) / 326.0), 1e-12);
}

// With a DAC, +limit is applied as limit − LSB (sampling.hpp): that is saturated too, while one
// more LSB below is not; without a DAC or in continuous mode only |u| = limit counts.
TEST(Metrics, SaturationThresholdAllowsForTheDacsTopCode) {
  SimulationSettings s;
  EXPECT_NEAR(saturation_threshold_v(s), 10.0, 1e-7);
  EXPECT_LT(saturation_threshold_v(s), 10.0);
  s.sampling.dac_bits = 8;  // continuous mode ignores the DAC
  EXPECT_NEAR(saturation_threshold_v(s), 10.0, 1e-7);
  s.mode = ControlMode::sampled;
  const double lsb = 10.0 / 128.0;
  EXPECT_LE(saturation_threshold_v(s), dac(10.0, 8, 10.0));
  EXPECT_GT(saturation_threshold_v(s), dac(10.0 - 2.0 * lsb, 8, 10.0));  // the code below the top one
  EXPECT_LE(saturation_threshold_v(s), std::abs(dac(-10.0, 8, 10.0)));
}

// An empty or one-row trajectory has no time span: no fraction (NaN, null in metrics.json).
TEST(Metrics, SaturatedFractionOfARunWithoutDurationIsNaN) {
  const Trajectory tr = make(
      0.0, 1e-3, [](double) { return 0.0; }, [](double) { return 10.0; });
  EXPECT_TRUE(std::isnan(metric(compute_metrics(tr, kBaseColumns, SimulationSettings{}), "saturated_fraction")));
}

}  // namespace
}  // namespace cats
