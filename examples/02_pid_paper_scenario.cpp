// 02: the paper's test (section 4) under the PID of eq. (29), read from a scenario file.
//
//   02_pid_paper_scenario [scenario.toml]     default: scenarios/paper.toml of the source tree
#include <cstdio>
#include <exception>
#include <filesystem>

#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"

int main(int argc, char** argv) {
  const std::filesystem::path file =
      argc > 1 ? std::filesystem::path(argv[1]) : std::filesystem::path(CATS_SOURCE_DIR) / "scenarios" / "paper.toml";
  try {
    const cats::Scenario scenario = cats::load_scenario(file);  // throws cats::ScenarioError
    const cats::RunOutput run = cats::run_scenario(scenario, "pid");
    if (!run.result.complete) {
      std::fprintf(stderr, "run stopped: %s\n", run.result.error.c_str());
      return 1;
    }
    std::printf("%s, controller %s: %zu steps, %.3f s wall time\n", scenario.name.c_str(), run.controller.c_str(),
                run.result.steps, run.result.wall_time_s);
    for (const auto& [name, value] : run.metrics) std::printf("  %-28s %.6g\n", name.c_str(), value);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
