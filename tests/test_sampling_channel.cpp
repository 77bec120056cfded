// One channel for sampling (issue 9, item 2): a controller learns the mode and the sample period
// only from the calls the simulator makes, so its continuous behaviour (and so the continuous
// linearisation) cannot depend on a sampled scenario's period, and the sampled loop's own memory
// (held command, delay line, sensors) is a value the simulator owns.
#include <algorithm>
#include <complex>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cats/control/adrc.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/linearize.hpp"
#include "cats/sim/sampling.hpp"
#include "cats/sim/simulate.hpp"
#include "support.hpp"

namespace cats {
namespace {

struct Case {
  std::string controller;
  std::vector<std::string> settings;  // the controller's discretisation (and PID's derivative source)
};

std::vector<Case> every_controller_and_discretisation() {
  std::vector<Case> cases;
  for (const char* d : {"euler", "backward_euler", "tustin"}) {
    for (const char* src : {"measured", "filtered_difference"}) {
      cases.push_back({"pid", {std::string("pid.discretisation=") + d, std::string("pid.derivative_source=") + src}});
    }
  }
  for (const char* d : {"euler", "zoh"}) cases.push_back({"dobapc", {std::string("dobapc.discretisation=") + d}});
  for (const char* d : {"euler", "zoh"}) cases.push_back({"adrc", {d}});
  return cases;
}

std::string describe(const Case& c, const std::string& sampling) {
  std::string out = c.controller + " [" + sampling + "]";
  for (const auto& s : c.settings) out += " " + s;
  return out;
}

// The paper's scenario with the case's settings, in continuous or sampled (Ts = 2 ms) mode.
Scenario scenario(const Case& c, bool sampled) {
  std::vector<std::string> o = {"scenario.duration_s=2"};
  if (c.controller != "adrc") o.insert(o.end(), c.settings.begin(), c.settings.end());
  if (sampled) {
    o.push_back("control.mode=sampled");
    o.push_back("control.sample_period_s=2e-3");
  }
  return load_scenario(test::paper_scenario(), o);
}

// The controller of a scenario. ADRC has no scenario section yet (the registry adds it): its
// parameters are built here, with the discretisation of the case.
std::unique_ptr<Controller> controller(const Case& c, const Scenario& sc) {
  if (c.controller != "adrc") return make_controller(sc, c.controller);
  AdrcParams p;
  p.discretisation = c.settings.front() == "euler" ? AdrcDiscretisation::euler : AdrcDiscretisation::zoh;
  p.initial_position_m = sc.initial.x_m;
  return std::make_unique<Adrc>(p);
}

// The run to at_s in continuous control, then the continuous loop's spectrum there: what
// linearize_scenario() does, for any controller object.
std::vector<std::complex<double>> continuous_spectrum(const Scenario& sc, const Controller& ctrl, double at_s) {
  Scenario s = sc;
  s.sim.mode = ControlMode::continuous;
  s.sim.sampling = SamplingEffects{};
  s.sim.duration_s = at_s;
  s.sim.output_period_s = at_s;
  const auto plant = make_plant(s);
  const SimulationResult run = simulate(*plant, ctrl, s.reference_m, s.sim);
  EXPECT_TRUE(run.complete) << run.error;
  const ClosedLoop loop(*plant, ctrl, s.reference_m, s.sim.command_limit_v);
  std::vector<double> scale(loop.size());
  loop.state_scale(scale);
  std::vector<std::complex<double>> out;
  for (const Eigenmode& m : linearize(loop, at_s, run.final_state, scale).modes) out.push_back(m.eigenvalue);
  return out;
}

void expect_same_spectrum(const std::vector<std::complex<double>>& a, const std::vector<std::complex<double>>& b,
                          const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  double largest = 0.0;
  for (const auto& l : a) largest = std::max(largest, std::abs(l));
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_LE(std::abs(a[i] - b[i]), 1e-12 * largest) << what << ": eigenvalue " << i << " " << a[i] << " vs " << b[i];
  }
}

// Before the period was copied into PidParams/DobapcParams at load time, the controller a sampled
// scenario built had other continuous dynamics: PID Tustin with the filtered difference put the
// filter pole at −1/(τ + Ts) instead of −1/τ (−501 against −1001 1/s at Ts = 1 ms), dobapc zoh ran
// its observer at α_d instead of α. Now the controller is the same object in both modes.
TEST(SamplingChannel, ContinuousLinearisationOfASampledScenarioEqualsItsContinuousTwin) {
  for (const Case& c : every_controller_and_discretisation()) {
    const Scenario cont = scenario(c, false);
    const Scenario samp = scenario(c, true);
    const auto from_cont = controller(c, cont);
    const auto from_samp = controller(c, samp);
    expect_same_spectrum(continuous_spectrum(cont, *from_cont, 1.0), continuous_spectrum(samp, *from_samp, 1.0),
                         describe(c, "library"));
    // And the linearisation `cats linearize` prints (through the scenario's controller factory).
    if (c.controller == "adrc") continue;
    std::vector<std::complex<double>> a, b;
    for (const auto& m : linearize_scenario(cont, c.controller, 1.0, false).continuous.modes) a.push_back(m.eigenvalue);
    for (const auto& m : linearize_scenario(samp, c.controller, 1.0, false).continuous.modes) b.push_back(m.eigenvalue);
    expect_same_spectrum(a, b, describe(c, "linearize_scenario"));
    expect_same_spectrum(a, continuous_spectrum(cont, *from_cont, 1.0), describe(c, "both ways"));
  }
}

// Sampled behaviour comes from the simulator's period alone: the controller a continuous scenario
// builds, run sampled, gives the same trajectory (bit for bit) and the same sampled-map
// multipliers as the one the sampled scenario builds. (With the period copied into the parameters
// at load time, the first had Ts = 0 inside and ran PID Tustin as Euler, dobapc zoh with α.)
TEST(SamplingChannel, SampledBehaviourComesFromTheSimulatorsPeriodAlone) {
  for (const Case& c : every_controller_and_discretisation()) {
    const Scenario cont = scenario(c, false);
    const Scenario samp = scenario(c, true);
    const auto from_cont = controller(c, cont);
    const auto from_samp = controller(c, samp);
    const auto plant = make_plant(samp);
    SimulationSettings settings = samp.sim;
    settings.duration_s = 0.5;
    const SimulationResult a = simulate(*plant, *from_cont, samp.reference_m, settings);
    const SimulationResult b = simulate(*plant, *from_samp, samp.reference_m, settings);
    ASSERT_TRUE(a.complete && b.complete) << describe(c, "sampled") << ": " << a.error << b.error;
    EXPECT_EQ(a.trajectory.values, b.trajectory.values) << describe(c, "sampled");
    const SampledLinearization la = linearize_sampled(*plant, *from_cont, samp.reference_m, settings.command_limit_v,
                                                      settings.sample_period_s, 0, 0.5, a.final_state, 0.0);
    const SampledLinearization lb = linearize_sampled(*plant, *from_samp, samp.reference_m, settings.command_limit_v,
                                                      settings.sample_period_s, 0, 0.5, a.final_state, 0.0);
    ASSERT_EQ(la.modes.size(), lb.modes.size());
    for (std::size_t i = 0; i < la.modes.size(); ++i) {
      EXPECT_LE(std::abs(la.modes[i].multiplier - lb.modes[i].multiplier), 1e-12) << describe(c, "sampled map");
    }
  }
}

// The sampled loop's memory outside plant and controller is one value: a copy taken in the
// middle of a run, with noise, a differentiated velocity and a delay of 1.5 samples, replays the
// same sensed samples and the same applied commands.
TEST(SampledLoopState, IsAValueThatACopyReplays) {
  SamplingEffects fx;
  fx.sensors.displacement_noise_m = 1e-6;
  fx.sensors.velocity_source = VelocitySource::differentiated;
  fx.sensors.velocity_filter_time_constant_s = 2e-3;
  fx.delay_samples = 1.5;
  fx.dac_bits = 12;
  fx.seed = 99;
  const double ts = 1e-3;
  const SampledIo io(fx, ts, 10.0);
  SampledLoopState state = io.initial_state();
  EXPECT_EQ(state.held_u_v, 0.0);
  auto step = [&](SampledLoopState& s, int k, std::vector<double>& log) {
    const double t = k * ts;
    const Measurement y = io.sense(s, Measurement{t, 1e-4 * k, 0.0, 1e6, 5e5});
    io.submit(s, t, 0.01 * k);
    io.apply_due(s, t + 1e-12);
    log.push_back(y.x_m);
    log.push_back(y.v_mps);
    log.push_back(s.held_u_v);
    // Between samples: the command due at t + 1.5·Ts lands half-way.
    if (io.apply_due(s, t + 0.5 * ts + 1e-12)) log.push_back(s.held_u_v);
  };
  std::vector<double> warmup;
  for (int k = 0; k < 20; ++k) step(state, k, warmup);
  SampledLoopState copy = state;
  std::vector<double> a, b;
  for (int k = 20; k < 60; ++k) step(state, k, a);
  for (int k = 20; k < 60; ++k) step(copy, k, b);
  EXPECT_EQ(a, b);
  // The commands went through the delay line: 40 samples, each logging x, v and the held command,
  // and one more value for each command that landed half-way between two samples.
  EXPECT_EQ(a.size(), 4u * 40u);
  EXPECT_NE(a[2], 0.0);
}

}  // namespace
}  // namespace cats
