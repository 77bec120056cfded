// Monte Carlo in `cats sweep` (docs/montecarlo.md): the draws follow their distributions, LHS fills
// every stratum once, Wilson intervals match published values, rows do not depend on --jobs, the
// printed rerun command reproduces the worst run, a drawn plant key leaves the controller's model
// alone, and a bad distribution is an input error naming the key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cats/control/dobapc.hpp"
#include "cats/montecarlo.hpp"
#include "cats/sweep.hpp"
#include "support.hpp"

namespace cats {
namespace {

namespace fs = std::filesystem;

// Kolmogorov–Smirnov: D = sup |F_n(x) − F(x)| of sorted xs against F.
double ks_statistic(std::vector<double> xs, const Distribution& f) {
  std::sort(xs.begin(), xs.end());
  const double n = static_cast<double>(xs.size());
  double d = 0.0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double F = f.cdf(xs[i]);
    d = std::max({d, static_cast<double>(i + 1) / n - F, F - static_cast<double>(i) / n});
  }
  return d;
}

// The asymptotic critical value of D at alpha = 0.001: sqrt(−ln(alpha/2)/2)/sqrt(n) = 1.9495/sqrt(n)
// (0.0195 for n = 10000; the asymptotic form is within 1 % of the exact one for n ≥ 100).
double ks_critical_0p001(std::size_t n) { return std::sqrt(-std::log(0.001 / 2.0) / 2.0) / std::sqrt(static_cast<double>(n)); }

std::vector<double> column(const std::vector<std::vector<double>>& draws, std::size_t k) {
  std::vector<double> out;
  for (const auto& r : draws) out.push_back(r[k]);
  return out;
}

const std::vector<std::string> kDistributions = {
    "x.a=uniform(2, 5)",          "x.b=normal(1e9, 1e8)",          "x.c=truncnormal(0, 1, -0.5, 2)",
    "x.d=truncnormal(0, 1, 1.5, 4)",  // entirely in the upper tail: the reflected branch
    "x.e=lognormal(0.3, 0.5)"};

MonteCarloSpec spec_of(const std::vector<std::string>& keys, std::uint64_t runs, bool lhs, std::uint64_t seed = 7) {
  MonteCarloSpec mc;
  for (const auto& k : keys) mc.keys.push_back(parse_sampled_key(k));
  mc.runs = runs;
  mc.lhs = lhs;
  mc.seed = seed;
  return mc;
}

// The same distribution moved by a tenth of its spread: a test that cannot reject this has no power.
Distribution shifted(Distribution d) {
  // (a truncated normal moves with its bounds: inside a far tail, moving mu alone barely changes the shape)
  const bool bounded = d.kind == DistributionKind::uniform || d.kind == DistributionKind::truncnormal;
  const std::array<double, 2> s = d.support();
  const double shift = 0.1 * (bounded ? s[1] - s[0] : d.p[1]);
  d.p[0] += shift;
  if (d.kind == DistributionKind::uniform) d.p[1] += shift;
  if (d.kind == DistributionKind::truncnormal) d.p[2] += shift, d.p[3] += shift;
  return d;
}

TEST(MonteCarlo, DrawsFollowTheirDistributionsByKolmogorovSmirnov) {
  constexpr std::size_t n = 10000;
  for (const bool lhs : {false, true}) {
    const MonteCarloSpec mc = spec_of(kDistributions, n, lhs);
    const auto draws = draw_samples(mc);
    ASSERT_EQ(draws.size(), n);
    for (std::size_t k = 0; k < mc.keys.size(); ++k) {
      const Distribution& f = mc.keys[k].dist;
      const auto xs = column(draws, k);
      const auto [lo, hi] = f.support();
      for (double x : xs) ASSERT_TRUE(x >= lo && x <= hi) << f.text() << ": " << x;
      const double d = ks_statistic(xs, f);
      EXPECT_LT(d, ks_critical_0p001(n)) << f.text() << (lhs ? " (LHS)" : "") << ", seed 7: D = " << d;
      EXPECT_GT(ks_statistic(xs, shifted(f)), ks_critical_0p001(n)) << f.text() << ": the test has no power";
    }
  }
}

TEST(MonteCarlo, TheNormalQuantileIsAccurateToRoundOff) {
  EXPECT_NEAR(standard_normal_quantile(0.975), 1.959963984540054, 1e-14);
  EXPECT_EQ(standard_normal_quantile(0.5), 0.0);
  EXPECT_NEAR(standard_normal_quantile(1e-10), -6.361340902404056, 1e-12);
  EXPECT_NEAR(standard_normal_quantile(0.8413447460685429), 1.0, 1e-14);  // Φ(1)
  for (double u = 1e-6; u < 1.0; u += 0.0137) {
    EXPECT_NEAR(standard_normal_cdf(standard_normal_quantile(u)), u, 4e-16 * std::max(1.0, u / (1.0 - u))) << u;
  }
}

TEST(MonteCarlo, LatinHypercubePutsExactlyOneDrawInEachStratumOfEveryKey) {
  constexpr std::size_t n = 1000;
  const MonteCarloSpec mc = spec_of({"x.u=uniform(0, 1)", "x.n=normal(3, 2)", "x.l=lognormal(0, 1)"}, n, true);
  const auto draws = draw_samples(mc);
  std::vector<std::vector<std::size_t>> strata(mc.keys.size());
  for (std::size_t k = 0; k < mc.keys.size(); ++k) {
    std::set<std::size_t> seen;
    for (const auto& r : draws) {
      const auto s = static_cast<std::size_t>(std::floor(mc.keys[k].dist.cdf(r[k]) * static_cast<double>(n)));
      strata[k].push_back(s);
      seen.insert(s);
    }
    EXPECT_EQ(seen.size(), n) << mc.keys[k].dist.text();
    EXPECT_EQ(*seen.rbegin(), n - 1);
  }
  EXPECT_NE(strata[0], strata[1]);  // each key its own permutation
  EXPECT_NE(strata[1], strata[2]);
  // Plain sampling leaves strata empty (for n = 1000 about n/e of them).
  const auto plain = draw_samples(spec_of({"x.u=uniform(0, 1)"}, n, false));
  std::set<std::size_t> seen;
  for (const auto& r : plain) seen.insert(static_cast<std::size_t>(std::floor(r[0] * n)));
  EXPECT_LT(seen.size(), n * 7 / 10);
}

TEST(MonteCarlo, DrawsDependOnTheSeedTheKeyAndTheRunOnly) {
  const auto a = draw_samples(spec_of({"x.a=uniform(0, 1)", "x.b=normal(0, 1)"}, 100, false));
  const auto b = draw_samples(spec_of({"x.a=uniform(0, 1)", "x.b=normal(0, 1)"}, 10, false));
  for (std::size_t r = 0; r < 10; ++r) EXPECT_EQ(a[r], b[r]) << r;  // counter-based: run r is run r
  const auto c = draw_samples(spec_of({"x.a=uniform(0, 1)", "x.b=normal(0, 1)"}, 100, false, 8));
  EXPECT_NE(a[0], c[0]);
  // The values recorded when this was written (glibc 2.36's erfc, exp and log): a change of the
  // hash, the stream layout or Φ⁻¹ changes every sweep's draws, and must be deliberate.
  EXPECT_EQ(fmt::format("{} {} {}", a[0][0], a[0][1], a[99][1]), "0.2493871608600166 0.4491898464626528 0.23184465155442255");
}

TEST(MonteCarlo, WilsonIntervalsMatchPublishedValues) {
  // 0/10, 5/10, 10/10 at z = 1.96: z²/(n + z²) = 0.27753 ends the first.
  const std::vector<std::tuple<int, int, double, double>> cases = {
      {0, 10, 0.0, 0.2775},    {5, 10, 0.2366, 0.7634}, {10, 10, 0.7225, 1.0},
      {81, 263, 0.2553, 0.3662},  // Newcombe (1998), Stat. Med. 17:857, example (a)
      {15, 148, 0.0624, 0.1605},  // ibid., example (b)
      {0, 20, 0.0, 0.1611},       // ibid., example (c)
  };
  for (const auto& [k, n, lo, hi] : cases) {
    const Interval ci = wilson_interval(k, n);
    EXPECT_NEAR(ci.lo, lo, 5e-5) << k << "/" << n;
    EXPECT_NEAR(ci.hi, hi, 5e-5) << k << "/" << n;
  }
  EXPECT_EQ(wilson_interval(0, 10).lo, 0.0);
  EXPECT_EQ(wilson_interval(10, 10).hi, 1.0);
}

TEST(MonteCarlo, QuantilesInterpolateBetweenOrderStatistics) {
  const std::vector<double> x = {1, 2, 3, 4, 5};
  EXPECT_DOUBLE_EQ(sample_quantile(x, 0.05), 1.2);
  EXPECT_DOUBLE_EQ(sample_quantile(x, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(sample_quantile(x, 0.95), 4.8);
  EXPECT_DOUBLE_EQ(sample_quantile(x, 1.0), 5.0);
  EXPECT_TRUE(std::isnan(sample_quantile({}, 0.5)));
}

TEST(MonteCarlo, BadDistributionsAreErrorsNamingTheKey) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"plant.bulk_modulus_pa=normal(1e9,-1)", "sigma"},
      {"plant.bulk_modulus_pa=gauss(1e9,1e8)", "unknown distribution 'gauss'"},
      {"plant.bulk_modulus_pa=uniform(1e9)", "takes 2 parameters"},
      {"plant.bulk_modulus_pa=truncnormal(1,2,3)", "takes 4 parameters"},
      {"plant.bulk_modulus_pa=uniform(2e9,1e9)", "b > a"},
      {"plant.bulk_modulus_pa=truncnormal(0,1,40,41)", "1e-12"},
      {"plant.bulk_modulus_pa=lognormal(nan,1)", "finite"},
      {"plant.bulk_modulus_pa=uniform(1e9,x)", "expected a number"},
      {"plant.bulk_modulus_pa=1e9", "distribution"},
  };
  for (const auto& [text, what] : bad) {
    try {
      (void)parse_sampled_key(text);
      ADD_FAILURE() << text << " was accepted";
    } catch (const ScenarioError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("plant.bulk_modulus_pa"), std::string::npos) << m;
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
  }
}

