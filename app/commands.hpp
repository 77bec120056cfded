#pragma once
#include <CLI/CLI.hpp>

namespace cats::cli {

// Exit codes: 0 success, 2 invalid input (nothing written), 3 the simulation diverged (partial
// results written and marked incomplete), 4 other failure.
inline constexpr int kExitInvalidInput = 2;
inline constexpr int kExitDiverged = 3;
inline constexpr int kExitFailure = 4;

void register_commands(CLI::App& app);
int exit_code();

}  // namespace cats::cli
