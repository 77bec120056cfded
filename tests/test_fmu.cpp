// The FMI 2.0 co-simulation FMUs of `cats export fmu` (docs/fmu.md), through a test-only importer
// (fmu_importer.hpp): the model description follows the standard's rules, the binary needs
// nothing but libc, libm and the loader, and controller and plant FMUs co-simulated at the sample
// period give cats' own sampled run of the same scenario.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "cats/scenario/scenario.hpp"
#include "cats/sim/closed_loop.hpp"
#include "cats/sim/simulate.hpp"
#include "fmu_importer.hpp"
#include "support.hpp"

namespace cats {
namespace {
namespace fmi = test::fmi;

std::filesystem::path scenario_file(const char* name) { return std::filesystem::path(CATS_SOURCE_DIR) / "scenarios" / name; }

// `cats export fmu` with fixed arguments (no user input reaches the shell).
std::filesystem::path export_fmu(const test::TempDir& dir, const std::string& scenario, const std::string& unit,
                                 const std::string& leaf, const std::vector<std::string>& extra = {}) {
  const std::filesystem::path out = dir.path() / leaf;
  std::string cmd = test::shell_quote(CATS_CLI) + " export fmu " + test::shell_quote(scenario) + " --unit " + unit + " --out " +
                    test::shell_quote(out.string());
  for (const std::string& e : extra) {
    cmd += ' ';
    cmd += test::shell_quote(e);
  }
  const test::ShellOutcome o = test::run_shell(cmd);
  if (o.status != 0) throw std::runtime_error("cats export fmu failed: " + o.out);
  return out;
}

// The ideal sampled loop of paper.toml (no sampling effects), for the co-simulation match.
const std::vector<std::string> kSampled = {"--set", "control.mode=\"sampled\""};

// Controller and plant FMUs co-simulated by a Gauss–Seidel master at the sample period: the plant's
// sensors into the controller, its command (direct feedthrough) into the plant, then both step.
struct CoSimulation {
  std::vector<double> t, u;
  // Per cats trajectory column: the plant's sensors and load, the controller's memory.
  std::map<std::string, std::vector<double>> columns;
};

CoSimulation cosimulate(fmi::Instance& ctl, fmi::Instance& plant, const fmi::ModelDescription& ctl_md, const Scenario& sc,
                        std::size_t steps, bool inputs_reference = true) {
  ctl.initialise();
  plant.initialise();
  std::vector<std::string> memory;
  for (const auto& v : ctl_md.variables) {
    if (v.name.rfind("state.", 0) == 0) memory.push_back(v.name);
  }
  const std::vector<std::pair<std::string, std::string>> plant_columns = {
      {"x", "x_m"}, {"v", "v_mps"}, {"p1", "p1_pa"}, {"p2", "p2_pa"}, {"load_torque", "load_torque_nm"}};
  CoSimulation out;
  const double ts = sc.sim.sample_period_s;
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * ts;
    for (const char* y : {"x", "v", "p1", "p2"}) EXPECT_EQ(ctl.set(y, plant.get(y)), fmi2OK);
    if (inputs_reference) {
      const Reference r = reference_at(sc.reference_m, t);
      ctl.set("x_d", r.x_m);
      ctl.set("v_d", r.v_mps);
      ctl.set("a_d", r.a_mps2);
      ctl.set("j_d", r.j_mps3);
    }
    const double u = ctl.get("u");
    EXPECT_EQ(plant.set("u", u), fmi2OK);
    out.t.push_back(t);
    out.u.push_back(u);
    out.columns["u_v"].push_back(u);
    for (const auto& [var, column] : plant_columns) out.columns[column].push_back(plant.get(var));
    for (const auto& m : memory) out.columns[m.substr(6)].push_back(ctl.get(m));
    if (ctl.step(t, ts) != fmi2OK) throw std::runtime_error("controller doStep: " + ctl.log().all());
    if (plant.step(t, ts) != fmi2OK) throw std::runtime_error("plant doStep: " + plant.log().all());
  }
  return out;
}

// cats' own sampled run, one row per sample.
Trajectory cats_run(Scenario sc, const std::string& controller, std::size_t steps) {
  sc.sim.output_period_s = sc.sim.sample_period_s;
  sc.sim.duration_s = static_cast<double>(steps - 1) * sc.sim.sample_period_s;
  const auto plant = make_plant(sc);
  const auto ctl = make_controller(sc, controller);
  SimulationResult r = simulate(*plant, *ctl, sc.reference_m, sc.sim);
  if (!r.complete) throw std::runtime_error("cats run: " + r.error);
  return std::move(r.trajectory);
}

// max_k |a_k − b_k| / max_k |b_k|: the error relative to the signal's peak.
double relative_error(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0.0, peak = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, std::abs(a[i] - b[i]));
    peak = std::max(peak, std::abs(b[i]));
  }
  return peak > 0.0 ? worst / peak : worst;
}