TEST(MonteCarlo, ADrawOutsideTheKeysRangeIsAnErrorNamingTheKeyAndTheDraw) {
  SweepSpec spec;
  spec.scenario = test::paper_scenario();
  spec.controllers = {"pid"};
  auto message = [&](const std::vector<std::string>& keys, std::uint64_t runs) -> std::string {
    spec.monte_carlo = spec_of(keys, runs, false);
    try {
      validate_sweep(spec);
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "";
  };
  const std::string neg = message({"plant.bulk_modulus_pa=normal(1e9,1e9)"}, 50);  // P(x ≤ 0) = 16 %
  EXPECT_NE(neg.find("plant.bulk_modulus_pa"), std::string::npos) << neg;
  EXPECT_NE(neg.find("outside the key's range"), std::string::npos) << neg;
  const std::string support = message({"plant.bulk_modulus_pa=uniform(-1,1e9)"}, 1);
  EXPECT_NE(support.find("draws in [-1, 1000000000]"), std::string::npos) << support;
  EXPECT_NE(message({"scenario.seed=uniform(1,5)"}, 4).find("not a real-valued"), std::string::npos);
  EXPECT_NE(message({"plant.no_such_key=uniform(1,5)"}, 4).find("plant.no_such_key"), std::string::npos);
  EXPECT_EQ(message({"plant.bulk_modulus_pa=normal(1e9,1e8)"}, 50), "");  // 10 σ from 0
  spec.axes = {parse_sweep_axis("plant.bulk_modulus_pa=1e9")};
  EXPECT_NE(message({"plant.bulk_modulus_pa=normal(1e9,1e8)"}, 5).find("also --set"), std::string::npos);
}

TEST(MonteCarlo, TheRunCountIsCheckedForOverflowAndAgainstMaxRuns) {
  SweepSpec spec;
  spec.scenario = test::paper_scenario();
  spec.controllers = {"pid", "dobapc"};
  spec.monte_carlo = spec_of({"plant.bulk_modulus_pa=uniform(8e8,1.2e9)"}, 3, false);
  spec.axes = {parse_sweep_axis("pid.kp_v_per_m=1000,2000")};
  EXPECT_EQ(sweep_runs(spec), 3u * (2 + 1));
  spec.max_runs = 8;
  EXPECT_THROW((void)sweep_runs(spec), ScenarioError);
  spec.max_runs = std::numeric_limits<std::uint64_t>::max();
  spec.monte_carlo.runs = std::numeric_limits<std::uint64_t>::max() / 2;
  try {
    (void)sweep_runs(spec);
    ADD_FAILURE() << "no overflow reported";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("2^64"), std::string::npos) << e.what();
  }
}

