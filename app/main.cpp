// cats: the command-line tool.
#include <CLI/CLI.hpp>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"cats: simulate and control the cutterhead anti-torque system of a slurry-shield TBM\n"
               "(Zhang et al., PLOS ONE 17(5), 2022). Scenario files are TOML; see docs/scenario.md.\n"
               "Exit status: 0 ok, 2 invalid input (nothing written), 3 a run diverged (partial\n"
               "results written, marked incomplete), 4 other failure (e.g. a write failed; the previous\n"
               "result is left as it was), 130 / 143 stopped by SIGINT / SIGTERM (partial results written,\n"
               "marked incomplete). A result folder is replaced as a whole, and only if it is empty or\n"
               "a cats result (docs/scenario.md, \"Result folders\")."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "cats 0.1.0");
  cats::cli::register_run(app);
  cats::cli::register_compare(app);
  cats::cli::register_linearize(app);
  cats::cli::register_sweep(app);
  cats::cli::register_merge(app);
  cats::cli::register_tune(app);
  cats::cli::register_fit(app);
  cats::cli::register_observe(app);
  cats::cli::register_shadow(app);
  cats::cli::register_plc_sim(app);
  cats::cli::register_export(app);
  cats::cli::register_list(app);
  cats::cli::register_serve(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : cats::cli::kExitInvalidInput;
  }
  return cats::cli::final_exit_status();
}
