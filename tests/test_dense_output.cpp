// The integrator unit (cats/sim/integrator.hpp): dense output of the right order against an
// analytic solution, the status of a run that cannot go on, and output instants that no longer
// end steps.
#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cats/run.hpp"
#include "cats/sim/integrator.hpp"
#include "cats/signal.hpp"
#include "support.hpp"

namespace cats {
namespace {

// z'' = −z: z = (cos t, −sin t) from (1, 0).
struct Oscillator final : OdeSystem {
  [[nodiscard]] std::size_t size() const noexcept override { return 2; }
  void rhs(double /*t_s*/, std::span<const double> z, std::span<double> dz) const noexcept override {
    dz[0] = z[1];
    dz[1] = -z[0];
  }
};

// y' = 1/(0.5 − t): y = −ln(1 − 2t) from 0, singular at t = 0.5.
struct Singular final : OdeSystem {
  [[nodiscard]] std::size_t size() const noexcept override { return 1; }
  void rhs(double t_s, std::span<const double> /*z*/, std::span<double> dz) const noexcept override {
    dz[0] = 1.0 / (0.5 - t_s);
  }
};

IntegratorSettings one_step_of(IntegratorMethod method, double h) {
  // A tolerance so loose that the first trial step h is accepted as it is.
  return {method, h, 1.0, 1.0, h};
}

// The error of the interpolant in the middle of one step of length h from t = 0.3.
double midpoint_error(IntegratorMethod method, double h) {
  const Oscillator system;
  const std::vector<double> scale{1.0, 1.0};
  const auto integrator = make_integrator(system, one_step_of(method, h), scale);
  const double t0 = 0.3;
  const std::vector<double> z0{std::cos(t0), -std::sin(t0)};
  EXPECT_EQ(integrator->restart(t0, z0), RunStatus::ok);
  EXPECT_EQ(integrator->step(t0 + 10.0), RunStatus::ok);
  EXPECT_NEAR(integrator->t() - t0, h, 1e-15) << "the trial step was not taken as it is";
  std::vector<double> z(2);
  // The interpolant ends on the step's own end.
  integrator->state_at(integrator->t(), z);
  EXPECT_NEAR(z[0], integrator->state()[0], 1e-15);
  const double tm = t0 + 0.5 * h;
  integrator->state_at(tm, z);
  return std::hypot(z[0] - std::cos(tm), z[1] + std::sin(tm));
}

// log2 of the error ratio per halving of h: the local order of the interpolant plus one.
double observed_local_order(IntegratorMethod method) {
  const double e1 = midpoint_error(method, 0.2);
  const double e2 = midpoint_error(method, 0.1);
  const double e3 = midpoint_error(method, 0.05);
  EXPECT_GT(e3, 1e-15) << "at round-off: no order to observe";
  return 0.5 * (std::log2(e1 / e2) + std::log2(e2 / e3));
}

TEST(DenseOutput, Dopri5ContinuousExtensionIsFourthOrder) {
  // A 4th-order interpolant has a local error O(h^5): 32× smaller per halving (a linear one: 4×).
  const double order = observed_local_order(IntegratorMethod::dopri5);
  EXPECT_GE(order, 4.6);
  EXPECT_LE(order, 5.6);
}

TEST(DenseOutput, Rk4HermiteInterpolantIsThirdOrder) {
  // The cubic Hermite interpolant: local error O(h^4), 16× per halving.
  const double order = observed_local_order(IntegratorMethod::rk4);
  EXPECT_GE(order, 3.6);
  EXPECT_LE(order, 4.6);
}

TEST(DenseOutput, EveryIntegratorInterpolatesWithinItsTolerance) {
  const Oscillator system;
  const std::vector<double> scale{1.0, 1.0};
  for (const auto& [method, tol] : {std::pair{IntegratorMethod::dopri5, 1e-10}, {IntegratorMethod::cvode, 1e-10},
                                    {IntegratorMethod::rk4, 0.0}}) {
    const IntegratorSettings s{method, method == IntegratorMethod::rk4 ? 1e-2 : 1e-4, tol, tol, 0.5};
    const auto integrator = make_integrator(system, s, scale);
    ASSERT_EQ(integrator->restart(0.0, std::vector<double>{1.0, 0.0}), RunStatus::ok);
    double worst = 0.0;
    std::size_t points = 0;
    std::vector<double> z(2);
    double t_out = 0.0;
    while (integrator->t() < 10.0) {
      ASSERT_EQ(integrator->step(10.0), RunStatus::ok) << integrator->message();
      for (; t_out <= integrator->t(); t_out += 1e-3, ++points) {
        integrator->state_at(t_out, z);
        worst = std::max(worst, std::abs(z[0] - std::cos(t_out)));
      }
    }
    EXPECT_EQ(integrator->t(), 10.0);
    EXPECT_GT(points, 9990u);
    // Global error over ~1.6 periods: a few hundred times the local tolerance (rk4: h^4 = 1e-12).
    EXPECT_LT(worst, 1e-7) << static_cast<int>(method);
    EXPECT_LT(integrator->steps(), points / 5) << "the outputs should not end steps";
  }
}

TEST(IntegratorStatus, ASingularityIsStepTooSmall) {
  const Singular system;
  const std::vector<double> scale{1.0};
  // (CVODE creeps on towards 0.5 in ever smaller steps until its step budget is spent.)
  for (const IntegratorMethod method : {IntegratorMethod::dopri5}) {
    const auto integrator = make_integrator(system, {method, 1e-4, 1e-10, 1e-10, 0.1}, scale);
    ASSERT_EQ(integrator->restart(0.0, std::vector<double>{0.0}), RunStatus::ok);
    RunStatus status = RunStatus::ok;
    for (int i = 0; i < 100000 && status == RunStatus::ok; ++i) status = integrator->step(1.0);
    EXPECT_EQ(status, RunStatus::step_too_small) << run_status_name(status) << ": " << integrator->message();
    EXPECT_LT(integrator->t(), 0.5);
    EXPECT_GT(integrator->t(), 0.49);
    EXPECT_FALSE(integrator->message().empty());
  }
}

// y' = 1 at t = 0, not a number anywhere after (a recoverable failure that never recovers; one
// that begins later lets CVODE creep towards it in ever smaller steps).
struct NotANumberLater final : OdeSystem {
  [[nodiscard]] std::size_t size() const noexcept override { return 1; }
  void rhs(double t_s, std::span<const double> /*z*/, std::span<double> dz) const noexcept override {
    dz[0] = t_s <= 0.0 ? 1.0 : std::nan("");
  }
};

TEST(IntegratorStatus, CvodeOnANonFiniteRightHandSideIsDiverged) {
  const NotANumberLater system;
  const auto integrator = make_integrator(system, {IntegratorMethod::cvode, 1e-4, 1e-8, 1e-8, 0.01}, std::vector<double>{1.0});
  ASSERT_EQ(integrator->restart(0.0, std::vector<double>{0.0}), RunStatus::ok);
  RunStatus status = RunStatus::ok;
  for (int i = 0; i < 100000 && status == RunStatus::ok; ++i) status = integrator->step(1.0);
  EXPECT_EQ(status, RunStatus::diverged) << run_status_name(status) << ": " << integrator->message();
  EXPECT_EQ(integrator->t(), 0.0);
  EXPECT_NE(integrator->message().find("CVODE failed"), std::string::npos) << integrator->message();
}

RunOutput run_paper(const std::vector<std::string>& overrides, const std::string& controller = "pid") {
  return run_scenario(load_scenario(test::paper_scenario(), overrides), controller);
}

TEST(RunStatusOfASimulation, DivergedInterruptedAndOk) {
  // RK4 at 50 ms is outside its stability region at the hydraulic resonance (test_cli).
  const RunOutput diverged = run_paper({"integrator.method=rk4", "integrator.step_s=0.05", "scenario.output_period_s=0.1"});
  EXPECT_EQ(diverged.result.status, RunStatus::diverged);
  EXPECT_FALSE(diverged.result.complete);
  EXPECT_FALSE(diverged.result.interrupted);
  EXPECT_NE(diverged.result.error.find("diverged at t = "), std::string::npos) << diverged.result.error;

  request_stop(SIGINT);
  const RunOutput stopped = run_paper({"scenario.duration_s=0.1"});
  clear_stop();
  EXPECT_EQ(stopped.result.status, RunStatus::interrupted);
  EXPECT_TRUE(stopped.result.interrupted);
  EXPECT_FALSE(stopped.result.complete);

  const RunOutput ok = run_paper({"scenario.duration_s=0.1"});
  EXPECT_EQ(ok.result.status, RunStatus::ok);
  EXPECT_TRUE(ok.result.complete);
  EXPECT_TRUE(ok.result.error.empty());
}

TEST(DenseOutputInSimulate, FewerStepsThanOutputInstantsAtTenthOfAMillisecond) {
  for (const char* method : {"dopri5", "cvode", "rk4"}) {
    const std::vector<std::string> base{"scenario.duration_s=1", "scenario.output_period_s=1e-4",
                                        fmt::format("integrator.method={}", method), "integrator.step_s=1e-4"};
    const RunOutput out = run_paper(base, "dobapc");
    ASSERT_TRUE(out.result.complete) << out.result.error;
    const std::size_t rows = out.result.trajectory.rows();
    ASSERT_EQ(rows, 10001u);
    // Before dense output every output instant ended a step: steps >= rows.
    if (std::string(method) != "rk4") {
      EXPECT_LT(out.result.steps, rows / 2) << method;
    }
    // The interpolated rows are as accurate as the steps: against a 1e-12 run on the same grid.
    auto tight = base;
    tight[2] = "integrator.method=dopri5";
    for (const char* key : {"integrator.rel_tol=1e-12", "integrator.abs_tol=1e-12"}) tight.emplace_back(key);
    const RunOutput ref = run_paper(tight, "dobapc");
    const auto x = out.result.trajectory.column_values("x_m");
    const auto x_ref = ref.result.trajectory.column_values("x_m");
    double worst = 0.0;
    for (std::size_t k = 0; k < rows; ++k) worst = std::max(worst, std::abs(x[k] - x_ref[k]));
    // paper.toml's tolerance 1e-9 on the 1 mm position scale: 1e-12 m; a few hundred steps' worth.
    EXPECT_LT(worst, 1e-9) << method;
    std::printf("[ %s ] 1 s at 0.1 ms output: %zu steps for %zu rows, max |x - x_ref| = %.3g m\n", method,
                out.result.steps, rows, worst);
  }
}

TEST(SignalOrder, TheValueAloneIsTheFullEvaluationsValue) {
  const Signal load = Signal::paper_load();
  const Signal sine(Signal::Sine{0.1, 2.0, 0.5, 0.3});
  for (double t = 0.0; t < 3.0; t += 0.0137) {
    EXPECT_EQ(load.value(t), load.eval(t).value) << t;
    EXPECT_EQ(sine.value(t), sine.eval(t).value) << t;
    const SignalValue one = sine.eval(t, 1);
    EXPECT_EQ(one.d1, sine.eval(t).d1);
    EXPECT_EQ(one.d2, 0.0);
    EXPECT_EQ(one.d3, 0.0);
  }
  // d/dt of the paper load's value is its d1 (central difference, 1e-6 relative to its 6e5 N/s scale).
  const double t = 0.4;
  const double h = 1e-5;
  EXPECT_NEAR((load.value(t + h) - load.value(t - h)) / (2 * h), load.eval(t).d1, 1e-6 * 2e5 * std::numbers::pi);
}

}  // namespace
}  // namespace cats
