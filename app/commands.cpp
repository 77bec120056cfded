#include "commands.hpp"

#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "cats/io/results.hpp"
#include "cats/run.hpp"
#include "progress.hpp"

namespace cats::cli {
namespace {

int g_exit = 0;

struct RunOptions {
  std::string scenario;
  std::string controller;
  std::string out;
  std::vector<std::string> overrides;
};

std::filesystem::path default_out(const Scenario& sc, const std::string& leaf) {
  return std::filesystem::path("results") / sc.name / leaf;
}

void add_common(CLI::App* cmd, RunOptions& o) {
  cmd->add_option("scenario", o.scenario, "Scenario file (TOML)")->required();
  cmd->add_option("--set", o.overrides,
                  "Override a scenario key, e.g. --set plant.bulk_modulus_pa=8e8 (repeatable)");
}

// Runs one controller, writes its files, reports. Returns false if the run diverged.
bool run_and_write(const Scenario& sc, const std::string& controller, const std::filesystem::path& dir,
                   RunOutput& out) {
  {
    Progress bar(fmt::format("{} {}", sc.name, controller));
    out = run_scenario(sc, controller, [&bar](double f) { bar(f); });
  }
  write_run(dir, sc, out);
  if (!out.result.complete) {
    std::cerr << fmt::format("cats: {} on {}: {}\n", controller, sc.file.string(), out.result.error);
    std::cerr << fmt::format("cats: partial results (to t = {:.6g} s) in {}, marked incomplete\n",
                             out.result.end_time_s, dir.string());
  }
  return out.result.complete;
}

void cmd_run(const RunOptions& o) {
  const Scenario sc = load_scenario(o.scenario, o.overrides);
  const std::string controller = o.controller.empty() ? sc.controller : o.controller;
  (void)make_controller(sc, controller);  // reject an unknown name before anything is written
  const std::filesystem::path dir = o.out.empty() ? default_out(sc, controller) : std::filesystem::path(o.out);
  RunOutput out;
  const bool ok = run_and_write(sc, controller, dir, out);
  std::cout << fmt::format("{} / {}: {} in {:.3f} s wall, {} steps\n", sc.name, controller,
                           ok ? "complete" : "INCOMPLETE", out.result.wall_time_s, out.result.steps);
  for (const auto& [name, value] : out.metrics) std::cout << fmt::format("  {:<36} {:.6g}\n", name, value);
  std::cout << fmt::format("results in {}\n", dir.string());
  if (!ok) g_exit = kExitDiverged;
}

template <class F>
void guarded(F&& f) {
  try {
    f();
  } catch (const ScenarioError& e) {
    std::cerr << "cats: error: " << e.what() << '\n';
    g_exit = kExitInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "cats: failure: " << e.what() << '\n';
    g_exit = kExitFailure;
  }
}

}  // namespace

int exit_code() { return g_exit; }

void register_commands(CLI::App& app) {
  static RunOptions run_opts;
  CLI::App* run = app.add_subcommand("run", "Simulate one scenario with one controller; write DIR/trajectory.csv "
                                            "and DIR/metrics.json and print the metrics.");
  add_common(run, run_opts);
  run->add_option("--controller", run_opts.controller,
                  "Controller to run (pid, dobapc); default: the scenario's [control] controller");
  run->add_option("--out", run_opts.out, "Output folder; default results/<scenario name>/<controller>");
  run->callback([] { guarded([] { cmd_run(run_opts); }); });
}

}  // namespace cats::cli
