// Plant-side faults (docs/faults.md): supply sag, leakage, air, relief valve stuck, spool
// bandwidth, load step and impact trains. Each changes the plant's right-hand side exactly as its
// equation says on a known state, on each plant that has the physics; a plant without it refuses
// the fault; onsets, ends, ramp ends and pulses are breakpoints; the closed loop reacts as physics
// predicts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "cats/plant/reduced.hpp"
#include "cats/plant/rig.hpp"
#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/faults.hpp"
#include "support.hpp"

namespace cats {
namespace {

std::filesystem::path scenario_file(const char* leaf) { return std::filesystem::path(CATS_SOURCE_DIR) / "scenarios" / leaf; }

Scenario with_faults(const test::TempDir& dir, const char* base, const std::string& faults, std::vector<std::string> o = {}) {
  return load_scenario(dir.write("faulty.toml", test::read_text(scenario_file(base)) + "\n" + faults), o);
}

std::string load_error(const test::TempDir& dir, const char* base, const std::string& faults, std::vector<std::string> o = {}) {
  try {
    (void)with_faults(dir, base, faults, std::move(o));
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "no error";
}

double metric(const Metrics& m, const std::string& name) {
  for (const auto& [n, v] : m) {
    if (n == name) return v;
  }
  ADD_FAILURE() << "no metric " << name;
  return NAN;
}

Fault plant_fault(FaultKind kind, double start_s, double end_s, double value) {
  Fault f;
  f.kind = kind;
  f.target = fixed_target(kind);
  f.start_s = start_s;
  f.end_s = end_s;
  f.value = value;
  return f;
}

// Settles a FaultRuntime's active set at t the way simulate() does (continuous mode).
class Instants {
 public:
  Instants() : sc_(load_scenario(test::paper_scenario())), plant_(make_plant(sc_)), ctrl_(make_controller(sc_, "pid")),
               loop_(*plant_, *ctrl_, sc_.reference_m, sc_.sim.command_limit_v), z_(loop_.size()) {
    loop_.initial_state(z_);
  }
  void at(FaultRuntime& rt, double t_s) { rt.begin_instant(t_s, 1e-12, loop_, z_, nullptr); }

 private:
  Scenario sc_;
  std::unique_ptr<Plant> plant_;
  std::unique_ptr<Controller> ctrl_;
  ClosedLoop loop_;
  std::vector<double> z_;
};

// The reduced plant's eq. (7), written out here: ẋ2 and ẋ3 at (x, u) with supply ps, leakage
// factor k and extra torque dT.
std::array<double, 3> eq7(const ReducedParams& p, double T, std::array<double, 3> x, double u, double ps, double k, double dT) {
  const double h = (p.initial_volume_m3 + p.piston_area_m2 * x[0]) / p.bulk_modulus_pa;
  const double dp = u >= 0.0 ? ps - x[2] : x[2] - p.tank_pressure_pa;
  const double q = p.valve_gain_m3_per_s_v_sqrt_pa * std::copysign(std::sqrt(std::abs(dp)), dp) * u;
  return {x[1],
          2.0 * p.piston_area_m2 * p.lever_arm_m * p.lever_arm_m / p.inertia_kg_m2 * (x[2] - p.passive_pressure_pa) -
              p.lever_arm_m / p.inertia_kg_m2 * (T + dT) - p.damping_n_m_s / p.inertia_kg_m2 * x[1],
          (-p.piston_area_m2 * x[1] - k * p.leakage_m3_per_s_pa * x[2] + 0.5 * q) / h};
}

constexpr double kRel = 1e-12;

TEST(ReducedPlantFaults, LeakageSagAndLoadStepGiveEq7sValuesExactly) {
  ReducedParams p;
  p.damping_n_m_s = 3e5;
  const double F = 4e5, Ll = 5.0;
  const ReducedPlant plant(p, {}, Signal::constant(F), Ll);
  const std::array<double, 3> x{0.01, 0.002, 8e6};
  std::array<double, 3> d{}, d0{};
  plant.derivative(0.5, x, 2.0, d0);
  PlantCondition c;
  c.leakage_factor = 250.0;
  c.supply_weight = 0.25;
  c.supply_target_pa = 1.2e7;
  c.extra_load_torque_nm = 7e5;
  plant.conditioned_derivative(0.5, x, 2.0, c, d);
  const double ps = p.supply_pressure_pa + 0.25 * (1.2e7 - p.supply_pressure_pa);
  const auto want = eq7(p, Ll * F, x, 2.0, ps, 250.0, 7e5);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(d[i], want[i], kRel * std::abs(want[i])) << i;
  // The load step's own share: ẋ2 changes by −L·ΔT/J, the rest of ẋ2 untouched.
  EXPECT_NEAR(d[1] - d0[1], -p.lever_arm_m * 7e5 / p.inertia_kg_m2, 1e-9 * std::abs(d0[1]) + 1e-15);
  // Nominal condition: the plain derivative, bit for bit.
  std::array<double, 3> dn{};
  plant.conditioned_derivative(0.5, x, 2.0, PlantCondition{}, dn);
  EXPECT_EQ(dn, d0);
  EXPECT_EQ(plant.conditioned_load_torque_nm(0.5, c), Ll * F + 7e5);
  // Leakage × k alone: ẋ3 falls by (k − 1)·Ct·x3/h.
  PlantCondition leak;
  leak.leakage_factor = 1e4;
  plant.conditioned_derivative(0.5, x, 2.0, leak, d);
  const double h = (p.initial_volume_m3 + p.piston_area_m2 * x[0]) / p.bulk_modulus_pa;
  EXPECT_NEAR(d[2] - d0[2], -(1e4 - 1.0) * p.leakage_m3_per_s_pa * x[2] / h, 1e-9 * std::abs(d0[2]));
  EXPECT_LT(d[2], d0[2]);
}

TEST(ReducedPlantFaults, ItSupportsSupplyLeakageAndLoadOnly) {
  const ReducedPlant plant(ReducedParams{}, {}, Signal::constant(0.0), 5.0);
  EXPECT_EQ(plant.supported_conditions(), kConditionSupply | kConditionLeakage | kConditionLoad);
}

TEST(SupplySag, FallsLinearlyOverItsRampStaysAndRestoresAndItsKinksAreBreakpoints) {
  Instants inst;
  Fault f = plant_fault(FaultKind::supply_sag, 1.0, 5.0, 1e7);
  f.ramp_s = 2.0;
  FaultRuntime rt({f}, 1, 0.0);
  const std::vector<double> bp = rt.breakpoints_s();
  EXPECT_EQ(bp, (std::vector<double>{1.0, 5.0, 3.0}));
  const double ps = 2.5e7;
  inst.at(rt, 0.0);
  EXPECT_EQ(conditioned_supply_pa(ps, rt.condition(0.5)), ps);
  inst.at(rt, 1.0);
  EXPECT_EQ(rt.active_mask(), 1U);
  EXPECT_EQ(conditioned_supply_pa(ps, rt.condition(1.0)), ps);  // continuous at onset
  EXPECT_EQ(conditioned_supply_pa(ps, rt.condition(1.5)), ps + 0.25 * (1e7 - ps));
  EXPECT_EQ(conditioned_supply_pa(ps, rt.condition(2.0)), 1.75e7);  // mid-ramp: exactly halfway
  inst.at(rt, 3.0);
  EXPECT_EQ(conditioned_supply_pa(ps, rt.condition(3.0)), 1e7);
  EXPECT_EQ(conditioned_supply_pa(ps, rt.condition(4.9)), 1e7);
  inst.at(rt, 5.0);
  EXPECT_EQ(rt.active_mask(), 0U);
  EXPECT_EQ(conditioned_supply_pa(ps, rt.condition(5.0)), ps);
  // A step (ramp 0) has no ramp breakpoint.
  FaultRuntime step({plant_fault(FaultKind::supply_sag, 1.0, 5.0, 1e7)}, 1, 0.0);
  EXPECT_EQ(step.breakpoints_s(), (std::vector<double>{1.0, 5.0}));
  inst.at(step, 1.0);
  EXPECT_EQ(conditioned_supply_pa(ps, step.condition(1.0)), 1e7);
}

TEST(PlantFaults, OverlapsComposeAsDocumented) {
  Instants inst;
  Fault a = plant_fault(FaultKind::leakage, 0.0, 9.0, 3.0), b = plant_fault(FaultKind::leakage, 0.0, 9.0, 5.0);
  Fault s1 = plant_fault(FaultKind::spool_bandwidth, 0.0, 9.0, 0.5), s2 = plant_fault(FaultKind::spool_bandwidth, 0.0, 9.0, 0.5);
  Fault l1 = plant_fault(FaultKind::load_step, 0.0, 9.0, 1e5), l2 = plant_fault(FaultKind::load_step, 0.0, 9.0, -3e5);
  Fault air1 = plant_fault(FaultKind::air, 0.0, 9.0, 0.01), air2 = plant_fault(FaultKind::air, 0.0, 9.0, 0.03);
  FaultRuntime rt({a, b, s1, s2, l1, l2, air1, air2}, 1, 0.0);
  inst.at(rt, 0.0);
  const PlantCondition c = rt.condition(1.0);
  EXPECT_EQ(c.leakage_factor, 15.0);
  EXPECT_EQ(c.spool_bandwidth_factor, 0.25);
  EXPECT_EQ(c.extra_load_torque_nm, -2e5);
  EXPECT_EQ(c.air_fraction, 0.03);  // the later one
  EXPECT_TRUE(rt.changes_plant());
  FaultRuntime sensors_only({[] {
                              Fault f;
                              f.kind = FaultKind::bias;
                              f.target = FaultTarget::x;
                              f.value = 1.0;
                              return f;
                            }()},
                            1, 0.0);
  EXPECT_FALSE(sensors_only.changes_plant());
}

// The rig of paper-rig.toml (every component real), and its state at rest.
struct Rig {
  explicit Rig(std::vector<std::string> overrides = {}, const char* file = "paper-rig.toml")
      : sc(load_scenario(scenario_file(file), std::move(overrides))), owned(make_plant(sc)), plant(dynamic_cast<RigPlant&>(*owned)),
        x(plant.state_size()), d(plant.state_size()), d0(plant.state_size()) {
    plant.initial_state(x);
  }
  Scenario sc;
  std::unique_ptr<Plant> owned;
  RigPlant& plant;
  std::vector<double> x, d, d0;
};

TEST(RigFaults, TheRealRigSupportsEveryConditionAndIdealComponentsDropTheirs) {
  const unsigned all = kConditionSupply | kConditionLeakage | kConditionAir | kConditionRelief | kConditionSpoolBandwidth | kConditionLoad;
  EXPECT_EQ(Rig().plant.supported_conditions(), all);
  EXPECT_EQ(Rig({"rig.oil.ideal=true"}).plant.supported_conditions(), all & ~kConditionAir);
  EXPECT_EQ(Rig({"rig.circuit.ideal=true"}).plant.supported_conditions(), all & ~kConditionRelief);
  EXPECT_EQ(Rig({"rig.servo_valve.ideal=true"}).plant.supported_conditions(), all & ~kConditionSpoolBandwidth);
}

TEST(RigFaults, NominalConditionIsThePlainDerivativeBitForBit) {
  Rig r;
  r.x[2] = 3e6;
  r.x[6] = 3.1e6;
  r.x[8] = 0.4;
  r.x[9] = 20.0;
  r.x[1] = 1e-4;
  r.plant.derivative(0.3, r.x, 1.5, r.d0);
  r.plant.conditioned_derivative(0.3, r.x, 1.5, PlantCondition{}, r.d);
  EXPECT_EQ(r.d, r.d0);
}

TEST(RigFaults, SpoolBandwidthScalesTheSpoolsNaturalFrequency) {
  Rig r;
  const RigServoValve& sv = r.plant.params().servo_valve;
  PlantCondition c;
  c.spool_bandwidth_factor = 0.3;
  // At rest, a unit command: ẍ_s = (f·ωn)²·(u − x_s); moving, the damping term 2ζ·f·ωn·ẋ_s.
  r.plant.conditioned_derivative(0.0, r.x, 1.0, c, r.d);
  const double wn = 2.0 * std::numbers::pi * sv.natural_frequency_hz * 0.3;
  EXPECT_NEAR(r.d[9], wn * wn, kRel * wn * wn);
  r.x[8] = 1.0;
  r.x[9] = 50.0;
  r.plant.conditioned_derivative(0.0, r.x, 1.0, c, r.d);
  EXPECT_NEAR(r.d[9], -2.0 * sv.damping_ratio * wn * 50.0, kRel * wn * 50.0);
  EXPECT_EQ(r.d[8], 50.0);
}

TEST(RigFaults, MoreAirSoftensTheOilAndSlowsThePressureRise) {
  Rig r;
  r.x[2] = 2e6;
  const double p = r.x[2];
  PlantCondition more, none;
  more.air_fraction = 0.05;  // nominal 0.002
  none.air_fraction = 0.0;
  const RigTerms k0 = r.plant.terms(0.0, r.x, 2.0);
  const RigTerms ka = r.plant.terms(0.0, r.x, 2.0, more);
  const RigTerms kn = r.plant.terms(0.0, r.x, 2.0, none);
  EXPECT_EQ(k0.bulk_modulus_pa[cap_a], r.plant.bulk_modulus_pa(p));
  EXPECT_EQ(ka.bulk_modulus_pa[cap_a], r.plant.bulk_modulus_pa(p, 0.05));
  EXPECT_LT(ka.bulk_modulus_pa[cap_a], k0.bulk_modulus_pa[cap_a]);
  EXPECT_EQ(kn.bulk_modulus_pa[cap_a], r.plant.params().oil.bulk_modulus_pa);  // air-free oil
  EXPECT_GT(kn.bulk_modulus_pa[cap_a], k0.bulk_modulus_pa[cap_a]);
  // The air model: β = β_oil / (1 + a(p)·β_oil/(κ·p_abs)), a(p) = a0·(p_atm/p_abs)^(1/κ).
  const RigOil& o = r.plant.params().oil;
  const double pabs = p + o.atmospheric_pressure_pa;
  const double a = 0.05 * std::pow(o.atmospheric_pressure_pa / pabs, 1.0 / o.polytropic_exponent);
  const double beta = o.bulk_modulus_pa / (1.0 + a * o.bulk_modulus_pa / (o.polytropic_exponent * pabs));
  EXPECT_NEAR(ka.bulk_modulus_pa[cap_a], beta, kRel * beta);
  // ṗ = β/V·(Q − V̇): same flows, so the pressure rates scale with β.
  r.plant.derivative(0.0, r.x, 2.0, r.d0);
  r.plant.conditioned_derivative(0.0, r.x, 2.0, more, r.d);
  ASSERT_NE(r.d0[2], 0.0);
  EXPECT_NEAR(r.d[2] / r.d0[2], ka.bulk_modulus_pa[cap_a] / k0.bulk_modulus_pa[cap_a], 1e-12);
  EXPECT_LT(std::abs(r.d[2]), std::abs(r.d0[2]));
}

// The circuit's laminar-regularized orifice root (src/plant/rig.cpp).
double root_reg(double dp, double dp_tr) { return dp / std::sqrt(std::sqrt(dp * dp + dp_tr * dp_tr)); }

TEST(RigFaults, ReliefStuckClosedPassesNothingAndStuckOpenItsFullOpeningFlow) {
  Rig r;
  const RigCircuit& k = r.plant.params().circuit;
  const double pt = r.plant.table1().tank_pressure_pa;
  const double k_relief = k.relief_rated_flow_m3_per_s / std::sqrt(k.relief_full_open_pressure_pa - pt);
  PlantCondition open, closed;
  open.relief = ReliefState::stuck_open;
  closed.relief = ReliefState::stuck_closed;
  // Below cracking: nominal shut, stuck open the full opening's orifice flow.
  r.x[7] = 0.5 * k.relief_cracking_pressure_pa;
  EXPECT_EQ(r.plant.terms(0.0, r.x, 0.0).relief_flow_m3_per_s, 0.0);
  EXPECT_NEAR(r.plant.terms(0.0, r.x, 0.0, open).relief_flow_m3_per_s, k_relief * root_reg(r.x[7] - pt, k.laminar_transition_pa), 1e-15);
  // At full opening: nominal and stuck open both the rated flow (up to the laminar rounding); closed 0.
  r.x[7] = k.relief_full_open_pressure_pa;
  const double rated = r.plant.terms(0.0, r.x, 0.0).relief_flow_m3_per_s;
  EXPECT_EQ(r.plant.terms(0.0, r.x, 0.0, open).relief_flow_m3_per_s, rated);
  EXPECT_NEAR(rated, k.relief_rated_flow_m3_per_s, 0.005 * k.relief_rated_flow_m3_per_s);
  EXPECT_EQ(r.plant.terms(0.0, r.x, 0.0, closed).relief_flow_m3_per_s, 0.0);
  // Closed: the low line gains the relief flow it no longer loses.
  r.plant.derivative(0.0, r.x, 0.0, r.d0);
  r.plant.conditioned_derivative(0.0, r.x, 0.0, closed, r.d);
  const RigTerms t = r.plant.terms(0.0, r.x, 0.0);
  EXPECT_NEAR(r.d[7] - r.d0[7], t.bulk_modulus_pa[low_line] / t.volume_m3[low_line] * rated, 1e-9 * std::abs(r.d[7] - r.d0[7]));
}

TEST(RigFaults, LeakageSagAndLoadStepOnTheIdealRigAreEq7) {
  // Every component ideal: the rig is eq. (7), and so under each condition it shares with it.
  ReducedParams t1;
  RigParams rp = default_rig_params(t1, 5.0);
  make_ideal(rp);
  const RigPlant rig(t1, rp, {}, Signal::constant(4e5), 5.0);
  const ReducedPlant reduced(t1, {}, Signal::constant(4e5), 5.0);
  std::vector<double> xr(rig.state_size()), dr(rig.state_size());
  rig.initial_state(xr);
  const std::array<double, 3> x{0.0, 0.002, 8e6};
  xr[1] = x[1] / t1.lever_arm_m;
  xr[2] = x[2];
  PlantCondition c;
  c.leakage_factor = 40.0;
  c.supply_weight = 0.5;
  c.supply_target_pa = 1e7;
  c.extra_load_torque_nm = -2e6;
  rig.conditioned_derivative(0.0, xr, 3.0, c, dr);
  std::array<double, 3> d{};
  reduced.conditioned_derivative(0.0, x, 3.0, c, d);
  EXPECT_NEAR(dr[1] * t1.lever_arm_m, d[1], 1e-12 * std::abs(d[1]));
  EXPECT_NEAR(dr[2], d[2], 1e-12 * std::abs(d[2]));
  EXPECT_EQ(rig.conditioned_load_torque_nm(0.0, c), reduced.conditioned_load_torque_nm(0.0, c));
}

TEST(RigFaults, ALoadStepActsInTheSenseOfTheDesignLoadWhicheverTheRotation) {
  // ω̇ = ΣT/J; the design load pushes −φ when pair I+IV is active (counterclockwise cutting) and
  // +φ when II+III is (clockwise): the extra torque too, and the logged torque moves with it.
  for (const char* file : {"paper-rig.toml", "rig-clockwise.toml"}) {
    Rig r({}, file);
    const double dir = r.plant.pair_a_active(0.0) ? 1.0 : -1.0;
    PlantCondition c;
    c.extra_load_torque_nm = 1e6;
    r.plant.derivative(0.0, r.x, 0.0, r.d0);
    r.plant.conditioned_derivative(0.0, r.x, 0.0, c, r.d);
    const double J = r.plant.table1().inertia_kg_m2;
    EXPECT_NEAR(r.d[1] - r.d0[1], -dir * 1e6 / J, 1e-9 * 1e6 / J) << file;
    EXPECT_EQ(r.plant.conditioned_load_torque_nm(0.0, c), r.plant.load_torque_nm(0.0) + dir * 1e6) << file;
    // The measured x moves with the active pair: its acceleration falls by L·ΔT/J either way.
    EXPECT_LT(dir * (r.d[1] - r.d0[1]), 0.0) << file;
  }
}

Fault impacts(double start_s, double end_s, double rate_hz, double width_s, double lo, double hi, int sign) {
  Fault f = plant_fault(FaultKind::impacts, start_s, end_s, 0.0);
  f.rate_hz = rate_hz;
  f.width_s = width_s;
  f.amplitude_min_nm = lo;
  f.amplitude_max_nm = hi;
  f.sign = sign;
  return f;
}

TEST(Impacts, SameSeedSameTrainAndTheCountAmplitudesAndSignsFollowTheirDistributions) {
  const Fault f = impacts(1.0, 2001.0, 5.0, 0.01, 1e5, 3e5, 0);
  const FaultRuntime a({f}, 42, 0.0), b({f}, 42, 0.0), c({f}, 43, 0.0);
  ASSERT_EQ(a.impacts(0).size(), b.impacts(0).size());
  for (std::size_t k = 0; k < a.impacts(0).size(); ++k) {
    EXPECT_EQ(a.impacts(0)[k].start_s, b.impacts(0)[k].start_s);
    EXPECT_EQ(a.impacts(0)[k].amplitude_nm, b.impacts(0)[k].amplitude_nm);
  }
  ASSERT_FALSE(c.impacts(0).empty());
  EXPECT_NE(a.impacts(0)[0].start_s, c.impacts(0)[0].start_s);
  // Poisson count over 2000 s at 5 Hz: mean 10000, σ = 100; 5σ.
  const auto pulses = a.impacts(0);
  EXPECT_NEAR(static_cast<double>(pulses.size()), 10000.0, 500.0);
  std::size_t positive = 0;
  double sum_abs = 0.0, prev = 1.0;
  for (const auto& p : pulses) {
    EXPECT_GE(p.start_s, prev);  // in time order, after the onset
    EXPECT_LT(p.start_s, 2001.0);
    prev = p.start_s;
    EXPECT_GE(std::abs(p.amplitude_nm), 1e5);
    EXPECT_LE(std::abs(p.amplitude_nm), 3e5);
    positive += p.amplitude_nm > 0.0;
    sum_abs += std::abs(p.amplitude_nm);
  }
  const double n = static_cast<double>(pulses.size());
  EXPECT_NEAR(static_cast<double>(positive) / n, 0.5, 5.0 * 0.5 / std::sqrt(n));
  // Uniform on [1e5, 3e5]: mean 2e5, σ = 2e5/√12 per draw.
  EXPECT_NEAR(sum_abs / n, 2e5, 5.0 * 2e5 / std::sqrt(12.0 * n));
  // Exponential gaps: the mean gap is 1/λ (σ of the mean 0.2/√n).
  EXPECT_NEAR((pulses.back().start_s - pulses.front().start_s) / (n - 1.0), 0.2, 5.0 * 0.2 / std::sqrt(n));
  // A given sign is every pulse's.
  const FaultRuntime neg({impacts(0.0, 100.0, 5.0, 0.01, 1e5, 3e5, -1)}, 42, 0.0);
  for (const auto& p : neg.impacts(0)) EXPECT_LT(p.amplitude_nm, 0.0);
}

TEST(Impacts, EachPulseIsAHalfSineWithItsPeakAndAreaAndItsEndsAreBreakpoints) {
  Instants inst;
  const double w = 0.02;
  FaultRuntime rt({impacts(0.0, 50.0, 1.0, w, 2e5, 4e5, 0)}, 9, 0.0);
  inst.at(rt, 0.0);
  const auto pulses = rt.impacts(0);
  ASSERT_GT(pulses.size(), 20U);
  // A lone pulse (no neighbour within a width): peak A at its middle, 0 at its ends, area 2Aw/π.
  std::size_t checked = 0;
  for (std::size_t k = 1; k + 1 < pulses.size(); ++k) {
    if (pulses[k].start_s - pulses[k - 1].start_s < 2 * w || pulses[k + 1].start_s - pulses[k].start_s < 2 * w) continue;
    const double t0 = pulses[k].start_s, A = pulses[k].amplitude_nm;
    EXPECT_NEAR(rt.impact_torque_nm(0, t0 + 0.5 * w), A, 1e-9 * std::abs(A));
    EXPECT_EQ(rt.condition(t0 + 0.5 * w).extra_load_torque_nm, rt.impact_torque_nm(0, t0 + 0.5 * w));
    EXPECT_EQ(rt.impact_torque_nm(0, t0 - 1e-9), 0.0);
    EXPECT_EQ(rt.impact_torque_nm(0, t0 + w + 1e-9), 0.0);
    // Simpson's rule over the pulse, 200 intervals: error ~ (w/200)^4, far below the tolerance.
    const int m = 200;
    double area = 0.0;
    for (int j = 0; j <= m; ++j) {
      const double wt = j == 0 || j == m ? 1.0 : j % 2 == 1 ? 4.0 : 2.0;
      area += wt * rt.impact_torque_nm(0, t0 + w * j / m);
    }
    area *= w / m / 3.0;
    EXPECT_NEAR(area, 2.0 * A * w / std::numbers::pi, 1e-8 * std::abs(A) * w);
    ++checked;
  }
  EXPECT_GT(checked, 10U);
  // Breakpoints: every pulse's start and end (the onset at 0 is none), and the fault's end.
  std::vector<double> bp = rt.breakpoints_s();
  std::sort(bp.begin(), bp.end());
  EXPECT_EQ(bp.size(), 2 * pulses.size() + 1);
  for (const auto& p : pulses) {
    EXPECT_TRUE(std::binary_search(bp.begin(), bp.end(), p.start_s));
    EXPECT_TRUE(std::binary_search(bp.begin(), bp.end(), p.start_s + w));
  }
  // Without an end, the train stops at the run's end.
  const FaultRuntime open({impacts(0.0, std::numeric_limits<double>::infinity(), 2.0, w, 1.0, 1.0, 1)}, 9, 0.0, 30.0);
  ASSERT_FALSE(open.impacts(0).empty());
  EXPECT_LT(open.impacts(0).back().start_s, 30.0);
}

TEST(PlantFaultInput, AFaultThePlantCannotRepresentIsAnInputErrorNamingFaultAndPlant) {
  test::TempDir dir;
  const std::string air = load_error(dir, "paper.toml", "[[fault]]\nkind = \"air\"\nair_fraction = 0.05\n");
  EXPECT_NE(air.find("faulty.toml:"), std::string::npos) << air;
  EXPECT_NE(air.find("fault[0].kind"), std::string::npos) << air;
  EXPECT_NE(air.find("\"air\""), std::string::npos) << air;
  EXPECT_NE(air.find("plant \"reduced\""), std::string::npos) << air;
  const std::string relief = load_error(dir, "paper.toml", "[[fault]]\nkind = \"relief_stuck\"\nstate = \"open\"\n");
  EXPECT_NE(relief.find("\"relief_stuck\""), std::string::npos) << relief;
  EXPECT_NE(relief.find("plant \"reduced\""), std::string::npos) << relief;
  const std::string spool =
      load_error(dir, "paper-rig.toml", "[[fault]]\nkind = \"spool_bandwidth\"\nfactor = 0.5\n", {"rig.servo_valve.ideal=true"});
  EXPECT_NE(spool.find("\"spool_bandwidth\""), std::string::npos) << spool;
  EXPECT_NE(spool.find("plant \"rig\""), std::string::npos) << spool;
  EXPECT_NE(spool.find("spool dynamics"), std::string::npos) << spool;
  const std::string oil = load_error(dir, "paper-rig.toml", "[[fault]]\nkind = \"air\"\nair_fraction = 0.05\n", {"rig.oil.ideal=true"});
  EXPECT_NE(oil.find("plant \"rig\""), std::string::npos) << oil;
  // The real rig takes them all.
  EXPECT_EQ(load_error(dir, "paper-rig.toml",
                       "[[fault]]\nkind = \"air\"\nair_fraction = 0.05\n[[fault]]\nkind = \"relief_stuck\"\nstate = \"closed\"\n"
                       "[[fault]]\nkind = \"spool_bandwidth\"\nfactor = 0.5\n"),
            "no error");
  // simulate() refuses the same, without the loader.
  const Scenario sc = load_scenario(test::paper_scenario());
  const auto plant = make_plant(sc);
  const auto ctrl = make_controller(sc, "pid");
  SimulationSettings s = sc.sim;
  s.faults = {plant_fault(FaultKind::air, 0.0, 1.0, 0.05)};
  EXPECT_THROW((void)simulate(*plant, *ctrl, sc.reference_m, s), std::invalid_argument);
}

TEST(PlantFaultInput, BadParametersAreErrorsWithKeyExpectedAndGot) {
  test::TempDir dir;
  const std::string rate = load_error(dir, "paper.toml",
                                      "[[fault]]\nkind = \"impacts\"\nrate_hz = 1e6\nwidth_s = 1e-3\namplitude_min_nm = 1\n"
                                      "amplitude_max_nm = 2\n");
  EXPECT_NE(rate.find("fault[0].kind"), std::string::npos) << rate;
  EXPECT_NE(rate.find("impacts"), std::string::npos) << rate;
  EXPECT_NE(rate.find("= 1e+07"), std::string::npos) << rate;
  const std::string order = load_error(dir, "paper.toml",
                                       "[[fault]]\nkind = \"impacts\"\nrate_hz = 1\nwidth_s = 1e-3\namplitude_min_nm = 5\n"
                                       "amplitude_max_nm = 2\n");
  EXPECT_NE(order.find("fault[0].amplitude_max_nm: expected at least amplitude_min_nm = 5 N·m, got 2 N·m"), std::string::npos) << order;
  const std::string sag = load_error(dir, "paper.toml", "[[fault]]\nkind = \"supply_sag\"\nsupply_pressure_pa = 3e7\n");
  EXPECT_NE(sag.find("fault[0].supply_pressure_pa: expected"), std::string::npos) << sag;
  EXPECT_NE(sag.find("got 3"), std::string::npos) << sag;
  const std::string spool = load_error(dir, "paper-rig.toml", "[[fault]]\nkind = \"spool_bandwidth\"\nfactor = 0\n");
  EXPECT_NE(spool.find("fault[0].factor: expected a factor in (0, 1], got 0"), std::string::npos) << spool;
  const std::string state = load_error(dir, "paper-rig.toml", "[[fault]]\nkind = \"relief_stuck\"\nstate = \"ajar\"\n");
  EXPECT_NE(state.find("fault[0].state"), std::string::npos) << state;
  const std::string target = load_error(dir, "paper.toml", "[[fault]]\nkind = \"leakage\"\ntarget = \"load\"\nfactor = 2\n");
  EXPECT_NE(target.find("fault[0].target"), std::string::npos) << target;
}

// Rows of a run: (t, column) lookups.
struct Rows {
  const Trajectory& tr;
  [[nodiscard]] double at(double t_s, const char* col) const {
    const std::size_t r = static_cast<std::size_t>(std::llround(t_s / (tr.at(1, tr.column("t_s")) - tr.at(0, tr.column("t_s")))));
    return tr.at(r, tr.column(col));
  }
};

TEST(PlantFaultRuns, TheActiveMaskAndTheLoggedLoadSwitchAtTheExactInstants) {
  test::TempDir dir;
  const std::string faults = "[[fault]]\nkind = \"load_step\"\ntorque_nm = 1e6\nstart_s = 2.0\nend_s = 3.0\n";
  const RunOutput run = run_scenario(with_faults(dir, "paper.toml", faults), "dobapc");
  const RunOutput clean = run_scenario(load_scenario(test::paper_scenario()), "dobapc");
  ASSERT_TRUE(run.result.complete) << run.result.error;
  const Trajectory& tr = run.result.trajectory;
  const std::size_t t_col = tr.column("t_s"), f_col = tr.column("faults_active"), l_col = tr.column("load_torque_nm");
  const std::size_t lc = clean.result.trajectory.column("load_torque_nm");
  ASSERT_EQ(tr.rows(), clean.result.trajectory.rows());
  for (std::size_t r = 0; r < tr.rows(); ++r) {
    const double t = tr.at(r, t_col);
    const bool on = r >= 2000 && r < 3000;
    ASSERT_EQ(tr.at(r, f_col), on ? 1.0 : 0.0) << t;
    ASSERT_EQ(tr.at(r, l_col), clean.result.trajectory.at(r, lc) + (on ? 1e6 : 0.0)) << t;
  }
  // Before the onset the run is the clean one up to the integrator's tolerance (the breakpoint
  // at the onset changes the steps before it, not the right-hand side: the step is not felt early).
  for (std::size_t r = 0; r < 2000; ++r) {
    ASSERT_NEAR(tr.at(r, tr.column("x_m")), clean.result.trajectory.at(r, clean.result.trajectory.column("x_m")), 1e-9);
  }
  // The step pushes x down at first: the error after onset is worse than the clean run's.
  EXPECT_LT(tr.at(2050, tr.column("error_m")), clean.result.trajectory.at(2050, clean.result.trajectory.column("error_m")));
}

TEST(PlantFaultRuns, ASupplySagBelowTheHoldingPressureLetsTheCylinderGive) {
  // Holding the load needs P1 = P2 + T/(2AL) (eq. 7 at rest); with the supply below it, even a
  // fully open valve cannot hold: x falls, whatever the controller does.
  test::TempDir dir;
  const std::vector<std::string> load = {"load.type=\"constant\"", "load.value_n=1e6", "scenario.duration_s=4"};
  const std::string faults = "[[fault]]\nkind = \"supply_sag\"\nsupply_pressure_pa = 1.5e6\nramp_s = 0.2\nstart_s = 2.0\n";
  const Scenario sc = with_faults(dir, "paper.toml", faults, load);
  const double holding = sc.reduced.passive_pressure_pa + 5e6 / (2.0 * sc.reduced.piston_area_m2 * sc.reduced.lever_arm_m);
  ASSERT_LT(1.5e6, holding);
  const RunOutput run = run_scenario(sc, "dobapc");
  ASSERT_TRUE(run.result.complete) << run.result.error;
  const Rows rows{run.result.trajectory};
  EXPECT_LT(std::abs(rows.at(1.999, "error_m")), 5e-5);  // held before
  EXPECT_LT(rows.at(3.0, "error_m"), -5e-4);             // gives way after
  EXPECT_LT(rows.at(4.0, "error_m"), rows.at(3.0, "error_m"));
  EXPECT_GT(metric(run.metrics, "fault0_max_abs_error_m"), 1e-3);
  // The logged supply is not a column; the load is unchanged by a sag.
  EXPECT_EQ(rows.at(3.0, "load_torque_nm"), 5e6);
}

TEST(PlantFaultRuns, MoreLeakageAtSteadyStateNeedsTheValveOpeningEq7Predicts) {
  // At rest ẋ3 = 0: ½·kq·kv·√(Ps − P1)·u = k·Ct·P1, P1 = P2 + T/(2AL).
  test::TempDir dir;
  const std::vector<std::string> load = {"load.type=\"constant\"", "load.value_n=1e6", "scenario.duration_s=6"};
  const RunOutput clean = run_scenario(load_scenario(test::paper_scenario(), load), "dobapc");
  const Scenario sc = with_faults(dir, "paper.toml", "[[fault]]\nkind = \"leakage\"\nfactor = 1000\nstart_s = 2.0\n", load);
  const RunOutput run = run_scenario(sc, "dobapc");
  ASSERT_TRUE(run.result.complete) << run.result.error;
  const ReducedParams& p = sc.reduced;
  const double p1 = p.passive_pressure_pa + 5e6 / (2.0 * p.piston_area_m2 * p.lever_arm_m);
  auto u_needed = [&](double k) { return 2.0 * k * p.leakage_m3_per_s_pa * p1 / (p.valve_gain_m3_per_s_v_sqrt_pa * std::sqrt(p.supply_pressure_pa - p1)); };
  const Rows a{clean.result.trajectory}, b{run.result.trajectory};
  EXPECT_NEAR(a.at(5.9, "u_v"), u_needed(1.0), 0.02 * u_needed(1.0));
  EXPECT_NEAR(b.at(5.9, "u_v"), u_needed(1000.0), 0.02 * u_needed(1000.0));
  EXPECT_GT(b.at(5.9, "u_v"), 100.0 * a.at(5.9, "u_v"));
}

TEST(PlantFaultRuns, RigFaultsRunInBothModesAndRerunBitIdentically) {
  test::TempDir dir;
  const std::string faults = "[[fault]]\nkind = \"impacts\"\nrate_hz = 20\nwidth_s = 5e-3\namplitude_min_nm = 1e5\n"
                             "amplitude_max_nm = 5e5\nstart_s = 0.2\nend_s = 0.8\n"
                             "[[fault]]\nkind = \"relief_stuck\"\nstate = \"closed\"\nstart_s = 0.3\n"
                             "[[fault]]\nkind = \"spool_bandwidth\"\nfactor = 0.2\nstart_s = 0.4\n"
                             "[[fault]]\nkind = \"air\"\nair_fraction = 0.02\nstart_s = 0.5\n";
  for (const std::vector<std::string>& mode : {std::vector<std::string>{}, std::vector<std::string>{"control.mode=\"sampled\"", "control.sample_period_s=1e-3"}}) {
    std::vector<std::string> o = mode;
    o.emplace_back("scenario.duration_s=1");
    const RunOutput a = run_scenario(with_faults(dir, "paper-rig.toml", faults, o), "pid");
    const RunOutput b = run_scenario(with_faults(dir, "paper-rig.toml", faults, o), "pid");
    ASSERT_TRUE(a.result.complete) << a.result.error;
    EXPECT_EQ(a.result.trajectory.values, b.result.trajectory.values);
    const Rows r{a.result.trajectory};
    EXPECT_EQ(r.at(0.1, "faults_active"), 0.0);
    EXPECT_EQ(r.at(0.9, "faults_active"), 14.0);  // impacts ended; relief, spool, air on
  }
}

TEST(PlantFaultInput, TheCliExitsWith2AndWritesNothing) {
  test::TempDir dir;
  const auto file = dir.write("bad.toml", test::read_text(test::paper_scenario()) + "\n[[fault]]\nkind = \"air\"\nair_fraction = 0.1\n");
  const test::ShellOutcome o = test::run_shell(std::string(CATS_CLI) + " run " + file.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(o.status, 2) << o.out;
  EXPECT_NE(o.out.find("plant \"reduced\""), std::string::npos) << o.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "trajectory.csv"));
}

}  // namespace
}  // namespace cats
