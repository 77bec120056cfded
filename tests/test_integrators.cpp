// The integrators on this model: observed order of RK4, dopri5 meeting its tolerance, and,
// for every integrator, exact output instants, sampled-mode holds, determinism and agreement
// on the paper's metrics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cats/control/pid.hpp"
#include "cats/plant/reduced.hpp"
#include "cats/names.hpp"
#include "cats/run.hpp"
#include "support.hpp"

namespace cats {
namespace {

std::string method_name(IntegratorMethod m) {
  for (const auto& [name, method] : integrator_names()) {
    if (method == m) return name;
  }
  return "?";
}

// paper.toml with extra overrides, run with its own controller unless one is named.
RunOutput run_paper(std::vector<std::string> overrides, const std::string& controller = "pid") {
  const Scenario sc = load_scenario(test::paper_scenario(), overrides);
  return run_scenario(sc, controller);
}

// Each state's typical size (plant and controller), as the error control weighs it.
std::vector<double> state_scale(const std::string& controller) {
  const Scenario sc = load_scenario(test::paper_scenario());
  const auto plant = make_plant(sc);
  const auto ctrl = make_controller(sc, controller);
  std::vector<double> scale(plant->state_size() + ctrl->state_size());
  plant->state_scale(std::span<double>(scale).first(plant->state_size()));
  ctrl->state_scale(std::span<double>(scale).subspan(plant->state_size()));
  return scale;
}

// max_i |a_i − b_i| / (scale_i + |b_i|)
double scaled_distance(const std::vector<double>& a, const std::vector<double>& b, const std::vector<double>& scale) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]) / (scale[i] + std::abs(b[i])));
  return d;
}

// A short horizon on a coarse output grid, so that output landings do not shorten the steps.
std::vector<std::string> short_horizon() { return {"scenario.duration_s=0.5", "scenario.output_period_s=0.05"}; }

std::vector<std::string> with(std::vector<std::string> base, const std::vector<std::string>& more) {
  base.insert(base.end(), more.begin(), more.end());
  return base;
}

std::vector<double> rk4_final_state(double step_s, const std::string& controller = "pid") {
  const RunOutput out = run_paper(with(short_horizon(), {"integrator.method=rk4", fmt::format("integrator.step_s={}", step_s)}),
                                  controller);
  EXPECT_TRUE(out.result.complete) << out.result.error;
  return out.result.final_state;
}

TEST(Rk4, ConvergesAtFourthOrderOnThePaperPidLoop) {
  // h = 4e-4 s is already in the asymptotic regime (h·ω_h ≈ 0.07 at the hydraulic resonance).
  const double h = 4e-4;
  const auto scale = state_scale("pid");
  const auto z1 = rk4_final_state(h);
  const auto z2 = rk4_final_state(h / 2);
  const auto z4 = rk4_final_state(h / 4);
  const double d12 = scaled_distance(z1, z2, scale);
  const double d24 = scaled_distance(z2, z4, scale);
  ASSERT_GT(d24, 1e-13) << "differences at round-off: the order cannot be observed";
  const double order = std::log2(d12 / d24);
  EXPECT_GE(order, 4.0 - 0.5) << "d(h, h/2) = " << d12 << ", d(h/2, h/4) = " << d24;
}

TEST(Rk4, ErrorAgainstAFineReferenceShrinksSixteenfoldPerHalving) {
  const auto scale = state_scale("pid");
  const auto ref = rk4_final_state(2.5e-5);
  const double e1 = scaled_distance(rk4_final_state(8e-4), ref, scale);
  const double e2 = scaled_distance(rk4_final_state(4e-4), ref, scale);
  EXPECT_GE(std::log2(e1 / e2), 3.5) << e1 << " " << e2;
}

TEST(Dopri5, GlobalErrorFollowsTheTolerance) {
  const auto scale = state_scale("pid");
  const auto ref = rk4_final_state(2.5e-5);  // ~1e-12 from the exact flow (see the order test)
  double last = 1.0;
  for (const double tol : {1e-7, 1e-8, 1e-9, 1e-10}) {
    const RunOutput out = run_paper(with(short_horizon(), {"integrator.method=dopri5", "integrator.max_step_s=0.05",
                                                           fmt::format("integrator.rel_tol={}", tol),
                                                           fmt::format("integrator.abs_tol={}", tol)}));
    ASSERT_TRUE(out.result.complete) << out.result.error;
    const double err = scaled_distance(out.result.final_state, ref, scale);
    // Local tolerance per step; over a few hundred steps the global error stays within 100·tol.
    EXPECT_LE(err, 100.0 * tol) << "tol = " << tol;
    // A tenfold tighter tolerance buys at least a threefold smaller error.
    EXPECT_LE(err, last / 3.0) << "tol = " << tol;
    last = err;
  }
}

