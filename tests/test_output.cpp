// Result folders written as a whole (cats/io/output.hpp), every write checked, SIGINT / SIGTERM
// stopping a run cleanly, progress lines off a terminal and the [limits] of a scenario.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cats/io/output.hpp"
#include "cats/io/results.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "support.hpp"

extern char** environ;

namespace cats {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
}

// Every file under dir (relative path -> content), to compare a folder before and after.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = test::read_text(e.path());
  }
  return files;
}

// The names in dir, to see that no temporary folder is left beside a target.
std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string last_line(const std::string& text) {
  std::string t = text;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  const auto nl = t.rfind('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

// ---------------------------------------------------------------- the library

TEST(OutputTransaction, CommitReplacesThePreviousResultAsAWhole) {
  const test::TempDir tmp;
  const fs::path target = tmp / "out";
  fs::create_directories(target / "pid");
  write_text(target / "metrics.json", "old");
  write_text(target / "pid" / "trajectory.csv", "old");
  {
    OutputTransaction tx(target, "run");
    EXPECT_EQ(tx.dir().parent_path(), fs::absolute(target).parent_path()) << "the temporary folder is beside the target";
    tx.write([&] { write_file(tx.dir() / "metrics.json", "new"); });
    EXPECT_EQ(test::read_text(target / "metrics.json"), "old") << "nothing changes before commit()";
    tx.commit();
  }
  const auto files = snapshot(target);
  EXPECT_EQ(files.size(), 2U) << "the old pid/ folder is gone: the folder was replaced, not merged";
  EXPECT_EQ(files.at("metrics.json"), "new");
  EXPECT_EQ(files.at(std::string(kResultMarker)), "cats run\n");
  EXPECT_EQ(names_in(tmp.path()), std::vector<std::string>{"out"}) << "no temporary or old folder is left";
}

// A compare into results/<name> replaces the compare, not the sweep in results/<name>/sweep.
TEST(OutputTransaction, KeepsNestedResultsOfOtherCommands) {
  const test::TempDir tmp;
  const fs::path target = tmp / "out";
  fs::create_directories(target / "pid");
  fs::create_directories(target / "sweep");
  fs::create_directories(target / "mine");
  write_text(target / std::string(kResultMarker), "cats compare\n");
  write_text(target / "pid" / "metrics.json", "old pid");
  write_text(target / "sweep" / std::string(kResultMarker), "cats sweep\n");
  write_text(target / "sweep" / "sweep.csv", "the sweep");
  write_text(target / "mine" / "notes.txt", "not a result");
  OutputTransaction tx(target, "compare");
  tx.write([&] {
    fs::create_directories(tx.dir() / "pid");
    write_file(tx.dir() / "pid" / "metrics.json", "new pid");
  });
  tx.commit();
  const auto files = snapshot(target);
  EXPECT_EQ(files.at("pid/metrics.json"), "new pid");
  EXPECT_EQ(files.at("sweep/sweep.csv"), "the sweep");
  EXPECT_EQ(files.count("mine/notes.txt"), 0U) << "a folder of the previous compare is not a result of its own";
  EXPECT_EQ(names_in(tmp.path()), std::vector<std::string>{"out"});
}

TEST(OutputTransaction, CreatesAnAbsentTargetAndItsParents) {
  const test::TempDir tmp;
  const fs::path target = tmp / "a" / "b" / "out";
  OutputTransaction tx(target, "compare");
  tx.write([&] { write_file(tx.dir() / "comparison.txt", "x"); });
  tx.commit();
  EXPECT_EQ(test::read_text(target / "comparison.txt"), "x");
  EXPECT_EQ(names_in(tmp / "a" / "b"), std::vector<std::string>{"out"});
}

// A write that fails (here: a file that is a link to /dev/full, so write() gives ENOSPC) is
// reported with the target's path and the system's reason, and without commit() the previous
// result stays as it was and the temporary folder is removed.
TEST(OutputTransaction, FailedWriteLeavesThePreviousResultAndNoTemporaries) {
  const test::TempDir tmp;
  const fs::path target = tmp / "out";
  fs::create_directories(target);
  write_text(target / "metrics.json", "old");
  const auto before = snapshot(target);
  try {
    OutputTransaction tx(target, "run");
    fs::create_symlink("/dev/full", tx.dir() / "trajectory.csv");
    tx.write([&] { write_file(tx.dir() / "trajectory.csv", std::string(100000, 'x')); });
    ADD_FAILURE() << "a write to /dev/full succeeded";
    tx.commit();
  } catch (const OutputError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr((target / "trajectory.csv").string()), HasSubstr("write failed"),
                                HasSubstr("No space left on device"), HasSubstr("is left as it was")));
    EXPECT_EQ(e.error_number(), ENOSPC);
  }
  EXPECT_EQ(snapshot(target), before);
  EXPECT_EQ(names_in(tmp.path()), std::vector<std::string>{"out"});
}

