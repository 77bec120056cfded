// The `cats` command: result files of a run, exit status 2 for invalid input (nothing written),
// exit status 3 for a diverging run (partial results marked incomplete), and the help texts.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "support.hpp"

namespace cats {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

struct CliResult {
  int status = -1;
  std::string out;
  std::string err;
};


// Runs `cats args...` with stdout and stderr captured in files of dir.
CliResult run_cli(const std::vector<std::string>& args, const test::TempDir& dir) {
  std::string cmd = test::shell_quote(CATS_CLI);
  for (const auto& a : args) {
    cmd.push_back(' ');
    cmd.append(test::shell_quote(a));
  }
  const auto out = dir / "stdout.txt";
  const auto err = dir / "stderr.txt";
  cmd.append(" >").append(test::shell_quote(out.string())).append(" 2>").append(test::shell_quote(err.string())).append(" </dev/null");
  const int raw = std::system(cmd.c_str());
  CliResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = test::read_text(out);
  r.err = test::read_text(err);
  return r;
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, sep)) parts.push_back(part);
  return parts;
}

std::size_t lines(const std::string& text) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')); }

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats command was not built";
  }
  test::TempDir dir_;
};

TEST_F(Cli, RunWritesTrajectoryAndMetrics) {
  const auto out = dir_ / "results";
  const CliResult r = run_cli({"run", test::paper_scenario().string(), "--out", out.string()}, dir_);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("complete"));

  const std::string csv = test::read_text(out / "trajectory.csv");
  const std::vector<std::string> rows = split(csv, '\n');
  ASSERT_GE(rows.size(), 2u);
  const std::vector<std::string> header = split(rows[0], ',');
  for (const char* col : {"t_s", "xd_m", "x_m", "v_mps", "p1_pa", "p2_pa", "u_v", "load_torque_nm"}) {
    EXPECT_NE(std::find(header.begin(), header.end(), col), header.end()) << col << " missing in " << rows[0];
  }
  EXPECT_EQ(rows.size(), 1u + 10001u);  // header + 0 s .. 10 s every 1 ms
  EXPECT_EQ(split(rows.back(), ',')[0], "10");
  EXPECT_EQ(split(rows[1], ',').size(), header.size());

  const auto metrics = nlohmann::json::parse(test::read_text(out / "metrics.json"));
  for (const char* key : {"max_abs_error_m", "rms_error_m", "max_abs_error_after_0p3s_m", "max_abs_u_v", "wall_time_s"}) {
    ASSERT_TRUE(metrics.contains(key)) << key;
    EXPECT_TRUE(metrics[key].is_number()) << key;
  }
  EXPECT_EQ(metrics["complete"], true);
  EXPECT_FALSE(metrics.contains("error"));
  EXPECT_EQ(metrics["controller"], "pid");
  EXPECT_GE(metrics["max_abs_error_m"].get<double>(), metrics["rms_error_m"].get<double>());
  EXPECT_GT(metrics["max_abs_error_m"].get<double>(), 0.0);
  // No temporary files left behind.
  for (const auto& entry : std::filesystem::directory_iterator(out)) {
    EXPECT_NE(entry.path().extension(), ".tmp") << entry.path();
  }
}

TEST_F(Cli, ControllerOptionSelectsTheController) {
  const auto out = dir_ / "dob";
  const CliResult r = run_cli({"run", test::paper_scenario().string(), "--controller", "dobapc", "--out", out.string(),
                               "--set", "scenario.duration_s=0.5"},
                              dir_);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto metrics = nlohmann::json::parse(test::read_text(out / "metrics.json"));
  EXPECT_EQ(metrics["controller"], "dobapc");
  EXPECT_EQ(metrics["duration_s"], 0.5);
  EXPECT_THAT(split(test::read_text(out / "trajectory.csv"), '\n')[0], HasSubstr("t_hat_nm"));
}

// ---- invalid input: status 2, one line naming file, line and key, nothing written ----

struct InvalidCase {
  std::string label;
  std::string toml;                 // scenario text ("" = use paper.toml)
  std::vector<std::string> extra;   // extra arguments
  std::vector<std::string> expect;  // substrings of the message
};

class CliInvalid : public Cli, public ::testing::WithParamInterface<InvalidCase> {};

TEST_P(CliInvalid, ExitsTwoWithOneLineAndWritesNothing) {
  const InvalidCase& c = GetParam();
  const auto scenario = c.toml.empty() ? test::paper_scenario() : dir_.write("bad.toml", c.toml);
  const auto out = dir_ / "must_not_exist";
  std::vector<std::string> args = {"run", scenario.string(), "--out", out.string()};
  args.insert(args.end(), c.extra.begin(), c.extra.end());
  const CliResult r = run_cli(args, dir_);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_THAT(r.err, HasSubstr("cats: error:"));
  for (const auto& s : c.expect) EXPECT_THAT(r.err, HasSubstr(s));
  EXPECT_FALSE(std::filesystem::exists(out)) << "results written for invalid input";
}

