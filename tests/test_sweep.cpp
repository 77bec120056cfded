// `cats sweep`: rows independent of --jobs, failing runs as rows, invalid input refused whole.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <set>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cats/scenario/scenario.hpp"
#include "cats/sweep.hpp"
#include "support.hpp"

namespace cats {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& leaf) {
  const fs::path p = fs::temp_directory_path() / ("cats_test_sweep_" + std::to_string(::getpid())) / leaf;
  fs::remove_all(p);
  return p;
}

int cli(const std::string& args) {
  const std::string cmd = std::string(CATS_CLI) + " " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct Outcome {
  int status = -1;
  std::string out;  // stdout and stderr
  double seconds = 0.0;
};

Outcome cli_output(const std::string& args) {
  const auto start = std::chrono::steady_clock::now();
  test::ShellOutcome o = test::run_shell(std::string(CATS_CLI) + " " + args);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return {o.status, std::move(o.out), seconds};
}

std::string values(std::size_t n, double first) {
  std::string v;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) v += ',';
    v += fmt::format("{:g}", first * static_cast<double>(i + 1));
  }
  return v;
}

std::vector<std::string> lines_without_last_column(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) out.push_back(line.substr(0, line.rfind(',')));  // wall_time_s is last
  return out;
}

const std::string kGrid =
    std::string(CATS_SOURCE_DIR) + "/scenarios/paper.toml --set scenario.duration_s=0.4 --set control.mode=sampled "
    "--set control.sample_period_s=5e-4,2e-3 --set dobapc.discretisation=euler,zoh "
    "--set sensors.displacement_noise_m=1e-7 --seeds 2";

TEST(Sweep, RowsAreIdenticalWhateverTheNumberOfJobs) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const fs::path one = temp_dir("jobs1"), two = temp_dir("jobs2");
  ASSERT_EQ(cli("sweep " + kGrid + " --jobs 1 --out " + one.string()), 0);
  ASSERT_EQ(cli("sweep " + kGrid + " --jobs 2 --out " + two.string()), 0);
  const auto a = lines_without_last_column(one / "sweep.csv");
  const auto b = lines_without_last_column(two / "sweep.csv");
  // header + Ts × seeds × (pid + dobapc × discretisation): dobapc.* keys do not cross pid's runs
  ASSERT_EQ(a.size(), 1u + 2 * 2 * (1 + 2));
  EXPECT_EQ(a, b);
  EXPECT_TRUE(fs::exists(one / "sweep.png"));
  EXPECT_TRUE(fs::exists(one / "sweep.svg"));
  // Two seeds with noise on: the rows of one grid point differ between the seeds.
  // Rows: (seed 1: pid, dobapc), (seed 2: pid, dobapc) per grid point; compare pid's metrics.
  ASSERT_NE(a[1].find(",1,pid,"), std::string::npos) << a[1];
  ASSERT_NE(a[3].find(",2,pid,"), std::string::npos) << a[3];
  EXPECT_NE(a[1].substr(a[1].find(",pid,")), a[3].substr(a[3].find(",pid,")));
  fs::remove_all(one.parent_path());
}

TEST(Sweep, ARunThatFailsIsARowWithItsError) {
  SweepSpec spec;
  spec.scenario = CATS_SOURCE_DIR "/scenarios/paper.toml";
  spec.axes = {parse_sweep_axis("scenario.duration_s=2.0"), parse_sweep_axis("control.mode=sampled"),
               parse_sweep_axis("control.sample_period_s=-1e-3,2e-3"), parse_sweep_axis("dobapc.discretisation=euler")};
  spec.controllers = {"dobapc"};
  validate_sweep(spec);
  const auto rows = run_sweep(spec, 2);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_FALSE(rows[0].complete);
  EXPECT_FALSE(rows[0].ran);
  EXPECT_NE(rows[0].error.find("sample_period_s"), std::string::npos) << rows[0].error;
  EXPECT_FALSE(rows[1].complete);  // forward Euler at α·Ts = 4 diverges (docs/sampling.md)
  EXPECT_TRUE(rows[1].ran);
  EXPECT_NE(rows[1].error.find("diverged"), std::string::npos) << rows[1].error;
  const std::string csv = sweep_csv(spec, rows);
  EXPECT_NE(csv.find("diverged"), std::string::npos);
}

