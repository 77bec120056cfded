// Untrusted input (issue 8, items 3–6): scenario and CSV files that are not what they claim,
// values out of their physical range, values that look like the wrong unit, and bytes that the
// TOML parser cannot be trusted with. Each rejection names file, line, key, expected and got.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cats/scenario/scenario.hpp"
#include "support.hpp"

namespace cats {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

std::string rejection(const std::filesystem::path& file, const std::vector<std::string>& overrides = {}) {
  try {
    (void)load_scenario(file, overrides);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << file << " was accepted";
  return {};
}

struct CliResult {
  int status = -1;
  std::string err;
};

// Runs `cats args...` in folder cwd, without a shell; stdout and stderr go to files of cwd.
CliResult run_cli(const std::vector<std::string>& args, const std::filesystem::path& cwd) {
  const std::filesystem::path err = cwd / "stderr.txt";
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(cwd.c_str()) != 0) ::_exit(127);
    const int out_fd = ::open("stdout.txt", O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err_fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in_fd = ::open("/dev/null", O_RDONLY);
    if (out_fd < 0 || err_fd < 0 || in_fd < 0) ::_exit(127);
    ::dup2(in_fd, 0);
    ::dup2(out_fd, 1);
    ::dup2(err_fd, 2);
    std::vector<std::string> all = {CATS_CLI};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int raw = 0;
  ::waitpid(pid, &raw, 0);
  CliResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.err = test::read_text(err);
  return r;
}

class Input : public ::testing::Test {
 protected:
  std::string reject(const std::string& text, const std::vector<std::string>& overrides = {}) {
    return rejection(dir_.write("bad.toml", text), overrides);
  }
  test::TempDir dir_;
};

// ---- item 3: paths ----

// `name = "../../escaped"` made the default folder results/../../escaped, outside results/.
TEST_F(Input, ScenarioNameThatLeavesResultsIsRejected) {
  for (const std::string name : {"../../escaped", "/tmp/abs", "a/b", "..", ".", "", ".hidden", "a\\\\b", "tab\\there"}) {
    EXPECT_THAT(reject("[scenario]\nname = \"" + name + "\"\n"),
                AllOf(HasSubstr("bad.toml:2:"), HasSubstr("scenario.name"), HasSubstr("a folder name for results/<name>/"),
                      HasSubstr("no '/'"), HasSubstr("got \"")))
        << name;
  }
  EXPECT_THAT(reject("[scenario]\nname = \"" + std::string(101, 'x') + "\"\n"), HasSubstr("it is 101 bytes long"));
  // What a name may hold besides: anything a folder name can.
  EXPECT_EQ(load_scenario(dir_.write("ok.toml", "[scenario]\nname = \"Prüfstand 2 (x$y)\"\n")).name, "Prüfstand 2 (x$y)");
}

TEST_F(Input, NameFromTheFileStemIsMadeAFolderName) {
  EXPECT_EQ(load_scenario(dir_.write(".hidden.toml", "")).name, "_.hidden");
  EXPECT_EQ(load_scenario(dir_.write("my run.toml", "")).name, "my run");
  EXPECT_EQ(scenario_name_problem("paper"), "");
}

TEST_F(Input, CliRejectsAnEscapingNameAndWritesNothing) {
  std::filesystem::create_directories(dir_ / "a" / "b");
  const auto file = dir_.write("a/b/bad.toml", "[scenario]\nname = \"../../escaped\"\nduration_s = 0.01\n");
  const CliResult r = run_cli({"run", file.string()}, dir_ / "a" / "b");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_THAT(r.err, AllOf(HasSubstr("bad.toml:2:"), HasSubstr("scenario.name"), HasSubstr("folder name")));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "a" / "escaped"));  // results/../../escaped from a/b
  EXPECT_FALSE(std::filesystem::exists(dir_ / "a" / "b" / "results"));
}

TEST_F(Input, SymlinkLoopIsAnInputError) {
  std::filesystem::create_symlink(dir_ / "b.toml", dir_ / "a.toml");
  std::filesystem::create_symlink(dir_ / "a.toml", dir_ / "b.toml");
  EXPECT_THAT(rejection(dir_ / "a.toml"), AllOf(HasSubstr("a.toml: scenario file"), HasSubstr("symbolic links")));
  const CliResult r = run_cli({"run", (dir_ / "a.toml").string(), "--out", (dir_ / "out").string()}, dir_.path());
  EXPECT_EQ(r.status, 2) << r.err;  // was 4 (a filesystem_error)
  EXPECT_THAT(r.err, HasSubstr("symbolic links"));
}

