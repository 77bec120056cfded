// The loader's split (issue 9, items 1, 3 and 5): one parser per section, the plants' sections
// read by their registry entries, RigParams::validate(), one set of Table 1 relations for the
// loader and ReducedParams::validate(), and checks that depend on the loop (PID's τ = 0, ADRC's
// Euler ESO) made by the params with a ValidationContext, through the library API.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cats/control/adrc.hpp"
#include "cats/control/pid.hpp"
#include "cats/plant/reduced.hpp"
#include "cats/plant/rig.hpp"
#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "support.hpp"

namespace cats {
namespace {

using testing::AllOf;
using testing::HasSubstr;

std::string load_error(const std::string& body) {
  test::TempDir dir;
  try {
    (void)load_scenario(dir.write("k.toml", body));
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(loaded)";
}

std::vector<std::string> keys_of(const std::vector<ParamProblem>& problems) {
  std::vector<std::string> keys;
  for (const ParamProblem& q : problems) keys.push_back(q.key);
  return keys;
}

// Every section the loader hands out (simulation, plant and controller sections) rejects a key
// its parser did not read, at that key's line.
TEST(Sections, EverySectionRejectsAnUnknownKeyAtItsLine) {
  std::vector<std::string> sections = reserved_section_names();
  for (const std::string& c : controller_names()) sections.push_back(c);
  for (const PlantEntry& e : plant_entries()) {
    EXPECT_NE(std::find(sections.begin(), sections.end(), e.section), sections.end()) << e.name;
  }
  for (const std::string& s : sections) {
    test::TempDir dir;
    const auto file = dir.write("k.toml", fmt::format("# one\n[{}]\nbogus_key = 1\n", s));
    EXPECT_THAT([&] { (void)load_scenario(file); },
                testing::ThrowsMessage<UnknownKeyError>(AllOf(HasSubstr("k.toml:3:"), HasSubstr("unknown key 'bogus_key'"))))
        << s;
  }
}

// [plant] and [rig] are read by their plant entries, whichever model runs; [plant] model and
// [control] controller default to the registry's first entries.
TEST(Sections, PlantSectionsAreReadByTheirEntriesAndDefaultsComeFromTheRegistry) {
  for (const PlantEntry& e : plant_entries()) {
    EXPECT_TRUE(e.parse) << e.name;
    EXPECT_TRUE(e.make) << e.name;
  }
  test::TempDir dir;
  const Scenario sc = load_scenario(
      dir.write("k.toml", "[plant]\ninertia_kg_m2 = 3e6\n[rig.cylinders]\nbore_m = 0.5\nrod_m = 0.4\n"));
  EXPECT_EQ(sc.plant_model, default_plant_name());
  EXPECT_EQ(default_plant_name(), plant_names().front());
  EXPECT_EQ(sc.controller, default_controller_name());
  EXPECT_EQ(default_controller_name(), controller_names().front());
  EXPECT_EQ(sc.reduced.inertia_kg_m2, 3e6);
  EXPECT_EQ(sc.rig.cylinders.bore_m, 0.5);
  EXPECT_EQ(sc.rig.cylinders.rod_m, 0.4);
  // The rig's defaults start from [plant] and [load] (read before [rig]).
  const Scenario rig = load_scenario(dir.write("r.toml", "[plant]\nlever_arm_m = 4\n[load]\nlever_arm_m = 6\n"));
  EXPECT_EQ(rig.rig.geometry.cylinders[0].box_x_m, 4.0);
  EXPECT_EQ(rig.rig.load_cylinders.cylinders[0].box_x_m, 6.0);
}

TEST(RigValidate, DefaultsAreValidAndEveryProblemIsListed) {
  const ReducedParams t1;
  RigParams r = default_rig_params(t1, 5.0);
  EXPECT_TRUE(r.validate(t1).empty());
  r.geometry.cylinders[0].shield_x_m = r.geometry.cylinders[0].box_x_m;
  r.geometry.cylinders[0].shield_y_m = r.geometry.cylinders[0].box_y_m;  // a strut of length 0
  r.cylinders.rod_m = 0.7;                                               // wider than the bore
  r.seals.static_n = -1.0;
  r.circuit.relief_full_open_pressure_pa = 4e5;  // below its cracking pressure
  r.oil.air_fraction = 1.0;
  EXPECT_EQ(keys_of(r.validate(t1)),
            (std::vector<std::string>{"geometry.shield_pin_y_m", "cylinders.rod_m", "seals.static_n",
                                      "circuit.relief_full_open_pressure_pa", "oil.air_fraction"}));
  EXPECT_THAT([&] { RigPlant(t1, r, {}, Signal::constant(0.0), 5.0); },
              testing::ThrowsMessage<std::invalid_argument>(AllOf(HasSubstr("cylinders.rod_m"), HasSubstr("oil.air_fraction"))));
  // The relief must open above the tank pressure of Table 1.
  RigParams ok = default_rig_params(t1, 5.0);
  ReducedParams high_tank = t1;
  high_tank.tank_pressure_pa = 6e5;
  high_tank.passive_pressure_pa = 6e5;
  EXPECT_EQ(keys_of(ok.validate(high_tank)), (std::vector<std::string>{"circuit.relief_full_open_pressure_pa"}));
}

TEST(RigValidate, TheLoaderGivesEachRelationItsFileAndLine) {
  const std::string what = load_error("[rig.cylinders]\nbore_m = 0.5\nrod_m = 0.6\n[rig.oil]\nair_fraction = 1\n");
  EXPECT_THAT(what, HasSubstr("k.toml:3: rig.cylinders.rod_m: expected rod_m < bore_m = 0.5 m, got 0.6 m")) << what;
  EXPECT_THAT(what, HasSubstr("k.toml:5: rig.oil.air_fraction: expected a volume fraction < 1, got 1")) << what;
}

// The loader's [plant] relations are ReducedParams::validate()'s, blamed on the key the file sets.
TEST(ReducedValidate, TheLoaderAndValidateShareTheRelations) {
  ReducedParams p;
  p.tank_pressure_pa = 3e7;
  const std::vector<ParamProblem> problems = p.validate();
  ASSERT_FALSE(problems.empty());
  ASSERT_EQ(problems[0].key, "supply_pressure_pa");
  EXPECT_THAT(load_error("[plant]\ntank_pressure_pa = 3e7\n"),
              HasSubstr(fmt::format("k.toml:2: plant.tank_pressure_pa: expected {}, got {}", problems[0].expected, problems[0].got)));
  EXPECT_THAT(load_error("[plant]\nsupply_pressure_pa = 2e5\ntank_pressure_pa = 3e5\n"),
              HasSubstr(fmt::format("k.toml:2: plant.supply_pressure_pa: expected supply pressure > tank pressure")));
}

PidParams unfiltered_pid() {
  PidParams p;
  p.derivative_source = DerivativeSource::filtered_difference;
  p.derivative_filter_time_constant_s = 0.0;  // v_k = (x_k − w_{k−1})/Ts: a pure difference
  return p;
}

// τ = 0 divides by the sample period: a continuous loop would divide by zero.
TEST(ModeAware, PidTauZeroIsValidOnlyForASampledLoop) {
  const PidParams p = unfiltered_pid();
  EXPECT_TRUE(p.validate().empty());
  EXPECT_EQ(keys_of(p.validate(ValidationContext::continuous())), (std::vector<std::string>{"derivative_filter_time_constant_s"}));
  EXPECT_TRUE(p.validate(ValidationContext::sampled_every(1e-3)).empty());
  EXPECT_EQ(keys_of(p.validate(ValidationContext::sampled_every(0.0))), (std::vector<std::string>{"sample_period_s"}));
  EXPECT_THAT([&] { Pid(p, ValidationContext::continuous()); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("derivative_filter_time_constant_s expected > 0 in continuous mode")));
  EXPECT_NO_THROW(Pid(p, ValidationContext::sampled_every(1e-3)));
  EXPECT_EQ(keys_of(Pid(p).validate(ValidationContext::continuous())), (std::vector<std::string>{"derivative_filter_time_constant_s"}));
}

// The Euler ESO's poles are 1 − ω_o·Ts: the constructor for that loop refuses ω_o·Ts >= 2.
TEST(ModeAware, AdrcEulerObserverIsRefusedByTheConstructorForItsLoop) {
  AdrcParams p;
  p.discretisation = AdrcDiscretisation::euler;
  p.omega_o_rad_per_s = 400.0;
  EXPECT_NO_THROW(Adrc(p, ValidationContext::continuous()));
  EXPECT_NO_THROW(Adrc(p, ValidationContext::sampled_every(4.9e-3)));
  EXPECT_THAT([&] { Adrc(p, ValidationContext::sampled_every(5e-3)); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("omega_o_rad_per_s expected < 2/sample_period_s = 400")));
  p.discretisation = AdrcDiscretisation::zoh;
  EXPECT_NO_THROW(Adrc(p, ValidationContext::sampled_every(5e-3)));
}

// A library user's scenario: the params set in code, not in TOML, are checked for the run's loop
// by run_scenario, also for a registered controller whose factory builds without the loop.
TEST(ModeAware, RunScenarioChecksTheControllerForItsLoop) {
  register_controller(controller_entry<PidParams>(
      "pid_unfiltered", "a PID with a pure difference, built without its loop",
      [](SectionReader&, const ControllerContext&) { return unfiltered_pid(); },
      [](const PidParams& p, const Scenario&) { return std::make_unique<Pid>(p); }));
  test::TempDir dir;
  Scenario sc = load_scenario(dir.write("k.toml", "[scenario]\nduration_s = 0.02\n"));
  sc.params<PidParams>("pid") = unfiltered_pid();
  for (const char* name : {"pid", "pid_unfiltered"}) {
    EXPECT_THAT([&] { (void)run_scenario(sc, name); },
                testing::ThrowsMessage<std::invalid_argument>(HasSubstr("derivative_filter_time_constant_s"))) << name;
  }
  sc.sim.mode = ControlMode::sampled;
  for (const char* name : {"pid", "pid_unfiltered"}) {
    const RunOutput out = run_scenario(sc, name);
    EXPECT_TRUE(out.result.complete) << name << ": " << out.result.error;
  }
}

// simulate() itself checks the controller for the loop it runs it in: a Pid built in code without
// its loop (τ = 0) is refused for continuous control instead of dividing by zero.
TEST(ModeAware, SimulateChecksTheControllerForItsLoop) {
  const ReducedPlant plant(ReducedParams{}, {}, Signal::constant(0.0), 5.0);
  const Pid pid(unfiltered_pid());
  SimulationSettings s;
  s.duration_s = 0.01;
  EXPECT_THAT([&] { (void)simulate(plant, pid, Signal::constant(0.0), s); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("derivative_filter_time_constant_s")));
  s.mode = ControlMode::sampled;
  EXPECT_TRUE(simulate(plant, pid, Signal::constant(0.0), s).complete);
}

// `cats list` shows the plants' keys, each with its doc, from the parsers.
TEST(Sections, CatsListDescribesEveryPlantKey) {
  std::size_t plant = 0, rig = 0;
  for (const KeyDescription& k : describe_scenario_keys()) {
    const bool is_plant = k.section == "plant", is_rig = k.section == "rig" || k.section.rfind("rig.", 0) == 0;
    if (!is_plant && !is_rig) continue;
    (is_plant ? plant : rig) += 1;
    EXPECT_FALSE(k.doc.empty()) << k.section << "." << k.key;
  }
  EXPECT_EQ(plant, 12u);  // model and Table 1's 11 parameters
  EXPECT_GT(rig, 60u);
}

}  // namespace
}  // namespace cats
