#include "cats/io/results.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cats/names.hpp"

namespace cats {

void write_file_atomic(const std::filesystem::path& file, const std::string& text) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path tmp = fmt::format("{}.tmp-{}-{}", file.string(), ::getpid(), counter++);
  try {
    write_file(tmp, text);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  if (std::rename(tmp.c_str(), file.c_str()) != 0) {
    const int e = errno;
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw OutputError(file, "cannot rename into place", e);
  }
}

void write_trajectory_csv(const std::filesystem::path& file, const Trajectory& trajectory, std::string_view incomplete) {
  CsvTrajectoryWriter out(file);
  replay(trajectory, out, {incomplete.empty(), false, incomplete, 0.0});
}

std::string metrics_json(const Scenario& scenario, const RunOutput& run) {
  nlohmann::ordered_json j;
  j["scenario"] = scenario.name;
  j["scenario_file"] = scenario.file.string();
  j["controller"] = run.controller;
  j["plant"] = scenario.plant_model;
  j["mode"] = enum_name(control_mode_names(), scenario.sim.mode);
  j["integrator"] = enum_name(integrator_names(), run.result.integrator);  // "auto" resolved
  j["complete"] = run.result.complete;
  if (!run.result.complete) {
    j["interrupted"] = run.result.interrupted;  // stopped by SIGINT / SIGTERM, not diverged
    j["error"] = run.result.error;
  }
  j["warnings"] = scenario.warnings;  // plausibility warnings of the scenario (may be empty)
  j["end_time_s"] = run.result.end_time_s;
  j["duration_s"] = scenario.sim.duration_s;
  for (const auto& [name, value] : run.metrics) j[name] = value;
  nlohmann::ordered_json spec;  // docs/spec.md
  spec["pass"] = run.spec.pass;
  spec["violations"] = nlohmann::ordered_json::array();
  for (const SpecViolation& v : run.spec.violations) {
    spec["violations"].push_back({{"key", v.key}, {"limit", v.limit}, {"value", v.value}});
  }
  spec["violation"] = run.spec.violation;
  j["spec"] = spec;
  j["wall_time_s"] = run.result.wall_time_s;
  j["integrator_steps"] = run.result.steps;
  return j.dump(2) + "\n";
}

namespace {
void create_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw OutputError(dir, "cannot create the folder", ec.value());
}
}  // namespace

RunOutput run_into(const std::filesystem::path& dir, const Scenario& scenario, const std::string& controller,
                   RunOptions options, OutputFormat format) {
  create_folder(dir);
  const std::unique_ptr<TrajectoryFile> file = open_trajectory_file(format, dir / output_file_name("trajectory", format));
  options.sink = file.get();
  RunOutput out = run_scenario(scenario, controller, options);
  file->add_metrics(out.metrics);
  write_file(dir / "metrics.json", metrics_json(scenario, out));
  return out;
}

void write_run(const std::filesystem::path& dir, const Scenario& scenario, const RunOutput& run) {
  create_folder(dir);
  const std::string incomplete = run.result.complete ? std::string() : run.result.error.empty() ? "stopped early" : run.result.error;
  write_trajectory_csv(dir / "trajectory.csv", run.result.trajectory, incomplete);
  write_file(dir / "metrics.json", metrics_json(scenario, run));
}

}  // namespace cats