TEST_F(Input, DirectoryAndDeviceSayWhatTheyAre) {
  EXPECT_THAT(rejection(dir_.path()), HasSubstr("scenario file is a directory"));
  EXPECT_THAT(rejection("/dev/null"), HasSubstr("/dev/null: scenario file is not a regular file (it is a character device)"));
  const CliResult r = run_cli({"run", "/dev/null", "--out", (dir_ / "out").string()}, dir_.path());
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("not a regular file"));
  EXPECT_THAT(rejection(dir_ / "nope.toml"), HasSubstr("no such scenario file"));
}

TEST_F(Input, ScenarioFileSizeIsCapped) {
  const auto big = dir_.write("big.toml", "# padding\n");
  std::filesystem::resize_file(big, (std::uintmax_t{1} << 20) + 1);
  EXPECT_THAT(rejection(big), AllOf(HasSubstr("big.toml: scenario file is too large: 1048577 bytes"),
                                    HasSubstr("limit of 1 MiB")));
}

std::string csv_scenario(const std::string& file) {
  return "[load]\ntype = \"csv\"\nfile = \"" + file + "\"\nvalue_column = \"force_n\"\n";
}

// The CSV loader used to read /dev/zero until memory ran out and to block on a FIFO.
TEST_F(Input, CsvMustBeARegularFile) {
  EXPECT_THAT(reject(csv_scenario("/dev/zero")),
              AllOf(HasSubstr("bad.toml:3:"), HasSubstr("load.file"), HasSubstr("/dev/zero: CSV file is not a regular file")));
  ASSERT_EQ(::mkfifo((dir_ / "pipe.csv").c_str(), 0600), 0);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THAT(reject(csv_scenario("pipe.csv")), AllOf(HasSubstr("load.file"), HasSubstr("(it is a FIFO)")));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  std::filesystem::create_directories(dir_ / "folder.csv");
  EXPECT_THAT(reject(csv_scenario("folder.csv")), HasSubstr("CSV file is a directory"));
}

TEST_F(Input, CsvSizeIsCappedAndTheLimitIsNamed) {
  const auto big = dir_.write("big.csv", "t_s,force_n\n0,1\n");
  std::filesystem::resize_file(big, (std::uintmax_t{64} << 20) + 1);
  EXPECT_THAT(reject(csv_scenario("big.csv")),
              AllOf(HasSubstr("load.file"), HasSubstr("big.csv: CSV file is too large: 67108865 bytes"),
                    HasSubstr("limit of 64 MiB")));
}

// ---- item 4: every key has a physical range ----

