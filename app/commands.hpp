#pragma once
// The subcommands of `cats`. Each lives in its own cmd_*.cpp and registers itself here.
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cats/io/output.hpp"
#include "cats/io/trajectory_file.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"

namespace cats::cli {

// Exit codes: 0 success, 2 invalid input (nothing written), 3 the simulation diverged (partial
// results written and marked incomplete), 4 other failure (e.g. a write failed: the previous
// result is left as it was), 5 every run completed but one fails its scenario's [spec] (`cats
// sweep --require-pass` only; all results written), 128 + the signal when stopped by SIGINT (130) or SIGTERM (143)
// (partial results written and marked incomplete).
inline constexpr int kExitInvalidInput = 2;
inline constexpr int kExitDiverged = 3;
inline constexpr int kExitFailure = 4;
inline constexpr int kExitSpecFailed = 5;
inline constexpr int kExitSignalBase = 128;

void register_run(CLI::App& app);
void register_compare(CLI::App& app);
void register_linearize(CLI::App& app);
void register_sweep(CLI::App& app);
void register_merge(CLI::App& app);  // cmd_merge.cpp: cats sweep --shard's shards into one result
void register_list(CLI::App& app);
void register_tune(CLI::App& app);
void register_fit(CLI::App& app);
void register_serve(CLI::App& app);  // cmd_serve.cpp: runs cats-serve (app/serve/)
void register_observe(CLI::App& app);  // cmd_observe.cpp
void register_shadow(CLI::App& app);   // cmd_shadow.cpp
void register_plc_sim(CLI::App& app);  // cmd_plc_sim.cpp
// `cats export` (cmd_export.cpp) and its targets, each registered under it.
void register_export(CLI::App& app);
void register_export_c(CLI::App& export_cmd);    // cmd_export_c.cpp
void register_export_fmu(CLI::App& export_cmd);  // cmd_export_fmu.cpp

// The exit status the process returns; a command sets it.
int& exit_status();

// Runs f, turning ScenarioError into exit 2 and other exceptions into exit 4, with a message.
void guarded(const std::function<void()>& f);

// The options every scenario command takes.
struct ScenarioOptions {
  std::string scenario;
  std::vector<std::string> overrides;
  std::vector<std::string> overlays;  // --overlay FILE: merged before the --set overrides
  std::string out;
  [[nodiscard]] std::vector<std::filesystem::path> overlay_paths() const { return {overlays.begin(), overlays.end()}; }
};
void add_scenario_options(CLI::App* cmd, ScenarioOptions& o);

// "pid,dobapc" -> {"pid", "dobapc"}; throws ScenarioError for an empty list, an empty name or a
// name given twice.
[[nodiscard]] std::vector<std::string> controller_list(const std::string& text);

// A CLI11 check: an integer >= 1.
[[nodiscard]] CLI::Validator positive_integer();

// The status main() returns: exit_status(), or 128 + the signal when a SIGINT or SIGTERM
// stopped the command (unless the input was invalid or a write failed).
[[nodiscard]] int final_exit_status();

// SIGINT and SIGTERM ask running simulations to stop (cats::request_stop) so that the command
// writes what it has, marked incomplete; a second signal of the same kind ends the process.
void install_stop_handlers();

// --progress and --progress-interval-s (progress.hpp).
void add_progress_options(CLI::App* cmd);

// Begins writing the result folder dir as a whole (cats/io/output.hpp): refuses, with
// ScenarioError (exit 2), a dir that is a file, a folder that is not a cats result, or one whose
// parent cannot be made. Call it before any work.
[[nodiscard]] OutputTransaction prepare_out_dir(const std::filesystem::path& dir, std::string_view kind);

// Runs one controller with progress on stderr, its rows streamed into dir/trajectory.<format>,
// then dir/metrics.json, and says on stderr when the run stopped early (its files are then marked
// incomplete). keep_trajectory: also keep the rows in memory (compare's figures).
[[nodiscard]] RunOutput run_and_write(const Scenario& sc, const std::string& controller,
                                      const std::filesystem::path& dir, bool keep_trajectory,
                                      OutputFormat format = OutputFormat::csv);

// --format csv|mat|h5 (docs/formats.md).
void add_format_option(CLI::App* cmd, OutputFormat& format);

// "cats: partial results (to t = … s) in DIR, marked incomplete" when out did not complete.
void say_if_partial(const RunOutput& out, const std::filesystem::path& dir);

// results/<scenario name>/<leaf>
[[nodiscard]] std::filesystem::path default_out(const Scenario& sc, const std::string& leaf);
// Prints the scenario's plausibility warnings to stderr, one "cats: warning: ..." line each.
void print_warnings(const Scenario& sc);

}  // namespace cats::cli
