#pragma once
// `cats serve`: a local HTTP server with one page (web/, embedded at build time) and a small JSON
// API over the library: the registry's keys as a form schema, the shipped scenarios, validation
// with the loader's messages, runs and sweeps in a bounded worker pool (docs/serve.md).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace cats::serve {

struct ServeConfig {
  std::string host = "127.0.0.1";
  int port = 8080;            // 0: any free port (the one bound is printed)
  bool allow_remote = false;  // --allow-remote: needed to bind anything but loopback
  std::filesystem::path scenarios_dir = "scenarios";
  unsigned workers = 2;                               // runs at once
  unsigned queue_limit = 4;                           // runs waiting; one more is refused with 503
  double run_timeout_s = 60.0;                        // wall-clock budget of one run or one sweep
  std::size_t max_body_bytes = std::size_t{2} << 20;  // larger request bodies: 413
  double max_output_rows = 1e6;                       // a run asking for more output rows is refused (400)
  std::size_t max_plot_rows = 20000;                  // rows sent to the page (every k-th row above it)
  std::uint64_t max_sweep_runs = 500;
};

// Binds, prints "cats serve: listening on http://HOST:PORT/" on stdout, and serves until SIGINT or
// SIGTERM. Returns the process exit status (2 for a configuration it refuses, 4 if it cannot bind).
int run_server(const ServeConfig& config);

// Whether host names the loopback interface ("127.0.0.1", "::1", "localhost").
[[nodiscard]] bool is_loopback(const std::string& host);

// Why `name` cannot be a scenario served from the scenarios folder, or "" if it can: 1 to 100
// characters of letters, digits, '.', '_' and '-', not starting with '.', ending in ".toml".
[[nodiscard]] std::string scenario_file_name_problem(const std::string& name);

}  // namespace cats::serve