// Per column, the error relative to the column's peak.
struct Match {
  std::vector<std::pair<std::string, double>> columns;
  [[nodiscard]] double worst() const {
    double w = 0.0;
    for (const auto& [n, e] : columns) w = std::max(w, e);
    return w;
  }
  [[nodiscard]] std::string text() const {
    std::ostringstream s;
    for (const auto& [n, e] : columns) s << " " << n << " " << e;
    return s.str();
  }
};

Match compare(const CoSimulation& co, const Trajectory& ref) {
  Match m;
  EXPECT_EQ(ref.rows(), co.t.size());
  const std::size_t rows = std::min(ref.rows(), co.t.size());
  for (std::size_t k = 0; k < rows; ++k) EXPECT_NEAR(ref.at(k, ref.column("t_s")), co.t[k], 1e-12);
  for (const auto& [name, values] : co.columns) {
    const std::size_t col = ref.column(name);
    std::vector<double> b;
    for (std::size_t k = 0; k < rows; ++k) b.push_back(ref.at(k, col));
    m.columns.emplace_back(name, relative_error(std::vector<double>(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(rows)), b));
  }
  return m;
}

class FmuTest : public ::testing::Test {
 protected:
  test::TempDir dir_;
};

TEST_F(FmuTest, ModelDescriptionFollowsTheStandard) {
  for (const char* unit : {"controller", "plant"}) {
    SCOPED_TRACE(unit);
    std::vector<std::string> extra = kSampled;
    if (std::string(unit) == "controller") extra.insert(extra.end(), {"--controller", "dobapc"});
    const auto file = export_fmu(dir_, scenario_file("paper.toml").string(), unit, std::string(unit) + ".fmu", extra);
    const test::TempDir unpacked;
    const std::vector<std::string> entries = fmi::unzip_to(file, unpacked.path());
    const fmi::ModelDescription md = fmi::read_model_description(unpacked.path() / "modelDescription.xml");
    // The standard's schema is not part of cats (nor of Debian): with CATS_FMI2_SCHEMA set to a
    // copy of fmi2ModelDescription.xsd (and its includes), xmllint validates against it too.
    if (const char* xsd = std::getenv("CATS_FMI2_SCHEMA"); xsd != nullptr && *xsd != '\0') {
      const auto lint = test::run_shell("xmllint --noout --schema " + test::shell_quote(xsd) + " " +
                                        test::shell_quote((unpacked.path() / "modelDescription.xml").string()));
      EXPECT_EQ(lint.status, 0) << lint.out;
    }
    EXPECT_EQ(md.root.at("fmiVersion"), "2.0");
    EXPECT_FALSE(md.root.at("modelName").empty());
    // guid: "{8-4-4-4-12}" hex
    const std::string guid = md.root.at("guid");
    ASSERT_EQ(guid.size(), 38U);
    EXPECT_EQ(guid.front(), '{');
    EXPECT_EQ(guid.back(), '}');
    // The schema's order of the root's elements (fmi2ModelDescription.xsd's sequence).
    const std::vector<std::string> order = {"ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions",
                                            "LogCategories", "DefaultExperiment", "VendorAnnotations", "ModelVariables",
                                            "ModelStructure"};
    std::size_t last = 0;
    for (const std::string& e : md.elements) {
      const auto it = std::find(order.begin(), order.end(), e);
      ASSERT_NE(it, order.end()) << e;
      const auto pos = static_cast<std::size_t>(it - order.begin());
      EXPECT_GE(pos, last) << e << " out of order";
      last = pos;
    }
    const std::string id = md.cosim.at("modelIdentifier");
    EXPECT_NE(std::find(entries.begin(), entries.end(), "binaries/linux64/" + id + ".so"), entries.end());
    EXPECT_NE(std::find(entries.begin(), entries.end(), "resources/scenario.toml"), entries.end());
    EXPECT_EQ(md.cosim.at("canNotUseMemoryManagementFunctions"), "true");
    EXPECT_EQ(md.cosim.count("canGetAndSetFMUstate"), 0U) << "only the true flags are written";
    EXPECT_EQ(md.cosim.count("canHandleVariableCommunicationStepSize"), std::string(unit) == "plant" ? 1U : 0U);
    EXPECT_DOUBLE_EQ(std::stod(md.experiment.at("stepSize")), 1e-3);
    // Variables: unique names and value references; the standard's combinations of causality,
    // variability, initial and start (FMI 2.0 section 2.2.7).
    std::set<std::string> names;
    std::set<unsigned> vrs;
    std::vector<int> outputs;
    const std::set<std::string> units(md.units.begin(), md.units.end());
    for (std::size_t i = 0; i < md.variables.size(); ++i) {
      const auto& v = md.variables[i];
      SCOPED_TRACE(v.name);
      EXPECT_TRUE(names.insert(v.name).second);
      EXPECT_TRUE(vrs.insert(v.vr).second);
      if (!v.unit.empty()) {
        EXPECT_TRUE(units.contains(v.unit)) << "undeclared unit " << v.unit;
      }
      if (v.causality == "input") {
        EXPECT_TRUE(v.start.has_value()) << "an input needs a start value";
        EXPECT_TRUE(v.variability == "continuous" || v.variability == "discrete");
        EXPECT_TRUE(v.initial.empty());
      } else if (v.causality == "output") {
        EXPECT_EQ(v.initial, "calculated");
        EXPECT_FALSE(v.start.has_value()) << "initial = calculated has no start";
        EXPECT_TRUE(v.variability == "continuous" || v.variability == "discrete");
        outputs.push_back(static_cast<int>(i + 1));
      } else {
        EXPECT_EQ(v.causality, "parameter");
        EXPECT_TRUE(v.variability == "fixed" || v.variability == "tunable");
        EXPECT_TRUE(v.start.has_value()) << "a parameter needs a start value";
        if (v.start && v.min) {
          EXPECT_GE(std::stod(*v.start), std::stod(*v.min));
        }
        if (v.start && v.max) {
          EXPECT_LE(std::stod(*v.start), std::stod(*v.max));
        }
      }
    }
    EXPECT_EQ(md.outputs, outputs) << "ModelStructure/Outputs lists every output, in order";
    EXPECT_EQ(md.initial_unknowns, outputs) << "every output is calculated at initialisation";
    if (std::string(unit) == "controller") {
      for (const char* in : {"x", "v", "p1", "p2", "x_d", "v_d", "a_d", "j_d"}) EXPECT_EQ(md.var(in).causality, "input");
      EXPECT_EQ(md.var("u").causality, "output");
      EXPECT_EQ(md.var("u").unit, "V");
      EXPECT_EQ(md.var("p1").unit, "Pa");
      EXPECT_EQ(md.var("dobapc.beta1").variability, "tunable");
      EXPECT_EQ(md.var("control.sample_period_s").variability, "fixed");
      EXPECT_EQ(md.output_dependencies.at(static_cast<int>(md.vr("u") + 1)), "1 2 3 4 5 6 7 8") << "u: direct feedthrough";
    } else {
      EXPECT_EQ(md.var("u").causality, "input");
      for (const char* out : {"x", "v", "p1", "p2", "load_torque", "state.x_m", "state.v_mps", "state.p1_pa"}) {
        EXPECT_EQ(md.var(out).causality, "output") << out;
      }
      EXPECT_EQ(md.var("plant.bulk_modulus_pa").variability, "fixed");
      EXPECT_EQ(md.var("plant.bulk_modulus_pa").start, "1000000000");
    }
  }
}