// sweep.csv has two writers, SweepCsv (which cats merge reads back) and sweep_table (the columns
// of sweep.mat and sweep.h5): as CSV the table is sweep.csv byte for byte, for a refused row, a
// diverged one, two controllers with different metrics and Monte Carlo draws.
TEST(Sweep, TheTableOfMatAndH5IsSweepCsvByteForByte) {
  SweepSpec grid;
  grid.scenario = CATS_SOURCE_DIR "/scenarios/paper.toml";
  grid.axes = {parse_sweep_axis("scenario.duration_s=0.5"), parse_sweep_axis("control.mode=sampled"),
               parse_sweep_axis("control.sample_period_s=-1e-3,2e-3"), parse_sweep_axis("dobapc.discretisation=euler")};
  grid.controllers = {"pid", "dobapc"};
  validate_sweep(grid);
  SweepSpec mc;
  mc.scenario = CATS_SOURCE_DIR "/scenarios/paper.toml";
  mc.axes = {parse_sweep_axis("scenario.duration_s=0.4")};
  mc.monte_carlo.keys = {parse_sampled_key("plant.inertia_kg_m2=uniform(1.96e6,2.94e6)")};
  mc.monte_carlo.runs = 3;
  mc.controllers = {"pid", "dobapc"};
  validate_sweep(mc);
  for (const SweepSpec* spec : {&grid, &mc}) {
    const auto rows = run_sweep(*spec, 2);
    ASSERT_GE(rows.size(), 4u);
    EXPECT_EQ(table_csv(sweep_table(*spec, rows)), sweep_csv(*spec, rows));
  }
}

TEST(Sweep, InvalidInputExitsTwoAndWritesNothing) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const std::string paper = std::string(CATS_SOURCE_DIR) + "/scenarios/paper.toml";
  for (const std::string& bad : {std::string("--set control.no_such_key=1,2"), std::string("--set pid.kp_v_per_m"),
                                 std::string("--set pid.kp_v_per_m=1,,2"),
                                 std::string("--set pid.kp_v_per_m=1,2 --controllers pid,lqr"),
                                 std::string("--set pid.kp_v_per_m=1,2 --metric no_such_metric"),
                                 std::string("--set pid.kp_v_per_m=1,2 --jobs 0")}) {
    const fs::path out = temp_dir("invalid");
    EXPECT_EQ(cli("sweep " + paper + " " + bad + " --out " + out.string()), 2) << bad;
    EXPECT_FALSE(fs::exists(out)) << bad;
  }
  const fs::path out = temp_dir("nofile");
  EXPECT_EQ(cli("sweep /no/such.toml --set pid.kp_v_per_m=1,2 --out " + out.string()), 2);
  EXPECT_FALSE(fs::exists(out));
}

const std::string kPaper = std::string(CATS_SOURCE_DIR) + "/scenarios/paper.toml";

