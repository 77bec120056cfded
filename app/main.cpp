// cats: the command-line tool.
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"cats: simulate and control the cutterhead anti-torque system of a slurry-shield TBM\n"
               "(Zhang et al., PLOS ONE 17(5), 2022). Scenario files are TOML; see docs/scenario.md."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "cats 0.1.0");
  cats::cli::register_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return cats::cli::exit_code();
}