TEST(OutputTransaction, RefusesAFolderThatIsNotACatsResultAndAFile) {
  const test::TempDir tmp;
  fs::create_directories(tmp / "home");
  write_text(tmp / "home" / "thesis.tex", "precious");
  EXPECT_THROW(OutputTransaction(tmp / "home", "run"), ScenarioError);
  EXPECT_EQ(test::read_text(tmp / "home" / "thesis.tex"), "precious");
  write_text(tmp / "file", "x");
  EXPECT_THROW(OutputTransaction(tmp / "file", "run"), ScenarioError);
  EXPECT_EQ(names_in(tmp.path()), (std::vector<std::string>{"file", "home"})) << "no temporary folder either";
}

TEST(FileWriter, ChecksEveryWrite) {
  EXPECT_THROW(write_file("/dev/full", "x"), OutputError);  // the write (or the fsync) fails
  EXPECT_THROW(write_file("/nonexistent-folder/x", "x"), OutputError);
}

TEST(TrajectoryCsv, IncompleteRunEndsWithAMarkerTheCsvLoaderRefuses) {
  const test::TempDir tmp;
  Trajectory tr;
  tr.columns = {"t_s", "force_n"};
  tr.values = {0.0, 1.0, 0.5, 2.0};
  write_trajectory_csv(tmp / "partial.csv", tr, "interrupted by SIGINT at t = 0.5 s\nsecond line");
  const std::string text = test::read_text(tmp / "partial.csv");
  EXPECT_EQ(last_line(text), "# incomplete: interrupted by SIGINT at t = 0.5 s second line");
  write_trajectory_csv(tmp / "full.csv", tr);
  EXPECT_EQ(test::read_text(tmp / "full.csv"), "t_s,force_n\n0,1\n0.5,2\n");

  EXPECT_NO_THROW((void)load_scenario(tmp.write("ok.toml", "[load]\ntype = \"csv\"\nfile = \"full.csv\"\nvalue_column = \"force_n\"\n")));
  try {
    (void)load_scenario(tmp.write("bad.toml", "[load]\ntype = \"csv\"\nfile = \"partial.csv\"\nvalue_column = \"force_n\"\n"));
    ADD_FAILURE() << "an incomplete CSV was read as a table";
  } catch (const ScenarioError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("partial.csv:4:"), HasSubstr("marked incomplete")));
  }
}

