#pragma once
// One scenario, one controller: build the plant and controller it names and simulate.
#include <string>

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

[[nodiscard]] RunOutput run_scenario(const Scenario& scenario, const std::string& controller,
                                     const ProgressFn& progress = {});

}  // namespace cats
