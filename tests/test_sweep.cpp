// `cats sweep`: rows independent of --jobs, failing runs as rows, invalid input refused whole.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cats/sweep.hpp"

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
  ASSERT_EQ(a.size(), 1u + 2 * 2 * 2 * 2);  // header + Ts × discretisation × seeds × controllers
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

}  // namespace
}  // namespace cats