// Sizes that overflowed 64 bits (a segfault, "0 runs" and exit 0, exit 4) or that grew to GBs
// before anything was written: refused at once with exit 2, the limit named, nothing written.
TEST(Sweep, ASweepAboveTheRunLimitOrBeyond64BitsExitsTwoQuicklyAndWritesNothing) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  std::string sixteen_keys;
  for (const char* key : {"plant.damping_n_m_s", "plant.bulk_modulus_pa", "plant.supply_pressure_pa",
                          "plant.passive_pressure_pa", "plant.lever_arm_m", "load.lever_arm_m", "pid.kp_v_per_m",
                          "pid.ki_v_per_m_s", "pid.kd_v_s_per_m", "dobapc.alpha", "dobapc.lambda",
                          "integrator.rel_tol", "integrator.abs_tol", "integrator.max_step_s",
                          "scenario.output_period_s", "control.command_limit_v"}) {
    sixteen_keys += std::string(" --set ") + key + "=" + values(16, 1.0);
  }
  const std::vector<std::string> cases = {
      "--controllers pid,dobapc --set plant.damping_n_m_s=0,1 --seeds 4611686018427387904",
      "--controllers pid,dobapc" + sixteen_keys,
      "--set plant.damping_n_m_s=0,1 --seeds 9223372036854775807",
      "--set plant.damping_n_m_s=" + values(1000, 1.0) + " --set plant.bulk_modulus_pa=" + values(1000, 1e6),
      "--set plant.damping_n_m_s=" + values(101, 1.0) + " --set plant.bulk_modulus_pa=" + values(100, 1e6) +
          " --controllers pid",  // 10100 runs: just above the default limit
  };
  for (const std::string& c : cases) {
    const fs::path out = temp_dir("too_large");
    const Outcome o = cli_output("sweep " + kPaper + " " + c + " --out " + out.string());
    EXPECT_EQ(o.status, 2) << c.substr(0, 200) << "\n" << o.out.substr(0, 2000);
    EXPECT_NE(o.out.find("--max-runs"), std::string::npos) << o.out.substr(0, 2000);
    EXPECT_NE(o.out.find("limit of 10000 runs"), std::string::npos) << o.out.substr(0, 2000);
    EXPECT_LT(o.seconds, 10.0) << c.substr(0, 200);
    EXPECT_FALSE(fs::exists(out)) << c.substr(0, 200);
  }
}

TEST(Sweep, TheRunCountIsCheckedForOverflowAndAgainstMaxRuns) {
  SweepSpec spec;
  spec.scenario = kPaper;
  spec.axes = {parse_sweep_axis("plant.damping_n_m_s=0,1,2"), parse_sweep_axis("pid.kp_v_per_m=1000,2000")};
  spec.controllers = {"pid", "dobapc"};
  spec.seeds = 2;
  // pid: 3 × 2 points, dobapc: 3 (pid.* does not apply), × 2 seeds.
  EXPECT_EQ(sweep_runs(spec), 18u);
  spec.max_runs = 17;
  EXPECT_THROW((void)sweep_runs(spec), ScenarioError);
  spec.max_runs = std::numeric_limits<std::uint64_t>::max();
  spec.seeds = std::size_t{1} << 62;  // 9 × 2^62 wraps to 2^62 in 64 bits
  EXPECT_THROW((void)sweep_runs(spec), ScenarioError);
  spec.seeds = 1;
  spec.axes.clear();
  for (int k = 0; k < 16; ++k) spec.axes.push_back({"plant.k" + std::to_string(k), std::vector<std::string>(16, "1")});
  EXPECT_THROW((void)sweep_runs(spec), ScenarioError);  // 16^16 = 2^64 wraps to 0
}

TEST(Sweep, MaxRunsRaisesOrLowersTheLimit) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const std::string grid = "sweep " + kPaper + " --set scenario.duration_s=0.2 --set pid.kp_v_per_m=1000,2000 "
                           "--controllers pid,dobapc";  // 2 pid runs + 1 dobapc run
  const fs::path out = temp_dir("max_runs");
  const Outcome refused = cli_output(grid + " --max-runs 2 --out " + out.string());
  EXPECT_EQ(refused.status, 2) << refused.out;
  EXPECT_NE(refused.out.find("the sweep has 3 runs"), std::string::npos) << refused.out;
  EXPECT_FALSE(fs::exists(out));
  const Outcome ok = cli_output(grid + " --max-runs 3 --no-figures --out " + out.string());
  EXPECT_EQ(ok.status, 0) << ok.out;
  EXPECT_EQ(lines_without_last_column(out / "sweep.csv").size(), 1u + 3u);
  fs::remove_all(out.parent_path());
}