TEST_F(Input, ValuesBeyondTheirPhysicalRangeAreRejected) {
  EXPECT_THAT(reject("[plant]\ninertia_kg_m2 = 1e300\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.inertia_kg_m2"), HasSubstr("<= 1e+20"), HasSubstr("got 1e+300")));
  EXPECT_THAT(reject("[integrator]\nrel_tol = 1e300\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("integrator.rel_tol"), HasSubstr(">= 1e-15 and <= 0.1"),
                    HasSubstr("got 1e+300")));
  EXPECT_THAT(reject("[reference]\ntype = \"sine\"\namplitude_m = 1e-3\nfrequency_hz = 1e300\n"),
              AllOf(HasSubstr("bad.toml:4:"), HasSubstr("reference.frequency_hz"), HasSubstr("<= 10000"),
                    HasSubstr("got 1e+300")));
  EXPECT_THAT(reject("[rig.servo_valve]\nnatural_frequency_hz = 1e300\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("rig.servo_valve.natural_frequency_hz"), HasSubstr("got 1e+300")));
  EXPECT_THAT(reject("[pid]\nkp_v_per_m = 1e300\n"), AllOf(HasSubstr("pid.kp_v_per_m"), HasSubstr("<= 1e+10")));
  EXPECT_THAT(reject("[dobapc]\nalpha = 1e300\n"), AllOf(HasSubstr("dobapc.alpha"), HasSubstr("<= 1e+07")));
  EXPECT_THAT(reject("[load]\ntype = \"table\"\ntime_s = [0, 1]\nvalue_n = [0, 1e300]\n"),
              AllOf(HasSubstr("bad.toml:4:"), HasSubstr("load.value_n"), HasSubstr("got 1e+300 (entry 1)")));
  EXPECT_THAT(reject("[control]\ncommand_limit_v = 1e300\n"), HasSubstr("control.command_limit_v"));
}

TEST_F(Input, IntegerAbove2To53IsReportedAsItselfNotNan) {
  const std::string m = reject("[pid]\nkp_v_per_m = 9007199254740993\n");
  EXPECT_THAT(m, AllOf(HasSubstr("bad.toml:2:"), HasSubstr("pid.kp_v_per_m"), HasSubstr("<= 1e+10"),
                       HasSubstr("got 9007199254740993")));
  EXPECT_THAT(m, Not(HasSubstr("nan")));
  EXPECT_THAT(reject("[scenario]\nseed = 9007199254740993\n"),
              AllOf(HasSubstr("scenario.seed"), HasSubstr("an integer in [0, 9007199254740992]"),
                    HasSubstr("got 9007199254740993 (integer out of range)")));
  EXPECT_EQ(load_scenario(dir_.write("ok.toml", "[scenario]\nseed = 9007199254740992\n")).seed, 9007199254740992u);
}

// --set 'plant.inertia_kg_m2=1\n[foo]\nx=1' used to load, with [foo] dropped in silence.
TEST_F(Input, OneSetIsOneValue) {
  const auto paper = test::paper_scenario();
  EXPECT_THAT(rejection(paper, {"plant.inertia_kg_m2=1\n[foo]\nx=1"}),
              AllOf(HasSubstr("--set plant.inertia_kg_m2"), HasSubstr("a single value on one line"), HasSubstr("line break")));
  EXPECT_THAT(rejection(paper, {"plant.inertia_kg_m2=1\r[foo]"}), HasSubstr("line break"));
  // A bare word is a string and is never parsed again, quotes included.
  EXPECT_EQ(load_scenario(paper, {"scenario.description=a\" b = \"c"}).description, "a\" b = \"c");
  EXPECT_EQ(load_scenario(paper, {"scenario.description=N·m"}).description, "N·m");
  EXPECT_EQ(load_scenario(paper, {"scenario.description=\"N·m\""}).description, "N·m");
  EXPECT_THAT(rejection(paper, {"scenario.description=\xC3\x28"}), HasSubstr("not valid UTF-8"));
  const CliResult r = run_cli({"run", paper.string(), "--set", "plant.inertia_kg_m2=1\n[foo]\nx=1", "--out",
                               (dir_ / "out").string()}, dir_.path());
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out"));
}

TEST_F(Input, CsvWithByteOrderMarkAndQuotedHeaderIsRead) {
  dir_.write("bom.csv", "\xEF\xBB\xBF\"t_s\",\"force_n\"\r\n0,1\r\n\"2\",\"3\"\r\n");
  const Scenario sc = load_scenario(dir_.write("s.toml", csv_scenario("bom.csv")));
  EXPECT_DOUBLE_EQ(sc.load_force_n.eval(1.0).value, 2.0);
}

TEST_F(Input, CsvWithNegativeTimeIsRejectedAsTablesAre) {
  dir_.write("neg.csv", "t_s,force_n\n-1,0\n0,1\n");
  EXPECT_THAT(reject(csv_scenario("neg.csv")),
              AllOf(HasSubstr("bad.toml:3:"), HasSubstr("load.file"), HasSubstr("neg.csv:2:"), HasSubstr("column 't_s'"),
                    HasSubstr("expected a time >= 0"), HasSubstr("got -1")));
  EXPECT_THAT(reject("[load]\ntype = \"table\"\ntime_s = [-1, 0]\nvalue_n = [0, 1]\n"),
              AllOf(HasSubstr("load.time_s"), HasSubstr(">= 0")));
}

TEST_F(Input, SemicolonSeparatedCsvGetsADelimiterHint) {
  dir_.write("semi.csv", "t_s;force_n\n0;1\n");
  EXPECT_THAT(reject(csv_scenario("semi.csv")),
              AllOf(HasSubstr("semi.csv:1:"), HasSubstr("no column 't_s'"), HasSubstr("';' but no ','"),
                    HasSubstr("comma-separated")));
}

TEST_F(Input, MissingCsvNamesThePathThatWasTried) {
  std::filesystem::create_directories(dir_ / "sub");
  const std::string m = rejection(dir_.write("sub/s.toml", csv_scenario("data/gone.csv")));
  EXPECT_THAT(m, AllOf(HasSubstr("s.toml:3:"), HasSubstr("load.file"), HasSubstr("no such CSV file"),
                       HasSubstr((dir_ / "sub" / "data" / "gone.csv").string())));
  // Relative to the scenario even when the scenario is named relative to the working folder.
  const CliResult r = run_cli({"run", "sub/s.toml", "--out", "out"}, dir_.path());
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_THAT(r.err, AllOf(HasSubstr("sub/data/gone.csv: no such CSV file (tried "),
                           HasSubstr((dir_ / "sub" / "data" / "gone.csv").string() + ")")));
}

TEST(InputShipped, EveryShippedScenarioLoadsWithoutWarnings) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(CATS_SOURCE_DIR) / "scenarios")) {
    if (e.path().extension() != ".toml") continue;
    ++n;
    const Scenario sc = load_scenario(e.path());
    EXPECT_TRUE(sc.warnings.empty()) << e.path() << ": " << sc.warnings.front();
  }
  EXPECT_GE(n, 6);
}

