#include <iostream>

#include "commands.hpp"

namespace cats::cli {

int& exit_status() {
  static int status = 0;
  return status;
}

void guarded(const std::function<void()>& f) {
  try {
    f();
  } catch (const ScenarioError& e) {
    std::cerr << "cats: error: " << e.what() << '\n';
    exit_status() = kExitInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "cats: failure: " << e.what() << '\n';
    exit_status() = kExitFailure;
  }
}

void add_scenario_options(CLI::App* cmd, ScenarioOptions& o) {
  cmd->add_option("scenario", o.scenario, "Scenario file (TOML)")->required();
  cmd->add_option("--set", o.overrides,
                  "Override a scenario key before validation, e.g. --set plant.bulk_modulus_pa=8e8 "
                  "or --set control.mode=sampled (repeatable)")
      ->allow_extra_args(false);
}

std::filesystem::path default_out(const Scenario& sc, const std::string& leaf) {
  return std::filesystem::path("results") / sc.name / leaf;
}

}  // namespace cats::cli
