// The registry: a controller registered by a library user loads its own [section], runs through
// run, compare and sweep like a built-in; validate() of every parameter struct through the API;
// `cats list` describes exactly the keys the loader accepts; ADRC through the CLI.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cats/control/adrc.hpp"
#include "cats/control/dobapc.hpp"
#include "cats/control/pid.hpp"
#include "cats/params.hpp"
#include "cats/plant/reduced.hpp"
#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sweep.hpp"
#include "support.hpp"

namespace cats {
namespace {

// u = kp·e + kd·ė: eq. (29) without the integral, i.e. the PID with ki = 0.
struct PdParams {
  double kp_v_per_m = 2000.0;
  double kd_v_s_per_m = 100.0;
  [[nodiscard]] std::vector<ParamProblem> validate() const {
    std::vector<ParamProblem> out;
    Range::non_negative(1e10).check("kp_v_per_m", kp_v_per_m, out);
    Range::non_negative(1e7).check("kd_v_s_per_m", kd_v_s_per_m, out);
    return out;
  }
};

class Pd final : public Controller {
 public:
  explicit Pd(PdParams p) : p_(p) { throw_if_invalid("user_pd", p_.validate()); }
  [[nodiscard]] std::string_view name() const noexcept override { return "user_pd"; }
  [[nodiscard]] std::size_t state_size() const noexcept override { return 0; }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override { return {}; }
  void initial_state(std::span<double>) const noexcept override {}
  void state_scale(std::span<double>) const noexcept override {}
  [[nodiscard]] double command(std::span<const double>, const Measurement& y, const Reference& r) const noexcept override {
    return p_.kp_v_per_m * (r.x_m - y.x_m) + p_.kd_v_s_per_m * (r.v_mps - y.v_mps);
  }
  void derivative(std::span<const double>, const Measurement&, const Reference&, double, std::span<double>) const noexcept override {}

