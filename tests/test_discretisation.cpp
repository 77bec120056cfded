// Sampled-mode discretisations of the controllers (docs/sampling.md): exactness where the
// discretisation claims it, convergence to continuous mode as Ts → 0, projection bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <vector>

#include "cats/control/dobapc.hpp"
#include "cats/control/pid.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/linearize.hpp"

namespace cats {
namespace {

// With no adaptation (β1 = β2 = 0) and a plant whose acceleration is exactly the observer's model
// acceleration f = a(x3 − P2) − L·T̂/J (B̂ = 0), the error obeys dx̃2/dt = −α·x̃2: the continuous
// solution is x̃2(t) = x̃2(0)·e^{−αt}. The zoh update must reproduce it at every sample instant,
// for any α·Ts; forward Euler gives (1 − αTs)^k instead.
TEST(DobapcZoh, ObserverErrorEqualsTheContinuousSolutionAtTheSamples) {
  for (double alpha_ts : {0.05, 0.5, 2.0, 10.0}) {
    for (auto disc : {DobapcDiscretisation::zoh, DobapcDiscretisation::euler}) {
      DobapcParams p;
      p.beta1 = 0.0;
      p.beta2 = 0.0;
      p.t_hat0_nm = 1e6;
      p.discretisation = disc;
      const double ts = alpha_ts / p.alpha;
      const Dobapc c(p);
      const ReducedParams& m = p.model;
      const double J = m.inertia_kg_m2, A = m.piston_area_m2, L = m.lever_arm_m;
      const double dp = 1e5;  // x3 − P2
      const double accel = 2 * A * L * L / J * dp - L * p.t_hat0_nm / J;
      const double v0 = 3e-3;
      std::vector<double> xc(3);
      c.initial_state(xc);
      double worst = 0.0;
      for (int k = 0; k <= 40; ++k) {
        const double t = k * ts;
        const double x2 = v0 + accel * t;
        const double exact = v0 * std::exp(-p.alpha * t);  // x̃2(0) = v0 − x̂2(0) = v0
        worst = std::max(worst, std::abs((x2 - xc[0]) - exact));
        const Measurement y{t, 0.0, x2, m.passive_pressure_pa + dp, m.passive_pressure_pa};
        c.advance(xc, y, Reference{}, 0.0, ts);
        ASSERT_EQ(xc[1], p.t_hat0_nm);  // no adaptation: T̂ stays
      }
      if (disc == DobapcDiscretisation::zoh) {
        EXPECT_LT(worst, 1e-15 * 40 + 1e-12 * std::abs(accel) * 40 * ts) << "alpha*Ts = " << alpha_ts;
      } else if (alpha_ts >= 0.5) {
        EXPECT_GT(worst, 1e-2 * v0) << "forward Euler should not be exact at alpha*Ts = " << alpha_ts;
      }
    }
  }
}

// The projection eq. (12) after discrete updates: T̂ ∈ [t_min, t_max] whatever the measurements,
// for both discretisations, including rates that would jump far beyond the bounds in one sample.
TEST(DobapcProjection, TorqueEstimateNeverLeavesItsBoundsAfterDiscreteUpdates) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> v(-0.05, 0.05), p(0.0, 2.5e7), x(-0.01, 0.01);
  for (auto disc : {DobapcDiscretisation::euler, DobapcDiscretisation::zoh}) {
    for (double ts : {1e-4, 1e-3, 5e-3}) {
      DobapcParams params;
      params.t_min_nm = -2e5;
      params.t_max_nm = 3e5;
      params.discretisation = disc;
      const Dobapc c(params);
      std::vector<double> xc(3);
      c.initial_state(xc);
      int at_bound = 0;
      for (int k = 0; k < 2000; ++k) {
        const Measurement y{k * ts, x(rng), v(rng), p(rng), 5e5};
        c.advance(xc, y, Reference{}, 0.0, ts);
        ASSERT_GE(xc[1], -2e5) << "seed 2024, Ts " << ts << ", k " << k;
        ASSERT_LE(xc[1], 3e5) << "seed 2024, Ts " << ts << ", k " << k;
        at_bound += (xc[1] == -2e5 || xc[1] == 3e5) ? 1 : 0;
      }
      EXPECT_GT(at_bound, 0) << "the bounds were never reached: the test exercised nothing";
    }
  }
}

// e_k = t_k (x_d = 0, x = −t): the three integral rules on a ramp, whose exact integral t²/2 the
// trapezoid (Tustin) reproduces exactly.
TEST(PidIntegral, EulerBackwardAndTustinSumTheRampAsTheirFormulasSay) {
  const double ts = 1e-3;
  for (auto disc : {PidDiscretisation::euler, PidDiscretisation::backward_euler, PidDiscretisation::tustin}) {
    PidParams p;
    p.kp_v_per_m = 0.0;
    p.kd_v_s_per_m = 0.0;
    p.ki_v_per_m_s = 1.0;
    p.discretisation = disc;
    const Pid c(p);
    std::vector<double> xc(2);
    c.initial_state(xc);
    for (int k = 0; k < 100; ++k) {
      const double t = k * ts;
      const Measurement y{t, -t, 0.0, 0.0, 0.0};
      const double u = c.sampled_command(xc, y, Reference{}, ts);
      const double kk = k;
      const double expected = disc == PidDiscretisation::tustin           ? t * t / 2
                              : disc == PidDiscretisation::backward_euler ? ts * ts * kk * (kk + 1) / 2
                                                                          : ts * ts * kk * (kk - 1) / 2;
      ASSERT_NEAR(u, expected, 1e-15) << "k " << k;
      c.advance(xc, y, Reference{}, u, ts);
    }
  }
}

// Without a velocity sensor the derivative term sees v_k = c·(1 − (τ/(τ+Ts))^k) on a ramp x = c·t.
TEST(PidFilteredDifference, DerivativeTermSeesTheFilteredDifferenceOfTheDisplacement) {
  const double ts = 1e-3, tau = 4e-3, slope = 0.01;
  PidParams p;
  p.kp_v_per_m = 0.0;
  p.ki_v_per_m_s = 0.0;
  p.kd_v_s_per_m = 1.0;
  p.derivative_source = DerivativeSource::filtered_difference;
  p.derivative_filter_time_constant_s = tau;
  const Pid c(p);
  std::vector<double> xc(2);
  c.initial_state(xc);
  for (int k = 0; k < 100; ++k) {
    const Measurement y{k * ts, slope * k * ts, 99.0 /* ignored */, 0.0, 0.0};
    const double u = c.sampled_command(xc, y, Reference{}, ts);  // kd·(ẋ_d − v) = −v
    EXPECT_NEAR(-u, slope * (1.0 - std::pow(tau / (tau + ts), k)), 1e-12) << "k " << k;
    c.advance(xc, y, Reference{}, u, ts);
  }
}

// As Ts → 0 each discretisation's run approaches the continuous-mode run: the largest difference
// of the position over 1 s of the paper's test falls at least like Ts^0.5 (sampling with a zero-
// order hold is first order; the SUNDIALS-style margin is 0.5) and is small at the finest Ts.
struct Case {
  std::string controller;
  std::vector<std::string> options;
};

double max_position_difference(const Trajectory& a, const Trajectory& b) {
  const std::size_t ca = a.column("x_m"), cb = b.column("x_m");
  double worst = 0.0;
  for (std::size_t r = 0; r < std::min(a.rows(), b.rows()); ++r) worst = std::max(worst, std::abs(a.at(r, ca) - b.at(r, cb)));
  return worst;
}

TEST(SampledMode, EveryDiscretisationConvergesToContinuousModeAsTsShrinks) {
  const std::vector<Case> cases = {
      {"pid", {"pid.discretisation=euler"}},
      {"pid", {"pid.discretisation=backward_euler"}},
      {"pid", {"pid.discretisation=tustin"}},
      {"pid", {"pid.discretisation=tustin", "pid.derivative_source=filtered_difference",
               "pid.derivative_filter_time_constant_s=2e-3"}},
      {"dobapc", {"dobapc.discretisation=euler"}},
      {"dobapc", {"dobapc.discretisation=zoh"}},
  };
  const auto file = CATS_SOURCE_DIR "/scenarios/paper.toml";
  for (const Case& c : cases) {
    std::vector<std::string> base = c.options;
    base.push_back("scenario.duration_s=1.0");
    const Scenario cont = load_scenario(file, base);
    const RunOutput ref = run_scenario(cont, c.controller);
    ASSERT_TRUE(ref.result.complete);
    const double scale = metric(ref.metrics, "max_abs_error_m");
    std::vector<double> diff;
    for (double ts : {4e-4, 1e-4, 2.5e-5}) {
      std::vector<std::string> o = base;
      o.push_back("control.mode=sampled");
      o.push_back("control.sample_period_s=" + std::to_string(ts));
      const RunOutput run = run_scenario(load_scenario(file, o), c.controller);
      ASSERT_TRUE(run.result.complete) << run.result.error;
      diff.push_back(max_position_difference(run.result.trajectory, ref.result.trajectory));
    }
    const std::string what = c.controller + " " + c.options.front() + (c.options.size() > 1 ? " +filtered" : "");
    for (std::size_t i = 1; i < diff.size(); ++i) {
      const double order = std::log(diff[i - 1] / diff[i]) / std::log(4.0);
      EXPECT_GT(order, 0.5) << what << ": differences " << diff[i - 1] << " -> " << diff[i];
    }
    EXPECT_LT(diff.back(), 0.05 * scale) << what;
  }
}

// A reference result on the paper's test with ideal sampling (no delay): forward-Euler dobapc
// matches continuous mode at 0.5 ms and diverges at 2 ms, while zoh still keeps the paper's
// ±0.05 mm after 0.3 s at 2 ms (docs/sampling.md, the study). Where between the two Euler is
// lost, and why, is the sampled linearisation's test below.
TEST(DobapcSampled, ForwardEulerMatchesContinuousAtHalfAMillisecondAndDivergesAtTwoWhileZohHolds) {
  const auto file = CATS_SOURCE_DIR "/scenarios/paper.toml";
  auto run = [&](const std::string& disc, const std::string& ts) {
    return run_scenario(load_scenario(file, {"scenario.duration_s=2.0", "control.mode=sampled",
                                             "control.sample_period_s=" + ts, "dobapc.discretisation=" + disc}),
                        "dobapc");
  };
  const RunOutput cont = run_scenario(load_scenario(file, {"scenario.duration_s=2.0"}), "dobapc");
  const double reference = metric(cont.metrics, "max_abs_error_after_0p3s_m");
  const RunOutput euler_fast = run("euler", "5e-4");
  ASSERT_TRUE(euler_fast.result.complete);
  EXPECT_NEAR(metric(euler_fast.metrics, "max_abs_error_after_0p3s_m"), reference, 0.01 * reference);
  const RunOutput euler_slow = run("euler", "2e-3");
  EXPECT_FALSE(euler_slow.result.complete);
  const RunOutput zoh_slow = run("zoh", "2e-3");
  ASSERT_TRUE(zoh_slow.result.complete) << zoh_slow.result.error;
  EXPECT_LT(metric(zoh_slow.metrics, "max_abs_error_after_0p3s_m"), 5e-5);
}

Scenario euler_ideal(const std::string& ts, const std::string& delay) {
  return load_scenario(CATS_SOURCE_DIR "/scenarios/paper.toml",
                       {"control.mode=sampled", "control.sample_period_s=" + ts, "control.delay_samples=" + delay,
                        "dobapc.discretisation=euler"});
}

double largest_multiplier(const SampledLinearization& lin) {
  return lin.modes.front().magnitude;
}

// The sampled linearisation against the continuous one: as Ts → 0 the multipliers of the one-period
// map are e^{λ·Ts} of the continuous eigenvalues (ln μ/Ts → λ), for PID's unstable 27.4 Hz oil mode
// and dobapc's poles alike. Forward Euler on the controller memory and the zero-order hold move
// ln μ/Ts from λ by O(λ²·Ts) (e.g. ln(1 − α·Ts)/Ts = −α − α²·Ts/2 − …): the bound is λ²·Ts.
TEST(SampledLinearisation, MultipliersTendToTheExponentialsOfTheContinuousEigenvalues) {
  for (const std::string controller : {"pid", "dobapc"}) {
    const Scenario sc = euler_ideal("2e-6", "0");
    const ScenarioLinearization cont = linearize_scenario(sc, controller, 5.0, false);
    const ScenarioLinearization samp = linearize_scenario(sc, controller, 5.0, true);
    ASSERT_EQ(cont.continuous.modes.size(), samp.sampled.modes.size());
    for (const Eigenmode& m : cont.continuous.modes) {
      double best = std::numeric_limits<double>::infinity();
      for (const SampledEigenmode& s : samp.sampled.modes) {
        best = std::min(best, std::abs(std::log(s.multiplier) / samp.sampled.period_s - m.eigenvalue));
      }
      EXPECT_LT(best, std::norm(m.eigenvalue) * samp.sampled.period_s + 1e-4 * std::abs(m.eigenvalue) + 1e-3)
          << controller << ": λ = " << m.eigenvalue;
    }
    EXPECT_EQ(cont.continuous.unstable(), samp.sampled.unstable()) << controller;
  }
}

// Forward-Euler dobapc with ideal sampling is not lost at α·Ts = 2 (1 ms) by its observer: the
// one-period map of the whole loop gets a multiplier μ < −1 (an alternation at the Nyquist
// frequency) between 0.842 and 0.843 ms without delay, and between 1.22 and 1.23 ms with one sample
// of delay (measured; docs/sampling.md). The nonlinear runs agree: without delay, 0.84 ms tracks as
// in continuous mode and 0.85 ms runs in a saturated limit cycle; with one sample of delay 1.22 ms
// tracks and 1.23 ms diverges.
TEST(SampledLinearisation, ForwardEulerDobapcLosesANyquistModeNearPoint843msOr1point22msWithOneSampleOfDelay) {
  struct Point {
    std::string ts, delay;
    bool unstable;
  };
  for (const Point& c : {Point{"8.42e-4", "0", false}, Point{"8.43e-4", "0", true}, Point{"1.22e-3", "1", false},
                         Point{"1.23e-3", "1", true}}) {
    const Scenario sc = euler_ideal(c.ts, c.delay);
    const SampledLinearization lin = linearize_scenario(sc, "dobapc", 5.0, true).sampled;
    EXPECT_EQ(lin.unstable(), c.unstable) << "Ts = " << c.ts << ", delay " << c.delay << ": |μ| = " << largest_multiplier(lin);
    if (c.unstable) {
      EXPECT_LT(lin.modes.front().multiplier.real(), -1.0) << "Ts = " << c.ts;
      EXPECT_NEAR(lin.modes.front().multiplier.imag(), 0.0, 1e-12) << "Ts = " << c.ts;
    }
  }
  auto run = [](const std::string& ts, const std::string& delay) { return run_scenario(euler_ideal(ts, delay), "dobapc"); };
  const RunOutput fine = run("8.4e-4", "0"), cycling = run("8.5e-4", "0");
  ASSERT_TRUE(fine.result.complete && cycling.result.complete);
  EXPECT_EQ(metric(fine.metrics, "saturated_fraction"), 0.0);
  EXPECT_GT(metric(cycling.metrics, "saturated_fraction"), 0.3);
  EXPECT_LT(metric(cycling.metrics, "max_abs_error_after_0p3s_m"), 5e-5) << "the limit cycle hides in u";
  EXPECT_TRUE(run("1.22e-3", "1").result.complete);
  EXPECT_FALSE(run("1.23e-3", "1").result.complete);
}

TEST(PaperPlcScenario, LoadsWithItsStatedSensorSet) {
  const Scenario sc = load_scenario(CATS_SOURCE_DIR "/scenarios/paper-plc.toml");
  EXPECT_EQ(sc.sim.mode, ControlMode::sampled);
  EXPECT_EQ(sc.sim.sampling.delay_samples, 1.0);
  EXPECT_EQ(sc.sim.sampling.dac_bits, 16);
  EXPECT_EQ(sc.sim.sampling.sensors.displacement_resolution_m, 1e-6);
  EXPECT_EQ(sc.sim.sampling.sensors.pressure_adc_bits, 16);
  EXPECT_EQ(sc.params<DobapcParams>("dobapc").discretisation, DobapcDiscretisation::zoh);
  const RunOutput out = run_scenario(sc, "dobapc");
  ASSERT_TRUE(out.result.complete) << out.result.error;
  EXPECT_LT(metric(out.metrics, "max_abs_error_after_0p3s_m"), 5e-5) << "seed " << sc.seed;
}

}  // namespace
}  // namespace cats
