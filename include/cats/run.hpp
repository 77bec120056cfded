#pragma once
// One scenario, one controller: build the plant and controller it names and simulate.
#include <string>
#include <vector>

#include "cats/scenario/scenario.hpp"
#include "cats/sim/metrics.hpp"
#include "cats/sim/spec.hpp"

namespace cats {

struct RunOutput {
  std::string controller;
  SimulationResult result;
  Metrics metrics;
  SpecResult spec;  // the run judged by the scenario's [spec] (docs/spec.md)
};

// Number of trajectory columns before the controller's own signals.
inline constexpr std::size_t kBaseColumns = 9;

// controller: any registered name (registry.hpp), a library user's included.
[[nodiscard]] RunOutput run_scenario(const Scenario& scenario, const std::string& controller,
                                     const ProgressFn& progress = {});

// `cats compare` without its files: the scenario under each controller, in order. Every name is
// checked (ScenarioError for an unknown one) before anything runs.
[[nodiscard]] std::vector<RunOutput> compare_controllers(const Scenario& scenario,
                                                         const std::vector<std::string>& controllers,
                                                         const ProgressFn& progress = {});

}  // namespace cats