// request_stop() (what the SIGINT / SIGTERM handlers call) stops a run between steps; the run
// says so, and after clear_stop() the same run is bit-identical to one never interrupted.
TEST(SimulateStop, RequestStopsTheRunAndClearingItRestoresIt) {
  const Scenario sc = load_scenario(test::paper_scenario(), {"scenario.duration_s=1"});
  const RunOutput ref = run_scenario(sc, "dobapc");
  ASSERT_TRUE(ref.result.complete);
  request_stop(SIGTERM);
  const RunOutput stopped = run_scenario(sc, "dobapc");
  EXPECT_EQ(stop_requested(), SIGTERM);
  clear_stop();
  EXPECT_FALSE(stopped.result.complete);
  EXPECT_TRUE(stopped.result.interrupted);
  EXPECT_EQ(stopped.result.end_time_s, 0.0);
  EXPECT_THAT(stopped.result.error, HasSubstr("interrupted by SIGTERM at t = 0 s"));
  const RunOutput again = run_scenario(sc, "dobapc");
  EXPECT_FALSE(again.result.interrupted);
  EXPECT_EQ(again.result.trajectory.values, ref.result.trajectory.values);
  EXPECT_EQ(again.metrics, ref.metrics);
}

// The caps on the work of one run are scenario keys: lowering one rejects a scenario the
// default accepts, raising one accepts a scenario the default rejects (both at load time).
TEST(ScenarioLimits, LoweredCapRejectsAndRaisedCapAccepts) {
  const auto p = test::paper_scenario();  // 10 s, output every 1 ms: 1e4 rows; max_step_s 1e-3: 1e4 steps
  EXPECT_NO_THROW((void)load_scenario(p, {"limits.max_output_rows=10000"}));
  auto rejects = [&](const std::vector<std::string>& sets) -> std::string {
    try {
      (void)load_scenario(p, sets);
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_THAT(rejects({"limits.max_output_rows=9999"}),
              AllOf(HasSubstr("scenario.output_period_s"), HasSubstr("at most 9999 output rows"),
                    HasSubstr("limits.max_output_rows")));
  // paper.toml: 10 s at max_step_s = 0.1 asks for 100 steps.
  EXPECT_THAT(rejects({"limits.max_steps=50"}), AllOf(HasSubstr("integrator.max_step_s"), HasSubstr("limits.max_steps")));
  EXPECT_THAT(rejects({"control.mode=\"sampled\"", "limits.max_samples=100"}),
              AllOf(HasSubstr("control.sample_period_s"), HasSubstr("limits.max_samples")));
  // Above the defaults (1e7 rows, 1e9 steps, 1e8 samples):
  EXPECT_THAT(rejects({"scenario.output_period_s=1e-7"}), HasSubstr("limits.max_output_rows"));
  EXPECT_EQ(rejects({"scenario.output_period_s=1e-7", "limits.max_output_rows=1e8"}), "accepted");
  EXPECT_THAT(rejects({"integrator.max_step_s=1e-9"}), HasSubstr("limits.max_steps"));
  EXPECT_EQ(rejects({"integrator.max_step_s=1e-9", "limits.max_steps=1e10"}), "accepted");
  EXPECT_THAT(rejects({"control.mode=\"sampled\"", "control.sample_period_s=1e-8"}), HasSubstr("limits.max_samples"));
  EXPECT_EQ(rejects({"control.mode=\"sampled\"", "control.sample_period_s=1e-8", "limits.max_samples=1e9"}), "accepted");
  // The limits themselves are checked.
  EXPECT_THAT(rejects({"limits.max_steps=0"}), HasSubstr("limits.max_steps"));
  EXPECT_THAT(rejects({"limits.max_steps=1e16"}), AllOf(HasSubstr("limits.max_steps"), HasSubstr("<= 1e+15")));
  EXPECT_THAT(rejects({"limits.max_rows=1"}), HasSubstr("max_rows"));
}

// simulate() itself holds a library user to the limits, not only the scenario loader.
TEST(ScenarioLimits, SimulateRejectsWorkBeyondTheLimits) {
  Scenario sc = load_scenario(test::paper_scenario());
  sc.sim.limits.max_output_rows = 100;
  EXPECT_THROW((void)run_scenario(sc, "pid"), std::invalid_argument);
  sc.sim.limits = WorkLimits{};
  sc.sim.limits.max_steps = 50;  // 10 s / max_step_s 0.1 = 100 steps
  EXPECT_THROW((void)run_scenario(sc, "pid"), std::invalid_argument);
  sc.sim.limits = WorkLimits{};
  EXPECT_TRUE(run_scenario(sc, "pid").result.complete);
}

// ---------------------------------------------------------------- the command

struct Child {
  pid_t pid = -1;
  fs::path out, err;
};

// Starts argv with stdout and stderr in files of dir, stdin /dev/null, SIGINT and SIGTERM at
// their defaults (a test runner may have them ignored), no shell.
Child spawn(const std::vector<std::string>& argv, const fs::path& dir, const std::string& tag,
            char** env = environ) {
  Child c;
  c.out = dir / (tag + ".out");
  c.err = dir / (tag + ".err");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, c.out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, c.err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int rc = posix_spawn(&c.pid, args[0], &fa, &attr, args.data(), env);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) c.pid = -1;
  return c;
}

// The exit status, or -signal when the child was killed by a signal.
int wait_for(const Child& c) {
  int raw = 0;
  if (waitpid(c.pid, &raw, 0) != c.pid) return -1000;
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : WIFSIGNALED(raw) ? -WTERMSIG(raw) : -1000;
}

int run_to_end(const std::vector<std::string>& argv, const fs::path& dir, const std::string& tag) {
  return wait_for(spawn(argv, dir, tag));
}

class CliOutput : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats command was not built";
  }
  // cats ARGS… under a file size limit of limit_kib (write() then fails with EFBIG; SIGXFSZ is
  // ignored so that the process sees the error instead of being killed).
  int run_with_file_limit(const std::vector<std::string>& args, int limit_blocks, const std::string& tag) {
    std::vector<std::string> argv = {"/bin/sh", "-c", "trap '' XFSZ; ulimit -f \"$0\"; exec \"$@\"",
                                     std::to_string(limit_blocks), CATS_CLI};
    argv.insert(argv.end(), args.begin(), args.end());
    return run_to_end(argv, dir_.path(), tag);
  }
  std::vector<std::string> cli(std::vector<std::string> args) const {
    args.insert(args.begin(), CATS_CLI);
    return args;
  }
  test::TempDir dir_;
  const std::string scenario_ = test::paper_scenario().string();
};

