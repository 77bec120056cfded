// The spec (docs/spec.md): each limit detects its own violation on a synthetic trajectory, the
// loader reads [spec] (numbers, "off", errors with file and line), and real runs the machine
// would reject fail it while passing on position.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <numbers>
#include <string>

#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/spec.hpp"
#include "support.hpp"

namespace cats {
namespace {

using Fn = std::function<double(double)>;

struct Synthetic {
  Fn error = [](double) { return 0.0; };
  Fn u = [](double) { return 0.0; };
  Fn p1 = [](double) { return 5e6; };
  Fn p2 = [](double) { return 5e5; };
};

// 10 s at dt, columns as simulate() writes them.
Trajectory make(const Synthetic& s, double dt = 1e-3, double t_end = 10.0) {
  Trajectory tr;
  tr.columns = {"t_s", "xd_m", "x_m", "v_mps", "p1_pa", "p2_pa", "u_v", "load_torque_nm", "error_m"};
  const auto n = static_cast<int>(std::lround(t_end / dt));
  for (int k = 0; k <= n; ++k) {
    const double t = k * dt;
    for (double v : {t, 0.0, s.error(t), 0.0, s.p1(t), s.p2(t), s.u(t), 0.0, s.error(t)}) tr.values.push_back(v);
  }
  return tr;
}

SimulationSettings sampled(double ts) {
  SimulationSettings st;
  st.mode = ControlMode::sampled;
  st.sample_period_s = ts;
  return st;
}

SpecContext context() {
  SpecContext c;
  c.tank_pressure_pa = 0.0;
  c.supply_pressure_pa = 2.5e7;
  c.duration_s = 10.0;
  c.end_time_s = 10.0;
  return c;
}

SpecResult judge(const Synthetic& s, const SimulationSettings& st = sampled(1e-3), const SpecLimits& lim = {},
                 double dt = 1e-3) {
  const Trajectory tr = make(s, dt);
  return evaluate_spec(tr, compute_metrics(tr, kBaseColumns, st), st, lim, context());
}

bool violates(const SpecResult& r, const std::string& key) {
  for (const SpecViolation& v : r.violations) {
    if (v.key == key) return true;
  }
  return false;
}

double value_of(const SpecResult& r, const std::string& key) {
  for (const SpecViolation& v : r.violations) {
    if (v.key == key) return v.value;
  }
  return std::nan("");
}

TEST(Spec, AQuietRunPasses) {
  Synthetic s;
  s.error = [](double t) { return 1e-5 * std::sin(t); };
  s.u = [](double t) { return 0.5 * std::sin(t); };
  const SpecResult r = judge(s);
  EXPECT_TRUE(r.pass) << violated_keys(r);
  EXPECT_EQ(r.violation, 0.0);
}

// Each key alone: a trajectory that breaks exactly that limit is caught on that key only, the
// reported value is the one computed in closed form, and the violation measure is (v − l)/l.
TEST(Spec, ErrorAfterSettleIsJudgedFromTheSettleTimeOn) {
  Synthetic s;
  s.error = [](double t) { return t < 0.3 ? 1e-3 : 6e-5; };  // rms 1e-3·√0.03 ≈ 1.7e-4 too: switch it off
  SpecLimits lim;
  lim.rms_error_m.reset();
  const SpecResult r = judge(s, sampled(1e-3), lim);
  ASSERT_EQ(r.violations.size(), 1u) << violated_keys(r);
  EXPECT_EQ(r.violations[0].key, "max_abs_error_after_settle_m");
  EXPECT_DOUBLE_EQ(r.violations[0].value, 6e-5);
  EXPECT_NEAR(r.violation, 6e-5 / 5e-5 - 1.0, 1e-12);
  lim.settle_time_s = 0.1;  // the transient is now inside the judged window
  EXPECT_DOUBLE_EQ(value_of(judge(s, sampled(1e-3), lim), "max_abs_error_after_settle_m"), 1e-3);
}

TEST(Spec, RmsError) {
  Synthetic s;
  s.error = [](double t) { return t < 0.3 ? 4e-4 : 1e-5; };  // settled error within 5e-5, RMS above
  const SpecResult r = judge(s);
  ASSERT_EQ(violated_keys(r), "rms_error_m");
  EXPECT_NEAR(value_of(r, "rms_error_m"), std::sqrt((300 * 1.6e-7 + 9701 * 1e-10) / 10001.0), 1e-12);
}

TEST(Spec, MaxAbsU) {
  Synthetic s;
  s.u = [](double t) { return std::abs(t - 5.0) < 1e-6 ? 12.0 : 0.0; };  // one sample at 12 V
  SpecLimits lim;
  const SpecResult r = judge(s, sampled(1e-3), lim);
  EXPECT_EQ(violated_keys(r), "max_abs_u_v");
  EXPECT_DOUBLE_EQ(value_of(r, "max_abs_u_v"), 12.0);
}

TEST(Spec, RmsU) {
  Synthetic s;
  s.u = [](double) { return -6.0; };  // constant: no chatter, never at ±10 V
  const SpecResult r = judge(s);
  EXPECT_EQ(violated_keys(r), "rms_u_v");
  EXPECT_NEAR(r.violation, 6.0 / 5.0 - 1.0, 1e-12);
}

TEST(Spec, SaturatedFraction) {
  Synthetic s;
  s.u = [](double t) { return t >= 4.0 && t < 4.2 ? 10.0 : 0.0; };  // 2 % of the time at the limit
  const SpecResult r = judge(s);
  EXPECT_EQ(violated_keys(r), "saturated_fraction");
  EXPECT_NEAR(value_of(r, "saturated_fraction"), 0.02, 1e-9);
}

TEST(Spec, TotalVariationOfUPerSecond) {
  // ±2.45 V alternating every 1 ms sample: Δu = 4.9 V per sample, 4900 V/s, above 4000, while
  // RMS u (2.45 V) and RMS Δu per sample (4.9 V) stay within their limits.
  Synthetic s;
  s.u = [](double t) { return (std::lround(t / 1e-3) % 2 ? 1.0 : -1.0) * 2.45; };
  const SpecResult r = judge(s);
  EXPECT_EQ(violated_keys(r), "u_variation_v_per_s");
  EXPECT_NEAR(value_of(r, "u_variation_v_per_s"), 4.9 / 1e-3, 1e-6);
  // The same command in continuous mode breaks the same limit (the variation applies to both).
  SimulationSettings cont;
  EXPECT_TRUE(violates(judge(s, cont), "u_variation_v_per_s"));
}

TEST(Spec, RmsDuPerSampleInSampledModeOnly) {
  // ±3 V every 2 ms at Ts = 2 ms, logged every 1 ms: Δu = 6 V once per sample, RMS 6 V per sample;
  // its variation is 3000 V/s (< 4000) and RMS u 3 V (< 5): only the per-sample key breaks.
  Synthetic s;
  s.u = [](double t) { return (static_cast<long>(std::floor(t / 2e-3 + 1e-9)) % 2 ? 1.0 : -1.0) * 3.0; };
  const SpecResult r = judge(s, sampled(2e-3));
  EXPECT_EQ(violated_keys(r), "rms_du_per_sample_v");
  EXPECT_NEAR(value_of(r, "rms_du_per_sample_v"), 6.0, 1e-3);
  // Continuous mode has no samples: the key does not apply.
  SimulationSettings cont;
  EXPECT_TRUE(judge(s, cont).pass) << violated_keys(judge(s, cont));
}

TEST(Spec, ChamberPressuresWithinTankAndSupply) {
  Synthetic s;
  s.p2 = [](double t) { return t > 2.0 && t < 2.5 ? -3e5 : 5e5; };  // 3 bar below the tank
  SpecResult r = judge(s);
  EXPECT_EQ(violated_keys(r), "pressure_excursion_pa");
  EXPECT_DOUBLE_EQ(value_of(r, "pressure_excursion_pa"), 3e5);
  EXPECT_NEAR(r.violation, 3e5 / 2.5e7, 1e-15);  // scaled by Ps − Pt
  s.p2 = [](double) { return 5e5; };
  s.p1 = [](double t) { return t > 2.0 && t < 2.5 ? 2.6e7 : 5e6; };  // 1 bar above the supply
  r = judge(s);
  EXPECT_EQ(violated_keys(r), "pressure_excursion_pa");
  EXPECT_DOUBLE_EQ(value_of(r, "pressure_excursion_pa"), 1e6);
}

TEST(Spec, OffDisablesAKeyAndAnIncompleteRunFails) {
  Synthetic s;
  s.u = [](double) { return -6.0; };
  SpecLimits lim;
  lim.rms_u_v.reset();
  EXPECT_TRUE(judge(s, sampled(1e-3), lim).pass);

  const Trajectory tr = make(Synthetic{}, 1e-3, 4.0);
  SpecContext c = context();
  c.complete = false;
  c.end_time_s = 4.0;
  const SimulationSettings st = sampled(1e-3);
  const SpecResult r = evaluate_spec(tr, compute_metrics(tr, kBaseColumns, st), st, SpecLimits{}, c);
  EXPECT_FALSE(r.pass);
  EXPECT_EQ(violated_keys(r), "complete");
  EXPECT_NEAR(r.violation, 1.6, 1e-12);  // 1 + the 60 % not simulated
}

TEST(Spec, ViolationGrowsContinuouslyWithTheExcess) {
  double last = 0.0;
  for (double level : {5.0, 5.5, 6.0, 7.0}) {
    Synthetic s;
    s.u = [level](double) { return level; };
    const SpecResult r = judge(s);
    EXPECT_NEAR(r.violation, level / 5.0 - 1.0, 1e-12);
    EXPECT_GE(r.violation, last);
    last = r.violation;
  }
}

TEST(Spec, ValidateReportsEveryBadLimit) {
  SpecLimits lim;
  lim.settle_time_s = -1.0;
  lim.rms_u_v = 0.0;
  lim.saturated_fraction = std::nan("");
  lim.pressure_excursion_pa = 0.0;  // allowed: no excursion at all
  const auto problems = lim.validate();
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_EQ(problems[0].key, "settle_time_s");
  EXPECT_EQ(problems[1].key, "rms_u_v");
  EXPECT_EQ(problems[2].key, "saturated_fraction");
}

// ---- the loader ----

TEST(SpecLoader, NumbersOffAndDefaults) {
  test::TempDir dir;
  const auto file = dir.write("s.toml", "[spec]\nsettle_time_s = 0.5\nrms_u_v = 3.0\nu_variation_v_per_s = \"off\"\n");
  const Scenario sc = load_scenario(file);
  EXPECT_EQ(sc.spec.settle_time_s, 0.5);
  EXPECT_EQ(sc.spec.rms_u_v, 3.0);
  EXPECT_FALSE(sc.spec.u_variation_v_per_s.has_value());
  EXPECT_EQ(sc.spec.max_abs_error_after_settle_m, 5e-5);  // default kept
  const Scenario over = load_scenario(file, {"spec.saturated_fraction=off", "spec.pressure_excursion_pa=0"});
  EXPECT_FALSE(over.spec.saturated_fraction.has_value());
  EXPECT_EQ(over.spec.pressure_excursion_pa, 0.0);
}

TEST(SpecLoader, BadValuesNameFileLineAndKey) {
  test::TempDir dir;
  auto expect_error = [&](const std::string& text, const std::string& part) {
    const auto file = dir.write("bad.toml", text);
    try {
      (void)load_scenario(file);
      ADD_FAILURE() << "loaded: " << text;
    } catch (const ScenarioError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("bad.toml:2"), std::string::npos) << what;
      EXPECT_NE(what.find(part), std::string::npos) << what;
    }
  };
  expect_error("[spec]\nrms_u_v = \"none\"\n", "spec.rms_u_v: expected a finite number > 0 and <= 1e+15 or \"off\", got \"none\"");
  expect_error("[spec]\nrms_u_v = 0\n", "spec.rms_u_v: expected a finite number > 0");
  expect_error("[spec]\npressure_excursion_pa = -1\n", "spec.pressure_excursion_pa: expected a finite number >= 0");
  expect_error("[spec]\nrms_u = 1\n", "unknown key 'rms_u'");
}

// ---- real runs ----

RunOutput run(const std::string& scenario, const std::string& controller, const std::vector<std::string>& sets = {}) {
  return run_scenario(load_scenario(std::filesystem::path(CATS_SOURCE_DIR) / "scenarios" / scenario, sets), controller);
}

TEST(SpecRuns, PaperDobapcPassesAndPaperPidFailsOnSettledError) {
  const RunOutput dob = run("paper.toml", "dobapc");
  EXPECT_TRUE(dob.spec.pass) << violated_keys(dob.spec);
  const RunOutput pid = run("paper.toml", "pid");
  EXPECT_FALSE(pid.spec.pass);
  EXPECT_NEAR(value_of(pid.spec, "max_abs_error_after_settle_m"), 1.37e-4, 0.01e-4);
}

// dobapc with zoh at Ts = 3 and 3.5 ms on the PLC: within ±0.05 mm, but u is a saturated limit
// cycle (docs/sampling.md): it fails on saturation and on the per-sample chatter.
TEST(SpecRuns, PlcZohAtThreeMillisecondsFailsOnSaturationAndChatter) {
  for (const char* ts : {"3e-3", "3.5e-3"}) {
    const RunOutput r = run("paper-plc.toml", "dobapc", {std::string("control.sample_period_s=") + ts});
    ASSERT_TRUE(r.result.complete);
    EXPECT_LT(metric(r.metrics, "max_abs_error_after_0p3s_m"), 5e-5) << ts;
    EXPECT_FALSE(violates(r.spec, "max_abs_error_after_settle_m")) << ts;
    EXPECT_TRUE(violates(r.spec, "saturated_fraction")) << ts;
    EXPECT_TRUE(violates(r.spec, "rms_du_per_sample_v")) << ts;
  }
  // The scenario as shipped (Ts = 1 ms) passes: the chatter limits sit above its sensor noise.
  const RunOutput base = run("paper-plc.toml", "dobapc");
  EXPECT_TRUE(base.spec.pass) << violated_keys(base.spec);
}

// Forward-Euler dobapc with ideal sampling at 0.85 and 0.9 ms: a Nyquist-rate limit cycle
// between −10 V and about +2 V while x stays within 0.05 mm.
TEST(SpecRuns, PlcEulerIdealSamplingNearNyquistFailsOnSaturationAndChatter) {
  const std::vector<std::string> ideal = {"dobapc.discretisation=euler", "control.delay_samples=0", "control.dac_bits=0",
                                          "sensors.displacement_resolution_m=0", "sensors.displacement_noise_m=0",
                                          "sensors.velocity_noise_mps=0", "sensors.pressure_adc_bits=0",
                                          "sensors.pressure_noise_pa=0"};
  for (const char* ts : {"8.5e-4", "9e-4"}) {
    std::vector<std::string> sets = ideal;
    sets.push_back(std::string("control.sample_period_s=") + ts);
    const RunOutput r = run("paper-plc.toml", "dobapc", sets);
    ASSERT_TRUE(r.result.complete);
    EXPECT_FALSE(violates(r.spec, "max_abs_error_after_settle_m")) << ts;
    EXPECT_TRUE(violates(r.spec, "saturated_fraction")) << ts;
    EXPECT_TRUE(violates(r.spec, "u_variation_v_per_s")) << ts;
    EXPECT_TRUE(violates(r.spec, "rms_du_per_sample_v")) << ts;
  }
  std::vector<std::string> sets = ideal;
  sets.emplace_back("control.sample_period_s=8.4e-4");  // linearly stable: no limit cycle
  EXPECT_TRUE(run("paper-plc.toml", "dobapc", sets).spec.pass);
}

// ---- the command line ----


// `cats args…`, stdout in dir/out.txt; returns the exit status.
int cats_cli(const std::vector<std::string>& args, const test::TempDir& dir) {
  std::string cmd = test::shell_quote(CATS_CLI);
  for (const auto& a : args) cmd.append(" ").append(test::shell_quote(a));
  cmd.append(" >").append(test::shell_quote((dir / "out.txt").string())).append(" 2>").append(test::shell_quote((dir / "err.txt").string()));
  cmd.append(" </dev/null");
  const int raw = std::system(cmd.c_str());
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

TEST(SpecCli, SweepRequirePassExitsFiveAndMarksEachRun) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats command was not built";
  test::TempDir dir;
  const std::string sc = test::paper_scenario().string();
  const std::vector<std::string> sweep = {"sweep", sc, "--set", "control.command_limit_v=10", "--controllers", "pid,dobapc",
                                          "--no-figures", "--out", (dir / "s").string()};
  ASSERT_EQ(cats_cli(sweep, dir), 0) << test::read_text(dir / "err.txt");  // PID fails the spec, but not asked
  std::vector<std::string> strict = sweep;
  strict.emplace_back("--require-pass");
  EXPECT_EQ(cats_cli(strict, dir), 5) << test::read_text(dir / "err.txt");
  EXPECT_NE(test::read_text(dir / "err.txt").find("1 of 2 runs fail the spec"), std::string::npos);
  const std::string csv = test::read_text(dir / "s" / "sweep.csv");
  EXPECT_NE(csv.find(",spec_pass,spec_violation,spec_violations,wall_time_s\n"), std::string::npos);
  EXPECT_NE(csv.find(",false,"), std::string::npos);
  EXPECT_NE(csv.find("max_abs_error_after_settle_m;rms_error_m"), std::string::npos);
  const std::string md = test::read_text(dir / "s" / "summary.md");
  EXPECT_NE(md.find("**fail** (1 of 1: max_abs_error_after_settle_m, rms_error_m)"), std::string::npos) << md;
  EXPECT_NE(md.find(" pass |"), std::string::npos) << md;
  // With the settled-error and RMS limits off, PID passes too: exit 0.
  strict.insert(strict.end(), {"--set", "spec.max_abs_error_after_settle_m=off", "--set", "spec.rms_error_m=off"});
  EXPECT_EQ(cats_cli(strict, dir), 0) << test::read_text(dir / "err.txt");
}

TEST(SpecCli, CompareShowsTheVerdictAndMetricsJsonCarriesIt) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats command was not built";
  test::TempDir dir;
  ASSERT_EQ(cats_cli({"compare", test::paper_scenario().string(), "--no-figures", "--out", (dir / "c").string()}, dir), 0);
  const std::string out = test::read_text(dir / "out.txt");
  EXPECT_NE(out.find("FAIL (2)"), std::string::npos) << out;
  EXPECT_NE(out.find("pid fails the spec: max_abs_error_after_settle_m 0.0001375 > 5e-05, rms_error_m 6.572e-05 > 5e-05"),
            std::string::npos) << out;
  EXPECT_NE(out.find("pass"), std::string::npos) << out;
  const std::string pid = test::read_text(dir / "c" / "pid" / "metrics.json");
  EXPECT_NE(pid.find("\"spec\": {\n    \"pass\": false,"), std::string::npos) << pid;
  EXPECT_NE(pid.find("\"key\": \"max_abs_error_after_settle_m\",\n        \"limit\": 5e-05,"), std::string::npos) << pid;
  const std::string dob = test::read_text(dir / "c" / "dobapc" / "metrics.json");
  EXPECT_NE(dob.find("\"pass\": true,\n    \"violations\": [],\n    \"violation\": 0.0"), std::string::npos) << dob;
}

}  // namespace
}  // namespace cats
