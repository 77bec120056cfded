#include "cats/run.hpp"

namespace cats {

RunOutput run_scenario(const Scenario& scenario, const std::string& controller, const ProgressFn& progress) {
  const auto plant = make_plant(scenario);
  const auto ctrl = make_controller(scenario, controller);
  RunOutput out;
  out.controller = controller;
  out.result = simulate(*plant, *ctrl, scenario.reference_m, scenario.sim, progress);
  out.metrics = compute_metrics(out.result.trajectory, kBaseColumns, scenario.sim);
  const SpecContext context{scenario.reduced.tank_pressure_pa, scenario.reduced.supply_pressure_pa, out.result.complete,
                            out.result.end_time_s, scenario.sim.duration_s};
  out.spec = evaluate_spec(out.result.trajectory, out.metrics, scenario.sim, scenario.spec, context);
  return out;
}

std::vector<RunOutput> compare_controllers(const Scenario& scenario, const std::vector<std::string>& controllers,
                                           const ProgressFn& progress) {
  for (const std::string& c : controllers) (void)controller_entry_for(c);
  std::vector<RunOutput> runs;
  for (const std::string& c : controllers) runs.push_back(run_scenario(scenario, c, progress));
  return runs;
}

}  // namespace cats