// Before: a file size limit left the old metrics.json ("complete": true) beside a new partial
// trajectory.csv.tmp, exit 4. Now: exit 4 naming the file and the reason, the previous result
// byte for byte as it was, no temporaries.
TEST_F(CliOutput, RunWriteFailureLeavesThePreviousResult) {
  const fs::path out = dir_ / "res";
  ASSERT_EQ(run_to_end(cli({"run", scenario_, "--out", out.string()}), dir_.path(), "first"), 0);
  const auto before = snapshot(out);
  ASSERT_EQ(before.size(), 3U);
  const int status = run_with_file_limit({"run", scenario_, "--controller", "dobapc", "--out", out.string()}, 64, "full");
  EXPECT_EQ(status, 4);
  EXPECT_THAT(test::read_text(dir_ / "full.err"),
              AllOf(HasSubstr("trajectory.csv: write failed: File too large"), HasSubstr("is left as it was")));
  EXPECT_THAT(test::read_text(dir_ / "full.out"), Not(HasSubstr("results in")));
  EXPECT_EQ(snapshot(out), before);
  const auto names = names_in(dir_.path());
  for (const auto& n : names) EXPECT_THAT(n, Not(HasSubstr("cats-"))) << "a temporary is left";
}

// The same for compare (several runs, tables and figures in one folder) and sweep.
TEST_F(CliOutput, CompareAndSweepWriteFailuresLeaveThePreviousResult) {
  const fs::path cmp = dir_ / "cmp";
  ASSERT_EQ(run_to_end(cli({"compare", scenario_, "--set", "scenario.duration_s=1", "--out", cmp.string()}),
                       dir_.path(), "cmp1"),
            0);
  const auto cmp_before = snapshot(cmp);
  EXPECT_EQ(run_with_file_limit({"compare", scenario_, "--set", "scenario.duration_s=2", "--out", cmp.string()}, 64,
                                "cmp2"),
            4);
  EXPECT_THAT(test::read_text(dir_ / "cmp2.err"), HasSubstr("File too large"));
  EXPECT_THAT(test::read_text(dir_ / "cmp2.out"), Not(HasSubstr("results in")));
  EXPECT_EQ(snapshot(cmp), cmp_before);

  const fs::path sw = dir_ / "sw";
  const std::vector<std::string> sweep = {"sweep", scenario_, "--set", "scenario.duration_s=0.5",
                                          "--set", "plant.damping_n_m_s=0,1,2,3", "--jobs", "1", "--out", sw.string()};
  ASSERT_EQ(run_to_end(cli(sweep), dir_.path(), "sw1"), 0);
  const auto sw_before = snapshot(sw);
  ASSERT_GT(sw_before.at("sweep.csv").size(), 1024U);
  auto sweep2 = sweep;
  sweep2[5] = "plant.damping_n_m_s=4,5,6,7";
  EXPECT_EQ(run_with_file_limit(sweep2, 1, "sw2"), 4);
  EXPECT_THAT(test::read_text(dir_ / "sw2.err"), AllOf(HasSubstr("sweep.csv"), HasSubstr("File too large")));
  EXPECT_EQ(snapshot(sw), sw_before);
  for (const auto& n : names_in(dir_.path())) EXPECT_THAT(n, Not(HasSubstr("cats-"))) << "a temporary is left";
}

