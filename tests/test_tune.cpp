// cats tune: the optimiser finds known optima and keeps its bounds, its result is a function of the
// problem and the seed only (not of --jobs), bad --gain input is refused, and tuned.toml loads back
// as an overlay with the exact values.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>

#include "cats/control/pid.hpp"
#include "cats/tune.hpp"
#include "support.hpp"

namespace cats {
namespace {

using ::testing::HasSubstr;

// The first-order plant ẋ = −a·x + b·u from x(0) = 1 under u = −k·x: x(t) = e^{−(a + b·k)·t}, and
// the quadratic cost J(k) = ∫(x² + ρ·u²) dt = (1 + ρ·k²) / (2·(a + b·k)) for a + b·k > 0. Its
// minimiser solves ρ·b·k² + 2·ρ·a·k − b = 0: k* = (−a + √(a² + b²/ρ)) / b, the LQR gain (the
// scalar Riccati equation). Unstable gains fail a "spec" by how far the pole is on the right.
struct FirstOrder {
  double a = 1.0, b = 2.0, rho = 0.1;
  [[nodiscard]] double best_k() const { return (-a + std::sqrt(a * a + b * b / rho)) / b; }
  [[nodiscard]] CaseScore score(double k) const {
    const double pole = a + b * k;
    if (pole <= 0.0) return {1.0 - pole, 0.0};
    return {0.0, (1.0 + rho * k * k) / (2.0 * pole)};
  }
};

TuneSettings settings(std::size_t budget, std::uint64_t seed = 1, unsigned jobs = 1) {
  TuneSettings s;
  s.budget = budget;
  s.seed = seed;
  s.jobs = jobs;
  s.local_xtol = 1e-8;
  return s;
}

TEST(Tune, FindsTheLqrGainOfAFirstOrderPlant) {
  const FirstOrder plant;
  const std::vector<TuneGain> gains = {{"pid.kp_v_per_m", 0.01, 100.0, true}};
  for (const LocalMethod local : {LocalMethod::sbplx, LocalMethod::bobyqa}) {
    TuneSettings s = settings(200);
    s.local = local;
    const TuneResult r = tune(gains, 1, [&](std::size_t, std::span<const double> v) { return plant.score(v[0]); }, s);
    ASSERT_EQ(r.best.size(), 1u);
    EXPECT_NEAR(r.best[0], plant.best_k(), 1e-4 * plant.best_k()) << enum_name(local_method_names(), local);
    const double c = plant.score(plant.best_k()).cost;
    EXPECT_NEAR(r.best_objective, c / (1.0 + c), 1e-9);
    EXPECT_LE(r.history.size(), 200u);
  }
}

// Two gains, one per factor: J = J1(k) + (m − 3)², optimum (k*, 3).
TEST(Tune, FindsTheOptimumOfTwoGains) {
  const FirstOrder plant;
  const std::vector<TuneGain> gains = {{"pid.kp_v_per_m", 0.01, 100.0, true}, {"pid.ki_v_per_m_s", 0.0, 10.0, false}};
  const TuneResult r = tune(
      gains, 1,
      [&](std::size_t, std::span<const double> v) {
        CaseScore s = plant.score(v[0]);
        s.cost += (v[1] - 3.0) * (v[1] - 3.0);
        return s;
      },
      settings(300));
  EXPECT_NEAR(r.best[0], plant.best_k(), 1e-3 * plant.best_k());
  EXPECT_NEAR(r.best[1], 3.0, 1e-3);
}

// Robust over cases: plants b = 1 … 4; the worst case of J_b(k) over b, and its median.
TEST(Tune, TheWorstCaseIsTheMaximumOverTheCasesAndTheQuantileInterpolates) {
  std::vector<FirstOrder> plants(4);
  for (std::size_t i = 0; i < plants.size(); ++i) plants[i].b = 1.0 + static_cast<double>(i);
  const CaseFn f = [&](std::size_t i, std::span<const double> v) { return plants[i].score(v[0]); };
  const std::vector<double> k = {1.5};
  std::vector<double> j;
  for (const auto& p : plants) {
    const double c = p.score(k[0]).cost;
    j.push_back(c / (1.0 + c));
  }
  std::sort(j.begin(), j.end());
  TuneSettings s = settings(10);
  EXPECT_DOUBLE_EQ(evaluate_point(plants.size(), f, k, s).objective, j.back());
  s.quantile = 0.5;
  EXPECT_DOUBLE_EQ(evaluate_point(plants.size(), f, k, s).objective, 0.5 * (j[1] + j[2]));  // type 7, h = 1.5
  // A failing case dominates every passing one.
  const CaseFn g = [&](std::size_t i, std::span<const double> v) {
    return i == 2 ? CaseScore{0.25, 0.0} : plants[i].score(v[0]);
  };
  s.quantile = 1.0;
  const TuneEvaluation e = evaluate_point(plants.size(), g, k, s);
  EXPECT_DOUBLE_EQ(e.objective, 1.25);
  EXPECT_EQ(e.passing, 3u);
  EXPECT_DOUBLE_EQ(e.worst_violation, 0.25);
}

TEST(Tune, KeepsToItsBoundsAndStopsAtTheBoundWhenTheOptimumIsOutside) {
  const FirstOrder plant;  // k* = 2.70, outside [0.05, 1]
  const std::vector<TuneGain> gains = {{"pid.kp_v_per_m", 0.05, 1.0, false}};
  const TuneResult r = tune(gains, 1, [&](std::size_t, std::span<const double> v) { return plant.score(v[0]); },
                            settings(80));
  for (const TuneEvaluation& e : r.history) {
    EXPECT_GE(e.values[0], 0.05);
    EXPECT_LE(e.values[0], 1.0);
  }
  EXPECT_NEAR(r.best[0], 1.0, 1e-6);
  // The ends map exactly, log or not.
  const TuneGain g{"pid.kp_v_per_m", 3.0, 7.0e4, true};
  EXPECT_EQ(g.value(0.0), 3.0);
  EXPECT_EQ(g.value(1.0), 7.0e4);
  EXPECT_NEAR(g.value(0.5), std::sqrt(3.0 * 7.0e4), 1e-9 * 7.0e4);
  EXPECT_NEAR(g.coordinate(g.value(0.3)), 0.3, 1e-12);
}

TEST(Tune, IsReproducibleForASeedAndIndependentOfJobs) {
  std::vector<FirstOrder> plants(5);
  for (std::size_t i = 0; i < plants.size(); ++i) plants[i].a = 0.5 + 0.3 * static_cast<double>(i);
  const CaseFn f = [&](std::size_t i, std::span<const double> v) {
    CaseScore s = plants[i].score(v[0]);
    s.cost += 0.01 * (v[1] - 1.0) * (v[1] - 1.0);
    return s;
  };
  const std::vector<TuneGain> gains = {{"pid.kp_v_per_m", 0.01, 100.0, true}, {"pid.ki_v_per_m_s", 0.0, 5.0, false}};
  const TuneResult one = tune(gains, plants.size(), f, settings(60, 7, 1));
  const TuneResult four = tune(gains, plants.size(), f, settings(60, 7, 4));
  const TuneResult again = tune(gains, plants.size(), f, settings(60, 7, 1));
  const TuneResult other = tune(gains, plants.size(), f, settings(60, 8, 1));
  ASSERT_EQ(one.history.size(), four.history.size());
  ASSERT_EQ(one.history.size(), again.history.size());
  for (std::size_t i = 0; i < one.history.size(); ++i) {
    EXPECT_EQ(one.history[i].values, four.history[i].values) << "evaluation " << i + 1;
    EXPECT_EQ(one.history[i].objective, four.history[i].objective);
    EXPECT_EQ(one.history[i].values, again.history[i].values);
  }
  EXPECT_EQ(one.best, four.best);
  EXPECT_NE(one.history[5].values, other.history[5].values) << "the seed changes the global stage's points";
}

TEST(Tune, TheBudgetSplitsIntoAGlobalAndALocalStage) {
  const FirstOrder plant;
  const std::vector<TuneGain> gains = {{"pid.kp_v_per_m", 0.01, 100.0, true}};
  TuneSettings s = settings(50);
  s.global_fraction = 0.4;
  const TuneResult r = tune(gains, 1, [&](std::size_t, std::span<const double> v) { return plant.score(v[0]); }, s);
  ASSERT_GE(r.history.size(), 21u);
  for (std::size_t i = 0; i < 20; ++i) EXPECT_EQ(r.history[i].stage, "global");
  EXPECT_EQ(r.history[20].stage, "local");
  for (std::size_t i = 1; i < r.history.size(); ++i) {
    EXPECT_LE(r.history[i].best_objective, r.history[i - 1].best_objective);
  }
}

TEST(Tune, TheCaseObjectivePutsTheViolationFirst) {
  EXPECT_DOUBLE_EQ(case_objective({0.0, 3.0}), 0.75);
  EXPECT_DOUBLE_EQ(case_objective({0.5, 0.0}), 1.5);
  EXPECT_LT(case_objective({0.0, 1e300}), case_objective({1e-12, 0.0}));
}

TEST(TuneInput, BadGainsAreInputErrors) {
  EXPECT_THROW((void)parse_gain("pid.no_such_key=1:2", "pid"), UnknownKeyError);
  EXPECT_THROW((void)parse_gain("discretisation=1:2", "pid"), UnknownKeyError);  // not a number key
  EXPECT_THROW((void)parse_gain("dobapc.alpha=1:2", "pid"), UnknownKeyError);    // another controller's
  EXPECT_THROW((void)parse_gain("kp_v_per_m=1:2", "no_such_controller"), ScenarioError);
  auto message = [](const std::string& text) {
    try {
      (void)parse_gain(text, "pid");
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message("kp_v_per_m=5:2"), HasSubstr("expected LO < HI"));
  EXPECT_THAT(message("kp_v_per_m=2:2"), HasSubstr("expected LO < HI"));
  EXPECT_THAT(message("kp_v_per_m=-1:2"), HasSubstr("outside the key's range"));
  EXPECT_THAT(message("kd_v_s_per_m=0:1e8"), HasSubstr("outside the key's range"));
  EXPECT_THAT(message("kp_v_per_m=0:10:log"), HasSubstr("LO > 0"));
  EXPECT_THAT(message("kp_v_per_m=1"), HasSubstr("expected pid.kp_v_per_m=LO:HI"));
  EXPECT_THAT(message("kp_v_per_m=1:2:lin"), HasSubstr("expected pid.kp_v_per_m=LO:HI"));
  EXPECT_THAT(message("kp_v_per_m=a:2"), HasSubstr("finite numbers"));
  EXPECT_THAT(message("kp_v_per_m=1:inf"), HasSubstr("finite numbers"));
  EXPECT_THAT(message("=1:2"), HasSubstr("expected KEY=LO:HI"));
  EXPECT_THAT(message("no_such=1:2"), HasSubstr("pid.kp_v_per_m"));  // lists the keys
  // Good ones, with and without the section, and a sub-table of a controller's section.
  const TuneGain g = parse_gain("kp_v_per_m=10:1e4:log", "pid");
  EXPECT_EQ(g.key, "pid.kp_v_per_m");
  EXPECT_EQ(g.lo, 10.0);
  EXPECT_EQ(g.hi, 1e4);
  EXPECT_TRUE(g.log);
  EXPECT_EQ(parse_gain("pid.ki_v_per_m_s=0:1e6", "pid").key, "pid.ki_v_per_m_s");
  EXPECT_EQ(parse_gain("model.bulk_modulus_pa=5e8:2e9", "dobapc").key, "dobapc.model.bulk_modulus_pa");
}

TEST(TuneInput, BadSettingsAreInputErrors) {
  const std::vector<TuneGain> gains = {{"pid.kp_v_per_m", 0.0, 1.0, false}};
  const CaseFn f = [](std::size_t, std::span<const double>) { return CaseScore{}; };
  TuneSettings s;
  s.budget = 1;
  EXPECT_THROW((void)tune(gains, 1, f, s), ScenarioError);
  s = {};
  s.quantile = 1.5;
  EXPECT_THROW((void)tune(gains, 1, f, s), ScenarioError);
  s = {};
  EXPECT_THROW((void)tune({}, 1, f, s), ScenarioError);
}

TEST(TuneOverlay, TunedTomlLoadsBackExactlyAsAnOverlay) {
  test::TempDir dir;
  const std::vector<TuneGain> gains = {{"pid.kp_v_per_m", 0.0, 1e4, false}, {"pid.ki_v_per_m_s", 1.0, 1e6, true},
                                       {"dobapc.model.bulk_modulus_pa", 5e8, 2e9, false}};
  const std::vector<double> values = {1234.5678901234567, 3000.0, 7.123456789e8};
  const auto file = dir.write("tuned.toml", overlay_toml(gains, values, {"a header"}));
  const Scenario sc = load_scenario(test::paper_scenario(), {}, {file});
  EXPECT_EQ(sc.params<PidParams>("pid").kp_v_per_m, values[0]);
  EXPECT_EQ(sc.params<PidParams>("pid").ki_v_per_m_s, values[1]);
  EXPECT_EQ(sc.params<PidParams>("pid").kd_v_s_per_m, load_scenario(test::paper_scenario()).params<PidParams>("pid").kd_v_s_per_m);
  // --set still wins over the overlay.
  EXPECT_EQ(load_scenario(test::paper_scenario(), {"pid.kp_v_per_m=5"}, {file}).params<PidParams>("pid").kp_v_per_m, 5.0);
}

TEST(TuneOverlay, AnErrorInAnOverlayNamesItsFileAndLine) {
  test::TempDir dir;
  const auto bad = dir.write("bad.toml", "# tuned\n[pid]\nkp_v_per_m = -5.0\n");
  const auto unknown = dir.write("unknown.toml", "[pid]\n\nkp = 5.0\n");
  const auto section = dir.write("section.toml", "[pdi]\nkp_v_per_m = 5.0\n");
  auto message = [](const std::filesystem::path& overlay) {
    try {
      (void)load_scenario(test::paper_scenario(), {}, {overlay});
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message(bad), HasSubstr(bad.string() + ":3: pid.kp_v_per_m"));
  EXPECT_THAT(message(unknown), HasSubstr(unknown.string() + ":3"));
  EXPECT_THAT(message(section), HasSubstr(section.string() + ":1"));
  EXPECT_THAT(message(dir / "missing.toml"), HasSubstr("missing.toml"));
}

// The simulator end to end: a short scenario at two sample periods, a small budget; the
// histories with 1 and 2 threads are the same, and the best point lies within the bounds.
TEST(TuneSimulation, TheHistoryDoesNotDependOnJobs) {
  const std::vector<TuneCase> cases =
      make_tune_cases({test::paper_scenario()},
                      {{"scenario.duration_s", {"0.4"}}, {"control.mode", {"sampled"}},
                       {"control.sample_period_s", {"1e-3", "2e-3"}}},
                      {});
  ASSERT_EQ(cases.size(), 2u);
  EXPECT_THAT(cases[1].label, HasSubstr("control.sample_period_s=2e-3"));
  const std::vector<TuneGain> gains = {parse_gain("kp_v_per_m=100:1e4:log", "pid"), parse_gain("ki_v_per_m_s=0:1e5", "pid")};
  const CaseFn f = [&](std::size_t i, std::span<const double> v) {
    return run_case(cases[i], "pid", gains, v, CostWeights{}).score;
  };
  const TuneResult one = tune(gains, cases.size(), f, settings(8, 3, 1));
  const TuneResult two = tune(gains, cases.size(), f, settings(8, 3, 2));
  ASSERT_EQ(one.history.size(), two.history.size());
  for (std::size_t i = 0; i < one.history.size(); ++i) {
    EXPECT_EQ(one.history[i].values, two.history[i].values);
    EXPECT_EQ(one.history[i].objective, two.history[i].objective);
  }
  // The objective is what the runs say: the best point's runs give it back.
  const std::vector<CaseRun> runs = run_cases(cases, "pid", gains, one.best, CostWeights{}, 2);
  std::vector<CaseScore> scores;
  for (const auto& r : runs) scores.push_back(r.score);
  EXPECT_EQ(aggregate(scores, 1.0).objective, one.best_objective);
  EXPECT_GE(one.best[0], 100.0);
  EXPECT_LE(one.best[0], 1e4);
}

}  // namespace
}  // namespace cats

namespace cats {
namespace {

int run_cats(const std::string& args, const test::TempDir& dir) {
  const std::string cmd = test::shell_quote(CATS_CLI) + " " + args + " >" + test::shell_quote((dir / "out.txt").string()) +
                          " 2>" + test::shell_quote((dir / "err.txt").string()) + " </dev/null";
  const int raw = std::system(cmd.c_str());
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

TEST(TuneCli, WritesAnOverlayThatRunLoadsAndRefusesBadInputWritingNothing) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats command was not built";
  test::TempDir dir;
  const std::string scenario = test::shell_quote(test::paper_scenario().string());
  const auto out = dir / "tune";
  const std::string common = "tune " + scenario + " --controller pid --set scenario.duration_s=0.4 --no-figures --jobs 2";
  ASSERT_EQ(run_cats(common + " --gain kp_v_per_m=100:1e4:log --gain kd_v_s_per_m=0:200 --budget 6 --out " +
                         test::shell_quote(out.string()), dir), 0)
      << test::read_text(dir / "err.txt");
  const std::string history = test::read_text(out / "history.csv");
  EXPECT_EQ(std::count(history.begin(), history.end(), '\n'), 7) << history;  // header + 6 evaluations
  EXPECT_THAT(test::read_text(out / "before_after.md"), HasSubstr("| paper.toml |"));
  EXPECT_THAT(test::read_text(out / "before_after.csv"), HasSubstr("\"paper.toml\",after,"));
  const auto tuned = out / "tuned.toml";
  EXPECT_THAT(test::read_text(tuned), HasSubstr("[pid]\nkp_v_per_m = "));
  const Scenario sc = load_scenario(test::paper_scenario(), {}, {tuned});
  EXPECT_GE(sc.params<PidParams>("pid").kp_v_per_m, 100.0);
  EXPECT_LE(sc.params<PidParams>("pid").kd_v_s_per_m, 200.0);
  EXPECT_EQ(run_cats("run " + scenario + " --controller pid --set scenario.duration_s=0.4 --overlay " +
                         test::shell_quote(tuned.string()) + " --out " + test::shell_quote((dir / "run").string()), dir),
            0)
      << test::read_text(dir / "err.txt");

  // Input errors: exit 2, and nothing written.
  const auto none = dir / "none";
  for (const std::string gain : {"kq_v_per_m=1:2", "kp_v_per_m=2:1", "kp_v_per_m=-1:2", "kp_v_per_m=0:1:log",
                                 "discretisation=1:2", "dobapc.alpha=1:2"}) {
    EXPECT_EQ(run_cats(common + " --gain " + gain + " --budget 4 --out " + test::shell_quote(none.string()), dir), 2)
        << gain;
    EXPECT_THAT(test::read_text(dir / "err.txt"), HasSubstr("--gain " + gain)) << gain;
    EXPECT_FALSE(std::filesystem::exists(none)) << gain;
  }
  EXPECT_EQ(run_cats(common + " --gain kp_v_per_m=1:2 --set control.no_such_key=1,2 --out " +
                         test::shell_quote(none.string()), dir), 2);
  EXPECT_FALSE(std::filesystem::exists(none));
}

}  // namespace
}  // namespace cats
