// cats serve [--host 127.0.0.1] [--port 8080] [--scenarios DIR] …: runs cats-serve, the server
// program installed beside cats (app/serve/), with the same arguments (docs/serve.md).
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>

#include "commands.hpp"

namespace cats::cli {

void register_serve(CLI::App& app) {
  static std::vector<std::string> args;
  CLI::App* cmd = app.add_subcommand(
      "serve",
      "A local web page to edit, run, compare and sweep scenarios (cats-serve; cats serve --help for its options)");
  cmd->prefix_command();
  cmd->set_help_flag();  // --help goes to cats-serve, which knows the options
  cmd->callback([cmd] {
    std::error_code ec;
    const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
    const std::filesystem::path server = (ec ? std::filesystem::path("cats") : self).parent_path() / "cats-serve";
    args = cmd->remaining();
    std::vector<char*> argv;
    std::string name = "cats-serve";
    argv.push_back(name.data());
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(server.c_str(), argv.data());  // an argument vector, never a shell
    std::cerr << fmt::format("cats: failure: cannot run {}: {} (it is built beside cats)\n", server.string(),
                             std::strerror(errno));
    exit_status() = kExitFailure;
  });
}

}  // namespace cats::cli