// A gnuplot that fails (here a stand-in first in PATH) fails the command: exit 4 with gnuplot's
// message, the previous compare or sweep folder as it was, no temporaries. Before: compare and
// sweep exited 0 over missing or empty figures.
TEST_F(CliOutput, FailingGnuplotFailsCompareAndSweepAndLeavesThePreviousResult) {
  const fs::path cmp = dir_ / "cmp";
  const fs::path sw = dir_ / "sw";
  const std::vector<std::string> compare = {"compare", scenario_, "--set", "scenario.duration_s=0.5", "--out", cmp.string()};
  const std::vector<std::string> sweep = {"sweep", scenario_, "--set", "scenario.duration_s=0.5", "--set",
                                          "plant.damping_n_m_s=0,1", "--jobs", "1", "--out", sw.string()};
  ASSERT_EQ(run_to_end(cli(compare), dir_.path(), "c1"), 0);
  ASSERT_EQ(run_to_end(cli(sweep), dir_.path(), "s1"), 0);
  const auto cmp_before = snapshot(cmp);
  const auto sw_before = snapshot(sw);

  const fs::path bin = dir_ / "bin";
  fs::create_directories(bin);
  write_text(bin / "gnuplot", "#!/bin/sh\necho 'fake gnuplot: cannot draw' >&2\nexit 1\n");
  fs::permissions(bin / "gnuplot", fs::perms::owner_all);
  std::string path = "PATH=" + bin.string() + ":" + (std::getenv("PATH") ? std::getenv("PATH") : "/usr/bin:/bin");
  std::vector<char*> env = {path.data(), nullptr};

  auto changed = compare;
  changed[3] = "scenario.duration_s=0.6";
  EXPECT_EQ(wait_for(spawn(cli(changed), dir_.path(), "c2", env.data())), 4);
  EXPECT_THAT(test::read_text(dir_ / "c2.err"),
              AllOf(HasSubstr("figures not drawn"), HasSubstr("left as it was"), HasSubstr("fake gnuplot: cannot draw")));
  EXPECT_THAT(test::read_text(dir_ / "c2.out"), Not(HasSubstr("results in")));
  EXPECT_EQ(snapshot(cmp), cmp_before);

  auto changed_sweep = sweep;
  changed_sweep[5] = "plant.damping_n_m_s=2,3";
  EXPECT_EQ(wait_for(spawn(cli(changed_sweep), dir_.path(), "s2", env.data())), 4);
  EXPECT_THAT(test::read_text(dir_ / "s2.err"),
              AllOf(HasSubstr("plot not drawn"), HasSubstr("left as it was"), HasSubstr("fake gnuplot: cannot draw")));
  EXPECT_EQ(snapshot(sw), sw_before);
  for (const auto& n : names_in(dir_.path())) EXPECT_THAT(n, Not(HasSubstr("cats-"))) << "a temporary is left";
}