TEST(MonteCarlo, ADrawnPlantKeyChangesThePlantAndNotTheControllersModel) {
  const Scenario perturbed = load_perturbed_scenario(test::paper_scenario(), {}, {"plant.bulk_modulus_pa=8e8"});
  EXPECT_EQ(perturbed.reduced.bulk_modulus_pa, 8e8);
  EXPECT_EQ(perturbed.params<DobapcParams>("dobapc").model.bulk_modulus_pa, 1e9);  // the scenario's nominal value
  const Scenario set = load_scenario(test::paper_scenario(), {"plant.bulk_modulus_pa=8e8"});
  EXPECT_EQ(set.params<DobapcParams>("dobapc").model.bulk_modulus_pa, 8e8);  // --set moves both, as before
  // A controller's own key is an override either way.
  const Scenario gain = load_perturbed_scenario(test::paper_scenario(), {}, {"dobapc.alpha=1500"});
  EXPECT_EQ(gain.params<DobapcParams>("dobapc").alpha, 1500.0);
}

// fault[i].key reaches the i-th [[fault]] table: --set changes it, a draw is checked by loading
// the scenario with its extremes, and a missing table or a refused draw is an error naming the key.
TEST(MonteCarlo, AFaultKeyIsSetAndDrawnByItsIndex) {
  test::TempDir dir;
  const fs::path file = dir.write(
      "bias.toml", test::read_text(test::paper_scenario()) +
                       "\n[[fault]]\nkind = \"bias\"\ntarget = \"x\"\noffset_m = 1e-4\nstart_s = 2.0\nend_s = 4.0\n"
                       "\n[[fault]]\nkind = \"gain_loss\"\nfactor = 0.5\nstart_s = 1.0\n");
  const Scenario sc = load_scenario(file, {"fault[1].factor=0.25", "fault[0].start_s=3"});
  ASSERT_EQ(sc.sim.faults.size(), 2u);
  EXPECT_EQ(sc.sim.faults[0].start_s, 3.0);
  EXPECT_EQ(sc.sim.faults[0].end_s, 4.0);  // the other keys of the table are kept
  EXPECT_EQ(sc.sim.faults[0].value, 1e-4);
  EXPECT_EQ(sc.sim.faults[1].value, 0.25);
  auto load_error = [&](const std::string& set) -> std::string {
    try {
      (void)load_scenario(file, {set});
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(load_error("fault[2].factor=0.5").find("expected an index below 2"), std::string::npos);
  EXPECT_NE(load_error("fault[x].factor=0.5").find("name[index]"), std::string::npos);
  EXPECT_NE(load_error("fault[-1].factor=0.5").find("name[index]"), std::string::npos);
  EXPECT_NE(load_error("plant[0].factor=0.5").find("no [[plant]] tables"), std::string::npos);
  EXPECT_NE(load_error("fault[1].factor=1.5").find("fault[1].factor"), std::string::npos);  // gain_loss ≤ 1

  SweepSpec spec;
  spec.scenario = file;
  spec.controllers = {"pid"};
  auto sweep_error = [&](const std::vector<std::string>& keys) -> std::string {
    spec.monte_carlo = spec_of(keys, 20, false);
    try {
      validate_sweep(spec);
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(sweep_error({"fault[0].start_s=uniform(0.5,3.5)", "fault[1].factor=uniform(0.1,0.9)"}), "");
  // Onsets after the table's end_s = 4 are refused, naming the key and the draw.
  const std::string late = sweep_error({"fault[0].start_s=uniform(0.5,6)"});
  EXPECT_NE(late.find("--sample fault[0].start_s"), std::string::npos) << late;
  EXPECT_NE(late.find("end_s"), std::string::npos) << late;
  EXPECT_NE(sweep_error({"fault[1].factor=uniform(0.5,1.5)"}).find("fault[1].factor"), std::string::npos);
  // A fault key is not a controller's: the controllers' parameters are read without it.
  EXPECT_FALSE(is_controller_key("fault[0].start_s"));
  EXPECT_TRUE(is_array_table_key("fault[0].start_s"));
  EXPECT_FALSE(is_array_table_key("plant.bulk_modulus_pa"));
}

// ---- through the CLI ----

std::vector<std::string> csv_lines(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) out.push_back(line.substr(0, line.rfind(',')));  // wall_time_s is last
  return out;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    if (c == ',' && !quoted) {
      out.push_back(cell);
      cell.clear();
    } else {
      cell += c;
    }
  }
  out.push_back(cell);
  return out;
}

const std::string kSweep = test::shell_quote(test::paper_scenario().string()) +
                           " --set scenario.duration_s=0.5 --controllers pid,dobapc "
                           "--sample 'plant.bulk_modulus_pa=uniform(8e8,1.2e9)' "
                           "--sample 'plant.inertia_kg_m2=truncnormal(2.45e6,2e5,2e6,2.9e6)' "
                           "--sample 'pid.kp_v_per_m=lognormal(7.6,0.1)' --runs 5 --lhs --seed 3";

TEST(MonteCarlo, RowsAreIdenticalWithOneJobAndTwoAndTheRerunReproducesTheWorstRun) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const test::TempDir tmp;
  const std::string cli = test::shell_quote(CATS_CLI);
  auto sweep = [&](const std::string& jobs, const fs::path& out) {
    return test::run_shell(cli + " sweep " + kSweep + " --jobs " + jobs + " --no-figures --out " + test::shell_quote(out.string()));
  };
  const auto one = sweep("1", tmp / "one");
  ASSERT_EQ(one.status, 0) << one.out;
  ASSERT_EQ(sweep("2", tmp / "two").status, 0);
  const auto a = csv_lines(tmp / "one" / "sweep.csv"), b = csv_lines(tmp / "two" / "sweep.csv");
  ASSERT_EQ(a.size(), 1u + 5 * 2);
  EXPECT_EQ(a, b);
  const auto header = split(a[0]);
  ASSERT_EQ(header[0], "scenario.duration_s");
  ASSERT_EQ(header[1], "draw");
  ASSERT_EQ(header[2], "plant.bulk_modulus_pa");
  ASSERT_EQ(header[4], "pid.kp_v_per_m");
  EXPECT_EQ(split(a[2])[4], "");  // pid's key on dobapc's row: empty

  // The worst run's command line from summary.md, run alone: the same metrics, to the bit.
  const std::string summary = test::read_text(tmp / "one" / "summary.md");
  EXPECT_NE(summary.find("95 % Wilson interval"), std::string::npos);
  EXPECT_NE(summary.find("| p5 | p50 | p95 | max |"), std::string::npos);
  const auto metric_col = static_cast<std::size_t>(
      std::find(header.begin(), header.end(), "max_abs_error_after_0p3s_m") - header.begin());
  std::istringstream lines(summary);
  std::string line;
  std::size_t reruns = 0;
  while (std::getline(lines, line)) {
    const auto at = line.find("cats run ");
    if (at == std::string::npos) continue;
    const std::string command = line.substr(at + 5);  // "run …"
    const auto from = command.find("--controller ") + 13;
    const std::string controller = command.substr(from, command.find(' ', from) - from);
    const fs::path out = tmp / ("rerun_" + controller);
    const auto rerun = test::run_shell(cli + " " + command + " --out " + test::shell_quote(out.string()));
    ASSERT_EQ(rerun.status, 0) << command << "\n" << rerun.out;
    const std::string json = test::read_text(out / "metrics.json");
    const auto key = json.find("\"max_abs_error_after_0p3s_m\": ");
    ASSERT_NE(key, std::string::npos);
    const double rerun_value = std::stod(json.substr(key + 30));
    // The worst row of that controller in sweep.csv.
    double worst = -1.0;
    for (std::size_t i = 1; i < a.size(); ++i) {
      const auto cells = split(a[i]);
      if (cells[6] == controller) worst = std::max(worst, std::stod(cells[metric_col]));
    }
    EXPECT_EQ(rerun_value, worst) << command;
    ++reruns;
  }
  EXPECT_EQ(reruns, 2u);
}

TEST(MonteCarlo, TheEcdfFigureIsDrawnUnlessNoFigures) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const test::TempDir tmp;
  const std::string base = test::shell_quote(CATS_CLI) + " sweep " + test::shell_quote(test::paper_scenario().string()) +
                           " --set scenario.duration_s=0.4 --controllers dobapc --sample 'plant.bulk_modulus_pa=uniform(8e8,1.2e9)'"
                           " --runs 3 --threshold 5e-5 --out ";
  const auto drawn = test::run_shell(base + test::shell_quote((tmp / "fig").string()));
  ASSERT_EQ(drawn.status, 0) << drawn.out;
  if (drawn.out.find("gnuplot") == std::string::npos) {  // not "plot not drawn: no gnuplot"
    EXPECT_TRUE(fs::exists(tmp / "fig" / "ecdf.png"));
    EXPECT_TRUE(fs::exists(tmp / "fig" / "ecdf.svg"));
  }
  EXPECT_FALSE(fs::exists(tmp / "fig" / "sweep.png"));  // no grid axis to plot against
  ASSERT_EQ(test::run_shell(base + test::shell_quote((tmp / "none").string()) + " --no-figures").status, 0);
  EXPECT_FALSE(fs::exists(tmp / "none" / "ecdf.png"));
  EXPECT_TRUE(fs::exists(tmp / "none" / "summary.md"));
}