// A pid.* key is crossed with pid's runs only: dobapc runs once per point of the other keys, its
// row has no pid value, and its metrics are those of the same run without the pid key.
TEST(Sweep, AControllerKeyCrossesOnlyThatControllersRuns) {
  SweepSpec spec;
  spec.scenario = kPaper;
  spec.axes = {parse_sweep_axis("scenario.duration_s=0.3"), parse_sweep_axis("plant.damping_n_m_s=0,1e5"),
               parse_sweep_axis("pid.ki_v_per_m_s=500,1000,2000")};
  spec.controllers = {"pid", "dobapc"};
  validate_sweep(spec);
  const auto rows = run_sweep(spec, 2);
  ASSERT_EQ(rows.size(), 2u * (3u + 1u));
  std::size_t dobapc = 0;
  std::set<std::pair<std::string, std::string>> pid_points;
  for (const SweepRow& r : rows) {
    ASSERT_TRUE(r.complete) << r.error;
    if (r.controller == "dobapc") {
      ++dobapc;
      EXPECT_EQ(r.values[2], "");
    } else {
      EXPECT_NE(r.values[2], "");
      pid_points.emplace(r.values[1], r.values[2]);
    }
  }
  EXPECT_EQ(dobapc, 2u);
  EXPECT_EQ(pid_points.size(), 6u);

  SweepSpec plain = spec;
  plain.axes.pop_back();
  plain.controllers = {"dobapc"};
  const auto same = run_sweep(plain, 1);
  ASSERT_EQ(same.size(), 2u);
  std::size_t k = 0;
  for (const SweepRow& r : rows) {
    if (r.controller != "dobapc") continue;
    EXPECT_EQ(r.values[1], same[k].values[1]);
    EXPECT_EQ(r.metrics, same[k].metrics);
    ++k;
  }
  const std::string csv = sweep_csv(spec, rows);
  EXPECT_EQ(csv.find("dobapc pid."), std::string::npos);
}

// --overlay (cats tune's tuned.toml) is merged into every run: the same rows as the overlay's
// values given as single-valued --set overrides, and other rows than without it.
TEST(Sweep, AnOverlayIsMergedIntoEveryRun) {
  const fs::path dir = temp_dir("overlay");
  fs::create_directories(dir);
  const fs::path overlay = dir / "tuned.toml";
  {
    std::ofstream out(overlay);
    out << "[pid]\nkp_v_per_m = 618.6\nki_v_per_m_s = 447400.0\nkd_v_s_per_m = 20.65\n";
  }
  SweepSpec spec;
  spec.scenario = kPaper;
  spec.axes = {parse_sweep_axis("scenario.duration_s=0.3"), parse_sweep_axis("plant.damping_n_m_s=0,1e5")};
  spec.controllers = {"pid"};
  SweepSpec overlaid = spec;
  overlaid.overlays = {overlay};
  SweepSpec set = spec;
  for (const char* s : {"pid.kp_v_per_m=618.6", "pid.ki_v_per_m_s=447400.0", "pid.kd_v_s_per_m=20.65"}) {
    set.axes.push_back(parse_sweep_axis(s));
  }
  validate_sweep(overlaid);
  const auto with = run_sweep(overlaid, 1), given = run_sweep(set, 1), without = run_sweep(spec, 1);
  ASSERT_EQ(with.size(), 2u);
  ASSERT_EQ(given.size(), 2u);
  ASSERT_EQ(without.size(), 2u);
  for (std::size_t i = 0; i < with.size(); ++i) {
    ASSERT_TRUE(with[i].complete) << with[i].error;
    EXPECT_EQ(with[i].metrics, given[i].metrics);
    EXPECT_NE(with[i].metrics, without[i].metrics);
  }

  // An overlay with a key that is not the scenario's is refused before anything runs.
  {
    std::ofstream out(overlay);
    out << "[pid]\nkp_volts = 1.0\n";
  }
  EXPECT_THROW(validate_sweep(overlaid), ScenarioError);
  fs::remove_all(dir.parent_path());
}

double csv_value(const fs::path& file, std::size_t row, const std::string& column) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::size_t index = 0;
  {
    std::stringstream cells(line);
    std::string cell;
    for (std::size_t i = 0; std::getline(cells, cell, ','); ++i) {
      if (cell == column) index = i;
    }
  }
  for (std::size_t r = 0; r < row; ++r) std::getline(in, line);
  std::stringstream cells(line);
  std::string cell;
  for (std::size_t i = 0; i <= index; ++i) std::getline(cells, cell, ',');
  return std::stod(cell);
}

