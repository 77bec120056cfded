// cats-serve: the server behind `cats serve` (which runs this program beside it), kept out of the
// cats command so that every other command starts without loading cpp-httplib and OpenSSL.
#include <CLI/CLI.hpp>

#include "serve/server.hpp"

int main(int argc, char** argv) {
  cats::serve::ServeConfig c;
  CLI::App app{
      "cats serve: the page and JSON API of cats on a local HTTP server (docs/serve.md). Binds 127.0.0.1 "
      "unless --allow-remote; stops on SIGINT or SIGTERM."};
  app.name("cats serve");
  std::string scenarios = c.scenarios_dir.string();
  app.add_option("--host", c.host, "Address to bind (default 127.0.0.1; anything but loopback needs --allow-remote)");
  app.add_option("--port", c.port, "TCP port (default 8080; 0: any free port, printed)")->check(CLI::Range(0, 65535));
  app.add_flag("--allow-remote", c.allow_remote,
               "Allow --host to be a non-loopback address (prints a warning: there is no authentication)");
  app.add_option("--scenarios", scenarios,
                 "Folder of the scenarios the page offers, the only files it reads (default scenarios)");
  app.add_option("--workers", c.workers, "Runs at once (default 2)")->check(CLI::Range(1, 64));
  app.add_option("--queue", c.queue_limit, "Runs waiting for a worker; one more is answered 503 (default 4)")
      ->check(CLI::Range(0, 1024));
  app.add_option("--run-timeout-s", c.run_timeout_s, "Wall-clock budget of one run or sweep (default 60)")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-body-bytes", c.max_body_bytes, "Largest request body; larger: 413 (default 2 MiB)")
      ->check(CLI::Range(std::size_t{1024}, std::size_t{64} << 20));
  app.add_option("--max-output-rows", c.max_output_rows, "Most output rows one run may ask for (default 1e6)")
      ->check(CLI::Range(1.0, 1e8));
  app.add_option("--max-plot-rows", c.max_plot_rows, "Most rows of a run sent to the page (default 20000)")
      ->check(CLI::Range(std::size_t{2}, std::size_t{1000000}));
  app.add_option("--max-sweep-runs", c.max_sweep_runs, "Most runs of one sweep (default 500)")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{100000}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  c.scenarios_dir = scenarios;
  return cats::serve::run_server(c);
}
