// `cats compare` and `cats linearize` end to end: files, table, figures, eigenvalues, bad input.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "support.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kCli = CATS_CLI;
const std::string kPaper = std::string(CATS_SOURCE_DIR) + "/scenarios/paper.toml";

using Outcome = cats::test::ShellOutcome;

Outcome run(const std::string& args) { return cats::test::run_shell(kCli + " " + args); }

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("cats_test_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  return dir;
}

std::string header(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  return line;
}

double table_value(const std::string& table, const std::string& label, int column) {
  std::istringstream in(table);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(label, 0) != 0) continue;
    std::istringstream cells(line.substr(label.size()));
    double v = 0.0;
    for (int c = 0; c <= column; ++c) cells >> v;
    return v;
  }
  ADD_FAILURE() << "no row '" << label << "' in\n" << table;
  return 0.0;
}

TEST(CliCompare, PaperComparisonWritesRunsTableAndFigures) {
  const fs::path dir = fresh_dir("compare");
  const Outcome o = run("compare " + kPaper + " --out " + dir.string());
  ASSERT_EQ(o.status, 0) << o.out;
  for (const char* c : {"pid", "dobapc"}) {
    EXPECT_TRUE(fs::exists(dir / c / "trajectory.csv")) << c;
    EXPECT_TRUE(fs::exists(dir / c / "metrics.json")) << c;
  }
  const std::string dob = header(dir / "dobapc" / "trajectory.csv");
  for (const char* col : {"t_s", "x_m", "u_v", ",s_mps,", "y3_pa", "v_hat_mps", "t_hat_nm", "b_hat_n_m_s"}) {
    EXPECT_NE(dob.find(col), std::string::npos) << col << " missing from " << dob;
  }
  // The paper's claim, on eq. (7): the PID error is more than twice dobapc's.
  const double pid_e = table_value(o.out, "max |e| (mm)", 0);
  const double dob_e = table_value(o.out, "max |e| (mm)", 1);
  EXPECT_GT(pid_e, 2.0 * dob_e);
  EXPECT_LT(dob_e, 0.13);
  std::ifstream md(dir / "comparison.md");
  EXPECT_TRUE(md.good());
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    for (const char* f : {"fig5a_tracking", "fig5b_control_voltage", "fig6a_sliding_surface", "fig6b_pressure",
                          "fig7a_velocity", "fig7b_estimates"}) {
      for (const char* ext : {".png", ".svg"}) {
        const fs::path file = dir / "figures" / (std::string(f) + ext);
        EXPECT_TRUE(fs::exists(file) && fs::file_size(file) > 1000) << file;
      }
    }
  }
  fs::remove_all(dir);
}

TEST(CliCompare, UnknownControllerIsRejectedBeforeAnythingIsWritten) {
  const fs::path dir = fresh_dir("compare_bad");
  const Outcome o = run("compare " + kPaper + " --controllers pid,fuzzy --out " + dir.string());
  EXPECT_EQ(o.status, 2) << o.out;
  EXPECT_NE(o.out.find("fuzzy"), std::string::npos) << o.out;
  EXPECT_FALSE(fs::exists(dir));
}

TEST(CliLinearize, PidHasAnUndampedHydraulicModeAndDobapcIsStable) {
  const Outcome pid = run("linearize " + kPaper + " --controller pid --at 5");
  ASSERT_EQ(pid.status, 0) << pid.out;
  EXPECT_NE(pid.out.find("UNSTABLE"), std::string::npos) << pid.out;
  EXPECT_NE(pid.out.find("27.4"), std::string::npos) << "the 27 Hz oil-column mode\n" << pid.out;
  const Outcome dob = run("linearize " + kPaper + " --controller dobapc --at 5");
  ASSERT_EQ(dob.status, 0) << dob.out;
  EXPECT_EQ(dob.out.find("UNSTABLE"), std::string::npos) << dob.out;
  EXPECT_NE(dob.out.find("-250"), std::string::npos) << "λ is a closed-loop pole\n" << dob.out;
}

TEST(CliLinearize, NegativeTimeIsRejected) {
  const Outcome o = run("linearize " + kPaper + " --controller pid --at -1");
  EXPECT_EQ(o.status, 2) << o.out;
  EXPECT_NE(o.out.find("--at"), std::string::npos) << o.out;
}

// The rig's 1 µm sensor staircase made central differences report PID UNSTABLE (+2.1e-4 1/s) at
// 5 s; the derivatives now use ideal sensors, and the first line of the output says so.
TEST(CliLinearize, RigIsLinearisedWithIdealSensorsAndSaysSo) {
  const Outcome o = run("linearize " + std::string(CATS_SOURCE_DIR) + "/scenarios/paper-rig.toml --controller pid --at 5");
  ASSERT_EQ(o.status, 0) << o.out;
  const std::string first = o.out.substr(0, o.out.find('\n'));
  EXPECT_NE(first.find("ideal sensors"), std::string::npos) << first;
  EXPECT_NE(first.find("quantisers removed"), std::string::npos) << first;
  EXPECT_EQ(o.out.find("UNSTABLE"), std::string::npos) << o.out;
}

}  // namespace

namespace {

TEST(CliArguments, ControllerListsAndCountsAreCheckedWithClearMessages) {
  const Outcome twice = run("compare " + kPaper + " --controllers pid,pid --out /tmp/cats_never_written");
  EXPECT_EQ(twice.status, 2) << twice.out;
  EXPECT_NE(twice.out.find("named twice"), std::string::npos) << twice.out;
  const Outcome empty = run("compare " + kPaper + " --controllers , --out /tmp/cats_never_written");
  EXPECT_EQ(empty.status, 2) << empty.out;
  EXPECT_NE(empty.out.find("empty"), std::string::npos) << empty.out;
  const Outcome jobs = run("sweep " + kPaper + " --set pid.kp_v_per_m=1,2 --jobs 0 --out /tmp/cats_never_written");
  EXPECT_EQ(jobs.status, 2) << jobs.out;
  EXPECT_NE(jobs.out.find("integer >= 1"), std::string::npos) << jobs.out;
  EXPECT_FALSE(fs::exists("/tmp/cats_never_written"));
}

TEST(CliArguments, AnOutFolderThatCannotBeMadeIsAnInputError) {
  const fs::path file = fresh_dir("out_is_file");
  { std::ofstream(file.string()) << "x"; }
  const Outcome o = run("run " + kPaper + " --out " + (file / "sub").string());
  EXPECT_EQ(o.status, 2) << o.out;
  EXPECT_NE(o.out.find("--out"), std::string::npos) << o.out;
  fs::remove(file);
}

}  // namespace