TEST(Dopri5, TighterToleranceTakesMoreSteps) {
  const auto loose = run_paper(with(short_horizon(), {"integrator.rel_tol=1e-6", "integrator.abs_tol=1e-6",
                                                      "integrator.max_step_s=0.05"}));
  const auto tight = run_paper(with(short_horizon(), {"integrator.rel_tol=1e-10", "integrator.abs_tol=1e-10",
                                                      "integrator.max_step_s=0.05"}));
  EXPECT_GT(tight.result.steps, 2 * loose.result.steps);
}

// ---- one suite, every integrator ----

class EveryIntegrator : public ::testing::TestWithParam<IntegratorMethod> {
 protected:
  // Settings that make each integrator accurate on the paper's loop.
  [[nodiscard]] std::vector<std::string> accurate() const {
    if (GetParam() == IntegratorMethod::rk4) return {"integrator.method=rk4", "integrator.step_s=1e-4"};
    if (GetParam() == IntegratorMethod::cvode) {
      return {"integrator.method=cvode", "integrator.rel_tol=1e-10", "integrator.abs_tol=1e-10"};
    }
    return {"integrator.method=dopri5", "integrator.rel_tol=1e-9", "integrator.abs_tol=1e-9"};
  }
};

TEST_P(EveryIntegrator, PaperPidMetricsAgreeWithinHalfAPercent) {
  const RunOutput out = run_paper(accurate());
  ASSERT_TRUE(out.result.complete) << out.result.error;
  // The other integrator is the reference.
  const IntegratorMethod other = GetParam() == IntegratorMethod::rk4 ? IntegratorMethod::dopri5 : IntegratorMethod::rk4;
  const RunOutput ref = run_paper(other == IntegratorMethod::rk4
                                      ? std::vector<std::string>{"integrator.method=rk4", "integrator.step_s=1e-4"}
                                      : std::vector<std::string>{"integrator.method=dopri5"});
  ASSERT_TRUE(ref.result.complete) << ref.result.error;
  for (const char* name : {"max_abs_error_m", "rms_error_m", "max_abs_error_after_0p3s_m", "rms_error_after_0p3s_m",
                           "max_abs_u_v", "rms_u_v"}) {
    const double a = metric(out.metrics, name);
    const double b = metric(ref.metrics, name);
    EXPECT_NEAR(a, b, 5e-3 * std::abs(b)) << name << ": " << method_name(GetParam()) << " " << a << " vs " << b;
  }
  // The PID tracking error on paper.toml stays well below a millimetre (0.14 mm measured).
  EXPECT_GT(metric(out.metrics, "max_abs_error_m"), 1e-5);
  EXPECT_LT(metric(out.metrics, "max_abs_error_m"), 1e-3);
  std::printf("[ %s ] paper.toml PID: max |x - x_d| = %.6f mm, rms = %.6f mm, max |u| = %.4f V\n",
              method_name(GetParam()).c_str(), 1e3 * metric(out.metrics, "max_abs_error_m"),
              1e3 * metric(out.metrics, "rms_error_m"), metric(out.metrics, "max_abs_u_v"));
}

TEST_P(EveryIntegrator, PaperDobapcMetricsAgreeWithinHalfAPercent) {
  const RunOutput out = run_paper(with(accurate(), {"scenario.duration_s=3"}), "dobapc");
  const RunOutput ref = run_paper({"scenario.duration_s=3", "integrator.rel_tol=1e-11", "integrator.abs_tol=1e-11"}, "dobapc");
  ASSERT_TRUE(out.result.complete) << out.result.error;
  for (const char* name : {"max_abs_error_m", "rms_error_m", "max_abs_u_v"}) {
    EXPECT_NEAR(metric(out.metrics, name), metric(ref.metrics, name), 5e-3 * std::abs(metric(ref.metrics, name))) << name;
  }
}

TEST_P(EveryIntegrator, OutputInstantsAreExactMultiplesOfThePeriod) {
  // A period that is not a binary fraction, a step that does not divide it, a duration that
  // is not a multiple of it: the grid is still k·period, then the duration itself.
  const double period = 0.003;
  const RunOutput out = run_paper(with(accurate(), {"scenario.duration_s=0.1", fmt::format("scenario.output_period_s={}", period),
                                                    "integrator.step_s=7e-4"}));
  ASSERT_TRUE(out.result.complete) << out.result.error;
  const auto t = out.result.trajectory.column_values("t_s");
  ASSERT_EQ(t.size(), 35u);  // 0, 0.003, ..., 0.099, then 0.1
  for (std::size_t k = 0; k + 1 < t.size(); ++k) EXPECT_EQ(t[k], static_cast<double>(k) * period) << "row " << k;
  EXPECT_EQ(t.back(), 0.1);
  EXPECT_EQ(out.result.end_time_s, 0.1);
}

