// The reduced CATS plant, eq. (1)–(8): equilibria, the pressure law, the valve law eq. (3),
// invariants and dissipation.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "cats/control/pid.hpp"
#include "cats/plant/reduced.hpp"
#include "cats/sim/simulate.hpp"

namespace cats {
namespace {

using State = std::array<double, ReducedPlant::kStates>;

State rate(const ReducedPlant& plant, double t, const State& x, double u) {
  State dx{};
  plant.derivative(t, x, u, dx);
  return dx;
}

// u > 0 such that the valve feeds exactly flow_m3_per_s at P1, by bisection on the library's
// own valve law (monotonic in u for P1 inside [Pt, Ps)).
double solve_command(const ReducedParams& p, double flow_m3_per_s, double p1_pa) {
  double lo = 0.0;
  double hi = 10.0;
  EXPECT_GT(valve_flow_m3_per_s(p, hi, p1_pa), flow_m3_per_s);
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (valve_flow_m3_per_s(p, mid, p1_pa) < flow_m3_per_s ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// A controller that never opens the valve: PID with all gains zero.
Pid closed_valve() { return Pid(PidParams{0.0, 0.0, 0.0, false}); }

TEST(ReducedPlantEquilibrium, DerivativeVanishesAtHoldingPressureAndLeakageFeed) {
  ReducedParams p;
  p.damping_n_m_s = 3e4;  // B multiplies v = 0: must not matter
  for (const double torque_nm : {0.0, 1e6, 3.5e6, 1e7}) {
    for (const double x_m : {0.0, 0.02, -0.05}) {
      const double lever = 5.0;
      const ReducedPlant plant(p, {}, Signal::constant(torque_nm / lever), lever);
      const double dp = plant.holding_pressure_difference_pa(torque_nm);
      EXPECT_DOUBLE_EQ(dp, torque_nm / (2.0 * p.piston_area_m2 * p.lever_arm_m));
      const double p1 = p.passive_pressure_pa + dp;
      // eq. (2), (5): each chamber takes Q/2, which must equal its leakage Ct·P1.
      const double u = solve_command(p, 2.0 * p.leakage_m3_per_s_pa * p1, p1);
      const State dx = rate(plant, 0.7, {x_m, 0.0, p1}, u);
      // Relative to the size of the terms that must cancel.
      const double accel_terms = 2.0 * p.piston_area_m2 * p.lever_arm_m * p.lever_arm_m / p.inertia_kg_m2 * p1;
      const double h = (p.initial_volume_m3 + p.piston_area_m2 * x_m) / p.bulk_modulus_pa;
      const double pressure_terms = p.leakage_m3_per_s_pa * p1 / h;
      EXPECT_EQ(dx[0], 0.0);
      EXPECT_LE(std::abs(dx[1]), 1e-12 * accel_terms) << "T = " << torque_nm;
      EXPECT_LE(std::abs(dx[2]), 1e-9 * pressure_terms) << "T = " << torque_nm << ", x = " << x_m;
    }
  }
}

TEST(ReducedPlantEquilibrium, AwayFromHoldingPressureThePistonAccelerates) {
  const ReducedParams p;
  const double torque = 2e6;
  const ReducedPlant plant(p, {}, Signal::constant(torque / 5.0), 5.0);
  const double p1 = p.passive_pressure_pa + plant.holding_pressure_difference_pa(torque);
  // 1 bar too much pushes the piston out, 1 bar too little lets the load push it in, by eq. (7).
  const double gain = 2.0 * p.piston_area_m2 * p.lever_arm_m * p.lever_arm_m / p.inertia_kg_m2;
  EXPECT_NEAR(rate(plant, 0.0, {0.0, 0.0, p1 + 1e5}, 0.0)[1], gain * 1e5, 1e-9 * gain * 1e5);
  EXPECT_NEAR(rate(plant, 0.0, {0.0, 0.0, p1 - 1e5}, 0.0)[1], -gain * 1e5, 1e-9 * gain * 1e5);
}

TEST(ReducedPlantEquilibrium, PidUnderConstantLoadSettlesAtTheHoldingState) {
  // With B = 0 and Table 1's leakage the linearised PID loop eq. (29) has no s³ term
  // (s⁴ + (ω_h² + c·kd)s² + c·kp·s + c·ki, c = a·βe·kq·kv·√(Ps − P1)/(2·V0)) and so is never
  // Hurwitz: it keeps oscillating at the hydraulic resonance. Damping makes it settle.
  ReducedParams p;
  p.leakage_m3_per_s_pa = 1e-11;  // a leaky cylinder, so that the holding feed is visible
  p.damping_n_m_s = 2e7;          // B/J ≈ 8 1/s, enough for the Routh–Hurwitz condition
  const double lever = 5.0;
  const double force = 5e5;
  const double torque = lever * force;
  const ReducedPlant plant(p, {}, Signal::constant(force), lever);
  const Pid pid(PidParams{});
  SimulationSettings s;
  s.duration_s = 40.0;
  s.output_period_s = 0.5;
  s.integrator.rel_tol = 1e-10;
  s.integrator.abs_tol = 1e-10;
  const SimulationResult r = simulate(plant, pid, Signal::constant(0.0), s);
  ASSERT_TRUE(r.complete) << r.error;
  const double x = r.final_state[0];
  const double v = r.final_state[1];
  const double p1 = r.final_state[2];
  const double dp_hold = plant.holding_pressure_difference_pa(torque);
  EXPECT_NEAR(p1 - p.passive_pressure_pa, dp_hold, 1e-6 * dp_hold);
  EXPECT_NEAR(x, 0.0, 1e-9);  // the integral removes the offset the leakage feed needs
  // At rest compared with the speed the leakage alone would give, Ct·P1/A.
  EXPECT_NEAR(v, 0.0, 1e-4 * p.leakage_m3_per_s_pa * p1 / p.piston_area_m2);
  // The valve feeds both chambers' leakage: Q = 2·Ct·P1.
  const auto t = r.trajectory.column_values("u_v");
  const double u = t.back();
  const double q = valve_flow_m3_per_s(p, u, p1);
  EXPECT_NEAR(q, 2.0 * p.leakage_m3_per_s_pa * p1, 1e-4 * 2.0 * p.leakage_m3_per_s_pa * p1);
}

TEST(ReducedPlantPressure, RateFollowsTheCompressibilityLaw) {
  // eq. (2) with Q = 0: dP1/dt = βe/(V0 + A·x)·(−A·v − Ct·P1).
  ReducedParams p;
  p.leakage_m3_per_s_pa = 3e-12;
  const ReducedPlant plant(p, {}, Signal::constant(0.0), 5.0);
  for (const double x : {0.0, 0.1, -0.15}) {
    for (const double v : {0.0, 2e-3, -5e-3}) {
      for (const double p1 : {0.0, 5e5, 1.2e7, 2.5e7}) {
        const double volume = p.initial_volume_m3 + p.piston_area_m2 * x;
        const double expected = p.bulk_modulus_pa / volume * (-p.piston_area_m2 * v - p.leakage_m3_per_s_pa * p1);
        const double got = rate(plant, 0.0, {x, v, p1}, 0.0)[2];
        EXPECT_NEAR(got, expected, 1e-12 * (std::abs(expected) + 1.0)) << "x=" << x << " v=" << v << " P1=" << p1;
      }
    }
  }
}

TEST(ReducedPlantPressure, ValveFlowEntersEachChamberHalved) {
  // eq. (5): Q = 2·Q1.
  const ReducedParams p;
  const ReducedPlant plant(p, {}, Signal::constant(0.0), 5.0);
  const double p1 = 4e6;
  const double u = 3.0;
  const double x = 0.05;
  const double volume = p.initial_volume_m3 + p.piston_area_m2 * x;
  const double no_valve = rate(plant, 0.0, {x, 0.0, p1}, 0.0)[2];
  const double with_valve = rate(plant, 0.0, {x, 0.0, p1}, u)[2];
  const double q = p.valve_gain_m3_per_s_v_sqrt_pa * u * std::sqrt(p.supply_pressure_pa - p1);
  EXPECT_NEAR(with_valve - no_valve, p.bulk_modulus_pa / volume * q / 2.0, 1e-12 * std::abs(with_valve));
}

TEST(ReducedPlantPressure, ClosedValveLeakageDecaysExponentially) {
  // Piston held by a huge inertia, valve closed: P1(t) = P1(0)·exp(−Ct·βe·t/V0).
  ReducedParams p;
  p.inertia_kg_m2 = 1e40;
  p.leakage_m3_per_s_pa = p.initial_volume_m3 / p.bulk_modulus_pa;  // time constant 1 s
  const double p10 = 2e7;
  const ReducedPlant plant(p, {0.0, 0.0, p10}, Signal::constant(0.0), 5.0);
  const Pid pid = closed_valve();
  SimulationSettings s;
  s.duration_s = 3.0;
  s.output_period_s = 0.1;
  s.integrator.rel_tol = 1e-11;
  s.integrator.abs_tol = 1e-11;
  const SimulationResult r = simulate(plant, pid, Signal::constant(0.0), s);
  ASSERT_TRUE(r.complete) << r.error;
  const auto t = r.trajectory.column_values("t_s");
  const auto p1 = r.trajectory.column_values("p1_pa");
  const auto x = r.trajectory.column_values("x_m");
  const double rate_per_s = p.leakage_m3_per_s_pa * p.bulk_modulus_pa / p.initial_volume_m3;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double expected = p10 * std::exp(-rate_per_s * t[i]);
    EXPECT_NEAR(p1[i], expected, 1e-8 * p10) << "t = " << t[i];
    EXPECT_LT(std::abs(x[i]), 1e-20);
  }
  EXPECT_NEAR(p1.back(), p10 * std::exp(-3.0), 1e-8 * p10);
}

// ---- eq. (3): the valve law ----

TEST(ValveFlow, OpeningTowardsSupplyUsesSupplyDrop) {
  ReducedParams p;
  p.tank_pressure_pa = 2e5;
  for (const double u : {0.5, 3.0, 10.0}) {
    for (const double p1 : {2e5, 1e6, 1.2e7, 2.4e7}) {
      const double expected = p.valve_gain_m3_per_s_v_sqrt_pa * u * std::sqrt(p.supply_pressure_pa - p1);
      EXPECT_DOUBLE_EQ(valve_flow_m3_per_s(p, u, p1), expected);
      EXPECT_GT(valve_flow_m3_per_s(p, u, p1), 0.0);
      EXPECT_DOUBLE_EQ(valve_root_sqrt_pa(p, u, p1), std::sqrt(p.supply_pressure_pa - p1));
    }
  }
}

TEST(ValveFlow, OpeningTowardsTankUsesTankDrop) {
  ReducedParams p;
  p.tank_pressure_pa = 2e5;
  for (const double u : {-0.5, -3.0, -10.0}) {
    for (const double p1 : {3e5, 1e6, 1.2e7, 2.5e7}) {
      const double expected = p.valve_gain_m3_per_s_v_sqrt_pa * u * std::sqrt(p1 - p.tank_pressure_pa);
      EXPECT_DOUBLE_EQ(valve_flow_m3_per_s(p, u, p1), expected);
      EXPECT_LT(valve_flow_m3_per_s(p, u, p1), 0.0);  // oil leaves the active chambers
    }
  }
}

TEST(ValveFlow, ZeroAtTheMeteringEdgesAndForZeroCommand) {
  ReducedParams p;
  p.tank_pressure_pa = 2e5;
  EXPECT_EQ(valve_flow_m3_per_s(p, 7.0, p.supply_pressure_pa), 0.0);
  EXPECT_EQ(valve_flow_m3_per_s(p, -7.0, p.tank_pressure_pa), 0.0);
  for (const double p1 : {0.0, 2e5, 1e7, 2.5e7, 3e7}) EXPECT_EQ(valve_flow_m3_per_s(p, 0.0, p1), 0.0);
  // The other edge stays open at the extremes.
  EXPECT_GT(valve_flow_m3_per_s(p, 7.0, p.tank_pressure_pa), 0.0);
  EXPECT_LT(valve_flow_m3_per_s(p, -7.0, p.supply_pressure_pa), 0.0);
}

TEST(ValveFlow, OutsideSupplyAndTankFlowReversesFiniteAndSigned) {
  ReducedParams p;
  p.tank_pressure_pa = 2e5;
  const double k = p.valve_gain_m3_per_s_v_sqrt_pa;
  // P1 above Ps with the supply edge open: oil is pushed back into the supply line.
  const double above = p.supply_pressure_pa + 4e6;
  EXPECT_DOUBLE_EQ(valve_flow_m3_per_s(p, 2.0, above), -k * 2.0 * std::sqrt(4e6));
  EXPECT_DOUBLE_EQ(valve_root_sqrt_pa(p, 2.0, above), -std::sqrt(4e6));
  // P1 below Pt with the tank edge open: oil is drawn in from the tank.
  const double below = p.tank_pressure_pa - 1e5;
  EXPECT_DOUBLE_EQ(valve_flow_m3_per_s(p, -2.0, below), k * 2.0 * std::sqrt(1e5));
  for (const double p1 : {-1e8, -1e3, 3e7, 1e9}) {
    for (const double u : {-10.0, -1e-3, 1e-3, 10.0}) {
      EXPECT_TRUE(std::isfinite(valve_flow_m3_per_s(p, u, p1))) << "u=" << u << " P1=" << p1;
    }
  }
}

TEST(ValveFlow, ContinuousAcrossTheEdgesAndAcrossZeroCommand) {
  ReducedParams p;
  p.tank_pressure_pa = 2e5;
  // Across P1 = Ps (u > 0) and P1 = Pt (u < 0) the flow goes to zero from both sides like √|Δp|.
  for (const double d : {1.0, 1e-2, 1e-4}) {
    // Ps ± d is rounded to the grid of Ps (4e-9 Pa): allow for it.
    const double bound = p.valve_gain_m3_per_s_v_sqrt_pa * 5.0 * std::sqrt(d) * (1.0 + 1e-3);
    EXPECT_LE(std::abs(valve_flow_m3_per_s(p, 5.0, p.supply_pressure_pa - d)), bound);
    EXPECT_LE(std::abs(valve_flow_m3_per_s(p, 5.0, p.supply_pressure_pa + d)), bound);
    EXPECT_LE(std::abs(valve_flow_m3_per_s(p, -5.0, p.tank_pressure_pa - d)), bound);
    EXPECT_LE(std::abs(valve_flow_m3_per_s(p, -5.0, p.tank_pressure_pa + d)), bound);
  }
  // Across u = 0 at any pressure: the edge switches but the flow is continuous (it is u·R).
  for (const double p1 : {2e5, 5e6, 2.5e7}) {
    for (const double du : {1e-3, 1e-6, 1e-9}) {
      const double bound = p.valve_gain_m3_per_s_v_sqrt_pa * du * std::sqrt(p.supply_pressure_pa) * (1.0 + 1e-9);
      EXPECT_LE(std::abs(valve_flow_m3_per_s(p, du, p1)), bound);
      EXPECT_LE(std::abs(valve_flow_m3_per_s(p, -du, p1)), bound);
    }
  }
}

TEST(ValveFlow, MonotonicInCommandAndInPressure) {
  const ReducedParams p;
  double last = -std::numeric_limits<double>::infinity();
  for (double u = -10.0; u <= 10.0; u += 0.25) {
    const double q = valve_flow_m3_per_s(p, u, 8e6);
    EXPECT_GT(q, last) << "u = " << u;
    last = q;
  }
  // More pressure in the chamber: less inflow (u > 0) and more outflow (u < 0).
  last = std::numeric_limits<double>::infinity();
  for (double p1 = -2e7; p1 <= 5e7; p1 += 1e6) {
    const double q_in = valve_flow_m3_per_s(p, 4.0, p1);
    EXPECT_LT(q_in, last) << "P1 = " << p1;
    last = q_in;
    EXPECT_LT(valve_flow_m3_per_s(p, -4.0, p1 + 1e6), valve_flow_m3_per_s(p, -4.0, p1));
  }
}

// ---- invariants and dissipation (u = 0, Ct = 0, no load) ----

struct Invariants {
  double mass_like;  // I = P1 + βe·ln(V0 + A·x): oil in a sealed chamber
  double energy;     // E = J/(4AL²)·v² + ∫(P2 − P1(ξ))dξ, per unit area
};

Invariants invariants(const ReducedParams& p, double i0, double x, double v, double p1) {
  const double volume = p.initial_volume_m3 + p.piston_area_m2 * x;
  const double v0 = p.initial_volume_m3;
  // Along a sealed motion P1(ξ) = I − βe·ln(V0 + A·ξ); the potential is its integral.
  const double potential = -(i0 - p.passive_pressure_pa) * x +
                           p.bulk_modulus_pa / p.piston_area_m2 *
                               ((volume * std::log(volume) - volume) - (v0 * std::log(v0) - v0));
  const double kinetic = p.inertia_kg_m2 / (4.0 * p.piston_area_m2 * p.lever_arm_m * p.lever_arm_m) * v * v;
  return {p1 + p.bulk_modulus_pa * std::log(volume), kinetic + potential};
}

SimulationResult sealed_run(const ReducedParams& p, double duration_s) {
  const ReducedPlant plant(p, {0.0, 0.0, 3e6}, Signal::constant(0.0), 5.0);
  const Pid pid = closed_valve();
  SimulationSettings s;
  s.duration_s = duration_s;
  s.output_period_s = 2e-3;
  s.integrator.rel_tol = 1e-12;
  s.integrator.abs_tol = 1e-12;
  return simulate(plant, pid, Signal::constant(0.0), s);
}

TEST(ReducedPlantSealed, WithoutDampingOilAndEnergyAreConserved) {
  ReducedParams p;
  p.leakage_m3_per_s_pa = 0.0;
  const SimulationResult r = sealed_run(p, 0.2);
  ASSERT_TRUE(r.complete) << r.error;
  const auto x = r.trajectory.column_values("x_m");
  const auto v = r.trajectory.column_values("v_mps");
  const auto p1 = r.trajectory.column_values("p1_pa");
  const double i0 = p1[0] + p.bulk_modulus_pa * std::log(p.initial_volume_m3);
  const Invariants start = invariants(p, i0, x[0], v[0], p1[0]);
  double swing = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const Invariants now = invariants(p, i0, x[k], v[k], p1[k]);
    EXPECT_NEAR(now.mass_like, start.mass_like, 1e-9 * p.bulk_modulus_pa) << "row " << k;
    swing = std::max(swing, std::abs(x[k]));
  }
  // The piston oscillates about the point where P1 = P2; the energy at its turning point
  // (v = 0) equals the start's. Compare the energy over the run against its kinetic peak.
  double kinetic_peak = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double ke = p.inertia_kg_m2 / (4.0 * p.piston_area_m2 * p.lever_arm_m * p.lever_arm_m) * v[k] * v[k];
    kinetic_peak = std::max(kinetic_peak, ke);
    EXPECT_NEAR(invariants(p, i0, x[k], v[k], p1[k]).energy, start.energy, 1e-6 * kinetic_peak + 1e-9) << "row " << k;
  }
  EXPECT_GT(swing, 1e-4);  // it really moved
  EXPECT_GT(kinetic_peak, 0.0);
}

TEST(ReducedPlantSealed, DampingDissipatesEnergyMonotonically) {
  ReducedParams p;
  p.leakage_m3_per_s_pa = 0.0;
  p.damping_n_m_s = 1e6;
  const SimulationResult r = sealed_run(p, 0.5);
  ASSERT_TRUE(r.complete) << r.error;
  const auto x = r.trajectory.column_values("x_m");
  const auto v = r.trajectory.column_values("v_mps");
  const auto p1 = r.trajectory.column_values("p1_pa");
  const double i0 = p1[0] + p.bulk_modulus_pa * std::log(p.initial_volume_m3);
  double last = invariants(p, i0, x[0], v[0], p1[0]).energy;
  const double first = last;
  for (std::size_t k = 1; k < x.size(); ++k) {
    const double e = invariants(p, i0, x[k], v[k], p1[k]).energy;
    EXPECT_LE(e, last + 1e-9 * std::abs(first)) << "row " << k;
    last = e;
  }
  EXPECT_LT(last, first);
}

TEST(ReducedPlantSealed, EnergyRateIsMinusDampingTimesSpeedSquared) {
  // dE/dt = −B·v²/(2AL²) along eq. (7), checked pointwise from derivative().
  ReducedParams p;
  p.leakage_m3_per_s_pa = 0.0;
  p.damping_n_m_s = 2.5e5;
  const ReducedPlant plant(p, {}, Signal::constant(0.0), 5.0);
  const double a_l2 = p.piston_area_m2 * p.lever_arm_m * p.lever_arm_m;
  for (const double x : {-0.05, 0.0, 0.08}) {
    for (const double v : {-4e-3, 1e-3, 6e-3}) {
      for (const double p1 : {1e5, 3e6, 2e7}) {
        const State dx = rate(plant, 0.0, {x, v, p1}, 0.0);
        const double de_dt = p.inertia_kg_m2 / (2.0 * a_l2) * v * dx[1] + (p.passive_pressure_pa - p1) * v;
        const double expected = -p.damping_n_m_s * v * v / (2.0 * a_l2);
        EXPECT_NEAR(de_dt, expected, 1e-9 * std::abs(p1 * v));
        // The sealed-oil invariant's rate is zero at every state.
        const double di_dt = dx[2] + p.bulk_modulus_pa * p.piston_area_m2 * v / (p.initial_volume_m3 + p.piston_area_m2 * x);
        EXPECT_NEAR(di_dt, 0.0, 1e-9 * std::abs(dx[2]) + 1e-6);
      }
    }
  }
}

TEST(ReducedPlantSealed, SmallOscillationRunsAtTheHydraulicNaturalFrequency) {
  // Linearised eq. (7) with u = 0, Ct = 0, B = 0: ẍ = −ω_h²·x with ω_h² = 2A²L²βe/(J·V0).
  ReducedParams p;
  p.leakage_m3_per_s_pa = 0.0;
  const ReducedPlant plant(p, {0.0, 0.0, p.passive_pressure_pa + 1e4}, Signal::constant(0.0), 5.0);
  const Pid pid = closed_valve();
  SimulationSettings s;
  s.duration_s = 0.2;
  s.output_period_s = 1e-5;
  s.integrator.rel_tol = 1e-11;
  s.integrator.abs_tol = 1e-11;
  const SimulationResult r = simulate(plant, pid, Signal::constant(0.0), s);
  ASSERT_TRUE(r.complete) << r.error;
  const auto t = r.trajectory.column_values("t_s");
  const auto v = r.trajectory.column_values("v_mps");
  // Velocity zero crossings (after t = 0, where v starts at 0), linearly interpolated.
  std::vector<double> crossings;
  for (std::size_t k = 2; k < v.size(); ++k) {
    if ((v[k - 1] < 0.0) != (v[k] < 0.0)) crossings.push_back(t[k - 1] + (t[k] - t[k - 1]) * v[k - 1] / (v[k - 1] - v[k]));
  }
  ASSERT_GE(crossings.size(), 6u);
  const double half_periods = static_cast<double>(crossings.size() - 1);
  const double period = 2.0 * (crossings.back() - crossings.front()) / half_periods;
  const double a = p.piston_area_m2, l = p.lever_arm_m;
  const double omega = std::sqrt(2.0 * a * a * l * l * p.bulk_modulus_pa / (p.inertia_kg_m2 * p.initial_volume_m3));
  EXPECT_NEAR(period, 2.0 * std::numbers::pi / omega, 1e-4 * 2.0 * std::numbers::pi / omega);
}

TEST(ReducedPlantSymmetry, MirroredStateGivesMirroredRate) {
  // No load, u = 0: reversing the velocity flips exactly the velocity terms of eq. (7),
  // −B·v/J and −A·v/h(x1), about the rate at rest.
  ReducedParams p;
  p.damping_n_m_s = 1e5;
  const ReducedPlant plant(p, {}, Signal::constant(0.0), 5.0);
  const State a = rate(plant, 0.0, {0.01, 2e-3, 4e6}, 0.0);
  const State b = rate(plant, 0.0, {0.01, -2e-3, 4e6}, 0.0);
  const State c = rate(plant, 0.0, {0.01, 0.0, 4e6}, 0.0);
  EXPECT_DOUBLE_EQ(a[0], -b[0]);
  EXPECT_NEAR(a[1] - c[1], -(b[1] - c[1]), 1e-12 * std::abs(c[1]));
  EXPECT_NEAR(a[2] - c[2], -(b[2] - c[2]), 1e-9 * std::abs(a[2] - c[2]));
}

TEST(ReducedPlantDiverged, FlagsPressureFarOutsideAndCollapsedVolume) {
  const ReducedParams p;
  const ReducedPlant plant(p, {}, Signal::constant(0.0), 5.0);
  std::string_view why;
  EXPECT_FALSE(plant.diverged(State{0.0, 0.0, 1e7}, why));
  EXPECT_FALSE(plant.diverged(State{0.0, 0.0, 2 * p.supply_pressure_pa - 1.0}, why));
  EXPECT_TRUE(plant.diverged(State{0.0, 0.0, 2 * p.supply_pressure_pa + 1.0}, why));
  EXPECT_NE(why.find("P1"), std::string_view::npos);
  EXPECT_TRUE(plant.diverged(State{0.0, 0.0, -p.supply_pressure_pa - 1.0}, why));
  EXPECT_TRUE(plant.diverged(State{-p.initial_volume_m3 / p.piston_area_m2, 0.0, 1e6}, why));
  EXPECT_NE(why.find("volume"), std::string_view::npos);
}

}  // namespace
}  // namespace cats
