// cats export c|… SCENARIO …: the scenario's controller taken out of cats. Each target is a
// sub-subcommand registered by its own register_export_*() (c: cmd_export_c.cpp).
#include "commands.hpp"

namespace cats::cli {

void register_export(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "export", "Take a scenario's controller out of cats: c writes a compile-ready C folder (docs/embedded.md)");
  cmd->require_subcommand(1);
  register_export_c(*cmd);
}

}  // namespace cats::cli
