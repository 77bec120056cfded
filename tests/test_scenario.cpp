// Scenario files: the paper's defaults, overrides, and every way an input is rejected. Each
// rejection must name the file, the line, the key and what was expected.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <variant>
#include <vector>

#include "cats/control/dobapc.hpp"
#include "cats/control/pid.hpp"
#include "cats/scenario/scenario.hpp"
#include "support.hpp"

namespace cats {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::ThrowsMessage;

// The message of the ScenarioError that loading file throws (fails the test if none).
std::string rejection(const std::filesystem::path& file, const std::vector<std::string>& overrides = {}) {
  try {
    (void)load_scenario(file, overrides);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << file << " was accepted";
  return {};
}

void expect_table1(const ReducedParams& p) {
  EXPECT_EQ(p.inertia_kg_m2, 2.45e6);
  EXPECT_EQ(p.piston_area_m2, 0.283);
  EXPECT_EQ(p.initial_volume_m3, 5.66e-2);
  EXPECT_EQ(p.lever_arm_m, 5.0);
  EXPECT_EQ(p.supply_pressure_pa, 2.5e7);
  EXPECT_EQ(p.tank_pressure_pa, 0.0);
  EXPECT_EQ(p.passive_pressure_pa, 5e5);  // section 2: P2 = 5 bar
  EXPECT_EQ(p.valve_gain_m3_per_s_v_sqrt_pa, 1.43e-7);
  EXPECT_EQ(p.bulk_modulus_pa, 1e9);
  EXPECT_EQ(p.leakage_m3_per_s_pa, 1e-14);
  EXPECT_EQ(p.damping_n_m_s, 0.0);
}

void expect_paper(const Scenario& sc) {
  expect_table1(sc.reduced);
  expect_table1(sc.params<DobapcParams>("dobapc").model);  // the controller's nominal model is the plant's
  EXPECT_EQ(sc.plant_model, "reduced");
  EXPECT_EQ(sc.initial.x_m, 0.0);
  EXPECT_EQ(sc.initial.v_mps, 0.0);
  EXPECT_EQ(sc.initial.p1_pa, 5e5);
  EXPECT_TRUE(std::holds_alternative<Signal::PaperLoad>(sc.load_force_n.kind()));
  EXPECT_EQ(sc.load_lever_arm_m, 5.0);
  EXPECT_EQ(sc.reference_m.eval(3.0).value, 0.0);  // x_d = 0
  EXPECT_EQ(sc.controller, "pid");
  EXPECT_EQ(sc.sim.mode, ControlMode::continuous);
  EXPECT_EQ(sc.sim.duration_s, 10.0);
  EXPECT_EQ(sc.sim.command_limit_v, 10.0);  // section 4: [-10, 10] V
  // eq. (29)
  EXPECT_EQ(sc.params<PidParams>("pid").kp_v_per_m, 2000.0);
  EXPECT_EQ(sc.params<PidParams>("pid").ki_v_per_m_s, 500.0);
  EXPECT_EQ(sc.params<PidParams>("pid").kd_v_s_per_m, 100.0);
  EXPECT_FALSE(sc.params<PidParams>("pid").anti_windup);
  // Table 2
  const DobapcParams& d = sc.params<DobapcParams>("dobapc");
  EXPECT_EQ(d.beta1, 1.25e12);
  EXPECT_EQ(d.beta2, 1.25e12);
  EXPECT_EQ(d.beta3, 1e-3);
  EXPECT_EQ(d.beta4, 1e-2);
  EXPECT_EQ(d.eta1, 120.0);
  EXPECT_EQ(d.eta2, 12.0);
  EXPECT_EQ(d.alpha, 2000.0);
  EXPECT_EQ(d.lambda, 250.0);
  EXPECT_EQ(d.t_hat0_nm, 0.0);
  EXPECT_EQ(d.b_hat0_n_m_s, 0.0);
}

TEST(ScenarioPaper, ParsesToTables1And2) {
  const Scenario sc = load_scenario(test::paper_scenario());
  expect_paper(sc);
  EXPECT_EQ(sc.name, "paper");
  EXPECT_EQ(sc.sim.output_period_s, 1e-3);
  EXPECT_EQ(sc.sim.integrator.method, IntegratorMethod::automatic);  // cvode for dobapc, dopri5 for pid
  EXPECT_EQ(sc.sim.integrator.max_step_s, 0.1);
  EXPECT_EQ(sc.sim.integrator.rel_tol, 1e-9);
  EXPECT_EQ(sc.sim.integrator.abs_tol, 1e-9);
}

TEST(ScenarioPaper, EmptyFileDefaultsToThePaper) {
  const test::TempDir dir;
  const Scenario sc = load_scenario(dir.write("empty.toml", ""));
  expect_paper(sc);
  EXPECT_EQ(sc.name, "empty");  // the file's stem
}

TEST(ScenarioOverrides, SetSyntaxReplacesAndAddsKeys) {
  const Scenario sc = load_scenario(
      test::paper_scenario(),
      {"plant.bulk_modulus_pa=8e8", "control.mode=sampled", "control.sample_period_s=5e-4",
       "integrator.method=\"rk4\"", "pid.anti_windup=true", "load.type=constant", "load.value_n=2.5e5",
       "dobapc.model.damping_n_m_s=1e3", "scenario.duration_s=2"});
  EXPECT_EQ(sc.reduced.bulk_modulus_pa, 8e8);
  EXPECT_EQ(sc.params<DobapcParams>("dobapc").model.bulk_modulus_pa, 8e8);  // the nominal model follows the plant...
  EXPECT_EQ(sc.params<DobapcParams>("dobapc").model.damping_n_m_s, 1e3);    // ...unless [dobapc.model] says otherwise
  EXPECT_EQ(sc.reduced.damping_n_m_s, 0.0);
  EXPECT_EQ(sc.sim.mode, ControlMode::sampled);
  EXPECT_EQ(sc.sim.sample_period_s, 5e-4);
  EXPECT_EQ(sc.sim.integrator.method, IntegratorMethod::rk4);
  EXPECT_TRUE(sc.params<PidParams>("pid").anti_windup);
  EXPECT_EQ(sc.load_force_n.eval(0.3).value, 2.5e5);
  EXPECT_EQ(sc.sim.duration_s, 2.0);
}

TEST(ScenarioOverrides, LaterOverrideWins) {
  const Scenario sc = load_scenario(test::paper_scenario(), {"pid.kp_v_per_m=1", "pid.kp_v_per_m=3"});
  EXPECT_EQ(sc.params<PidParams>("pid").kp_v_per_m, 3.0);
}

TEST(ScenarioOverrides, RejectedOverrideNamesSetAndKey) {
  const auto paper = test::paper_scenario();
  EXPECT_THAT(rejection(paper, {"plant.inertia_kg_m2=-3"}),
              AllOf(HasSubstr("paper.toml (--set)"), HasSubstr("plant.inertia_kg_m2"), HasSubstr("> 0"),
                    HasSubstr("-3")));
  EXPECT_THAT(rejection(paper, {"plant.no_such_key=1"}),
              AllOf(HasSubstr("(--set)"), HasSubstr("[plant]"), HasSubstr("unknown key 'no_such_key'")));
  EXPECT_THAT(rejection(paper, {"justakey"}), HasSubstr("expected section.key=value"));
  EXPECT_THAT(rejection(paper, {"plant=3"}), HasSubstr("expected section.key=value"));
  EXPECT_THAT(rejection(paper, {"plant.inertia_kg_m2.x=3"}), HasSubstr("'inertia_kg_m2' is not a table"));
}

// An override that creates a section that does not exist used to be reported at "file:0", a
// line that is not in the file.
TEST(ScenarioOverrides, UnknownSectionFromSetIsNotReportedAtLineZero) {
  const std::string message = rejection(test::paper_scenario(), {"no_such_section.key=1"});
  EXPECT_THAT(message, AllOf(HasSubstr("paper.toml (--set)"), HasSubstr("unknown section or key 'no_such_section'"),
                             HasSubstr("known sections")));
  EXPECT_THAT(message, ::testing::Not(HasSubstr(":0:")));
}

// ---- rejected files ----

class ScenarioRejects : public ::testing::Test {
 protected:
  // Writes the scenario and returns the message of its rejection.
  std::string reject(const std::string& text, const std::vector<std::string>& overrides = {}) {
    return rejection(dir_.write("bad.toml", text), overrides);
  }
  test::TempDir dir_;
};

TEST_F(ScenarioRejects, UnknownKey) {
  EXPECT_THAT(reject("[plant]\ninertia_kg_m2 = 1e6\n\ninertia_kgm2 = 1e6\n"),
              AllOf(HasSubstr("bad.toml:4:"), HasSubstr("[plant]"), HasSubstr("unknown key 'inertia_kgm2'"),
                    HasSubstr("known keys"), HasSubstr("inertia_kg_m2")));
  // A key of another signal kind is unknown for this kind.
  EXPECT_THAT(reject("[load]\ntype = \"constant\"\nvalue_n = 1\namplitude_n = 2\n"),
              AllOf(HasSubstr("bad.toml:4:"), HasSubstr("[load]"), HasSubstr("'amplitude_n'")));
  EXPECT_THAT(reject("[dobapc.model]\nbulk_modulus_pa = 1e9\nbogus = 1\n"),
              AllOf(HasSubstr("bad.toml:3:"), HasSubstr("[dobapc.model]"), HasSubstr("'bogus'")));
}

TEST_F(ScenarioRejects, UnknownSectionOrTopLevelKey) {
  EXPECT_THAT(reject("[scenario]\nname = \"x\"\n\n[plantt]\nx = 1\n"),
              AllOf(HasSubstr("bad.toml:4:"), HasSubstr("unknown section or key 'plantt'"),
                    HasSubstr("known sections"), HasSubstr("plant")));
  EXPECT_THAT(reject("duration_s = 3\n"), AllOf(HasSubstr("bad.toml:1:"), HasSubstr("'duration_s'")));
  EXPECT_THAT(reject("plant = 3\n"), AllOf(HasSubstr("bad.toml:1:"), HasSubstr("[plant] must be a table")));
}

TEST_F(ScenarioRejects, WrongType) {
  EXPECT_THAT(reject("[plant]\ninertia_kg_m2 = \"heavy\"\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.inertia_kg_m2"), HasSubstr("expected a number"),
                    HasSubstr("\"heavy\"")));
  EXPECT_THAT(reject("[pid]\nanti_windup = 1\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("pid.anti_windup"), HasSubstr("expected true or false")));
  EXPECT_THAT(reject("[scenario]\nname = 5\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("scenario.name"), HasSubstr("expected a string")));
  EXPECT_THAT(reject("[control]\ncontroller = \"lqr\"\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("control.controller"), HasSubstr("one of pid, dobapc"),
                    HasSubstr("\"lqr\"")));
  EXPECT_THAT(reject("[integrator]\nmethod = \"euler\"\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("integrator.method"), HasSubstr("rk4"), HasSubstr("dopri5")));
  EXPECT_THAT(reject("[load]\ntype = \"table\"\ntime_s = [0, 1]\nvalue_n = [1, \"a\"]\n"),
              AllOf(HasSubstr("bad.toml:4:"), HasSubstr("load.value_n"), HasSubstr("array of numbers")));
}

TEST_F(ScenarioRejects, TomlSyntaxError) {
  EXPECT_THAT(reject("[plant]\ninertia_kg_m2 = = 3\n"), AllOf(HasSubstr("bad.toml:2:"), HasSubstr("TOML syntax")));
}

TEST_F(ScenarioRejects, MissingFile) {
  const auto missing = dir_ / "does_not_exist.toml";
  EXPECT_THAT(rejection(missing), AllOf(HasSubstr("does_not_exist.toml"), HasSubstr("no such scenario file")));
}

TEST_F(ScenarioRejects, NonPhysicalPlant) {
  EXPECT_THAT(reject("[plant]\n\npiston_area_m2 = -0.283\n"),
              AllOf(HasSubstr("bad.toml:3:"), HasSubstr("plant.piston_area_m2"), HasSubstr("> 0"), HasSubstr("-0.283")));
  EXPECT_THAT(reject("[plant]\ninitial_volume_m3 = 0.0\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.initial_volume_m3"), HasSubstr("> 0"), HasSubstr("got 0")));
  EXPECT_THAT(reject("[plant]\ninertia_kg_m2 = 0\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.inertia_kg_m2"), HasSubstr("> 0")));
  EXPECT_THAT(reject("[plant]\ninertia_kg_m2 = -1e6\n"), HasSubstr("plant.inertia_kg_m2"));
  EXPECT_THAT(reject("[plant]\nleakage_m3_per_s_pa = -1e-14\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.leakage_m3_per_s_pa"), HasSubstr(">= 0")));
  EXPECT_THAT(reject("[plant]\nbulk_modulus_pa = 0\n"), HasSubstr("plant.bulk_modulus_pa"));
}

TEST_F(ScenarioRejects, SupplyNotAboveTank) {
  EXPECT_THAT(reject("[plant]\nsupply_pressure_pa = 1e6\ntank_pressure_pa = 2e6\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.supply_pressure_pa"), HasSubstr("> tank pressure")));
  EXPECT_THAT(reject("[plant]\nsupply_pressure_pa = 1e6\ntank_pressure_pa = 1e6\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.supply_pressure_pa")));
  EXPECT_THAT(reject("[plant]\npassive_pressure_pa = 3e7\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.passive_pressure_pa"), HasSubstr("within")));
}

TEST_F(ScenarioRejects, InitialStateOutsideTheModel) {
  EXPECT_THAT(reject("[initial]\np1_pa = 3e7\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("initial.p1_pa"), HasSubstr("[Pt, Ps]")));
  EXPECT_THAT(reject("[initial]\nx_m = -1.0\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("initial.x_m"), HasSubstr("V0 + A·x > 0")));
}

TEST_F(ScenarioRejects, NonPositiveDurationsAndPeriods) {
  EXPECT_THAT(reject("[scenario]\nduration_s = 0\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("scenario.duration_s"), HasSubstr("> 0")));
  EXPECT_THAT(reject("[scenario]\noutput_period_s = -1e-3\n"), HasSubstr("scenario.output_period_s"));
  EXPECT_THAT(reject("[control]\nsample_period_s = 0\n"), HasSubstr("control.sample_period_s"));
  EXPECT_THAT(reject("[integrator]\nstep_s = 0\n"), HasSubstr("integrator.step_s"));
  EXPECT_THAT(reject("[integrator]\nrel_tol = -1\n"), HasSubstr("integrator.rel_tol"));
}

TEST_F(ScenarioRejects, NanAndInfinity) {
  EXPECT_THAT(reject("[plant]\ninertia_kg_m2 = nan\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.inertia_kg_m2"), HasSubstr("finite"), HasSubstr("nan")));
  EXPECT_THAT(reject("[plant]\nbulk_modulus_pa = inf\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("plant.bulk_modulus_pa"), HasSubstr("finite"), HasSubstr("inf")));
  EXPECT_THAT(reject("[scenario]\nduration_s = +inf\n"), AllOf(HasSubstr("bad.toml:2:"), HasSubstr("scenario.duration_s")));
  // Keys without a sign restriction still have to be finite.
  EXPECT_THAT(reject("[initial]\nx_m = -inf\n"), AllOf(HasSubstr("bad.toml:2:"), HasSubstr("initial.x_m"), HasSubstr("finite")));
  EXPECT_THAT(reject("[dobapc]\nt_hat0_nm = nan\n"), AllOf(HasSubstr("bad.toml:2:"), HasSubstr("dobapc.t_hat0_nm")));
  EXPECT_THAT(reject("[load]\ntype = \"table\"\ntime_s = [0, 1]\nvalue_n = [0, nan]\n"),
              AllOf(HasSubstr("bad.toml:4:"), HasSubstr("load.value_n"), HasSubstr("finite")));
}

TEST_F(ScenarioRejects, InconsistentSignals) {
  EXPECT_THAT(reject("[load]\ntype = \"table\"\ntime_s = [0, 1, 1]\nvalue_n = [0, 1, 2]\n"),
              AllOf(HasSubstr("bad.toml:3:"), HasSubstr("load.time_s"), HasSubstr("strictly increasing")));
  EXPECT_THAT(reject("[load]\ntype = \"table\"\ntime_s = [0, 1]\nvalue_n = [0]\n"),
              AllOf(HasSubstr("bad.toml:4:"), HasSubstr("load.value_n"), HasSubstr("as many values")));
  EXPECT_THAT(reject("[reference]\ntype = \"ramp\"\nstart_s = 2\nend_s = 1\n"),
              AllOf(HasSubstr("bad.toml:4:"), HasSubstr("reference.end_s"), HasSubstr("end_s >= start_s")));
  EXPECT_THAT(reject("[reference]\ntype = \"paper\"\n"),
              AllOf(HasSubstr("bad.toml:2:"), HasSubstr("reference.type")));  // eq. (28) is a force
}

TEST_F(ScenarioRejects, UnreadableCsv) {
  dir_.write("load.csv", "t_s,force_n\n0,1\n0.5,2\n1.0,abc\n");
  EXPECT_THAT(reject("[load]\ntype = \"csv\"\nfile = \"load.csv\"\nvalue_column = \"force\"\n"),
              AllOf(HasSubstr("bad.toml:3:"), HasSubstr("load.file"), HasSubstr("load.csv:1:"),
                    HasSubstr("no column 'force'"), HasSubstr("t_s, force_n")));
  EXPECT_THAT(reject("[load]\ntype = \"csv\"\nfile = \"load.csv\"\nvalue_column = \"force_n\"\n"),
              AllOf(HasSubstr("load.csv:4:"), HasSubstr("column 'force_n'"), HasSubstr("expected a finite number"),
                    HasSubstr("'abc'")));
  dir_.write("short.csv", "t_s,force_n\n0,1\n0.5\n");
  EXPECT_THAT(reject("[load]\ntype = \"csv\"\nfile = \"short.csv\"\nvalue_column = \"force_n\"\n"),
              AllOf(HasSubstr("short.csv:3:"), HasSubstr("missing column 'force_n'")));
  dir_.write("back.csv", "t_s,force_n\n0,1\n0.5,2\n0.4,3\n");
  EXPECT_THAT(reject("[load]\ntype = \"csv\"\nfile = \"back.csv\"\nvalue_column = \"force_n\"\n"),
              AllOf(HasSubstr("back.csv:4:"), HasSubstr("strictly increasing")));
  EXPECT_THAT(reject("[load]\ntype = \"csv\"\nfile = \"load.csv\"\n"),
              AllOf(HasSubstr("load.value_column"), HasSubstr("missing")));
}

// A CSV the scenario names but that cannot be read used to be reported by the CSV's name alone,
// without the scenario file, line and key that referred to it.
TEST_F(ScenarioRejects, MissingCsvNamesTheScenarioKeyThatReferredToIt) {
  EXPECT_THAT(reject("[load]\ntype = \"csv\"\n\nfile = \"nowhere.csv\"\nvalue_column = \"force_n\"\n"),
              AllOf(HasSubstr("bad.toml:4:"), HasSubstr("load.file"), HasSubstr("nowhere.csv"),
                    HasSubstr("no such CSV file")));
}

TEST(ScenarioCsv, RelativeCsvPathIsResolvedFromTheScenarioFolder) {
  const test::TempDir dir;
  std::filesystem::create_directories(dir / "data");
  dir.write("data/f.csv", "time,f\n0,0\n2,10\n");
  const Scenario sc = load_scenario(dir.write("s.toml", "[load]\ntype = \"csv\"\nfile = \"data/f.csv\"\n"
                                                        "time_column = \"time\"\nvalue_column = \"f\"\n"));
  EXPECT_DOUBLE_EQ(sc.load_force_n.eval(0.5).value, 2.5);
}

TEST(ScenarioRegistry, UnknownControllerListsTheKnownOnes) {
  const Scenario sc = load_scenario(test::paper_scenario());
  EXPECT_NE(make_controller(sc, "pid"), nullptr);
  EXPECT_NE(make_controller(sc, "dobapc"), nullptr);
  try {
    (void)make_controller(sc, "lqr");
    ADD_FAILURE() << "lqr accepted";
  } catch (const ScenarioError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("'lqr'"), HasSubstr("pid"), HasSubstr("dobapc")));
  }
}


// cats serve's scenarios are texts: merged with overrides they read back to the same scenario,
// their numbers are the file's, and a CSV signal is refused before its file is opened (the
// message is the refusal, not "cannot be opened", for a file that does not exist).
TEST(ScenarioText, MergedTextReadsBackAndRefusesACsvSignalBeforeOpeningIt) {
  const std::string text = test::read_text(test::paper_scenario());
  const std::string merged = merged_scenario_toml_text(text, "paper.toml", {"pid.kp_v_per_m=3000"});
  const Scenario a = load_scenario_text(merged, "paper.toml");
  EXPECT_EQ(a.params<PidParams>("pid").kp_v_per_m, 3000.0);
  EXPECT_EQ(a.sim.duration_s, load_scenario(test::paper_scenario()).sim.duration_s);
  const auto from_text = scenario_numbers_text(text, "paper.toml");
  const auto from_file = scenario_numbers(test::paper_scenario());
  ASSERT_EQ(from_text.size(), from_file.size());
  for (std::size_t i = 0; i < from_text.size(); ++i) {
    EXPECT_EQ(from_text[i].section + "." + from_text[i].key, from_file[i].section + "." + from_file[i].key);
    EXPECT_EQ(from_text[i].value, from_file[i].value) << from_text[i].key;
  }
  const std::string csv = "[load]\ntype = \"csv\"\nfile = \"/nonexistent/secret.csv\"\n";
  EXPECT_THAT([&] { (void)merged_scenario_toml_text(csv, "up.toml"); },
              ThrowsMessage<ScenarioError>(AllOf(HasSubstr("up.toml: [load] type = \"csv\""), Not(HasSubstr("opened")))));
  EXPECT_THAT([&] { (void)merged_scenario_toml_text(text, "paper.toml", {"reference.type=\"csv\"", "reference.file=\"/x.csv\""}); },
              ThrowsMessage<ScenarioError>(HasSubstr("[reference] type = \"csv\"")));
}

}  // namespace
}  // namespace cats