// ---- item 5: plausibility ----

TEST_F(Input, PressuresBelowOneBarWarn) {
  const Scenario sc = load_scenario(dir_.write("w.toml", "[plant]\npassive_pressure_pa = 5\n\n[initial]\np1_pa = 5\n"));
  ASSERT_EQ(sc.warnings.size(), 2u);
  EXPECT_THAT(sc.warnings[0], AllOf(HasSubstr("w.toml:2:"), HasSubstr("plant.passive_pressure_pa"), HasSubstr("5 Pa"),
                                    HasSubstr("below 1 bar"), HasSubstr("bar given in Pa")));
  EXPECT_THAT(sc.warnings[1], AllOf(HasSubstr("w.toml:5:"), HasSubstr("initial.p1_pa"), HasSubstr("below 1 bar")));
  EXPECT_TRUE(load_scenario(dir_.write("ok.toml", "[plant]\npassive_pressure_pa = 5e5\n")).warnings.empty());
}

// The same check where the other pressures of a scenario are: the controller's model and the
// rig's relief valve (the tank pressure, 0 in Table 1, is a gauge value and is not checked).
TEST_F(Input, ModelAndReliefPressuresBelowOneBarWarn) {
  const Scenario sc = load_scenario(dir_.write(
      "w.toml", "[plant]\nmodel = \"rig\"\n[dobapc.model]\npassive_pressure_pa = 5\n"
                "[rig.circuit]\nrelief_cracking_pressure_pa = 4.8\nrelief_full_open_pressure_pa = 5.5\n"));
  ASSERT_EQ(sc.warnings.size(), 3u);
  EXPECT_THAT(sc.warnings[0], AllOf(HasSubstr("w.toml:4:"), HasSubstr("dobapc.model.passive_pressure_pa"), HasSubstr("below 1 bar")));
  EXPECT_THAT(sc.warnings[1], AllOf(HasSubstr("w.toml:6:"), HasSubstr("rig.circuit.relief_cracking_pressure_pa"),
                                    HasSubstr("4.8 Pa is below 1 bar")));
  EXPECT_THAT(sc.warnings[2], AllOf(HasSubstr("w.toml:7:"), HasSubstr("rig.circuit.relief_full_open_pressure_pa")));
  EXPECT_TRUE(load_scenario(dir_.write("plain.toml", "[plant]\ntank_pressure_pa = 0\n")).warnings.empty());
}

