// Figures are checked, not assumed: a gnuplot that fails or writes nothing makes compare and sweep
// exit 4 without claiming "figures in …"; --no-figures runs no gnuplot at all. A stand-in gnuplot
// (a shell script first on PATH) plays the failing one.
#include <sys/stat.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "support.hpp"

namespace cats {
namespace {

namespace fs = std::filesystem;

using Outcome = test::ShellOutcome;

// Runs cats with `bin` first on PATH (stdout and stderr together).
Outcome cats_with_path(const fs::path& bin, const std::string& args) {
  return test::run_shell("PATH='" + bin.string() + "':/usr/bin:/bin " + CATS_CLI + " " + args);
}

// bin/gnuplot: a script that records that it ran, then does `body`.
fs::path fake_gnuplot(const fs::path& dir, const std::string& body) {
  const fs::path bin = dir / "bin";
  fs::create_directories(bin);
  std::ofstream(bin / "gnuplot") << "#!/bin/sh\ntouch '" << (dir / "gnuplot-ran").string() << "'\n" << body << "\n";
  ::chmod((bin / "gnuplot").c_str(), 0755);
  return bin;
}

const std::string kCompare = "compare " + test::paper_scenario().string() + " --set scenario.duration_s=0.3";
const std::string kSweep = "sweep " + test::paper_scenario().string() +
                           " --set scenario.duration_s=0.3 --set pid.kp_v_per_m=1000,2000 --controllers pid";

class CliFigures : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats command was not built";
  }
  test::TempDir dir_;
};

TEST_P(CliFigures, AGnuplotThatFailsOrWritesNothingMakesCompareExitFour) {
  const fs::path bin = fake_gnuplot(dir_.path(), GetParam());
  const Outcome o = cats_with_path(bin, kCompare + " --out " + (dir_.path() / "out").string());
  EXPECT_TRUE(fs::exists(dir_.path() / "gnuplot-ran"));
  EXPECT_EQ(o.status, 4) << o.out;
  EXPECT_EQ(o.out.find("figures (PNG, SVG) in"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("6 of 6 figures failed"), std::string::npos) << o.out;
  // A failed figure is a failed write: the folder is not put in place (docs/scenario.md).
  EXPECT_NE(o.out.find("left as it was"), std::string::npos) << o.out;
  EXPECT_FALSE(fs::exists(dir_.path() / "out")) << o.out;
}

TEST_P(CliFigures, AGnuplotThatFailsOrWritesNothingMakesSweepExitFour) {
  const fs::path bin = fake_gnuplot(dir_.path(), GetParam());
  const Outcome o = cats_with_path(bin, kSweep + " --out " + (dir_.path() / "out").string());
  EXPECT_TRUE(fs::exists(dir_.path() / "gnuplot-ran"));
  EXPECT_EQ(o.status, 4) << o.out;
  EXPECT_NE(o.out.find("plot not drawn"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("1 of 1 figures failed"), std::string::npos) << o.out;
  EXPECT_FALSE(fs::exists(dir_.path() / "out")) << o.out;
}

INSTANTIATE_TEST_SUITE_P(FailingGnuplots, CliFigures,
                         ::testing::Values("echo 'gnuplot: broken' >&2; exit 1",  // non-zero status
                                           "exit 0",                              // success, no file
                                           "kill -9 $$"));                        // killed

TEST(CliNoFigures, NoFiguresRunsNoGnuplotAndExitsZero) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats command was not built";
  test::TempDir dir;
  const fs::path bin = fake_gnuplot(dir.path(), "exit 1");
  const Outcome c = cats_with_path(bin, kCompare + " --no-figures --out " + (dir.path() / "c").string());
  EXPECT_EQ(c.status, 0) << c.out;
  EXPECT_EQ(c.out.find("figures"), std::string::npos) << c.out;
  const Outcome s = cats_with_path(bin, kSweep + " --no-figures --out " + (dir.path() / "s").string());
  EXPECT_EQ(s.status, 0) << s.out;
  EXPECT_FALSE(fs::exists(dir.path() / "gnuplot-ran"));
  EXPECT_FALSE(fs::exists(dir.path() / "c" / "figures"));
  EXPECT_TRUE(fs::exists(dir.path() / "c" / "comparison.md"));
  EXPECT_TRUE(fs::exists(dir.path() / "s" / "summary.md"));
  EXPECT_FALSE(fs::exists(dir.path() / "s" / "sweep.png"));
}

}  // namespace
}  // namespace cats
