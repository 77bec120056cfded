// cats_embedded (embedded/, docs/embedded.md): its step API run in closed loop against cats'
// plant gives cats' own sampled run to the bit; init rejects bad parameters with a status that
// names them; a non-finite or out-of-range sample holds the last command and raises the fault
// flag without touching the memory; a bumpless start gives the given command at the first step;
// float stays close to double on the PLC scenario.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "cats/control/adrc.hpp"
#include "cats/control/dobapc.hpp"
#include "cats/control/pid.hpp"
#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/simulate.hpp"
#include "cats_embedded/cats_embedded.h"
#include "stepped_controller.hpp"

namespace cats {
namespace {

const std::filesystem::path kScenarios = std::filesystem::path(CATS_SOURCE_DIR) / "scenarios";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void pid_memory(const cats_pid_d* c, double* out) {
  out[0] = c->m.integral_m_s;
  if (c->p.derivative_source == CATS_DERIVATIVE_FILTERED_DIFFERENCE) out[1] = c->m.position_filter_m;
}
void dobapc_memory(const cats_dobapc_d* c, double* out) {
  out[0] = c->m.v_hat_mps;
  out[1] = c->m.t_hat_nm;
  out[2] = c->m.b_hat_n_m_s;
}
void adrc_memory(const cats_adrc_d* c, double* out) { std::copy(c->m.z, c->m.z + 4, out); }

// cats' run of sc with `name`, and the run with the embedded controller's step API in its place
// (init from the same parameters, cats_embedded's default measurement ranges): identical rows.
template <class C, class Params, class Init, class Step, class Memory>
void expect_step_is_cats_run(const Scenario& sc, const std::string& name, Params params, Init init, Step step,
                             Memory memory) {
  const auto plant = make_plant(sc);
  const auto own = make_controller(sc, name);
  const SimulationResult expected = simulate(*plant, *own, sc.reference_m, sc.sim);
  ASSERT_TRUE(expected.complete) << expected.error;
  C c{};
  const char* bad = nullptr;
  ASSERT_EQ(init(&c, &params, &bad), CATS_OK) << (bad ? bad : "");
  const test::SteppedController<C> stepped(*own, c, step, memory);
  const SimulationResult got = simulate(*plant, stepped, sc.reference_m, sc.sim);
  ASSERT_TRUE(got.complete) << got.error;
  EXPECT_EQ(test::first_difference(expected.trajectory, got.trajectory), "") << sc.name << " / " << name;
  EXPECT_EQ(stepped.embedded().faults, 0u);
  EXPECT_GT(expected.trajectory.rows(), 1000u);
}

Scenario plc(std::vector<std::string> overrides) {
  overrides.emplace_back("scenario.duration_s=3.0");
  return load_scenario(kScenarios / "paper-plc.toml", overrides);
}

template <class P>
P with_default_range(P p, void (*defaults)(P*)) {
  P d{};
  defaults(&d);
  p.range = d.range;
  return p;
}

TEST(EmbeddedStep, PidIsCatsSampledRunToTheBit) {
  for (const std::vector<std::string>& set :
       {std::vector<std::string>{}, {"pid.discretisation=\"euler\"", "pid.derivative_source=\"filtered_difference\""},
        {"pid.discretisation=\"backward_euler\"", "pid.anti_windup=true", "pid.kp_v_per_m=2e5"}}) {
    const Scenario sc = plc(set);
    const auto p = with_default_range(
        embedded_params(sc.params<PidParams>("pid"), sc.sim.sample_period_s, sc.sim.command_limit_v), &cats_pid_default_params_d);
    expect_step_is_cats_run<cats_pid_d>(sc, "pid", p, &cats_pid_init_d, &cats_pid_step_d, &pid_memory);
  }
}

TEST(EmbeddedStep, DobapcIsCatsSampledRunToTheBit) {
  for (const std::vector<std::string>& set :
       {std::vector<std::string>{}, {"dobapc.discretisation=\"euler\"", "dobapc.t_hat_rate_limit_nm_per_s=1e6"}}) {
    const Scenario sc = plc(set);
    const auto p = with_default_range(
        embedded_params(sc.params<DobapcParams>("dobapc"), sc.sim.sample_period_s, sc.sim.command_limit_v),
        &cats_dobapc_default_params_d);
    expect_step_is_cats_run<cats_dobapc_d>(sc, "dobapc", p, &cats_dobapc_init_d, &cats_dobapc_step_d, &dobapc_memory);
  }
  const Scenario rig = load_scenario(kScenarios / "rig-plc.toml", {"scenario.duration_s=2.0"});
  const auto p = with_default_range(
      embedded_params(rig.params<DobapcParams>("dobapc"), rig.sim.sample_period_s, rig.sim.command_limit_v),
      &cats_dobapc_default_params_d);
  expect_step_is_cats_run<cats_dobapc_d>(rig, "dobapc", p, &cats_dobapc_init_d, &cats_dobapc_step_d, &dobapc_memory);
}

TEST(EmbeddedStep, AdrcIsCatsSampledRunToTheBit) {
  for (const std::vector<std::string>& set :
       {std::vector<std::string>{}, {"adrc.discretisation=\"euler\""}, {"adrc.model_spring_rad_per_s=170.0"}}) {
    const Scenario sc = plc(set);
    const auto p = with_default_range(
        embedded_params(sc.params<AdrcParams>("adrc"), sc.sim.sample_period_s, sc.sim.command_limit_v),
        &cats_adrc_default_params_d);
    expect_step_is_cats_run<cats_adrc_d>(sc, "adrc", p, &cats_adrc_init_d, &cats_adrc_step_d, &adrc_memory);
  }
}

// ---- init ----

template <class C, class P, class Init>
std::string rejected(Init init, const P& p) {
  C c{};
  const char* bad = nullptr;
  const cats_status s = init(&c, &p, &bad);
  if (s == CATS_OK) return "accepted";
  EXPECT_EQ(s, CATS_ERR_PARAM);
  return bad ? bad : "(no name)";
}

TEST(EmbeddedInit, RejectsBadParametersWithTheirName) {
  cats_pid_params_d pid{};
  cats_pid_default_params_d(&pid);
  EXPECT_EQ((rejected<cats_pid_d>(&cats_pid_init_d, pid)), "accepted");
  auto p = pid;
  p.kp_v_per_m = kNaN;
  EXPECT_EQ((rejected<cats_pid_d>(&cats_pid_init_d, p)), "kp_v_per_m");
  p = pid;
  p.ki_v_per_m_s = -1.0;
  EXPECT_EQ((rejected<cats_pid_d>(&cats_pid_init_d, p)), "ki_v_per_m_s");
  p = pid;
  p.sample_period_s = 0.0;
  EXPECT_EQ((rejected<cats_pid_d>(&cats_pid_init_d, p)), "sample_period_s");
  p = pid;
  const int not_a_rule = 7;  // as a C caller could write it
  static_assert(sizeof p.discretisation == sizeof not_a_rule);
  std::memcpy(&p.discretisation, &not_a_rule, sizeof not_a_rule);
  EXPECT_EQ((rejected<cats_pid_d>(&cats_pid_init_d, p)), "discretisation");
  p = pid;
  p.range.x_min_m = 2.0;  // above x_max
  EXPECT_EQ((rejected<cats_pid_d>(&cats_pid_init_d, p)), "range");

  cats_dobapc_params_d dob{};
  cats_dobapc_default_params_d(&dob);
  EXPECT_EQ((rejected<cats_dobapc_d>(&cats_dobapc_init_d, dob)), "accepted");
  auto d = dob;
  d.alpha = 0.0;
  EXPECT_EQ((rejected<cats_dobapc_d>(&cats_dobapc_init_d, d)), "alpha");
  d = dob;
  d.t_hat0_nm = 2.0 * dob.t_max_nm;
  EXPECT_EQ((rejected<cats_dobapc_d>(&cats_dobapc_init_d, d)), "t_hat0_nm");
  d = dob;
  d.model.inertia_kg_m2 = 0.0;
  EXPECT_EQ((rejected<cats_dobapc_d>(&cats_dobapc_init_d, d)), "model.inertia_kg_m2");
  d = dob;
  d.command_limit_v = kNaN;
  EXPECT_EQ((rejected<cats_dobapc_d>(&cats_dobapc_init_d, d)), "command_limit_v");

  cats_adrc_params_d adrc{};
  cats_adrc_default_params_d(&adrc);
  EXPECT_EQ((rejected<cats_adrc_d>(&cats_adrc_init_d, adrc)), "accepted");
  auto a = adrc;
  a.discretisation = CATS_ADRC_EULER;
  a.omega_o_rad_per_s = 2.0 / a.sample_period_s;  // the Euler ESO's poles reach −1
  EXPECT_EQ((rejected<cats_adrc_d>(&cats_adrc_init_d, a)), "omega_o_rad_per_s");
  a = adrc;
  a.b0_mps3_per_v = -35.2;
  EXPECT_EQ((rejected<cats_adrc_d>(&cats_adrc_init_d, a)), "b0_mps3_per_v");

  cats_pid_params_f pf{};
  cats_pid_default_params_f(&pf);
  pf.kd_v_s_per_m = std::numeric_limits<float>::infinity();
  EXPECT_EQ((rejected<cats_pid_f>(&cats_pid_init_f, pf)), "kd_v_s_per_m");

  cats_pid_d c{};
  EXPECT_EQ(cats_pid_init_d(nullptr, &pid, nullptr), CATS_ERR_NULL);
  EXPECT_EQ(cats_pid_init_d(&c, nullptr, nullptr), CATS_ERR_NULL);
}

// ---- faults and bumpless start, for each law ----

const cats_measurement_d kSample{1e-3, 2e-3, 3e6, 5e5};
const cats_reference_d kRef{0.0, 0.0, 0.0, 0.0};

template <class C, class P>
struct Law {
  void (*defaults)(P*);
  cats_status (*init)(C*, const P*, const char**);
  double (*step)(C*, const cats_measurement_d*, const cats_reference_d*);
  void (*start)(C*, double, const cats_measurement_d*, const cats_reference_d*);
  void (*memory)(const C*, double*);
  C make() const {
    P p{};
    defaults(&p);
    C c{};
    EXPECT_EQ(init(&c, &p, nullptr), CATS_OK);
    return c;
  }
};

const Law<cats_pid_d, cats_pid_params_d> kPid{&cats_pid_default_params_d, &cats_pid_init_d, &cats_pid_step_d,
                                               &cats_pid_start_d, &pid_memory};
const Law<cats_dobapc_d, cats_dobapc_params_d> kDobapc{&cats_dobapc_default_params_d, &cats_dobapc_init_d,
                                                       &cats_dobapc_step_d, &cats_dobapc_start_d, &dobapc_memory};
const Law<cats_adrc_d, cats_adrc_params_d> kAdrc{&cats_adrc_default_params_d, &cats_adrc_init_d, &cats_adrc_step_d,
                                                 &cats_adrc_start_d, &adrc_memory};

// A few good samples, then a NaN and an out-of-range one: each returns the last command exactly,
// sets its bit, counts, and leaves the memory alone (a twin that never saw them stays in step).
template <class C, class P>
void expect_fault_holds(const Law<C, P>& law, cats_measurement_d nan_sample, cats_measurement_d far_sample) {
  C c = law.make();
  C twin = law.make();
  double u = 0.0;
  for (int k = 0; k < 5; ++k) {
    u = law.step(&c, &kSample, &kRef);
    EXPECT_EQ(u, law.step(&twin, &kSample, &kRef));
  }
  ASSERT_TRUE(std::isfinite(u));
  EXPECT_NE(u, 0.0);
  double before[4] = {}, after[4] = {};
  law.memory(&c, before);
  EXPECT_EQ(law.step(&c, &nan_sample, &kRef), u);
  EXPECT_EQ(c.faults, static_cast<unsigned>(CATS_FAULT_NOT_FINITE));
  EXPECT_EQ(law.step(&c, &far_sample, &kRef), u);
  EXPECT_EQ(c.faults, static_cast<unsigned>(CATS_FAULT_NOT_FINITE | CATS_FAULT_RANGE));
  EXPECT_EQ(c.fault_count, 2u);
  law.memory(&c, after);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(before[i], after[i]) << i;
  const cats_reference_d nan_ref{kNaN, 0.0, 0.0, 0.0};
  EXPECT_EQ(law.step(&c, &kSample, &nan_ref), u);
  EXPECT_EQ(c.fault_count, 3u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(law.step(&c, &kSample, &kRef), law.step(&twin, &kSample, &kRef));
  EXPECT_EQ(c.faults, static_cast<unsigned>(CATS_FAULT_NOT_FINITE | CATS_FAULT_RANGE));  // sticky until reset
}

TEST(EmbeddedFault, NonFiniteOrOutOfRangeSampleHoldsTheLastCommand) {
  cats_measurement_d nan_x = kSample, far_x = kSample;
  nan_x.x_m = kNaN;
  far_x.x_m = 5.0;  // beyond the default ±1 m
  expect_fault_holds(kPid, nan_x, far_x);
  expect_fault_holds(kAdrc, nan_x, far_x);
  cats_measurement_d nan_p = kSample, far_p = kSample;
  nan_p.p1_pa = kNaN;
  far_p.p2_pa = 5e8;  // beyond the default 1000 bar
  expect_fault_holds(kDobapc, nan_p, far_p);
  cats_measurement_d inf_v = kSample;
  inf_v.v_mps = std::numeric_limits<double>::infinity();
  expect_fault_holds(kPid, inf_v, far_x);
}

template <class C, class P>
void expect_bumpless(const Law<C, P>& law, const char* name) {
  for (const double u0 : {-7.5, -0.3, 0.0, 2.0, 9.9}) {
    C c = law.make();
    law.start(&c, u0, &kSample, &kRef);
    const double u = law.step(&c, &kSample, &kRef);
    EXPECT_NEAR(u, u0, 1e-9 * std::max(1.0, std::abs(u0))) << name << " from " << u0;
    EXPECT_EQ(c.faults, 0u);
  }
}

TEST(EmbeddedStart, BumplessStartGivesTheCommandAtTheFirstStep) {
  expect_bumpless(kPid, "pid");
  expect_bumpless(kDobapc, "dobapc");
  expect_bumpless(kAdrc, "adrc");
}

TEST(EmbeddedStart, BumplessStartInFloat) {
  cats_dobapc_params_f p{};
  cats_dobapc_default_params_f(&p);
  cats_dobapc_f c{};
  ASSERT_EQ(cats_dobapc_init_f(&c, &p, nullptr), CATS_OK);
  const cats_measurement_f y{1e-3f, 2e-3f, 3e6f, 5e5f};
  const cats_reference_f r{0.0f, 0.0f, 0.0f, 0.0f};
  cats_dobapc_start_f(&c, 2.5f, &y, &r);
  EXPECT_NEAR(cats_dobapc_step_f(&c, &y, &r), 2.5f, 1e-3f);
  cats_adrc_params_f ap{};
  cats_adrc_default_params_f(&ap);
  cats_adrc_f a{};
  ASSERT_EQ(cats_adrc_init_f(&a, &ap, nullptr), CATS_OK);
  cats_adrc_start_f(&a, -4.0f, &y, &r);
  EXPECT_NEAR(cats_adrc_step_f(&a, &y, &r), -4.0f, 1e-4f);
}

// ---- float against double (docs/embedded.md has the table) ----

double max_abs_column_difference(const Trajectory& a, const Trajectory& b, const std::string& column) {
  const std::vector<double> x = a.column_values(column), y = b.column_values(column);
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i) worst = std::max(worst, std::abs(x[i] - y[i]));
  return worst;
}

TEST(EmbeddedFloat, FloatTracksDoubleOnThePlcScenario) {
  // paper-plc with ideal sensors and DAC (quantised ones make a 1-LSB flip grow into a different
  // noise path, which measures the sensors, not the arithmetic). Measured (bench/embedded.sh):
  // max |x_float − x_double| 2.3e-9 m (pid), 5.1e-11 m (dobapc), 1.5e-11 m (adrc); max |Δu|
  // 3.1e-5, 1.1e-4, 1.6e-6 V. Bounds: 1e-8 m and 1e-3 V (3 DAC LSBs of a 16-bit ±10 V DAC).
  for (const std::string name : {"pid", "dobapc", "adrc"}) {
    const std::vector<std::string> ideal = {"sensors.displacement_resolution_m=0.0", "sensors.displacement_noise_m=0.0",
                                            "sensors.velocity_noise_mps=0.0",       "sensors.pressure_noise_pa=0.0",
                                            "sensors.pressure_adc_bits=0",          "control.dac_bits=0"};
    std::vector<std::string> as_float = ideal;
    as_float.push_back(name + ".precision=\"float\"");
    const RunOutput d = run_scenario(plc(ideal), name);
    const RunOutput f = run_scenario(plc(as_float), name);
    ASSERT_TRUE(d.result.complete && f.result.complete) << name;
    const double dx = max_abs_column_difference(d.result.trajectory, f.result.trajectory, "x_m");
    const double du = max_abs_column_difference(d.result.trajectory, f.result.trajectory, "u_v");
    EXPECT_GT(du, 0.0) << name << ": the float law must differ from the double one somewhere";
    EXPECT_LT(dx, 1e-8) << name;
    EXPECT_LT(du, 1e-3) << name;
  }
}

TEST(EmbeddedFloat, FloatNeedsSampledMode) {
  for (const std::string name : {"pid", "dobapc", "adrc"}) {
    try {
      const Scenario sc = load_scenario(kScenarios / "paper.toml", {name + ".precision=\"float\""});
      (void)run_scenario(sc, name);
      ADD_FAILURE() << name << ": float in continuous mode was accepted";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("precision"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace cats