TEST_F(FmuTest, BinaryNeedsOnlyLibcLibmAndTheLoaderAndExportsOnlyFmi2) {
#ifndef CATS_FMU_SELF_CONTAINED
  GTEST_SKIP() << "the FMU binary is self-contained in the release build (CATS_SELF_CONTAINED) only";
#else
  const auto file = export_fmu(dir_, scenario_file("paper.toml").string(), "plant", "plant.fmu", kSampled);
  const fmi::Fmu fmu(file, dir_.path() / "plant");
  const auto needed = test::run_shell("readelf -d " + test::shell_quote(fmu.binary().string()));
  ASSERT_EQ(needed.status, 0) << needed.out;
  std::istringstream lines(needed.out);
  std::vector<std::string> libs;
  for (std::string line; std::getline(lines, line);) {
    if (line.find("(NEEDED)") == std::string::npos) continue;
    const auto open = line.find('['), close = line.find(']');
    libs.push_back(line.substr(open + 1, close - open - 1));
  }
  for (const std::string& lib : libs) {
    EXPECT_TRUE(lib == "libc.so.6" || lib == "libm.so.6" || lib == "ld-linux-x86-64.so.2") << "needs " << lib;
  }
  const auto symbols = test::run_shell("nm -D --defined-only " + test::shell_quote(fmu.binary().string()));
  ASSERT_EQ(symbols.status, 0) << symbols.out;
  std::istringstream syms(symbols.out);
  int fmi2 = 0;
  for (std::string line; std::getline(syms, line);) {
    const std::string name = line.substr(line.rfind(' ') + 1);
    if (name.rfind("fmi2", 0) == 0) {
      ++fmi2;
    } else {
      ADD_FAILURE() << "exports " << name;
    }
  }
  EXPECT_EQ(fmi2, 34) << "the 34 functions of FMI 2.0 co-simulation";
#endif
}

