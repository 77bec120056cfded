// cats export c|fmu SCENARIO …: the controller (and the plant) taken out of cats. Each target is a
// sub-subcommand registered by its own register_export_*() (c: cmd_export_c.cpp, fmu:
// cmd_export_fmu.cpp).
#include "commands.hpp"

namespace cats::cli {

void register_export(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "export", "Take a scenario's controller or plant out of cats: c writes a compile-ready C folder "
                "(docs/embedded.md), fmu an FMI 2.0 co-simulation unit (docs/fmu.md)");
  cmd->require_subcommand(1);
  register_export_c(*cmd);
  register_export_fmu(*cmd);
}

}  // namespace cats::cli
