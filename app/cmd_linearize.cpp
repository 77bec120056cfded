// cats linearize SCENARIO --controller NAME [--at T_S]
#include <iostream>

#include <fmt/format.h>

#include "cats/sim/linearize.hpp"
#include "cats/sim/simulate.hpp"
#include "commands.hpp"

namespace cats::cli {
namespace {

struct Options : ScenarioOptions {
  std::string controller;
  double at_s = 5.0;
};

void cmd_linearize(const Options& o) {
  Scenario sc = load_scenario(o.scenario, o.overrides);
  print_warnings(sc);
  if (!(o.at_s >= 0.0 && o.at_s <= sc.sim.duration_s)) {
    throw ScenarioError(fmt::format("--at: expected a time within the scenario's [0, duration_s = {}] s, got {}",
                                    sc.sim.duration_s, o.at_s));
  }
  const std::string name = o.controller.empty() ? sc.controller : o.controller;
  const auto plant = make_plant(sc);
  const auto controller = make_controller(sc, name);
  // The state the run reaches at --at, in continuous control (the Jacobian of a sampled loop
  // is not a matrix of one right-hand side).
  sc.sim.mode = ControlMode::continuous;
  std::vector<double> z;
  std::vector<std::string> names;
  if (o.at_s > 0.0) {
    sc.sim.duration_s = o.at_s;
    sc.sim.output_period_s = o.at_s;
    const SimulationResult run = simulate(*plant, *controller, sc.reference_m, sc.sim);
    if (!run.complete) throw std::runtime_error(fmt::format("the run to t = {} s failed: {}", o.at_s, run.error));
    z = run.final_state;
    names = run.state_names;
  }
  const ClosedLoop loop(*plant, *controller, sc.reference_m, sc.sim.command_limit_v, ControlMode::continuous);
  std::vector<double> scale(loop.size());
  loop.state_scale(scale);
  if (z.empty()) {
    z.resize(loop.size());
    loop.initial_state(z);
    for (auto n : plant->state_names()) names.emplace_back(n);
    for (auto n : controller->state_names()) names.emplace_back(n);
  }
  const Linearization lin = linearize(loop, o.at_s, z, scale);
  std::cout << fmt::format("{} / {}: closed loop linearised at t = {} s (continuous control, time frozen)\n",
                           sc.name, name, o.at_s);
  std::cout << "state:";
  for (std::size_t i = 0; i < z.size(); ++i) std::cout << fmt::format(" {} = {:.6g}", names[i], z[i]);
  std::cout << fmt::format("\n\n{:>14} {:>14} {:>16} {:>10}\n", "Re λ (1/s)", "Im λ (1/s)", "frequency (Hz)", "damping");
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
      "Linearise the closed loop (plant and controller states together, central differences) about the state "
      "a continuous-control run reaches at --at; print eigenvalues with frequency (Hz) and damping ratio.");
  add_scenario_options(cmd, o);
  cmd->add_option("--controller", o.controller, "Controller: pid or dobapc (default: the scenario's)");
  cmd->add_option("--at", o.at_s, "Time of the operating point, s (default 5)");
  cmd->callback([] { guarded([] { cmd_linearize(o); }); });
}

}  // namespace cats::cli