TEST_F(Input, SensorRangeThatDoesNotCoverTheWorkingRangeWarns) {
  const auto plc = std::filesystem::path(CATS_SOURCE_DIR) / "scenarios" / "paper-plc.toml";
  const Scenario sc = load_scenario(plc, {"sensors.pressure_range_max_pa=400"});
  ASSERT_EQ(sc.warnings.size(), 1u);
  EXPECT_THAT(sc.warnings[0], AllOf(HasSubstr("paper-plc.toml (--set)"), HasSubstr("sensors.pressure_range_max_pa"),
                                    HasSubstr("[0, 400] Pa does not cover [Pt, Ps] = [0, 25000000] Pa")));
  EXPECT_THAT(load_scenario(plc, {"sensors.pressure_range_min_pa=1e6"}).warnings.at(0),
              HasSubstr("sensors.pressure_range_min_pa"));
}

TEST_F(Input, WarningsReachStderrAndMetricsJson) {
  const auto file = dir_.write("w.toml", "[scenario]\nduration_s = 0.01\n[plant]\npassive_pressure_pa = 5\n");
  const CliResult r = run_cli({"run", file.string(), "--out", "out"}, dir_.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.err, AllOf(HasSubstr("cats: warning: "), HasSubstr("w.toml:4: plant.passive_pressure_pa")));
  const auto j = nlohmann::json::parse(test::read_text(dir_ / "out" / "metrics.json"));
  ASSERT_TRUE(j.contains("warnings"));
  ASSERT_EQ(j["warnings"].size(), 1u);
  EXPECT_THAT(j["warnings"][0].get<std::string>(), HasSubstr("plant.passive_pressure_pa"));
}

// supply_pressure_pa = 250 used to blame passive_pressure_pa (5e5, the default, is above it).
TEST_F(Input, TheKeyOutOfRangeIsTheOneBlamed) {
  EXPECT_THAT(reject("[plant]\nsupply_pressure_pa = 250\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.supply_pressure_pa"), HasSubstr(">= 100000"),
                    HasSubstr("got 250"), Not(HasSubstr("passive"))));
  EXPECT_THAT(reject("[plant]\nsupply_pressure_pa = 3e5\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.supply_pressure_pa"),
                    HasSubstr("at least passive_pressure_pa = 500000 Pa (its default)")));
  EXPECT_THAT(reject("[plant]\nsupply_pressure_pa = 3e5\npassive_pressure_pa = 4e5\n"),
              AllOf(HasSubstr("bad.toml:3:"), HasSubstr("plant.passive_pressure_pa"), HasSubstr("within [Pt, Ps]")));
  EXPECT_THAT(reject("[plant]\ntank_pressure_pa = 1e6\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.tank_pressure_pa"), HasSubstr("at most passive_pressure_pa")));
}

// ---- item 6: bytes toml++ 3.3.0 cannot be trusted with ----

// C2 B7 ("·") outside a string reached an "unreachable" branch in toml++ 3.3.0's
// is_non_ascii_horizontal_whitespace (undefined behaviour; it happened to answer exit 2).
TEST_F(Input, NonAsciiOutsideStringsIsRejectedBeforeParsing) {
  EXPECT_THAT(reject("\xC2\xB7"), AllOf(HasSubstr("bad.toml:1:1: non-ASCII byte 0xC2 outside a string or comment")));
  EXPECT_THAT(reject("[plant]\ninertia_kg_m2 = 1 \xC2\xB7\n"), HasSubstr("bad.toml:2:19: non-ASCII byte 0xC2"));
  EXPECT_THAT(reject("[plant]\ninertia_kg_m2\xC2\xA0= 1\n"), HasSubstr("bad.toml:2:14:"));
  EXPECT_THAT(reject("a = \"x\" \xC2\xB7\n"), HasSubstr("bad.toml:1:9:"));  // after the string closed
  const CliResult r = run_cli({"run", dir_.write("dot.toml", "\xC2\xB7").string(), "--out", "out"}, dir_.path());
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("dot.toml:1:1:"));
}

