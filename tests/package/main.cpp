// Uses the installed library through its public headers only: scenario loading (toml++ inside),
// a short closed-loop run, and the metrics JSON (fmt and nlohmann inside).
//   consumer <scenario.toml>
#include <cstdio>
#include <exception>

#include "cats/io/results.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer <scenario.toml>\n");
    return 2;
  }
  try {
    const cats::Scenario scenario = cats::load_scenario(argv[1], {"scenario.duration_s=0.5"});
    const cats::RunOutput run = cats::run_scenario(scenario, "dobapc");
    std::printf("%s\n", cats::metrics_json(scenario, run).c_str());
    return run.result.complete ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