TEST(MonteCarlo, ABadDistributionOnTheCommandLineExitsTwoAndWritesNothing) {
  if (std::string(CATS_CLI).empty()) GTEST_SKIP() << "the cats CLI is not built";
  const test::TempDir tmp;
  const std::string paper = test::shell_quote(test::paper_scenario().string());
  for (const std::string& bad : {std::string("--sample 'plant.bulk_modulus_pa=normal(1e9,-1)' --runs 3"),
                                 std::string("--sample 'plant.bulk_modulus_pa=normal(1e9,1e9)' --runs 50"),
                                 std::string("--sample 'plant.bulk_modulus_pa=poisson(3)' --runs 3"),
                                 std::string("--sample 'plant.bulk_modulus_pa=uniform(1,2,3)' --runs 3"),
                                 std::string("--sample 'plant.bulk_modulus_pa=uniform(8e8,1e9)'"),
                                 std::string("--sample 'plant.bulk_modulus_pa=uniform(8e8,1e9)' --runs 6000 --max-runs 10000")}) {
    const fs::path out = tmp / "out";
    const auto o = test::run_shell(test::shell_quote(CATS_CLI) + " sweep " + paper + " " + bad + " --out " + test::shell_quote(out.string()));
    EXPECT_EQ(o.status, 2) << bad << "\n" << o.out;
    EXPECT_FALSE(fs::exists(out)) << bad;
    EXPECT_TRUE(o.out.find("plant.bulk_modulus_pa") != std::string::npos || o.out.find("--runs") != std::string::npos ||
                o.out.find("runs") != std::string::npos)
        << bad << "\n" << o.out;
  }
}

}  // namespace
}  // namespace cats
