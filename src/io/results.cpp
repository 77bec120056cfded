#include "cats/io/results.hpp"

#include <fstream>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

namespace cats {

void write_file_atomic(const std::filesystem::path& file, const std::string& text) {
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(fmt::format("{}: cannot write", tmp.string()));
    out << text;
    if (!out.flush()) throw std::runtime_error(fmt::format("{}: write failed", tmp.string()));
  }
  std::filesystem::rename(tmp, file);
}

void write_trajectory_csv(const std::filesystem::path& file, const Trajectory& trajectory) {
  std::string text = fmt::format("{}\n", fmt::join(trajectory.columns, ","));
  const std::size_t cols = trajectory.columns.size();
  text.reserve(trajectory.values.size() * 14);
  for (std::size_t r = 0; r < trajectory.rows(); ++r) {
    for (std::size_t c = 0; c < cols; ++c) {
      // Shortest representation that reads back to the same double: bit-identical reruns.
      fmt::format_to(std::back_inserter(text), "{}{}", c ? "," : "", trajectory.at(r, c));
    }
    text += '\n';
  }
  write_file_atomic(file, text);
}

std::string metrics_json(const Scenario& scenario, const RunOutput& run) {
  nlohmann::ordered_json j;
  j["scenario"] = scenario.name;
  j["scenario_file"] = scenario.file.string();
  j["controller"] = run.controller;
  j["plant"] = scenario.plant_model;
  j["mode"] = scenario.sim.mode == ControlMode::sampled ? "sampled" : "continuous";
  const IntegratorMethod method = scenario.sim.integrator.method;
  j["integrator"] = method == IntegratorMethod::rk4 ? "rk4" : method == IntegratorMethod::cvode ? "cvode" : "dopri5";
  j["complete"] = run.result.complete;
  if (!run.result.complete) j["error"] = run.result.error;
  j["warnings"] = scenario.warnings;  // plausibility warnings of the scenario (may be empty)
  j["end_time_s"] = run.result.end_time_s;
  j["duration_s"] = scenario.sim.duration_s;
  for (const auto& [name, value] : run.metrics) j[name] = value;
  j["wall_time_s"] = run.result.wall_time_s;
  j["integrator_steps"] = run.result.steps;
  return j.dump(2) + "\n";
}

void write_run(const std::filesystem::path& dir, const Scenario& scenario, const RunOutput& run) {
  std::filesystem::create_directories(dir);
  write_trajectory_csv(dir / "trajectory.csv", run.result.trajectory);
  write_file_atomic(dir / "metrics.json", metrics_json(scenario, run));
}

}  // namespace cats
