// cats linearize SCENARIO --controller NAME [--at T_S] [--sampled]
#include <iostream>

#include <fmt/format.h>

#include "cats/sim/linearize.hpp"
#include "commands.hpp"

namespace cats::cli {
namespace {

struct Options : ScenarioOptions {
  std::string controller;
  double at_s = 5.0;
  bool sampled = false;
};

void print_state(const std::vector<std::string>& names, const std::vector<double>& z) {
  std::cout << "state:";
  for (std::size_t i = 0; i < z.size(); ++i) std::cout << fmt::format(" {} = {:.6g}", names[i], z[i]);
  std::cout << "\n";
}

void cmd_linearize(const Options& o) {
  const Scenario sc = load_scenario(o.scenario, o.overrides, o.overlay_paths());
  print_warnings(sc);
  const std::string name = o.controller.empty() ? sc.controller : o.controller;
  const ScenarioLinearization result = linearize_scenario(sc, name, o.at_s, o.sampled);
  // What the derivatives see: a quantiser's staircase has no useful slope, so it is removed
  // (linearize_scenario); the rig's sensor offsets are smooth and stay.
  const bool offsets = sc.plant_model == "rig" && !sc.rig.sensors.ideal &&
                       (sc.rig.sensors.displacement_offset_i_m != 0.0 || sc.rig.sensors.displacement_offset_ii_m != 0.0 ||
                        sc.rig.sensors.pressure_offset_a_pa != 0.0 || sc.rig.sensors.pressure_offset_b_pa != 0.0);
  std::string sensors = offsets ? "ideal sensors but for their offsets" : "ideal sensors";
  if (result.quantisers_removed) {
    sensors += ": the rig's sensor quantisers removed for the derivatives, the operating point from a run with them";
  }
  if (o.sampled) {
    const SampledLinearization& lin = result.sampled;
    std::cout << fmt::format(
        "{} / {}: sampled loop linearised over one period Ts = {} s at t = {} s, {} sample(s) of delay, ideal "
        "sampling ({}); operating point from a continuous-control run\n",
        sc.name, name, lin.period_s, o.at_s, lin.delay_samples, sensors);
    print_state(result.state_names, lin.state);
    std::cout << fmt::format("\n{:>14} {:>14} {:>12} {:>16} {:>18}\n", "Re μ", "Im μ", "|μ|", "frequency (Hz)",
                             "ln|μ|/Ts (1/s)");
    for (const SampledEigenmode& m : lin.modes) {
      std::cout << fmt::format("{:>14.6g} {:>14.6g} {:>12.8f} {:>16.6g} {:>18.6g}\n", m.multiplier.real(),
                               m.multiplier.imag(), m.magnitude, m.frequency_hz, m.growth_rate_per_s);
    }
    const double tol = SampledLinearization::kUnitCircleTolerance;
    if (lin.unstable()) {
      std::cout << fmt::format("\nUNSTABLE: at least one multiplier lies outside the unit circle (|μ| > 1 + {:.3g}).\n",
                               tol);
    } else {
      std::cout << fmt::format("\nNo multiplier lies outside the unit circle (beyond the round-off bound {:.3g}).\n", tol);
    }
    if (lin.marginal()) std::cout << "Marginal: at least one multiplier is on the unit circle within that bound.\n";
    return;
  }
  const Linearization& lin = result.continuous;
  std::cout << fmt::format("{} / {}: closed loop linearised at t = {} s (continuous control, time frozen; {})\n",
                           sc.name, name, o.at_s, sensors);
  print_state(result.state_names, lin.state);
  std::cout << fmt::format("\n{:>14} {:>14} {:>16} {:>10}\n", "Re λ (1/s)", "Im λ (1/s)", "frequency (Hz)", "damping");
  for (const Eigenmode& m : lin.modes) {
    std::cout << fmt::format("{:>14.6g} {:>14.6g} {:>16.6g} {:>10.4f}\n", m.eigenvalue.real(), m.eigenvalue.imag(),
                             m.natural_frequency_hz, m.damping_ratio);
  }
  const double tol = lin.zero_tolerance();
  if (lin.unstable()) {
    std::cout << fmt::format("\nUNSTABLE: at least one eigenvalue has a positive real part (> {:.3g} 1/s).\n", tol);
  } else {
    std::cout << fmt::format("\nNo eigenvalue has a positive real part (beyond the round-off bound {:.3g} 1/s).\n", tol);
  }
  if (lin.marginal()) {
    std::cout << "Marginal: at least one eigenvalue is zero within that bound (a direction the loop neither damps\n"
                 "nor excites at this point, e.g. an estimate that the signals do not excite).\n";
  }
}

}  // namespace

void register_linearize(CLI::App& app) {
  static Options o;
  CLI::App* cmd = app.add_subcommand(
      "linearize",
      "Linearise the closed loop (plant and controller states together, central differences, ideal sensors: quantisers "
      "removed) about the state a continuous-control run reaches at --at; print eigenvalues with frequency (Hz) "
      "and damping ratio. --sampled: the sampled loop's map over one control.sample_period_s instead, with "
      "control.delay_samples (whole samples) and ideal sensors; print its multipliers.");
  add_scenario_options(cmd, o);
  cmd->add_option("--controller", o.controller,
                  fmt::format("Controller, one of {} (default: the scenario's)", fmt::join(controller_names(), ", ")));
  cmd->add_option("--at", o.at_s, "Time of the operating point, s (default 5)");
  cmd->add_flag("--sampled", o.sampled, "Linearise the sampled loop's one-period map (multipliers μ per sample)");
  cmd->callback([] { guarded([] { cmd_linearize(o); }); });
}

}  // namespace cats::cli