// summary.md shows the metric in compare's unit (mm for a length), scaled from sweep.csv's SI value.
TEST(Sweep, TheSummaryIsInTheUnitsOfCompare) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const fs::path out = temp_dir("summary_units");
  const Outcome o = cli_output("sweep " + kPaper + " --set scenario.duration_s=0.4 --set pid.kp_v_per_m=1000,2000 "
                               "--controllers pid --no-figures --out " + out.string());
  ASSERT_EQ(o.status, 0) << o.out;
  std::ifstream md(out / "summary.md");
  std::string head, line;
  std::getline(md, head);
  EXPECT_NE(head.find("max_abs_error_after_0p3s_m (mm)"), std::string::npos) << head;
  while (std::getline(md, line) && !line.starts_with("| 1000 |")) {
  }
  ASSERT_TRUE(line.starts_with("| 1000 |")) << line;
  const double shown = std::stod(line.substr(std::string("| 1000 |").size()));
  const double si = csv_value(out / "sweep.csv", 1, "max_abs_error_after_0p3s_m");
  EXPECT_NEAR(shown, si * 1e3, 1e-3 * si * 1e3) << line;
  fs::remove_all(out.parent_path());
}

// A run that does not complete makes the sweep exit 3 (a run diverged, as cats run), unless
// --allow-failures; either way every row is written and the failed point is marked in the table
// and the plot.
TEST(Sweep, AFailedRunMakesTheSweepExitThreeUnlessFailuresAreAllowed) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const std::string grid = "sweep " + kPaper + " --set scenario.duration_s=0.4 --set control.mode=sampled "
                           "--set control.sample_period_s=-1e-3,5e-4 --controllers dobapc";
  const fs::path out = temp_dir("failures");
  const Outcome failed = cli_output(grid + " --out " + out.string());
  EXPECT_EQ(failed.status, 3) << failed.out;
  EXPECT_NE(failed.out.find("1 of 2 runs failed"), std::string::npos) << failed.out;
  EXPECT_EQ(lines_without_last_column(out / "sweep.csv").size(), 3u);
  std::ifstream md(out / "summary.md");
  const std::string summary((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(summary.find("failed"), std::string::npos) << summary;
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    std::ifstream gp(out / "sweep.gp");
    const std::string script((std::istreambuf_iterator<char>(gp)), std::istreambuf_iterator<char>());
    EXPECT_NE(script.find("dobapc: failed"), std::string::npos) << script;  // marked, not dropped
    EXPECT_GT(fs::file_size(out / "sweep.png"), 1000u);
  }
  const Outcome allowed = cli_output(grid + " --allow-failures --out " + out.string());
  EXPECT_EQ(allowed.status, 0) << allowed.out;
  fs::remove_all(out.parent_path());
}

// Every curve of a sweep plot has its own look: no two "linespoints" series share colour and
// dash pattern, and each controller keeps its colour from compare when it has one curve.
TEST(Sweep, NoTwoCurvesOfASweepPlotLookAlike) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const fs::path out = temp_dir("palette");
  const Outcome o = cli_output("sweep " + kPaper + " --set scenario.duration_s=0.2 --set control.mode=sampled "
                               "--set control.sample_period_s=1e-4,2e-4 --set dobapc.discretisation=euler,zoh "
                               "--set pid.discretisation=euler,backward_euler,tustin --set plant.damping_n_m_s=0,1 "
                               "--out " + out.string());
  ASSERT_EQ(o.status, 0) << o.out;
  std::ifstream in(out / "sweep.gp");
  std::string line;
  std::set<std::string> looks;
  std::size_t curves = 0;
  while (std::getline(in, line)) {
    if (line.starts_with("set terminal svg")) break;  // the PNG half is enough
    for (std::size_t at = line.find("with linespoints"); at != std::string::npos;
         at = line.find("with linespoints", at + 1)) {
      const std::string rest = line.substr(at);
      const std::string dash = rest.substr(rest.find(" dt "), 6);
      const std::string colour = rest.substr(rest.find("lc rgb "), 17);
      looks.insert(colour + dash);
      ++curves;
    }
  }
  EXPECT_EQ(curves, 2u * (3u + 2u));  // damping × (pid × 3 + dobapc × 2)
  EXPECT_EQ(looks.size(), curves);
  fs::remove_all(out.parent_path());
}

}  // namespace
}  // namespace cats