// What the FMU embeds: every shipped scenario, merged and read back, has every number as it was.
TEST_F(FmuTest, MergedScenarioReadsBackToTheSameNumbers) {
  for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(CATS_SOURCE_DIR) / "scenarios")) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().filename().string());
    const std::filesystem::path merged = dir_.path() / entry.path().filename();
    {
      std::ofstream(merged) << merged_scenario_toml(entry.path());
    }
    const auto a = scenario_numbers(entry.path()), b = scenario_numbers(merged);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].section + "." + a[i].key, b[i].section + "." + b[i].key);
      EXPECT_EQ(a[i].value, b[i].value) << a[i].section << "." << a[i].key;
    }
  }
}

// Bad input: exit 2 with the reason, and an FMU already at --out is left as it was.
TEST_F(FmuTest, ExportRefusesBadInputAndLeavesAnExistingFmuAlone) {
  const auto good = export_fmu(dir_, scenario_file("paper.toml").string(), "plant", "plant.fmu", kSampled);
  const std::string before = test::read_text(good);
  auto cli = [&](const std::string& args) {
    return test::run_shell(test::shell_quote(CATS_CLI) + " export fmu " + test::shell_quote(scenario_file("paper.toml").string()) +
                           " " + args);
  };
  const auto bad_key = cli("--unit plant --set plant.bulk_modulus_pa=-1 --out " + test::shell_quote(good.string()));
  EXPECT_EQ(bad_key.status, 2) << bad_key.out;
  EXPECT_NE(bad_key.out.find("bulk_modulus_pa"), std::string::npos) << bad_key.out;
  EXPECT_EQ(test::read_text(good), before);
  const auto bad_name = cli("--unit controller --controller nosuch --out " + test::shell_quote(good.string()));
  EXPECT_EQ(bad_name.status, 2) << bad_name.out;
  EXPECT_NE(bad_name.out.find("nosuch"), std::string::npos) << bad_name.out;
  const auto bad_out = cli("--unit plant --out " + test::shell_quote((dir_.path() / "plant.zip").string()));
  EXPECT_EQ(bad_out.status, 2) << bad_out.out;
  EXPECT_EQ(test::read_text(good), before);
  // A continuous-control scenario gives the sampled law, validated for the sampled loop.
  const auto cont = export_fmu(dir_, scenario_file("paper.toml").string(), "controller", "cont.fmu");
  const test::TempDir unpacked;
  fmi::unzip_to(cont, unpacked.path());
  EXPECT_NE(test::read_text(unpacked.path() / "resources" / "scenario.toml").find("mode = \"sampled\""), std::string::npos);
  // An overlay (cats tune's tuned.toml) gives the parameters' start values.
  const std::filesystem::path overlay = dir_.path() / "tuned.toml";
  std::ofstream(overlay) << "[pid]\nkp_v_per_m = 3125.5\n";
  const auto tuned = export_fmu(dir_, scenario_file("paper.toml").string(), "controller", "tuned.fmu",
                                {"--controller", "pid", "--overlay", overlay.string()});
  const test::TempDir tuned_dir;
  fmi::unzip_to(tuned, tuned_dir.path());
  EXPECT_EQ(fmi::read_model_description(tuned_dir.path() / "modelDescription.xml").var("pid.kp_v_per_m").start, "3125.5");
  // The same input gives the same file (fixed zip timestamps, GUID from the content).
  EXPECT_EQ(test::read_text(export_fmu(dir_, scenario_file("paper.toml").string(), "plant", "again.fmu", kSampled)), before);
}

