// No user string reaches a shell or gnuplot's command substitution: scenario names, --out and
// swept values that contain $(…) or `…` run nothing, and the figures are still drawn.
// The cats binary is started with an argument vector (no shell here either), in a fresh folder.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support.hpp"

namespace cats {
namespace {

namespace fs = std::filesystem;

struct Outcome {
  int status = -1;
  std::string out;
};

// Runs CATS_CLI with args inside cwd; stdout and stderr together in the returned text.
Outcome cats_in(const fs::path& cwd, const std::vector<std::string>& args) {
  const fs::path log = cwd.parent_path() / (cwd.filename().string() + ".log");
  std::vector<std::string> argv_s = {CATS_CLI};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int null = ::open("/dev/null", O_RDONLY);
    if (fd < 0 || null < 0 || ::chdir(cwd.c_str()) != 0) _exit(126);
    ::dup2(null, 0);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execv(argv[0], argv.data());
    _exit(127);
  }
  int raw = 0;
  ::waitpid(pid, &raw, 0);
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, test::read_text(log)};
}

// Every file named PWNED below root.
std::vector<fs::path> pwned_files(const fs::path& root) {
  std::vector<fs::path> found;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.path().filename() == "PWNED") found.push_back(e.path());
  }
  return found;
}

bool has_gnuplot() {
  for (const char* dir : {"/usr/bin", "/usr/local/bin", "/bin"}) {
    if (::access((std::string(dir) + "/gnuplot").c_str(), X_OK) == 0) return true;
  }
  return false;
}

void expect_nonempty(const fs::path& file) {
  EXPECT_TRUE(fs::is_regular_file(file) && fs::file_size(file) > 1000) << file;
}

// The figure `leaf` somewhere below root (the default folder is derived from the scenario name,
// which the loader may sanitise), non-empty.
void expect_figure_below(const fs::path& root, const std::string& leaf) {
  std::vector<fs::path> found;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.path().filename() == leaf) found.push_back(e.path());
  }
  ASSERT_EQ(found.size(), 1u) << leaf;
  expect_nonempty(found.front());
}

// The paper scenario, 0.4 s, with the given [scenario] name, as cwd/<leaf>.
fs::path scenario_named(const fs::path& cwd, const std::string& leaf, const std::string& name) {
  std::string text = test::read_text(test::paper_scenario());
  const std::string from = "name = \"paper\"";
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, from.size(), "name = \"" + name + "\"");
  const fs::path file = cwd / leaf;
  std::ofstream(file) << text;
  return file;
}

class CliSecurity : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats command was not built";
    cwd_ = dir_ / "cwd";
    fs::create_directories(cwd_);
  }
  test::TempDir dir_;
  fs::path cwd_;
};

TEST_F(CliSecurity, ScenarioNameWithCommandSubstitutionRunsNothingInCompare) {
  const fs::path sc = scenario_named(cwd_, "evil.toml", "x$(touch PWNED)");
  const Outcome o = cats_in(cwd_, {"compare", sc.string(), "--set", "scenario.duration_s=0.4"});
  EXPECT_EQ(o.status, 0) << o.out;
  EXPECT_EQ(pwned_files(dir_.path()), std::vector<fs::path>{}) << o.out;
  if (has_gnuplot()) expect_figure_below(cwd_, "fig5a_tracking.png");
}

TEST_F(CliSecurity, ScenarioNameWithBackticksRunsNothingInCompare) {
  const fs::path sc = scenario_named(cwd_, "evil.toml", "x`touch PWNED`");
  const Outcome o = cats_in(cwd_, {"compare", sc.string(), "--set", "scenario.duration_s=0.4"});
  EXPECT_EQ(o.status, 0) << o.out;
  EXPECT_EQ(pwned_files(dir_.path()), std::vector<fs::path>{}) << o.out;
  if (has_gnuplot()) expect_figure_below(cwd_, "fig6b_pressure.svg");
}

TEST_F(CliSecurity, OutFolderWithCommandSubstitutionRunsNothing) {
  const std::string out = "out$(touch PWNED)`touch PWNED`'@GPVAL_VERSION";
  const Outcome c = cats_in(cwd_, {"compare", test::paper_scenario().string(), "--set", "scenario.duration_s=0.4",
                                   "--out", out});
  EXPECT_EQ(c.status, 0) << c.out;
  const Outcome s = cats_in(cwd_, {"sweep", test::paper_scenario().string(), "--set", "scenario.duration_s=0.4",
                                   "--set", "pid.kp_v_per_m=1000,2000", "--controllers", "pid", "--out", out + "s"});
  EXPECT_EQ(s.status, 0) << s.out;
  EXPECT_EQ(pwned_files(dir_.path()), std::vector<fs::path>{}) << c.out << s.out;
  if (has_gnuplot()) {
    expect_nonempty(cwd_ / out / "figures" / "fig5b_control_voltage.png");
    expect_nonempty(cwd_ / (out + "s") / "sweep.png");
  }
}

TEST_F(CliSecurity, SweptValuesWithBackticksRunNothingInTheSweepPlot) {
  const fs::path out = cwd_ / "sweep";
  const Outcome o = cats_in(cwd_, {"sweep", test::paper_scenario().string(), "--set", "scenario.duration_s=0.4",
                                   "--set", "scenario.description=a`touch PWNED`,b$(touch PWNED),c'`touch PWNED`'",
                                   "--controllers", "pid", "--out", out.string()});
  EXPECT_EQ(o.status, 0) << o.out;
  EXPECT_EQ(pwned_files(dir_.path()), std::vector<fs::path>{}) << o.out;
  if (has_gnuplot()) {
    expect_nonempty(out / "sweep.png");
    expect_nonempty(out / "sweep.svg");
  }
}

TEST_F(CliSecurity, ScenarioFileNameWithBackticksRunsNothingInTheSweepTitle) {
  const fs::path sc = scenario_named(cwd_, "a`touch PWNED`.toml", "plain");
  const fs::path out = cwd_ / "sweep";
  const Outcome o = cats_in(cwd_, {"sweep", sc.string(), "--set", "scenario.duration_s=0.4", "--set",
                                   "pid.kp_v_per_m=1000,2000", "--controllers", "pid", "--out", out.string()});
  EXPECT_EQ(o.status, 0) << o.out;
  EXPECT_EQ(pwned_files(dir_.path()), std::vector<fs::path>{}) << o.out;
  if (has_gnuplot()) expect_nonempty(out / "sweep.png");
}

}  // namespace
}  // namespace cats
