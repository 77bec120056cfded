#pragma once
// Parameter sweeps: one scenario over the grid of every swept key's values × seeds × controllers,
// run in parallel. Rows come out in grid order whatever the number of threads, and every column
// except wall_time_s is a function of (scenario, grid point, seed, controller) only.
//
// A key of a controller's own section (pid.*, dobapc.*: the section named after the controller)
// is crossed with that controller's runs only; every other key is crossed with every controller.
// So the number of runs is seeds × Σ over controllers of the product of the value counts of the
// keys that apply to it, and it may not exceed SweepSpec::max_runs.
//
// Monte Carlo (SweepSpec::monte_carlo, docs/montecarlo.md): every grid point runs the same N draws
// of the sampled keys (common random numbers: grid points and controllers are compared on the same
// machines), so the runs are multiplied by N. A drawn key that is not a controller's changes the
// plant only: the controllers' parameters are read without it (load_perturbed_scenario).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cats/io/table_file.hpp"
#include "cats/montecarlo.hpp"
#include "cats/run.hpp"

namespace cats {

// One swept key: "section.key" and its values, each in the --set value syntax (TOML or a bare word).
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
};

// The default limit on the number of runs of one sweep (cats sweep --max-runs raises it).
inline constexpr std::uint64_t kDefaultMaxRuns = 10000;

struct SweepSpec {
  std::filesystem::path scenario;
  std::vector<SweepAxis> axes;          // the first varies slowest
  std::vector<std::string> controllers;  // run in this order at each grid point
  std::size_t seeds = 1;                 // seed = scenario.seed + i, i = 0 … seeds − 1
  std::uint64_t max_runs = kDefaultMaxRuns;
  MonteCarloSpec monte_carlo;  // sampled keys, draws per grid point, their seed, LHS
  // --overlay files (e.g. cats tune's tuned.toml), merged into every run's scenario in order,
  // before the swept and sampled values (as load_scenario's overlays).
  std::vector<std::filesystem::path> overlays;
};

// Whether swept key "section.key" is crossed with the runs of `controller`: false exactly when
// the section is another registered controller's.
[[nodiscard]] bool key_applies(std::string_view key, std::string_view controller);

// The number of runs of the sweep. Throws ScenarioError (naming the factors) when it is above
// spec.max_runs or does not fit in 64 bits, or when an axis has no value.
[[nodiscard]] std::uint64_t sweep_runs(const SweepSpec& spec);

struct SweepRow {
  std::vector<std::string> values;  // one per axis; empty where the key does not apply to the controller
  std::uint64_t draw = 0;     // the Monte Carlo draw's index (0 without sampled keys)
  std::vector<double> drawn;  // one per sampled key; NaN where the key does not apply to the controller
  std::uint64_t seed = 0;
  std::string controller;
  bool complete = false;
  std::string error;   // why the run failed: the loader's message or the simulator's
  bool ran = false;    // false when the grid point's scenario was rejected (metrics empty)
  double end_time_s = 0.0;
  std::size_t steps = 0;
  Metrics metrics;
  SpecResult spec;  // meaningful when ran
  double wall_time_s = 0.0;  // the only column that depends on the machine and on --jobs
};

// "KEY=V1,V2,…" → axis. Throws ScenarioError for a missing '=', an empty key or an empty value.
[[nodiscard]] SweepAxis parse_sweep_axis(const std::string& text);

// Checks what makes the whole sweep meaningless, before anything runs: the scenario file itself,
// the controller names, seeds ≥ 1, no key swept or sampled twice, every draw within its key's
// range (check_draws), the number of runs (sweep_runs, checked
// before any value is loaded), and every key (an unknown key is an UnknownKeyError). A known key
// with a bad value is not an error here: it becomes a failed row.
void validate_sweep(const SweepSpec& spec);

// Sharding (cats sweep --shard K/N, cats merge; docs/slurm.md). Row i of the grid order (0-based,
// the order of sweep.csv) belongs to shard K of N (1 ≤ K ≤ N) exactly when i mod N = K − 1: round
// robin rather than contiguous blocks, so that the rows of one region of the grid (one grid point's
// draws, one value of the slowest axis), which may all run long, are spread over every shard.
// Every column but wall_time_s of a row is the same whichever shard runs it.
inline constexpr std::uint64_t kMaxShards = 1000000;
struct SweepShard {
  std::uint64_t index = 1;  // K, 1 … count
  std::uint64_t count = 1;  // N
};
// "K/N" → shard. Throws ScenarioError unless K and N are integers with 1 ≤ K ≤ N ≤ kMaxShards.
[[nodiscard]] SweepShard parse_shard(std::string_view text);
// The rows of shard K of N among `total`, increasing: K − 1, K − 1 + N, … (empty when K > total).
[[nodiscard]] std::vector<std::size_t> shard_rows(std::size_t total, SweepShard shard);