 private:
  PdParams p_;
};

void register_user_pd() {
  static const bool once = [] {
    register_controller(controller_entry<PdParams>(
        "user_pd", "a PD law registered by a test",
        [](SectionReader& sec, const ControllerContext&) {
          PdParams p;
          p.kp_v_per_m = sec.number("kp_v_per_m", p.kp_v_per_m, Range::non_negative(1e10), {"position gain"});
          p.kd_v_s_per_m = sec.number("kd_v_s_per_m", p.kd_v_s_per_m, Range::non_negative(1e7), {"velocity gain"});
          if (const auto problems = p.validate(); !problems.empty()) sec.fail(problems);
          return p;
        },
        [](const PdParams& p, const Scenario&) { return std::make_unique<Pd>(p); }));
    return true;
  }();
  (void)once;
}

double metric(const Metrics& m, const std::string& name) {
  for (const auto& [n, v] : m) {
    if (n == name) return v;
  }
  ADD_FAILURE() << "no metric " << name;
  return NAN;
}

constexpr const char* kShort = "[scenario]\nduration_s = 1.0\n";

TEST(Registry, ALibraryControllerLoadsItsOwnSectionFromToml) {
  register_user_pd();
  test::TempDir dir;
  const auto file = dir.write("s.toml", std::string(kShort) + "[control]\ncontroller = \"user_pd\"\n[user_pd]\nkp_v_per_m = 1234.0\n");
  const Scenario sc = load_scenario(file);
  EXPECT_EQ(sc.controller, "user_pd");
  EXPECT_EQ(sc.params<PdParams>("user_pd").kp_v_per_m, 1234.0);
  EXPECT_EQ(sc.params<PdParams>("user_pd").kd_v_s_per_m, 100.0);  // its default
  // Its keys are checked like a built-in's: range with file and line, unknown keys refused.
  const auto bad = dir.write("bad.toml", std::string(kShort) + "[user_pd]\n\nkd_v_s_per_m = -1.0\n");
  try {
    (void)load_scenario(bad);
    FAIL() << "a negative gain loaded";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml:5: user_pd.kd_v_s_per_m: expected a finite number >= 0"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)load_scenario(dir.write("u.toml", "[user_pd]\nki = 1.0\n")), UnknownKeyError);
  // And it is listed by --controller's registry and `cats list`'s description.
  const auto names = controller_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "user_pd"), names.end());
  bool listed = false;
  for (const KeyDescription& k : describe_scenario_keys()) listed = listed || (k.section == "user_pd" && k.key == "kp_v_per_m");
  EXPECT_TRUE(listed);
}

TEST(Registry, ALibraryControllerRunsThroughCompareAndSweepAsThePidWithoutIntegral) {
  register_user_pd();
  test::TempDir dir;
  const auto file = dir.write("s.toml", std::string(kShort) + "[pid]\nki_v_per_m_s = 0.0\n");
  const Scenario sc = load_scenario(file);
  // compare: the user's PD and the PID with ki = 0 are the same law, so the same trajectory.
  const std::vector<RunOutput> runs = compare_controllers(sc, {"pid", "user_pd"});
  ASSERT_EQ(runs.size(), 2u);
  ASSERT_TRUE(runs[0].result.complete && runs[1].result.complete);
  EXPECT_EQ(runs[1].controller, "user_pd");
  EXPECT_GT(metric(runs[1].metrics, "max_abs_error_m"), 0.0);
  EXPECT_NEAR(metric(runs[1].metrics, "max_abs_error_m"), metric(runs[0].metrics, "max_abs_error_m"), 1e-12);
  EXPECT_THROW((void)compare_controllers(sc, {"pid", "lqr"}), ScenarioError);

  // sweep: its own key is crossed with its runs only (1 pid run + 2 user_pd runs), and a swept
  // row equals the run of the scenario loaded with that value.
  SweepSpec spec;
  spec.scenario = file;
  spec.axes = {parse_sweep_axis("user_pd.kp_v_per_m=1000,4000")};
  spec.controllers = {"pid", "user_pd"};
  validate_sweep(spec);
  EXPECT_EQ(sweep_runs(spec), 3u);
  const std::vector<SweepRow> rows = run_sweep(spec, 2);
  ASSERT_EQ(rows.size(), 3u);
  std::vector<std::string> seen;
  for (const SweepRow& row : rows) {
    ASSERT_TRUE(row.complete) << row.error;
    if (row.controller == "pid") {
      EXPECT_TRUE(row.values[0].empty());
      continue;
    }
    seen.push_back(row.values[0]);
    const Scenario one = load_scenario(file, {"user_pd.kp_v_per_m=" + row.values[0]});
    EXPECT_EQ(metric(row.metrics, "max_abs_error_m"), metric(run_scenario(one, "user_pd").metrics, "max_abs_error_m"));
  }
  EXPECT_EQ(seen, (std::vector<std::string>{"1000", "4000"}));
  EXPECT_NE(sweep_csv(spec, rows).find("user_pd"), std::string::npos);
  // An unknown key of its section refuses the whole sweep, as for a built-in.
  spec.axes = {parse_sweep_axis("user_pd.kq=1,2")};
  EXPECT_THROW(validate_sweep(spec), UnknownKeyError);
}

TEST(Registry, RegistrationRefusesTakenReservedAndMalformedNames) {
  auto entry = [](std::string name) {
    return controller_entry<PdParams>(
        std::move(name), "x", [](SectionReader&, const ControllerContext&) { return PdParams{}; },
        [](const PdParams& p, const Scenario&) { return std::make_unique<Pd>(p); });
  };
  for (const char* name : {"pid", "dobapc", "adrc", "plant", "control", "rig", "Bad-Name", ""}) {
    EXPECT_THROW(register_controller(entry(name)), std::invalid_argument) << name;
  }
}

TEST(Validate, PidParamsReportsEveryProblemAndTheConstructorThrows) {
  EXPECT_TRUE(PidParams{}.validate().empty());
  PidParams p;
  p.kp_v_per_m = -1.0;
  p.kd_v_s_per_m = NAN;
  p.derivative_filter_time_constant_s = -1.0;
  const std::vector<ParamProblem> problems = p.validate();
  std::vector<std::string> keys;
  for (const ParamProblem& q : problems) keys.push_back(q.key);
  EXPECT_EQ(keys, (std::vector<std::string>{"kp_v_per_m", "kd_v_s_per_m", "derivative_filter_time_constant_s"}));
  EXPECT_EQ(problems[0].got, "-1");
  try {
    const Pid pid(p);
    FAIL() << "constructed";
  } catch (const std::invalid_argument& e) {
    for (const std::string& k : keys) EXPECT_NE(std::string(e.what()).find(k), std::string::npos) << e.what();
  }
  // τ = 0 is a pure difference, valid in sampled mode; the period comes from the simulator
  // (issue 9 item 2), so validate() does not judge it and validate(loop) does (test_sections.cpp).
  p.derivative_source = DerivativeSource::filtered_difference;
  p.derivative_filter_time_constant_s = 0.0;
  p.kp_v_per_m = 1.0;
  p.kd_v_s_per_m = 1.0;
  EXPECT_TRUE(p.validate().empty());
}

TEST(Validate, DobapcParamsReportsRangesRelationsAndItsModel) {
  EXPECT_TRUE(DobapcParams{}.validate().empty());
  DobapcParams d;
  d.beta3 = 0.0;               // divides eq. (21)
  d.t_min_nm = 1e6;
  d.t_max_nm = -1e6;           // empty projection interval
  d.model.bulk_modulus_pa = -1.0;
  std::vector<std::string> keys;
  for (const ParamProblem& q : d.validate()) keys.push_back(q.key);
  EXPECT_EQ(keys, (std::vector<std::string>{"beta3", "model.bulk_modulus_pa"}));  // bounds need a valid model
  d.model = ReducedParams{};
  keys.clear();
  for (const ParamProblem& q : d.validate()) keys.push_back(q.key);
  EXPECT_EQ(keys, (std::vector<std::string>{"beta3", "t_hat0_nm", "t_max_nm"}));
  EXPECT_THROW(Dobapc{d}, std::invalid_argument);
}

TEST(Validate, ReducedParamsAndThePlantConstructors) {
  EXPECT_TRUE(ReducedParams{}.validate().empty());
  ReducedParams p;
  p.piston_area_m2 = 0.0;
  p.supply_pressure_pa = 1e5;
  p.tank_pressure_pa = 2e5;  // Pt > Ps, and P2 = 5 bar outside [Pt, Ps]
  std::vector<std::string> keys;
  for (const ParamProblem& q : p.validate()) keys.push_back(q.key);
  EXPECT_EQ(keys, (std::vector<std::string>{"piston_area_m2", "supply_pressure_pa", "passive_pressure_pa"}));
  EXPECT_THROW(ReducedPlant(p, {}, Signal::constant(0.0), 5.0), std::invalid_argument);
  // ADRC's problems are the same shared type.
  AdrcParams a;
  a.omega_o_rad_per_s = -1.0;
  const std::vector<ParamProblem> adrc = a.validate();
  ASSERT_EQ(adrc.size(), 1u);
  EXPECT_EQ(adrc[0].key, "omega_o_rad_per_s");
}

TEST(Validate, TheLoaderGivesEveryProblemItsFileAndLine) {
  test::TempDir dir;
  // Two relations broken at once (each key in range): both reported, each at its own line.
  const auto file = dir.write("two.toml", "[dobapc]\nt_hat0_nm = 9e9\nb_min_n_m_s = 5.0\nb_max_n_m_s = 1.0\n");
  try {
    (void)load_scenario(file);
    FAIL() << "loaded";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("two.toml:2: dobapc.t_hat0_nm: expected an initial estimate within the projection bounds"), std::string::npos) << what;
    EXPECT_NE(what.find("two.toml:4: dobapc.b_max_n_m_s: expected b_min_n_m_s < b_max_n_m_s, got [5, 1]"), std::string::npos) << what;
  }
}

