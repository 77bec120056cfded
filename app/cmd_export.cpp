// cats export: the controller (and the plant) taken out of cats, one sub-subcommand each in its
// own file (fmu: cmd_export_fmu.cpp).
#include "commands.hpp"

namespace cats::cli {

void register_export(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("export", "Export a scenario's controller or plant for use outside cats");
  cmd->require_subcommand(1);
  register_export_fmu(*cmd);
}

}  // namespace cats::cli