TEST_F(CliOutput, RefusesToReplaceAFolderThatIsNotACatsResult) {
  const fs::path out = dir_ / "mine";
  fs::create_directories(out);
  write_text(out / "notes.txt", "mine");
  EXPECT_EQ(run_to_end(cli({"run", scenario_, "--out", out.string()}), dir_.path(), "r"), 2);
  EXPECT_THAT(test::read_text(dir_ / "r.err"), AllOf(HasSubstr("not a cats result"), HasSubstr(out.string())));
  EXPECT_EQ(snapshot(out).size(), 1U);
}

// A run long enough to be interrupted: 1e5 s of the paper scenario (~2 min), output every 10 ms.
std::vector<std::string> long_run(const std::string& scenario, const fs::path& out) {
  return {CATS_CLI, "run", scenario, "--set", "scenario.duration_s=100000", "--set", "scenario.output_period_s=0.01",
          "--progress-interval-s", "0.05", "--out", out.string()};
}

// Waits until the child's stderr shows a progress line (it is simulating), at most 60 s.
bool wait_for_progress(const Child& c) {
  for (int i = 0; i < 600; ++i) {
    if (test::read_text(c.err).find("cats: progress") != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

class CliSignal : public CliOutput, public ::testing::WithParamInterface<int> {};

// Before: SIGINT / SIGTERM killed cats (status: killed by the signal) and nothing was written.
// Now: the run stops, exit 128 + the signal, and the partial result is on disk, marked
// incomplete in metrics.json and in the last line of trajectory.csv; no temporaries.
TEST_P(CliSignal, StopsTheRunAndWritesAPartialResultMarkedIncomplete) {
  const int sig = GetParam();
  const fs::path out = dir_ / "long";
  const Child c = spawn(long_run(scenario_, out), dir_.path(), "long");
  ASSERT_GT(c.pid, 0);
  ASSERT_TRUE(wait_for_progress(c)) << test::read_text(c.err);
  ASSERT_EQ(::kill(c.pid, sig), 0);
  EXPECT_EQ(wait_for(c), 128 + sig);
  const std::string name = sig == SIGINT ? "SIGINT" : "SIGTERM";
  const std::string err = test::read_text(c.err);
  EXPECT_THAT(err, AllOf(HasSubstr("interrupted by " + name), HasSubstr("marked incomplete")));
  EXPECT_THAT(test::read_text(c.out), HasSubstr("INTERRUPTED"));
  const auto j = nlohmann::json::parse(test::read_text(out / "metrics.json"));
  EXPECT_FALSE(j.at("complete").get<bool>());
  EXPECT_TRUE(j.at("interrupted").get<bool>());
  EXPECT_THAT(j.at("error").get<std::string>(), HasSubstr("interrupted by " + name + " at t = "));
  const double end = j.at("end_time_s").get<double>();
  EXPECT_GT(end, 0.0);
  EXPECT_LT(end, 100000.0);
  const std::string csv = test::read_text(out / "trajectory.csv");
  EXPECT_THAT(last_line(csv), StartsWith("# incomplete: interrupted by " + name + " at t = "));
  EXPECT_EQ(test::read_text(out / std::string(kResultMarker)), "cats run\n");
  for (const auto& n : names_in(dir_.path())) EXPECT_THAT(n, Not(HasSubstr("cats-"))) << "a temporary is left";
}

INSTANTIATE_TEST_SUITE_P(Signals, CliSignal, ::testing::Values(SIGINT, SIGTERM),
                         [](const auto& p) { return p.param == SIGINT ? "SIGINT" : "SIGTERM"; });

// A sweep stopped by SIGINT: exit 130 and sweep.csv marked incomplete in its last line.
TEST_F(CliOutput, InterruptedSweepIsMarkedIncomplete) {
  const fs::path out = dir_ / "sw";
  const Child c = spawn(cli({"sweep", scenario_, "--set", "scenario.duration_s=100000", "--set",
                             "scenario.output_period_s=0.01", "--set", "plant.damping_n_m_s=0,1", "--controllers",
                             "pid", "--jobs", "2", "--progress-interval-s", "0.05", "--out", out.string()}),
                        dir_.path(), "sw");
  ASSERT_GT(c.pid, 0);
  // A sweep's progress counts finished runs, and none finishes here: give it time to start.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ASSERT_EQ(::kill(c.pid, SIGINT), 0);
  EXPECT_EQ(wait_for(c), 130) << test::read_text(c.err);
  const std::string csv = test::read_text(out / "sweep.csv");
  EXPECT_THAT(last_line(csv), StartsWith("# incomplete: interrupted by SIGINT; 0 of 2 runs complete"));
  EXPECT_FALSE(fs::exists(out / "sweep.svg"));
}

// Off a terminal a long run prints progress lines; a short one none (the default interval is 5 s).
TEST_F(CliOutput, ProgressLinesWhenStderrIsNotATerminal) {
  const fs::path out = dir_ / "p";
  ASSERT_EQ(run_to_end(cli({"run", scenario_, "--set", "scenario.duration_s=300", "--set",
                            "scenario.output_period_s=0.01", "--progress-interval-s", "0.02", "--out", out.string()}),
                       dir_.path(), "p"),
            0);
  const std::string err = test::read_text(dir_ / "p.err");
  std::size_t lines = 0;
  for (std::size_t at = err.find("cats: progress paper pid t="); at != std::string::npos;
       at = err.find("cats: progress paper pid t=", at + 1)) {
    ++lines;
  }
  EXPECT_GE(lines, 2U) << err;
  EXPECT_THAT(err, AllOf(HasSubstr("/300 s "), HasSubstr("% elapsed "), HasSubstr(" eta ")));
  ASSERT_EQ(run_to_end(cli({"run", scenario_, "--out", out.string()}), dir_.path(), "q"), 0);
  EXPECT_EQ(test::read_text(dir_ / "q.err"), "");
  ASSERT_EQ(run_to_end(cli({"run", scenario_, "--set", "scenario.duration_s=300", "--progress-interval-s", "0",
                            "--out", out.string()}),
                       dir_.path(), "r"),
            0);
  EXPECT_EQ(test::read_text(dir_ / "r.err"), "");
}

// A lowered cap is an invalid input: exit 2, the key named, nothing written.
TEST_F(CliOutput, LoweredCapExitsTwoAndWritesNothing) {
  const fs::path out = dir_ / "capped";
  EXPECT_EQ(run_to_end(cli({"run", scenario_, "--set", "limits.max_output_rows=1000", "--out", out.string()}),
                       dir_.path(), "c"),
            2);
  EXPECT_THAT(test::read_text(dir_ / "c.err"),
              AllOf(HasSubstr("scenario.output_period_s"), HasSubstr("limits.max_output_rows"), HasSubstr("1e+04")));
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(run_to_end(cli({"run", scenario_, "--set", "limits.max_output_rows=10000", "--out", out.string()}),
                       dir_.path(), "d"),
            0);
}

}  // namespace
}  // namespace cats