// `cats list` is read from the parsers: every key it lists, set to its listed default, loads.
TEST(CatsList, EveryListedKeyAtItsDefaultLoads) {
  std::size_t tried = 0, plant_keys = 0;
  for (const KeyDescription& k : describe_scenario_keys()) {
    if (k.section.find(' ') != std::string::npos || k.default_value == "unset" || k.default_value == "required") continue;
    if (k.section == "control" && k.key == "mode") continue;  // set below
    test::TempDir dir;
    // Sampled mode, so that [sensors] keys may be set; [control]'s own keys go into that table.
    const std::string body = k.section == "control"
                                 ? fmt::format("[control]\nmode = \"sampled\"\n{} = {}\n", k.key, k.default_value)
                                 : fmt::format("[control]\nmode = \"sampled\"\n[{}]\n{} = {}\n", k.section, k.key, k.default_value);
    EXPECT_NO_THROW((void)load_scenario(dir.write("k.toml", body))) << body;
    ++tried;
    // The plants' sections ([plant], [rig] and its components) are listed and covered too.
    for (const PlantEntry& e : plant_entries()) {
      if (k.section == e.section || k.section.rfind(e.section + ".", 0) == 0) ++plant_keys;
    }
  }
  EXPECT_GT(tried, 100u);
  EXPECT_GT(plant_keys, 70u);
}

int run_cli(const std::string& args, std::string* out = nullptr) {
  test::ShellOutcome o = test::run_shell(std::string(CATS_CLI) + " " + args);
  if (out) *out = std::move(o.out);
  return o.status;
}

TEST(CatsList, ListsEveryControllerPlantIntegratorAndType) {
  std::string out;
  ASSERT_EQ(run_cli("list", &out), 0);
  for (const char* s : {"pid ", "dobapc ", "adrc ", "reduced ", "rig ", "rk4, dopri5, cvode", "continuous, sampled",
                        "paper, constant, step, ramp, sine, table, csv", "adrc.discretisation", "[adrc]",
                        "omega_o_rad_per_s", "V/(m·s)"}) {
    EXPECT_NE(out.find(s), std::string::npos) << s;
  }
  ASSERT_EQ(run_cli("list --markdown", &out), 0);
  EXPECT_NE(out.find("| `kp_v_per_m` | V/m | 2000 |"), std::string::npos);
}

TEST(Adrc, RunsAndComparesThroughTheCliByItsRegisteredName) {
  test::TempDir dir;
  const std::string scenario = test::paper_scenario().string();
  std::string out;
  ASSERT_EQ(run_cli(fmt::format("run {} --controller adrc --set scenario.duration_s=1 --out {}", scenario, (dir / "run").string()), &out), 0) << out;
  EXPECT_NE(test::read_text(dir / "run" / "metrics.json").find("\"controller\": \"adrc\""), std::string::npos);
  ASSERT_EQ(run_cli(fmt::format("compare {} --controllers pid,dobapc,adrc --no-figures --set scenario.duration_s=1 --out {}",
                                scenario, (dir / "cmp").string()), &out), 0) << out;
  EXPECT_NE(out.find("adrc"), std::string::npos);
  EXPECT_EQ(run_cli(fmt::format("run {} --controller lqr --out {}", scenario, (dir / "x").string()), &out), 2);
  EXPECT_NE(out.find("known: pid, dobapc, adrc"), std::string::npos) << out;
}

}  // namespace
}  // namespace cats