// The acceptance test of issue 13: the co-simulation of the reduced plant matches cats' sampled
// run to 1e-9 of each signal's peak, for every built-in controller.
TEST_F(FmuTest, CoSimulationOfTheReducedPlantMatchesCatsSampledRun) {
  const std::size_t steps = 10000;  // paper.toml's 10 s at Ts = 1 ms
  const Scenario sc = load_scenario(scenario_file("paper.toml"), {"control.mode=\"sampled\""});
  const auto plant_file = export_fmu(dir_, scenario_file("paper.toml").string(), "plant", "plant.fmu", kSampled);
  const fmi::Fmu plant_fmu(plant_file, dir_.path() / "plant");
  for (const char* controller : {"pid", "dobapc", "adrc"}) {
    SCOPED_TRACE(controller);
    std::vector<std::string> extra = kSampled;
    extra.insert(extra.end(), {"--controller", controller});
    const auto ctl_file = export_fmu(dir_, scenario_file("paper.toml").string(), "controller", std::string(controller) + ".fmu", extra);
    const fmi::Fmu ctl_fmu(ctl_file, dir_.path() / controller);
    fmi::Instance ctl(ctl_fmu, "controller");
    fmi::Instance plant(plant_fmu, "plant");
    ASSERT_NE(ctl.get(), nullptr) << ctl.log().all();
    ASSERT_NE(plant.get(), nullptr) << plant.log().all();
    const CoSimulation co = cosimulate(ctl, plant, ctl_fmu.md, sc, steps);
    const Trajectory ref = cats_run(sc, controller, steps);
    const Match m = compare(co, ref);
    std::cout << "[ measured ] " << controller << " reduced: max relative error " << m.text() << "\n";
    EXPECT_LE(m.worst(), 1e-9) << m.text();
    // Measured: equal to the last bit (the same compiled cats code, the same steps and stops).
    EXPECT_EQ(m.worst(), 0.0) << m.text();
  }
}

// The rig, integrated by CVODE inside the FMU. cats integrates the plant together with the
// controller's (frozen) memory, whose components enter CVODE's weighted RMS error norm, so the two
// take different steps: each is a solution within the integrator's tolerance, and their
// difference is the integrators' error, amplified in u by dobapc's gains (beta1 = 1.25e12). It
// must shrink with the tolerance (measured: u 3.7e-4 of its peak at paper-rig.toml's rel_tol =
// abs_tol = 1e-7, 1.1e-6 at 1e-10). Ideal sensors: the rig's 1 µm displacement quantiser turns that difference
// into whole LSB steps that the loop then follows (docs/fmu.md).
TEST_F(FmuTest, CoSimulationOfTheRigMatchesCatsSampledRunToTheIntegratorTolerance) {
  const std::size_t steps = 2000;  // 2 s at Ts = 1 ms
  auto run = [&](const std::string& tol) {
    const std::vector<std::string> sets = {"control.mode=\"sampled\"", "control.controller=\"dobapc\"", "rig.sensors.ideal=true",
                                           "integrator.rel_tol=" + tol, "integrator.abs_tol=" + tol};
    const Scenario sc = load_scenario(scenario_file("paper-rig.toml"), sets);
    std::vector<std::string> extra;
    for (const auto& s : sets) extra.insert(extra.end(), {"--set", s});
    const auto plant_file = export_fmu(dir_, scenario_file("paper-rig.toml").string(), "plant", "rig" + tol + ".fmu", extra);
    const auto ctl_file = export_fmu(dir_, scenario_file("paper-rig.toml").string(), "controller", "ctl" + tol + ".fmu", extra);
    const fmi::Fmu plant_fmu(plant_file, dir_.path() / ("rig" + tol));
    const fmi::Fmu ctl_fmu(ctl_file, dir_.path() / ("ctl" + tol));
    fmi::Instance ctl(ctl_fmu, "controller");
    fmi::Instance plant(plant_fmu, "rig");
    EXPECT_NE(ctl.get(), nullptr) << ctl.log().all();
    EXPECT_NE(plant.get(), nullptr) << plant.log().all();
    const CoSimulation co = cosimulate(ctl, plant, ctl_fmu.md, sc, steps);
    const Match m = compare(co, cats_run(sc, "dobapc", steps));
    std::cout << "[ measured ] dobapc rig, tolerance " << tol << ": max relative error" << m.text() << "\n";
    return m.worst();
  };
  const double coarse = run("1e-7");  // paper-rig.toml's tolerance
  const double fine = run("1e-10");
  EXPECT_LE(coarse, 1e-3);
  EXPECT_LE(fine, 1e-5);
  EXPECT_LE(fine, coarse / 10.0) << "the difference is the integrators' error: it must shrink with the tolerance";
}