// Called from the worker threads (serialised by the sweep) after each run.
using SweepProgressFn = std::function<void(std::size_t done, std::size_t total)>;

// Runs the sweep on `jobs` threads (0: one per hardware thread). Never throws for a failing run;
// throws ScenarioError if the base scenario itself does not load or the sweep is too large
// (validate_sweep first).
[[nodiscard]] std::vector<SweepRow> run_sweep(const SweepSpec& spec, unsigned jobs,
                                              const SweepProgressFn& progress = {});

// Runs only the rows `which` of the grid order (increasing indices below sweep_runs(spec), e.g.
// shard_rows), on `jobs` threads, and returns them in that order; each is the row run_sweep gives
// at its index. Throws ScenarioError as run_sweep does, and for an index out of range.
[[nodiscard]] std::vector<SweepRow> run_sweep_rows(const SweepSpec& spec, const std::vector<std::size_t>& which,
                                                   unsigned jobs, const SweepProgressFn& progress = {});

// Every row of the sweep with only what its definition fixes (values, draw, drawn, controller):
// nothing is run. cats merge fills in the rest from the shards' sweep.csv (SweepCsv::parse_row).
[[nodiscard]] std::vector<SweepRow> plan_sweep(const SweepSpec& spec);

// The metric names a controller's runs produce, in metrics.json order.
[[nodiscard]] std::vector<std::string> metric_names(const Scenario& scenario, const std::string& controller);

// sweep.csv: axis keys, (with sampled keys: draw, then each sampled key's drawn value, round-trip
// exact), seed, controller, complete, error, end_time_s, integrator_steps, every
// metric (the union over the sweep's controllers; empty where a run has none), spec_pass,
// spec_violation, spec_violations (the violated keys, ';'-separated; docs/spec.md), wall_time_s last.
[[nodiscard]] std::string sweep_csv(const SweepSpec& spec, const std::vector<SweepRow>& rows);
// The same table as columns, for sweep.mat and sweep.h5 (write_table, docs/formats.md): complete
// and spec_pass as 1 or 0, NaN for an empty cell (a run that did not run, a metric it has not);
// the swept values, controller, error and spec_violations as text.
[[nodiscard]] std::vector<TableColumn> sweep_table(const SweepSpec& spec, const std::vector<SweepRow>& rows);

// sweep.csv a line at a time: sweep_csv(spec, rows) is header() and then row(r) of every row.
class SweepCsv {
 public:
  // Loads the base scenario for the metric columns (ScenarioError as load_scenario).
  explicit SweepCsv(const SweepSpec& spec);
  [[nodiscard]] std::string header() const;    // with its '\n'
  [[nodiscard]] std::string row(const SweepRow& row) const;  // with its '\n'
  // Reads one line (without its '\n') that row() wrote for a row planned as `row` is (values,
  // draw, drawn and controller as plan_sweep gives them) into row's other fields: seed, complete,
  // error, ran, end_time_s, steps, metrics (in metrics.json order), spec (pass, violation, the
  // violated keys) and wall_time_s. Returns "" when row() of the result gives the line back byte for
  // byte, else what differs (the line is then of another sweep, or damaged). An error's line breaks,
  // which sweep.csv turns into spaces, stay spaces.
  [[nodiscard]] std::string parse_row(std::string_view line, SweepRow& row) const;
  // The metric columns: the union of the controllers' metrics, in first-seen order.
  [[nodiscard]] const std::vector<std::string>& metrics() const noexcept { return metrics_; }

 private:
  const SweepSpec* spec_;
  std::vector<std::string> metrics_;                       // the columns: the union, first-seen order
  std::vector<std::vector<std::size_t>> own_;              // per controller: its metrics' columns, in its order
};

// A CSV field: text in double quotes, a quote doubled, a line break turned into a space.
[[nodiscard]] std::string csv_quote(const std::string& text);
// The finite number the whole of text is, or nothing.
[[nodiscard]] std::optional<double> finite_number(const std::string& text);

}  // namespace cats
