#include "commands.hpp"
namespace cats::cli {
void register_compare(CLI::App&) {}
}  // namespace cats::cli