// The rig's breakpoints (the directional valve's switch at the reversal, and the end of its
// transition) inside one communication step: the plant stops and restarts its integrator at each,
// so one step over both gives what three steps that end on them give.
TEST_F(FmuTest, PlantStopsAtItsBreakpointsInsideACommunicationStep) {
  const std::vector<std::string> sets = {"rig.circuit.reversal_time_s=0.05", "rig.circuit.directional_transition_s=0.02"};
  std::vector<std::string> extra;
  for (const auto& s : sets) extra.insert(extra.end(), {"--set", s});
  const fmi::Fmu fmu(export_fmu(dir_, scenario_file("rig-reversal.toml").string(), "plant", "rig.fmu", extra), dir_.path() / "rig");
  auto run = [&](const std::vector<double>& points) {
    fmi::Instance p(fmu, "rig");
    p.initialise();
    for (std::size_t i = 0; i + 1 < points.size(); ++i) {
      p.set("u", 1.0);
      EXPECT_EQ(p.step(points[i], points[i + 1] - points[i]), fmi2OK) << p.log().all();
    }
    std::vector<double> x;
    for (const auto& v : fmu.md.variables) {
      if (v.name.rfind("state.", 0) == 0) x.push_back(p.get(v.name));
    }
    return x;
  };
  const std::vector<double> one = run({0.0, 0.1});
  const std::vector<double> split = run({0.0, 0.05, 0.05 + 0.02, 0.1});
  ASSERT_EQ(one.size(), split.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_NEAR(one[i], split[i], 1e-12 * std::max(1.0, std::abs(split[i]))) << fmu.md.variables[i].name;
  }
}

// The plant's extra load torque input: a constant load F1 plus an extra L·(F2 − F1) is the
// constant load F2.
TEST_F(FmuTest, ExtraLoadTorqueInputAddsToTheScenarioLoad) {
  const double lever_m = 5.0, f1 = 1e5, f2 = 3e5;
  auto plant_fmu = [&](double f, const std::string& leaf) {
    return export_fmu(dir_, scenario_file("paper.toml").string(), "plant", leaf + ".fmu",
                      {"--set", "load.type=\"constant\"", "--set", "load.value_n=" + std::to_string(f), "--set",
                       "load.lever_arm_m=" + std::to_string(lever_m)});
  };
  const fmi::Fmu a_fmu(plant_fmu(f1, "a"), dir_.path() / "a");
  const fmi::Fmu b_fmu(plant_fmu(f2, "b"), dir_.path() / "b");
  EXPECT_EQ(a_fmu.md.output_dependencies.at(static_cast<int>(a_fmu.md.vr("load_torque") + 1)),
            std::to_string(a_fmu.md.vr("extra_load_torque") + 1));
  auto run = [&](const fmi::Fmu& fmu, double extra_nm) {
    fmi::Instance p(fmu, "p");
    p.initialise();
    EXPECT_EQ(p.set("extra_load_torque", extra_nm), fmi2OK);
    const double torque = p.get("load_torque");
    for (int k = 0; k < 200; ++k) {
      p.set("u", 0.5);
      EXPECT_EQ(p.step(k * 1e-3, 1e-3), fmi2OK) << p.log().all();
    }
    return std::vector<double>{torque, p.get("state.x_m"), p.get("state.v_mps"), p.get("state.p1_pa")};
  };
  const auto a = run(a_fmu, lever_m * (f2 - f1)), b = run(b_fmu, 0.0), a0 = run(a_fmu, 0.0);
  EXPECT_DOUBLE_EQ(a[0], lever_m * f2);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-9 * std::max(std::abs(b[i]), 1e-9)) << i;
  EXPECT_GT(std::abs(a0[1] - b[1]), 1e3 * 1e-9 * std::abs(b[1])) << "the extra load must matter";
}

