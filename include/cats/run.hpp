#pragma once
// One scenario, one controller: build the plant and controller it names and simulate.
#include <string>
#include <vector>

#include "cats/scenario/scenario.hpp"
#include "cats/sim/columns.hpp"
#include "cats/sim/metrics.hpp"
#include "cats/sim/spec.hpp"

namespace cats {

struct RunOutput {
  std::string controller;
  SimulationResult result;
  Metrics metrics;
  SpecResult spec;  // the run judged by the scenario's [spec] (docs/spec.md)
};

struct RunOptions {
  // Keep every row in RunOutput::result.trajectory (memory grows with the duration); without it
  // the metrics and the spec are computed online, in constant memory.
  bool keep_trajectory = true;
  RowSink* sink = nullptr;  // also gets every row, e.g. a CsvTrajectoryWriter; its end() may throw
  ProgressFn progress;
};

// controller: any registered name (registry.hpp), a library user's included.
[[nodiscard]] RunOutput run_scenario(const Scenario& scenario, const std::string& controller,
                                     const RunOptions& options);
[[nodiscard]] RunOutput run_scenario(const Scenario& scenario, const std::string& controller,
                                     const ProgressFn& progress = {});
// The same with a controller built elsewhere (not from the registry: e.g. the Python module's
// controller written in Python); RunOutput::controller is its name().
[[nodiscard]] RunOutput run_scenario(const Scenario& scenario, const Controller& controller,
                                     const RunOptions& options);

// `cats compare` without its files: the scenario under each controller, in order. Every name is
// checked (ScenarioError for an unknown one) before anything runs.
[[nodiscard]] std::vector<RunOutput> compare_controllers(const Scenario& scenario,
                                                         const std::vector<std::string>& controllers,
                                                         const ProgressFn& progress = {});

}  // namespace cats
