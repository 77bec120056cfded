// Figures of merit on trajectories whose statistics are known in closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cats/run.hpp"
#include "cats/sim/metrics.hpp"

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
  const Metrics m = compute_metrics(tr, kBaseColumns);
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
  const Metrics m = compute_metrics(tr, kBaseColumns);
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
  const Metrics m = compute_metrics(tr, kBaseColumns);
  EXPECT_EQ(metric(m, "max_abs_error_m"), 2e-3);
  EXPECT_TRUE(std::isnan(metric(m, "max_abs_error_after_0p3s_m")));
  EXPECT_TRUE(std::isnan(metric(m, "rms_error_after_0p3s_m")));
  EXPECT_TRUE(std::isnan(metric(m, "max_abs_s_after_0p3s")));
}

}  // namespace
}  // namespace cats
