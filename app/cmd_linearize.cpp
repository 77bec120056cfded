#include "commands.hpp"
namespace cats::cli {
void register_linearize(CLI::App&) {}
}  // namespace cats::cli
