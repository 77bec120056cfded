// Sensor, actuator and delay models of sampled mode (sampling.hpp): each does exactly what its
// documentation says on signals whose answer is known.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/sampling.hpp"
#include "cats/sim/simulate.hpp"

namespace cats {
namespace {

TEST(Quantise, RoundsToTheNearestMultipleOfTheResolution) {
  const double lsb = 1e-6;
  EXPECT_DOUBLE_EQ(quantise(1.4e-6, lsb), 1e-6);
  EXPECT_DOUBLE_EQ(quantise(1.6e-6, lsb), 2e-6);
  EXPECT_DOUBLE_EQ(quantise(-2.6e-6, lsb), -3e-6);
  EXPECT_EQ(quantise(0.3e-6, lsb), 0.0);
  EXPECT_EQ(quantise(1.2345, 0.0), 1.2345);  // resolution 0: ideal sensor
  for (int i = -1000; i <= 1000; ++i) {
    const double v = 0.7531e-6 * i;
    EXPECT_LE(std::abs(quantise(v, lsb) - v), 0.5 * lsb * (1 + 1e-12));
  }
}

TEST(Adc, HasTwoToTheBitsLevelsSpanningTheRangeAndSaturates) {
  const int bits = 8;
  const double lo = 0.0, hi = 4e7;
  const double lsb = (hi - lo) / 255.0;
  std::set<double> levels;
  for (int i = -200; i <= 1200; ++i) {
    const double v = lo + (hi - lo) * i / 1000.0;
    const double q = adc(v, bits, lo, hi);
    levels.insert(q);
    EXPECT_GE(q, lo);
    EXPECT_LE(q, hi);
    if (v >= lo && v <= hi) {
      EXPECT_LE(std::abs(q - v), 0.5 * lsb * (1 + 1e-9)) << v;
    }
  }
  EXPECT_EQ(levels.size(), 256u);
  EXPECT_EQ(adc(-5e6, bits, lo, hi), lo);
  EXPECT_EQ(adc(9e7, bits, lo, hi), hi);
  EXPECT_DOUBLE_EQ(adc(lo + 17 * lsb, bits, lo, hi), lo + 17 * lsb);  // a code reads back as itself
  EXPECT_EQ(adc(1.234e6, 0, lo, hi), 1.234e6);
}

TEST(Dac, IsBipolarTwosComplementOverTheLimit) {
  const double lsb = 10.0 / 2048.0;  // 12 bits over ±10 V
  EXPECT_DOUBLE_EQ(dac(10.0, 12, 10.0), 10.0 - lsb);
  EXPECT_DOUBLE_EQ(dac(-10.0, 12, 10.0), -10.0);
  EXPECT_EQ(dac(0.4 * lsb, 12, 10.0), 0.0);
  EXPECT_DOUBLE_EQ(dac(0.6 * lsb, 12, 10.0), lsb);
  EXPECT_DOUBLE_EQ(dac(-3.3 * lsb, 12, 10.0), -3.0 * lsb);
  std::set<double> levels;
  for (int i = -5000; i <= 5000; ++i) {
    const double u = 10.0 * i / 5000.0;
    const double q = dac(u, 12, 10.0);
    levels.insert(q);
    if (u < 10.0 - lsb) {
      EXPECT_LE(std::abs(q - u), 0.5 * lsb * (1 + 1e-9));
    }
  }
  EXPECT_EQ(levels.size(), 4096u);
  EXPECT_EQ(dac(3.21, 0, 10.0), 3.21);
}

TEST(GaussianNoise, IsReproducibleFromItsSeedAndStandardNormal) {
  GaussianNoise a(42), b(42), c(43);
  std::vector<double> xs;
  bool differs = false;
  for (int i = 0; i < 40000; ++i) {
    const double x = a.next();
    ASSERT_EQ(x, b.next()) << "seed 42, draw " << i;
    differs = differs || x != c.next();
    xs.push_back(x);
  }
  EXPECT_TRUE(differs);
  double mean = 0.0, var = 0.0, fourth = 0.0;
  for (double x : xs) mean += x;
  mean /= static_cast<double>(xs.size());
  for (double x : xs) {
    var += (x - mean) * (x - mean);
    fourth += std::pow(x - mean, 4);
  }
  var /= static_cast<double>(xs.size());
  fourth /= static_cast<double>(xs.size());
  // Standard errors for N = 40000: mean 0.005, variance 0.007, fourth moment ≈ 0.05.
  EXPECT_NEAR(mean, 0.0, 0.025) << "seed 42";
  EXPECT_NEAR(var, 1.0, 0.035) << "seed 42";
  EXPECT_NEAR(fourth / (var * var), 3.0, 0.25) << "seed 42";  // Gaussian kurtosis
}

TEST(FilteredDifference, OnARampApproachesTheSlopeGeometrically) {
  const double ts = 1e-3, slope = 0.02;
  for (double tau : {0.0, 2e-3, 1e-2}) {
    const FilteredDifference d(tau, ts);
    DifferentiatorMemory memory;
    const double ratio = tau / (tau + ts);
    for (int k = 0; k < 200; ++k) {
      const double v = d.update(memory, slope * ts * k);
      // v_k = slope·(1 − (τ/(τ+Ts))^k): the filter's exact step response to a ramp.
      EXPECT_NEAR(v, slope * (1.0 - std::pow(ratio, k)), 1e-12) << "tau " << tau << " k " << k;
    }
  }
}

TEST(SensorChain, QuantisesAndDifferentiatesAsConfigured) {
  SensorSettings s;
  s.displacement_resolution_m = 1e-6;
  s.pressure_adc_bits = 16;
  s.velocity_source = VelocitySource::differentiated;
  const SensorChain chain(s, 1e-3);
  SensorMemory memory{GaussianNoise(7), {}};
  const double lsb_p = 4e7 / 65535.0;
  double last_x = 0.0;
  for (int k = 0; k < 50; ++k) {
    const Measurement truth{k * 1e-3, 3.3e-7 * k, 123.0, 1.0e7 + 0.1 * k, 5e5};
    const Measurement y = chain.sample(memory, truth);
    EXPECT_DOUBLE_EQ(y.x_m, 1e-6 * std::nearbyint(truth.x_m / 1e-6));
    EXPECT_LE(std::abs(y.p1_pa - truth.p1_pa), 0.5 * lsb_p * (1 + 1e-9));
    // τ = 0: the velocity is the backward difference of the quantised displacement.
    EXPECT_DOUBLE_EQ(y.v_mps, k == 0 ? 0.0 : (y.x_m - last_x) / 1e-3);
    last_x = y.x_m;
  }
}

// ẋ = u, and a controller that commands its sample time: the logged command shows when each
// sample's command reached the valve.
class Integrator final : public Plant {
 public:
  static constexpr std::array<std::string_view, 1> kNames{"x_m"};
  std::size_t state_size() const noexcept override { return 1; }
  std::span<const std::string_view> state_names() const noexcept override { return kNames; }
  void initial_state(std::span<double> x) const noexcept override { x[0] = 0.0; }
  void state_scale(std::span<double> s) const noexcept override { s[0] = 1.0; }
  void derivative(double, std::span<const double>, double u, std::span<double> dx) const noexcept override { dx[0] = u; }
  Measurement measure(double t, std::span<const double> x) const noexcept override { return {t, x[0], 0.0, 0.0, 0.0}; }
  double load_torque_nm(double) const noexcept override { return 0.0; }
  bool diverged(std::span<const double>, std::string_view&) const noexcept override { return false; }
};

class Clock final : public Controller {
 public:
  std::string_view name() const noexcept override { return "clock"; }
  std::size_t state_size() const noexcept override { return 0; }
  std::span<const std::string_view> state_names() const noexcept override { return {}; }
  void initial_state(std::span<double>) const noexcept override {}
  void state_scale(std::span<double>) const noexcept override {}
  double command(std::span<const double>, const Measurement& y, const Reference&) const noexcept override {
    return 1.0 + y.t_s;  // never 0, so an unapplied command is told from the first one
  }
  void derivative(std::span<const double>, const Measurement&, const Reference&, double,
                  std::span<double>) const noexcept override {}
};

TEST(ComputationDelay, AppliesTheCommandOfSampleKAtTkPlusDTs) {
  const Integrator plant;
  const Clock ctrl;
  const Signal ref = Signal::constant(0.0);
  const double ts = 1e-3;
  for (double d : {0.0, 0.25, 0.5, 1.0, 2.0, 2.75}) {
    SimulationSettings s;
    s.duration_s = 0.02;
    s.output_period_s = ts / 8;
    s.mode = ControlMode::sampled;
    s.sample_period_s = ts;
    s.integrator.method = IntegratorMethod::rk4;
    s.integrator.step_s = ts / 16;
    s.sampling.delay_samples = d;
    const SimulationResult r = simulate(plant, ctrl, ref, s);
    ASSERT_TRUE(r.complete) << r.error;
    const std::size_t tc = r.trajectory.column("t_s"), uc = r.trajectory.column("u_v");
    for (std::size_t row = 0; row < r.trajectory.rows(); ++row) {
      const double t = r.trajectory.at(row, tc);
      // The latest sample whose command has landed by t (0 before the first lands).
      const double k = std::floor((t - d * ts) / ts + 1e-6);
      const double expected = k < 0.0 ? 0.0 : 1.0 + k * ts;
      ASSERT_NEAR(r.trajectory.at(row, uc), expected, 1e-12) << "d = " << d << ", t = " << t;
    }
    // x(T) = ∫u: the delayed staircase integrated exactly (rk4 is exact on piecewise constants
    // when steps land on the switching instants, which the event loop guarantees).
    double integral = 0.0;
    for (int k = 0; k < 20; ++k) {
      const double on = k * ts + d * ts, off = std::min((k + 1) * ts + d * ts, s.duration_s);
      if (on < s.duration_s) integral += (1.0 + k * ts) * (off - on);
    }
    EXPECT_NEAR(r.final_state[0], integral, 1e-12) << "d = " << d;
  }
}

Scenario paper(const std::vector<std::string>& extra = {}) {
  std::vector<std::string> o = {"scenario.duration_s=1.0", "control.mode=sampled", "control.sample_period_s=5e-4"};
  o.insert(o.end(), extra.begin(), extra.end());
  return load_scenario(CATS_SOURCE_DIR "/scenarios/paper.toml", o);
}

TEST(SensorNoise, ClosedLoopRunsAreReproducibleFromTheScenarioSeed) {
  const std::vector<std::string> noisy = {"sensors.displacement_noise_m=2e-7", "sensors.pressure_noise_pa=2e3",
                                          "sensors.velocity_noise_mps=1e-5"};
  auto run = [&](int seed) {
    std::vector<std::string> o = noisy;
    o.push_back("scenario.seed=" + std::to_string(seed));
    return run_scenario(paper(o), "dobapc").result.trajectory.values;
  };
  const auto a = run(5), b = run(5), c = run(6);
  EXPECT_EQ(a, b) << "seed 5 twice";
  EXPECT_NE(a, c) << "seeds 5 and 6";
  EXPECT_NE(a, run_scenario(paper(), "dobapc").result.trajectory.values) << "noise on vs off";
}

TEST(SamplingScenario, EffectsAreRefusedInContinuousMode) {
  const auto file = CATS_SOURCE_DIR "/scenarios/paper.toml";
  EXPECT_THROW((void)load_scenario(file, {"sensors.displacement_resolution_m=1e-6"}), ScenarioError);
  EXPECT_THROW((void)load_scenario(file, {"control.delay_samples=1"}), ScenarioError);
  EXPECT_THROW((void)load_scenario(file, {"control.mode=sampled", "sensors.bogus=1"}), UnknownKeyError);
  EXPECT_THROW((void)load_scenario(file, {"control.mode=sampled", "control.dac_bits=12.5"}), ScenarioError);
  EXPECT_THROW((void)load_scenario(file, {"control.mode=sampled", "dobapc.discretisation=tustin"}), ScenarioError);
  const Scenario ok = load_scenario(file, {"control.mode=sampled", "control.dac_bits=16", "control.delay_samples=1"});
  EXPECT_EQ(ok.sim.sampling.dac_bits, 16);
  EXPECT_EQ(ok.sim.sampling.delay_samples, 1.0);
}

}  // namespace
}  // namespace cats
