#include "cats/run.hpp"

#include <limits>

namespace cats {

RunOutput run_scenario(const Scenario& scenario, const std::string& controller, const RunOptions& options) {
  const auto ctrl = make_controller(scenario, controller);
  RunOutput out = run_scenario(scenario, *ctrl, options);
  out.controller = controller;
  return out;
}

RunOutput run_scenario(const Scenario& scenario, const Controller& ctrl, const RunOptions& options) {
  const auto plant = make_plant(scenario);
  SpecContext context{scenario.reduced.tank_pressure_pa, scenario.reduced.supply_pressure_pa, true, 0.0,
                      scenario.sim.duration_s};
  MetricsAccumulator metrics(scenario.sim);
  SpecAccumulator spec(scenario.spec, context);
  TrajectoryRecorder recorder;
  FanOut rows({&metrics, &spec});
  if (options.keep_trajectory) rows.add(recorder);
  if (options.sink != nullptr) rows.add(*options.sink);
  FaultMetricsAccumulator fault_metrics(scenario.sim.faults, scenario.spec.max_abs_error_after_settle_m.value_or(
                                                                 std::numeric_limits<double>::quiet_NaN()));
  if (!scenario.sim.faults.empty()) rows.add(fault_metrics);
  RunOutput out;
  out.controller = std::string(ctrl.name());
  out.result = simulate(*plant, ctrl, scenario.reference_m, scenario.sim, rows, options.progress);
  if (options.keep_trajectory) out.result.trajectory = std::move(recorder.trajectory());
  out.metrics = metrics.metrics();
  for (auto& m : fault_metrics.metrics()) out.metrics.push_back(std::move(m));
  if (scenario.sim.safety.enabled) {  // docs/safety.md: when the net tripped (null: never) and which check
    out.metrics.emplace_back("safety_trip_s", out.result.safety_trip_s);
    out.metrics.emplace_back("safety_trip_code", static_cast<double>(out.result.safety_trip_code));
  }
  context.complete = out.result.complete;
  context.end_time_s = out.result.end_time_s;
  out.spec = evaluate_spec(spec, out.metrics, scenario.sim, scenario.spec, context);
  return out;
}

RunOutput run_scenario(const Scenario& scenario, const std::string& controller, const ProgressFn& progress) {
  return run_scenario(scenario, controller, RunOptions{true, nullptr, progress});
}

std::vector<RunOutput> compare_controllers(const Scenario& scenario, const std::vector<std::string>& controllers,
                                           const ProgressFn& progress) {
  for (const std::string& c : controllers) (void)controller_entry_for(c);
  std::vector<RunOutput> runs;
  for (const std::string& c : controllers) runs.push_back(run_scenario(scenario, c, progress));
  return runs;
}

}  // namespace cats
