// cats run SCENARIO [--controller NAME] [--set KEY=V …] [--perturb KEY=V …] [--out DIR] [--format csv|mat|h5]
#include <iostream>

#include <fmt/format.h>

#include "cats/io/results.hpp"
#include "cats/names.hpp"
#include "cats/montecarlo.hpp"
#include "cats/run.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace cats::cli {
namespace {

struct Options : ScenarioOptions {
  std::string controller;
  std::vector<std::string> perturbations;  // --perturb
  OutputFormat format = OutputFormat::csv;
};

void cmd_run(const Options& o) {
  install_stop_handlers();
  const Scenario sc = load_perturbed_scenario(o.scenario, o.overrides, o.perturbations, o.overlay_paths());
  print_warnings(sc);
  const std::string controller = o.controller.empty() ? sc.controller : o.controller;
  (void)make_controller(sc, controller);  // reject an unknown name before anything is written
  const std::filesystem::path dir = o.out.empty() ? default_out(sc, controller) : std::filesystem::path(o.out);
  OutputTransaction tx = prepare_out_dir(dir, "run");
  RunOutput out;
  tx.write([&] { out = run_and_write(sc, controller, tx.dir(), false, o.format); });
  tx.commit();
  say_if_partial(out, dir);
  const bool ok = out.result.complete;
  std::cout << fmt::format("{} / {}: {} in {:.3f} s wall, {}, {} steps, {} rhs calls\n", sc.name, controller,
                           ok ? "complete" : out.result.interrupted ? "INTERRUPTED" : "INCOMPLETE",
                           out.result.wall_time_s, enum_name(integrator_names(), out.result.integrator),
                           out.result.steps, out.result.rhs_calls);
  for (const auto& [name, value] : out.metrics) std::cout << fmt::format("  {:<36} {:.6g}\n", name, value);
  std::cout << fmt::format("results in {}\n", dir.string());
  if (!ok && !out.result.interrupted) exit_status() = kExitDiverged;
}

}  // namespace

void register_run(CLI::App& app) {
  static Options o;
  CLI::App* cmd = app.add_subcommand(
      "run", "Simulate one scenario with one controller; write DIR/trajectory.csv (.mat, .h5 with --format) and "
      "DIR/metrics.json.");
  add_scenario_options(cmd, o);
  cmd->add_option("--controller", o.controller,
                  fmt::format("Controller to run, one of {} (default: [control] controller of the scenario)",
                              fmt::join(controller_names(), ", ")));
  cmd->add_option("--perturb", o.perturbations,
                  "Like --set, but the controllers' parameters are read without it: a plant key changes the plant "
                  "and not the controller's nominal model (dobapc's [dobapc.model]); what cats sweep --sample does")
      ->allow_extra_args(false);
  cmd->add_option("--out", o.out,
                  "Output folder (default: results/<scenario name>/<controller>); replaced as a whole, and only "
                  "if it is empty or a cats result");
  add_format_option(cmd, o.format);
  add_progress_options(cmd);
  cmd->callback([] { guarded([] { cmd_run(o); }); });
}

}  // namespace cats::cli
