#pragma once
// What `cats sweep` and `cats merge` share (cmd_sweep.cpp, cmd_merge.cpp;
// docs/slurm.md): the options that define a sweep, the checks that turn them
// into a SweepSpec, the writing of a result folder from the rows, and a shard's
// record, shard.json.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cats/io/output.hpp"
#include "cats/io/trajectory_file.hpp"
#include "cats/sweep.hpp"

namespace cats::cli {

struct SweepOptions {
  std::string scenario;
  std::vector<std::string> sets;
  std::string controllers;  // set to the registry's
                            // default_compare_controllers() in register_sweep
  std::size_t seeds = 1;
  unsigned jobs = 0;
  std::string metric = "max_abs_error_after_0p3s_m";
  std::optional<double> threshold;
  std::string out;
  std::uint64_t max_runs = kDefaultMaxRuns;
  bool allow_failures = false;
  bool require_pass = false;
  bool no_figures = false;
  std::vector<std::string> overlays;  // --overlay FILE
  std::vector<std::string> samples;   // --sample KEY=DIST
  std::uint64_t runs = 0;
  std::uint64_t sample_seed = 1;
  bool lhs = false;
  std::string shard;  // --shard K/N, empty: every row
  OutputFormat format = OutputFormat::csv;  // --format: sweep.csv, sweep.mat or sweep.h5
};

// The sweep the options define, checked whole before anything runs
// (validate_sweep, and --metric among the controllers' metrics). Throws
// ScenarioError.
[[nodiscard]] SweepSpec make_sweep_spec(const SweepOptions& o);

// Writes sweep.csv (the text csv; sweep.mat or sweep.h5 of the same rows for o.format), summary.md and the plot into tx (not when
// stop, the signal that interrupted the runs, is not 0), commits tx, prints the
// closing line and sets the exit status for failed runs (3) or runs failing the
// spec (5, --require-pass). What cats sweep writes, and cats merge.
void write_sweep_result(OutputTransaction& tx, const std::filesystem::path& dir, const SweepSpec& spec,
                        const std::vector<SweepRow>& rows, const SweepOptions& o, const std::string& csv, int stop);

// "fnv1a64:<16 hex digits>" of the scenario as every row reads it before its
// swept and sampled values: the file with its overlays merged
// (merged_scenario_toml), or, for a scenario that merged_scenario_toml cannot
// write (a csv signal), the bytes of the file and of each overlay.
[[nodiscard]] std::string scenario_hash(const SweepSpec& spec);

// shard.json's "sweep": every option that changes the rows, the summary or the
// plot (not --jobs,
// --out or --shard), and the scenario's hash. Two shards belong to the same
// sweep exactly when these are equal. sweep_options_from_json reads it back
// (ScenarioError naming the key when malformed).
[[nodiscard]] nlohmann::json sweep_identity(const SweepOptions& o, const SweepSpec& spec);
[[nodiscard]] SweepOptions sweep_options_from_json(const nlohmann::json& sweep, const std::string& where);

// The name of a shard's record in its folder.
inline constexpr const char* kShardRecord = "shard.json";

}  // namespace cats::cli