TEST_P(EveryIntegrator, SampledModeHoldsTheCommandBetweenSamples) {
  // Outputs every 0.25 ms, samples every 1 ms: u may change only at every fourth output.
  const RunOutput out = run_paper(with(accurate(), {"scenario.duration_s=0.2", "scenario.output_period_s=2.5e-4",
                                                    "control.mode=sampled", "control.sample_period_s=1e-3"}));
  ASSERT_TRUE(out.result.complete) << out.result.error;
  const auto u = out.result.trajectory.column_values("u_v");
  const auto t = out.result.trajectory.column_values("t_s");
  std::size_t changes = 0;
  for (std::size_t k = 1; k < u.size(); ++k) {
    if (k % 4 != 0) {
      EXPECT_EQ(u[k], u[k - 1]) << "u changed between samples at t = " << t[k];
    } else if (u[k] != u[k - 1]) {
      ++changes;
    }
  }
  EXPECT_GT(changes, 150u);  // and it does change at the samples
  // The held command is eq. (29) on the state sampled at that instant. At the first sample
  // after t = 0 the integral is still 1 ms·e(0) = 0, so u = −kp·x − kd·v exactly.
  const auto x = out.result.trajectory.column_values("x_m");
  const auto v = out.result.trajectory.column_values("v_mps");
  EXPECT_EQ(u[0], 0.0);
  EXPECT_NE(u[4], 0.0);
  EXPECT_NEAR(u[4], -2000.0 * x[4] - 100.0 * v[4], 1e-12 * std::abs(u[4]));
}

TEST_P(EveryIntegrator, IdenticalRunsAreBitIdentical) {
  const auto settings = with(accurate(), {"scenario.duration_s=1"});
  const RunOutput a = run_paper(settings, "dobapc");
  const RunOutput b = run_paper(settings, "dobapc");
  ASSERT_TRUE(a.result.complete) << a.result.error;
  EXPECT_EQ(a.result.trajectory.columns, b.result.trajectory.columns);
  ASSERT_EQ(a.result.trajectory.values.size(), b.result.trajectory.values.size());
  EXPECT_TRUE(a.result.trajectory.values == b.result.trajectory.values);
  EXPECT_TRUE(a.result.final_state == b.result.final_state);
  EXPECT_EQ(a.result.steps, b.result.steps);
}

TEST_P(EveryIntegrator, ClosedValveLeakageMatchesTheExponential) {
  // Analytic solution: piston held by a huge inertia, valve shut, P1 = P1(0)·exp(−Ct·βe·t/V0).
  // J = 1e20 (the top of its range): the 2.8e7 N·m of A·L·P1 moves x by 3e-12 m in 2 s, which
  // changes P1 by βe·A·x/V0 ≈ 0.02 Pa, 1 % of the 2 Pa tolerance.
  const double tau_s = 0.5;
  const double p10 = 2e7;
  const auto out = run_paper(with(accurate(), {"scenario.duration_s=2", "scenario.output_period_s=0.1",
                                               "plant.inertia_kg_m2=1e20", fmt::format("initial.p1_pa={}", p10),
                                               fmt::format("plant.leakage_m3_per_s_pa={}", 5.66e-2 / 1e9 / tau_s),
                                               "load.type=constant", "pid.kp_v_per_m=0", "pid.ki_v_per_m_s=0",
                                               "pid.kd_v_s_per_m=0", "integrator.max_step_s=0.1"}));
  ASSERT_TRUE(out.result.complete) << out.result.error;
  const auto t = out.result.trajectory.column_values("t_s");
  const auto p1 = out.result.trajectory.column_values("p1_pa");
  for (std::size_t k = 0; k < t.size(); ++k) EXPECT_NEAR(p1[k], p10 * std::exp(-t[k] / tau_s), 1e-7 * p10) << t[k];
}

INSTANTIATE_TEST_SUITE_P(Integrators, EveryIntegrator,
                         ::testing::Values(IntegratorMethod::rk4, IntegratorMethod::dopri5, IntegratorMethod::cvode),
                         [](const ::testing::TestParamInfo<IntegratorMethod>& param_info) { return method_name(param_info.param); });

// ---- contract ----

TEST(SimulateContract, NonPositivePeriodsThrow) {
  const Scenario sc = load_scenario(test::paper_scenario());
  const auto plant = make_plant(sc);
  const auto ctrl = make_controller(sc, "pid");
  SimulationSettings s = sc.sim;
  s.output_period_s = 0.0;
  EXPECT_THROW((void)simulate(*plant, *ctrl, sc.reference_m, s), std::invalid_argument);
  s = sc.sim;
  s.integrator.step_s = -1.0;
  EXPECT_THROW((void)simulate(*plant, *ctrl, sc.reference_m, s), std::invalid_argument);
}

}  // namespace
}  // namespace cats