// "[#" (a table header that begins with a comment sign) failed an assertion in toml++ 3.3.0's
// parse_key (found by tests/fuzz in a Debug build; Release answered with a syntax error).
TEST_F(Input, ATableHeaderThatDoesNotBeginWithAKeyIsRejectedBeforeParsing) {
  const std::string why = "a table header must begin with a key";
  EXPECT_THAT(reject("[#"), HasSubstr("bad.toml:1:2: " + why));
  EXPECT_THAT(reject("[plant]\ninertia_kg_m2 = 1 # c\n  [[ #\n"), HasSubstr("bad.toml:3:6: " + why));
  EXPECT_THAT(reject("[ ]\n"), HasSubstr("bad.toml:1:3: " + why));
  // Arrays are values, not headers: a '[' after '=' or inside an array, on any line, passes.
  // They reach the loader, which then names the first unknown key.
  EXPECT_THAT(reject("a = [ # c\n  [ # d\n 1], [#e\n2]]\n[t]\nb = [[1]]\n"),
              AllOf(Not(HasSubstr(why)), HasSubstr("unknown")));
  EXPECT_THAT(reject("s = \"\"\"\n[#\"\"\"\n['x']\n[\"y\"]\n[ -a ]\n[[_b]]\n"),
              AllOf(Not(HasSubstr(why)), HasSubstr("unknown")));
}

// a=6'·' reached toml++ 3.3.0's "unreachable" branch too: its number lookahead ran past the
// quote (tests/fuzz). A quote inside or directly after a number, a sign or a date is rejected first.
TEST_F(Input, AQuoteDirectlyAfterANumberIsRejectedBeforeParsing) {
  const std::string why = "a quote inside or directly after a value";
  EXPECT_THAT(reject("a=6'\xC2\xB7'"), HasSubstr("bad.toml:1:4: " + why));
  EXPECT_THAT(reject("[plant]\ninertia_kg_m2 = 1e4\"x\"\n"), HasSubstr("bad.toml:2:20: " + why));
  EXPECT_THAT(reject("a = [1, -'x']"), HasSubstr("bad.toml:1:10: " + why));
  EXPECT_THAT(reject("a = 1979-05-27 07:32'x'"), HasSubstr("bad.toml:1:21: " + why));
  EXPECT_THAT(reject("a = [[6['x']]]"), HasSubstr("bad.toml:1:9: " + why));
  EXPECT_THAT(reject("a = 6{'x'}"), HasSubstr("bad.toml:1:7: " + why));
  // A string after a number and a separator, or a quoted part of a dotted key, is not one.
  EXPECT_THAT(reject("a = [6, 'x', 1979-05-27 'y']\n1.'z' = 2\n"), Not(HasSubstr(why)));
}

TEST_F(Input, Utf8InsideStringsAndCommentsStillLoads) {
  const Scenario sc = load_scenario(dir_.write(
      "u.toml", "# Prüfstand: torque in N·m\n[scenario]\ndescription = \"2 MN·m, x_d = 0.5 mm·sin(2π·f·t)\"  # µm\n"
                "name = 'Prüfstand'\n"));
  EXPECT_EQ(sc.description, "2 MN·m, x_d = 0.5 mm·sin(2π·f·t)");
  EXPECT_EQ(sc.name, "Prüfstand");
  // A quoted key may be non-ASCII too: it passes the guard and is then an unknown key.
  EXPECT_THAT(reject("[plant]\n\"schlüssel\" = 1\n"), AllOf(HasSubstr("bad.toml:2:"), HasSubstr("unknown key 'schlüssel'")));
}

TEST_F(Input, Utf8InMultilineStringsWithQuotesAndEscapesLoads) {
  const Scenario sc = load_scenario(dir_.write(
      "m.toml", "[scenario]\ndescription = \"\"\"a \\\"·\\\" \"\"·\"\"\"\"\nname = '''N·m''''\n"));
  EXPECT_EQ(sc.description, "a \"·\" \"\"·\"");
  EXPECT_EQ(sc.name, "N·m'");
}

TEST_F(Input, MalformedUtf8IsRejectedEvenInComments) {
  EXPECT_THAT(reject("# \xC3\x28\n"), HasSubstr("bad.toml:1:3: invalid UTF-8 (byte 0xC3)"));
  EXPECT_THAT(reject("a = \"\xED\xA0\x80\"\n"), HasSubstr("bad.toml:1:6: invalid UTF-8"));  // a surrogate
  EXPECT_THAT(reject("a = \"\xC0\xAF\"\n"), HasSubstr("invalid UTF-8"));                   // overlong '/'
  EXPECT_THAT(reject("a = \"\xF4\x90\x80\x80\"\n"), HasSubstr("invalid UTF-8"));           // above U+10FFFF
}

}  // namespace
}  // namespace cats