// scenario_reference = true: the controller reads the scenario's reference at each sample, the
// same values a master gives through x_d … j_d (a sine: every derivative is used).
TEST_F(FmuTest, ScenarioReferenceEqualsTheReferenceGivenAsInputs) {
  const std::size_t steps = 500;
  const Scenario sc = load_scenario(scenario_file("sine-tracking.toml"), {"control.mode=\"sampled\""});
  const fmi::Fmu ctl_fmu(export_fmu(dir_, scenario_file("sine-tracking.toml").string(), "controller", "ctl.fmu", kSampled),
                         dir_.path() / "ctl");
  const fmi::Fmu plant_fmu(export_fmu(dir_, scenario_file("sine-tracking.toml").string(), "plant", "plant.fmu", kSampled),
                           dir_.path() / "plant");
  fmi::Instance given(ctl_fmu, "given"), inside(ctl_fmu, "inside"), plant(plant_fmu, "plant");
  const fmi2ValueReference flag = ctl_fmu.md.vr("scenario_reference");
  const fmi2Boolean on = fmi2True;
  ASSERT_EQ(inside.api().set_boolean(inside.get(), &flag, 1, &on), fmi2OK);
  for (auto* i : {&given, &inside, &plant}) i->initialise();
  const fmi2Boolean off = fmi2False;
  EXPECT_EQ(inside.api().set_boolean(inside.get(), &flag, 1, &off), fmi2Error) << "fixed after initialisation";
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * sc.sim.sample_period_s;
    const Reference r = reference_at(sc.reference_m, t);
    for (const char* y : {"x", "v", "p1", "p2"}) {
      given.set(y, plant.get(y));
      inside.set(y, plant.get(y));
    }
    given.set("x_d", r.x_m);
    given.set("v_d", r.v_mps);
    given.set("a_d", r.a_mps2);
    given.set("j_d", r.j_mps3);
    const double u = given.get("u");
    ASSERT_EQ(inside.get("u"), u) << "sample " << k;
    plant.set("u", u);
    for (auto* i : {&given, &inside, &plant}) ASSERT_EQ(i->step(t, sc.sim.sample_period_s), fmi2OK);
  }
}

// Two instances of one controller FMU (and of one plant FMU) in one process, in lockstep with
// different gains: each gives what it gives alone.
TEST_F(FmuTest, TwoInstancesOfOneFmuDoNotShareState) {
  const std::size_t steps = 2000;
  const Scenario sc = load_scenario(scenario_file("paper.toml"), {"control.mode=\"sampled\""});
  std::vector<std::string> extra = kSampled;
  extra.insert(extra.end(), {"--controller", "pid"});
  const fmi::Fmu ctl_fmu(export_fmu(dir_, scenario_file("paper.toml").string(), "controller", "pid.fmu", extra), dir_.path() / "pid");
  const fmi::Fmu plant_fmu(export_fmu(dir_, scenario_file("paper.toml").string(), "plant", "plant.fmu", kSampled),
                           dir_.path() / "plant");
  const double kp = ctl_fmu.md.var("pid.kp_v_per_m").start ? std::stod(*ctl_fmu.md.var("pid.kp_v_per_m").start) : 0.0;
  ASSERT_GT(kp, 0.0);
  auto alone = [&](double gain) {
    fmi::Instance c(ctl_fmu, "alone");
    fmi::Instance p(plant_fmu, "alone-plant");
    EXPECT_EQ(c.set("pid.kp_v_per_m", gain), fmi2OK);
    return cosimulate(c, p, ctl_fmu.md, sc, steps);
  };
  const CoSimulation a_alone = alone(kp), b_alone = alone(2.0 * kp);
  fmi::Instance ca(ctl_fmu, "a"), cb(ctl_fmu, "b");
  fmi::Instance pa(plant_fmu, "pa"), pb(plant_fmu, "pb");
  ASSERT_EQ(cb.set("pid.kp_v_per_m", 2.0 * kp), fmi2OK);
  for (auto* i : {&ca, &cb, &pa, &pb}) i->initialise();
  std::vector<double> ua, ub;
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * sc.sim.sample_period_s;
    for (auto [c, p] : {std::pair{&ca, &pa}, std::pair{&cb, &pb}}) {
      for (const char* y : {"x", "v", "p1", "p2"}) c->set(y, p->get(y));
      p->set("u", c->get("u"));
    }
    ua.push_back(ca.get("u"));
    ub.push_back(cb.get("u"));
    for (auto* i : {&ca, &cb, &pa, &pb}) ASSERT_EQ(i->step(t, sc.sim.sample_period_s), fmi2OK);
  }
  EXPECT_EQ(ua, a_alone.u);
  EXPECT_EQ(ub, b_alone.u);
  EXPECT_NE(ua, ub) << "the gains differ, so must the commands";
}