INSTANTIATE_TEST_SUITE_P(
    Inputs, CliInvalid,
    ::testing::Values(
        InvalidCase{"unknown_key", "[plant]\ninertia_kg_m2 = 1e6\nmass_kg = 3\n", {}, {"bad.toml:3:", "[plant]", "'mass_kg'"}},
        InvalidCase{"unknown_section", "[scenario]\n[plants]\n", {}, {"bad.toml:2:", "'plants'", "known sections"}},
        InvalidCase{"wrong_type", "[pid]\nkp_v_per_m = \"high\"\n", {}, {"bad.toml:2:", "pid.kp_v_per_m", "expected a number"}},
        InvalidCase{"nan", "[plant]\n\nbulk_modulus_pa = nan\n", {}, {"bad.toml:3:", "plant.bulk_modulus_pa", "finite"}},
        InvalidCase{"supply_below_tank", "[plant]\nsupply_pressure_pa = 1e5\ntank_pressure_pa = 2e5\n", {},
                    {"bad.toml:2:", "plant.supply_pressure_pa", "> tank pressure"}},
        InvalidCase{"bad_set", "", {"--set", "plant.piston_area_m2=-1"}, {"paper.toml (--set)", "plant.piston_area_m2", "> 0"}},
        InvalidCase{"missing_csv", "[load]\ntype = \"csv\"\nfile = \"gone.csv\"\nvalue_column = \"f\"\n", {},
                    {"bad.toml:3:", "load.file", "gone.csv"}},
        InvalidCase{"unknown_controller", "", {"--controller", "lqr"}, {"'lqr'", "pid", "dobapc"}}),
    [](const ::testing::TestParamInfo<InvalidCase>& param_info) { return param_info.param.label; });

TEST_F(Cli, MissingScenarioFileExitsTwo) {
  const auto out = dir_ / "must_not_exist";
  const CliResult r = run_cli({"run", (dir_ / "nope.toml").string(), "--out", out.string()}, dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_THAT(r.err, AllOf(HasSubstr("nope.toml"), HasSubstr("no such scenario file")));
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(Cli, BadCommandLineExitsTwoAndWritesNothing) {
  const auto out = dir_ / "must_not_exist";
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"run", test::paper_scenario().string(), "--out", out.string(), "--bogus"},
        std::vector<std::string>{"run", "--out", out.string()}, std::vector<std::string>{"fly"},
        std::vector<std::string>{}}) {
    const CliResult r = run_cli(args, dir_);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_FALSE(r.err.empty());
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

// ---- a diverging run: status 3, partial results marked incomplete ----

TEST_F(Cli, DivergingRunExitsThreeWithPartialResults) {
  // RK4 at h = 50 ms is far outside its stability region at the hydraulic resonance
  // (ω_h ≈ 170 rad/s, h·ω_h ≈ 8.5 > 2.8): P1 leaves any physical range within a few steps.
  const auto out = dir_ / "diverged";
  const CliResult r = run_cli({"run", test::paper_scenario().string(), "--out", out.string(), "--set",
                               "integrator.method=rk4", "--set", "integrator.step_s=0.05", "--set",
                               "scenario.output_period_s=0.1"},
                              dir_);
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_THAT(r.err, AllOf(HasSubstr("diverged at t ="), HasSubstr("partial results")));

  const auto metrics = nlohmann::json::parse(test::read_text(out / "metrics.json"));
  EXPECT_EQ(metrics["complete"], false);
  ASSERT_TRUE(metrics.contains("error"));
  const std::string error = metrics["error"];
  // When, why, and the whole state.
  EXPECT_THAT(error, AllOf(HasSubstr("diverged at t = "), HasSubstr("P1"), HasSubstr("x_m = "), HasSubstr("v_mps = "),
                           HasSubstr("p1_pa = "), HasSubstr("integral_error_m_s = ")));
  // It stopped before 0.3 s: there is no settled error to report (null, not 0).
  EXPECT_TRUE(metrics["max_abs_error_after_0p3s_m"].is_null()) << metrics["max_abs_error_after_0p3s_m"];
  EXPECT_GT(metrics["max_abs_error_m"].get<double>(), 0.0);
  const double end = metrics["end_time_s"];
  EXPECT_GT(end, 0.0);
  EXPECT_LT(end, 10.0);

  const std::vector<std::string> rows = split(test::read_text(out / "trajectory.csv"), '\n');
  ASSERT_GE(rows.size(), 3u);  // header, at least t = 0, and the marker a CSV reader sees
  EXPECT_THAT(rows[0], HasSubstr("t_s"));
  EXPECT_THAT(rows.back(), ::testing::StartsWith("# incomplete: diverged at t = "));
  const double last_t = std::stod(split(rows[rows.size() - 2], ',')[0]);
  EXPECT_LE(last_t, end);  // only instants actually reached
  EXPECT_LT(last_t, 10.0);
}

// ---- help ----

TEST_F(Cli, HelpMentionsEveryOption) {
  const CliResult top = run_cli({"--help"}, dir_);
  EXPECT_EQ(top.status, 0);
  EXPECT_THAT(top.out, AllOf(HasSubstr("--help"), HasSubstr("--version"), HasSubstr("run"), HasSubstr("Exit status")));
  const CliResult run = run_cli({"run", "--help"}, dir_);
  EXPECT_EQ(run.status, 0);
  EXPECT_THAT(run.out, AllOf(HasSubstr("scenario"), HasSubstr("--set"), HasSubstr("--controller"), HasSubstr("--out"),
                             HasSubstr("--help"), HasSubstr("pid"), HasSubstr("dobapc")));
  const CliResult version = run_cli({"--version"}, dir_);
  EXPECT_EQ(version.status, 0);
  EXPECT_THAT(version.out, HasSubstr("cats"));
}

}  // namespace
}  // namespace cats
