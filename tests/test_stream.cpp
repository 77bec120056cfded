// Streamed results (issue 10 item 3) and columns defined once (issue 9 item 4): rows reach their
// sinks as they are computed; the online metrics and spec values equal the batch functions on
// the recorded trajectory bit for bit; the CSV text is fmt's "{}" and reads back exactly; memory
// does not grow with the duration; a write failure is reported at the end, never thrown mid-run.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cats/io/csv_writer.hpp"
#include "cats/io/results.hpp"
#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/sim/columns.hpp"
#include "cats/sim/metrics.hpp"
#include "cats/sim/spec.hpp"
#include "cats/sweep.hpp"
#include "counting_new.hpp"
#include "support.hpp"

namespace cats {
namespace {

using ::testing::HasSubstr;

const std::filesystem::path kScenarios = std::filesystem::path(CATS_SOURCE_DIR) / "scenarios";

// Equal as bit patterns (NaN equals NaN of the same payload; 0 and −0 differ).
bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

struct Case {
  const char* file;
  const char* controller;
};
class OnlineEqualsBatch : public ::testing::TestWithParam<Case> {};

// The metrics and spec computed from the rows as they came (run_scenario) against
// compute_metrics and evaluate_spec of the same run's recorded trajectory.
TEST_P(OnlineEqualsBatch, MetricsAndSpecBitForBit) {
  const Scenario sc = load_scenario(kScenarios / GetParam().file);
  const RunOutput run = run_scenario(sc, GetParam().controller);  // keeps the trajectory too
  ASSERT_TRUE(run.result.complete) << run.result.error;
  const Trajectory& tr = run.result.trajectory;
  ASSERT_GT(tr.rows(), 1000u);
  const Metrics batch = compute_metrics(tr, kBaseColumns, sc.sim);
  ASSERT_EQ(run.metrics.size(), batch.size());
  for (std::size_t i = 0; i < batch.size(); ++i) {
    EXPECT_EQ(run.metrics[i].first, batch[i].first);
    EXPECT_TRUE(same_bits(run.metrics[i].second, batch[i].second))
        << batch[i].first << ": online " << run.metrics[i].second << ", batch " << batch[i].second;
  }
  const SpecContext context{sc.reduced.tank_pressure_pa, sc.reduced.supply_pressure_pa, true, run.result.end_time_s,
                            sc.sim.duration_s};
  const auto online_values = spec_values(tr, run.metrics, sc.spec, context);
  SpecAccumulator acc(sc.spec, context);
  replay(tr, acc, {});
  const auto streamed = spec_values_of(acc.max_abs_error_after_settle_m(), acc.pressure_excursion_pa(), run.metrics);
  ASSERT_EQ(streamed.size(), online_values.size());
  for (std::size_t i = 0; i < streamed.size(); ++i) {
    EXPECT_TRUE(same_bits(streamed[i].second, online_values[i].second)) << streamed[i].first;
  }
  const SpecResult batch_spec = evaluate_spec(tr, batch, sc.sim, sc.spec, context);
  EXPECT_EQ(run.spec.pass, batch_spec.pass);
  EXPECT_TRUE(same_bits(run.spec.violation, batch_spec.violation));
  EXPECT_EQ(violated_keys(run.spec), violated_keys(batch_spec));
}

INSTANTIATE_TEST_SUITE_P(ShippedRuns, OnlineEqualsBatch,
                         ::testing::Values(Case{"paper.toml", "dobapc"}, Case{"paper.toml", "pid"},
                                           Case{"paper-plc.toml", "dobapc"}, Case{"paper-plc.toml", "adrc"},
                                           Case{"paper-rig.toml", "pid"}),
                         [](const ::testing::TestParamInfo<Case>& p) {
                           std::string name = std::string(p.param.file) + "_" + p.param.controller;
                           for (char& ch : name) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return name;
                         });

std::string shortest(double v) {
  char buf[kMaxShortestChars];
  return {buf, format_shortest(v, buf)};
}

// The CSV's number text is today's fmt::format("{}") byte for byte, and reads back to the same
// double (std::from_chars, round-to-nearest).
TEST(CsvNumbers, AreFmtsShortestTextAndReadBackExactly) {
  std::mt19937_64 rng(20261215);
  std::vector<double> values = {0.0,  -0.0, 1.0, -1.0, 0.1, 1e-5, 1e-4, 1e15, 1e16, 1e17, 123456789.0, 1e5,
                                5e-324, std::numeric_limits<double>::max(), std::numeric_limits<double>::min(),
                                -2.2250738585072014e-308, 2e6, 1.7e6, 0.30000000000000004,
                                // the switch to exponent notation (below 1e-4, from 1e16 on) and 3-digit exponents
                                9.9999999999999991e-5, 0.00012345, 1.2345e-5, 9999999999999998.0, 1.2345e16, 1e99, 1e100,
                                1.5e-100, 1e-99, 123.0, 12.5, 1234567890123456.0, 0.001, -0.0001234};
  for (int i = 0; i < 200000; ++i) values.push_back(std::bit_cast<double>(rng()));  // every exponent
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < 100000; ++i) values.push_back(unit(rng) * std::pow(10.0, static_cast<int>(rng() % 40) - 20));
  for (const double v : values) {
    const std::string text = shortest(v);
    ASSERT_EQ(text, fmt::format("{}", v));
    ASSERT_LE(text.size(), kMaxShortestChars);
    if (!std::isfinite(v)) continue;
    double back = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), back);
    ASSERT_EQ(ec, std::errc());
    ASSERT_EQ(end, text.data() + text.size());
    ASSERT_TRUE(same_bits(back, v)) << text;
  }
  EXPECT_EQ(shortest(std::numeric_limits<double>::quiet_NaN()), fmt::format("{}", std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(shortest(-std::numeric_limits<double>::quiet_NaN()), fmt::format("{}", -std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(shortest(std::numeric_limits<double>::infinity()), fmt::format("{}", std::numeric_limits<double>::infinity()));
  EXPECT_EQ(shortest(-std::numeric_limits<double>::infinity()), "-inf");
}

std::vector<std::vector<double>> parse_csv(const std::string& text, std::vector<std::string>& header) {
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  header.clear();
  for (std::size_t start = 0;;) {
    const auto comma = line.find(',', start);
    header.push_back(line.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    if (line.starts_with("#")) break;
    std::vector<double> row;
    const char* p = line.data();
    const char* end = line.data() + line.size();
    while (p < end) {
      double v = 0.0;
      const auto r = std::from_chars(p, end, v);
      EXPECT_EQ(r.ec, std::errc()) << line;
      row.push_back(v);
      p = r.ptr + 1;
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

// A streamed run's trajectory.csv is the recorded trajectory, exactly, and the same bytes as
// write_trajectory_csv of it.
TEST(StreamedCsv, IsTheRecordedTrajectoryExactly) {
  const test::TempDir dir;
  Scenario sc = load_scenario(kScenarios / "paper-plc.toml");
  sc.sim.duration_s = 2.0;
  const RunOutput run = run_into(dir.path() / "run", sc, "dobapc", RunOptions{true, nullptr, {}});
  ASSERT_TRUE(run.result.complete);
  const std::string streamed = test::read_text(dir.path() / "run" / "trajectory.csv");
  write_trajectory_csv(dir.path() / "batch.csv", run.result.trajectory);
  EXPECT_EQ(streamed, test::read_text(dir.path() / "batch.csv"));
  std::vector<std::string> header;
  const auto rows = parse_csv(streamed, header);
  const Trajectory& tr = run.result.trajectory;
  EXPECT_EQ(header, tr.columns);
  ASSERT_EQ(rows.size(), tr.rows());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    ASSERT_EQ(rows[r].size(), tr.columns.size());
    for (std::size_t c = 0; c < rows[r].size(); ++c) ASSERT_TRUE(same_bits(rows[r][c], tr.at(r, c))) << r << "," << c;
  }
  // metrics.json beside it, from the online metrics.
  EXPECT_THAT(test::read_text(dir.path() / "run" / "metrics.json"), HasSubstr("\"max_abs_s_mps\""));
}

// The columns: the base ones, every memory state under state_names(), then the derived signals;
// no signal repeats a state, and every name ends in a unit.
TEST(Columns, EveryControllerStateIsLoggedUnderItsNameAndSignalsAreDerivedOnly) {
  const Scenario sc = load_scenario(test::paper_scenario());
  for (const std::string& name : controller_names()) {
    const auto ctrl = make_controller(sc, name);
    const std::vector<std::string> cols = trajectory_columns(*ctrl);
    ASSERT_EQ(cols.size(), kBaseColumns + ctrl->state_size() + ctrl->signal_names().size()) << name;
    for (std::size_t i = 0; i < kBaseColumns; ++i) EXPECT_EQ(cols[i], kBaseColumnNames[i]);
    for (std::size_t i = 0; i < ctrl->state_size(); ++i) EXPECT_EQ(cols[kBaseColumns + i], ctrl->state_names()[i]);
    for (const auto s : ctrl->signal_names()) {
      for (const auto st : ctrl->state_names()) EXPECT_NE(s, st) << name << " re-publishes its state " << st;
    }
    for (const std::string& c : cols) {
      bool unit = false;
      for (const char* suffix : {"_s", "_m", "_mps", "_mps2", "_mps3", "_pa", "_v", "_nm", "_n_m_s", "_m_s"}) {
        unit = unit || c.ends_with(suffix);
      }
      EXPECT_TRUE(unit) << name << ": column " << c << " carries no unit";
    }
  }
  for (const ColumnRename& r : column_renames()) {
    const auto cols = trajectory_columns(*make_controller(sc, std::string(r.controller)));
    EXPECT_EQ(std::count(cols.begin(), cols.end(), r.now), 1) << r.now;
    EXPECT_EQ(std::count(cols.begin(), cols.end(), r.before), 0) << r.before;
  }
}

// The logged states are the states: at the end of a complete run the last row's state columns
// are the final controller state.
TEST(Columns, LastRowsStatesAreTheFinalState) {
  const Scenario sc = load_scenario(test::paper_scenario());
  for (const char* name : {"pid", "dobapc", "adrc"}) {
    const RunOutput run = run_scenario(sc, name);
    ASSERT_TRUE(run.result.complete);
    const Trajectory& tr = run.result.trajectory;
    const auto ctrl = make_controller(sc, name);
    const std::size_t plant_states = run.result.final_state.size() - ctrl->state_size();
    for (std::size_t i = 0; i < ctrl->state_size(); ++i) {
      EXPECT_TRUE(same_bits(tr.at(tr.rows() - 1, kBaseColumns + i), run.result.final_state[plant_states + i]))
          << name << " " << ctrl->state_names()[i];
    }
  }
}

// Sweep's metric columns are known without a run, and are the names a run gives.
TEST(Columns, SweepsMetricNamesAreARunsNames) {
  const Scenario sc = load_scenario(test::paper_scenario());
  for (const std::string& name : controller_names()) {
    std::vector<std::string> run_names;
    Scenario short_run = sc;
    short_run.sim.duration_s = 0.01;
    for (const auto& [k, v] : run_scenario(short_run, name).metrics) run_names.push_back(k);
    EXPECT_EQ(metric_names(sc, name), run_names) << name;
  }
}

std::int64_t allocations_of_run(double duration_s) {
  Scenario sc = load_scenario(test::paper_scenario());
  sc.sim.duration_s = duration_s;
  const long before = g_allocations.load();
  const RunOutput run = run_scenario(sc, "dobapc", RunOptions{false, nullptr, {}});
  EXPECT_TRUE(run.result.complete);
  EXPECT_EQ(run.result.trajectory.rows(), 0u);
  return g_allocations.load() - before;
}

// Without a recorded trajectory (cats run, cats sweep) a run's allocations do not depend on its
// duration: 1 s and 4 s of the paper scenario (1000 and 4000 rows) allocate the same.
TEST(StreamedRun, AllocatesTheSameWhateverItsDuration) {
  const std::int64_t short_run = allocations_of_run(1.0);
  const std::int64_t long_run = allocations_of_run(4.0);
  EXPECT_EQ(short_run, long_run);
  EXPECT_LT(long_run, 1000);
}

// A row sink that cannot write fails at end(), never in row(): here every write goes to
// /dev/full (ENOSPC).
TEST(StreamedCsv, WriteFailureIsReportedAtTheEndNotInTheLoop) {
  const test::TempDir dir;
  std::filesystem::create_symlink("/dev/full", dir.path() / "trajectory.csv");
  CsvTrajectoryWriter csv(dir.path() / "trajectory.csv");
  const std::vector<std::string> cols = {"t_s", "u_v"};
  csv.begin(cols, 0);
  const std::vector<double> row = {0.125, -3.5};
  static_assert(noexcept(csv.row(row)));
  for (int i = 0; i < 200000; ++i) csv.row(row);  // several MiB: the buffer is flushed, and fails
  try {
    csv.end({});
    ADD_FAILURE() << "writing to /dev/full succeeded";
  } catch (const OutputError& e) {
    EXPECT_EQ(e.error_number(), ENOSPC);
    EXPECT_THAT(e.what(), HasSubstr("trajectory.csv: write failed"));
  }
  // Through a whole run: run_into throws OutputError after the run.
  Scenario sc = load_scenario(test::paper_scenario());
  sc.sim.duration_s = 0.5;
  std::filesystem::create_directories(dir.path() / "run");
  std::filesystem::create_symlink("/dev/full", dir.path() / "run" / "trajectory.csv");
  EXPECT_THROW((void)run_into(dir.path() / "run", sc, "pid", RunOptions{false, nullptr, {}}), OutputError);
}

// A run that stops early ends its streamed CSV with the incomplete marker.
TEST(StreamedCsv, StoppedRunEndsWithTheIncompleteMarker) {
  const test::TempDir dir;
  Scenario sc = load_scenario(test::paper_scenario());
  sc.sim.duration_s = 1.0;
  request_stop(SIGINT);
  const RunOutput run = run_into(dir.path() / "run", sc, "dobapc", RunOptions{false, nullptr, {}});
  clear_stop();
  EXPECT_FALSE(run.result.complete);
  const std::string text = test::read_text(dir.path() / "run" / "trajectory.csv");
  EXPECT_THAT(text, HasSubstr(std::string(kIncompleteMarker) + " interrupted by SIGINT at t = 0 s\n"));
}

}  // namespace
}  // namespace cats