TEST_F(FmuTest, ErrorPathsFollowTheStandard) {
  std::vector<std::string> extra = kSampled;
  extra.insert(extra.end(), {"--controller", "pid"});
  const fmi::Fmu ctl_fmu(export_fmu(dir_, scenario_file("paper.toml").string(), "controller", "pid.fmu", extra), dir_.path() / "pid");
  const fmi::Fmu plant_fmu(export_fmu(dir_, scenario_file("paper.toml").string(), "plant", "plant.fmu", kSampled),
                           dir_.path() / "plant");
  {  // a wrong GUID: no instance, and a message
    fmi::Instance c(ctl_fmu, "wrong-guid", "{00000000-0000-0000-0000-000000000000}");
    EXPECT_EQ(c.get(), nullptr);
    EXPECT_NE(c.log().all().find("fmuGUID"), std::string::npos) << c.log().all();
  }
  {  // a message with '%' in it reaches the (printf-style) logger as text
    fmi::Instance c(ctl_fmu, "percent", "{%s%n%s}");
    EXPECT_EQ(c.get(), nullptr);
    EXPECT_NE(c.log().all().find("'{%s%n%s}'"), std::string::npos) << c.log().all();
  }
  fmi::Instance c(ctl_fmu, "c");
  ASSERT_NE(c.get(), nullptr);
  // Out of sequence: a step before initialisation, an output before initialisation.
  EXPECT_EQ(c.step(0.0, 1e-3), fmi2Error);
  EXPECT_NE(c.log().all().find("not allowed in phase 'instantiated'"), std::string::npos) << c.log().all();
  // An invalid parameter: outside its range, with the range in the message; the value is kept.
  EXPECT_EQ(c.set("pid.kp_v_per_m", -1.0), fmi2Error);
  EXPECT_NE(c.log().all().find("pid.kp_v_per_m = -1"), std::string::npos) << c.log().all();
  EXPECT_EQ(c.set("control.sample_period_s", std::nan("")), fmi2Error);
  EXPECT_EQ(c.set("u", 1.0), fmi2Error) << "an output cannot be set";
  c.initialise();
  EXPECT_EQ(c.step(0.0, 2e-3), fmi2Error) << "a step that is not the sample period";
  EXPECT_NE(c.log().all().find("is not the sample period"), std::string::npos);
  EXPECT_EQ(c.step(5e-3, 1e-3), fmi2Error) << "a step that skips ahead";
  EXPECT_EQ(c.set("control.sample_period_s", 2e-3), fmi2Error) << "fixed after initialisation";
  // A tunable gain between steps: accepted, and the command follows it.
  c.set("x", 1e-3);
  const double u1 = c.get("u");
  ASSERT_EQ(c.set("pid.kp_v_per_m", 2.0 * std::stod(*ctl_fmu.md.var("pid.kp_v_per_m").start)), fmi2OK) << c.log().all();
  EXPECT_NE(c.get("u"), u1);
  EXPECT_EQ(c.step(0.0, 1e-3), fmi2OK) << c.log().all();
  EXPECT_EQ(c.api().get_fmu_state(c.get(), nullptr), fmi2Error) << "canGetAndSetFMUstate is false";
  EXPECT_EQ(c.api().terminate(c.get()), fmi2OK);
  EXPECT_EQ(c.step(1e-3, 1e-3), fmi2Error) << "no step after fmi2Terminate";

  // A diverging plant: fmi2Discard, the last good time, and a message.
  fmi::Instance p(plant_fmu, "p");
  ASSERT_NE(p.get(), nullptr);
  p.initialise();
  fmi2Status status = fmi2OK;
  double t = 0.0;
  for (int k = 0; k < 100000 && status == fmi2OK; ++k, t += 1e-2) {
    p.set("u", -10.0);  // the valve wide open to tank: the load drives the cylinder to its end
    status = p.step(t, 1e-2);
  }
  EXPECT_EQ(status, fmi2Discard) << p.log().all();
  double last = -1.0;
  EXPECT_EQ(p.api().get_real_status(p.get(), fmi2LastSuccessfulTime, &last), fmi2OK);
  EXPECT_GE(last, 0.0);
  EXPECT_LE(last, t + 1e-2);
  EXPECT_NE(p.log().all().find("diverged"), std::string::npos) << p.log().all();
  EXPECT_EQ(p.step(t, 1e-2), fmi2Error) << "after fmi2Discard the unit only terminates or resets";
  EXPECT_EQ(p.api().reset(p.get()), fmi2OK);
  p.initialise();
  EXPECT_EQ(p.get("state.x_m"), 0.0) << "reset returns to the scenario's initial state";
}

}  // namespace
}  // namespace cats
