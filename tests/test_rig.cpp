// The virtual test rig (include/cats/plant/rig.hpp): its ideal forms against eq. (7), mass
// conservation, symmetry, the relief valve, the end stops, the geometry and the integrator.
#include <algorithm>
#include <cstdio>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cats/plant/rig.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/linearize.hpp"

namespace cats {
namespace {

std::string scenario_path(const char* name) { return std::string(CATS_SOURCE_DIR) + "/scenarios/" + name; }

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

RigPlant make_rig(const Scenario& sc) {
  return RigPlant(sc.reduced, sc.rig, sc.initial, sc.load_force_n, sc.load_lever_arm_m);
}

// Classical RK4 on the plant alone with a given open-loop command, h fixed. extra(t, x, dm)
// adds the rates of extra integrated quantities (appended to the state).
struct OpenLoop {
  const RigPlant& plant;
  std::function<double(double)> u_v;
  std::function<void(double, const std::vector<double>&, double, std::span<double>)> extra;
  std::size_t n_extra = 0;

  void rate(double t, const std::vector<double>& y, std::vector<double>& dy) const {
    const std::size_t n = plant.state_size();
    const double u = u_v(t);
    plant.derivative(t, std::span<const double>(y.data(), n), u, std::span<double>(dy.data(), n));
    if (n_extra) extra(t, y, u, std::span<double>(dy.data() + n, n_extra));
  }

  // Integrates y over [0, t_end]; observe(t, y) after every step, false stops.
  void run(std::vector<double>& y, double t_end, double h,
           const std::function<bool(double, const std::vector<double>&)>& observe) const {
    const std::size_t m = y.size();
    std::vector<double> k1(m), k2(m), k3(m), k4(m), tmp(m);
    const auto steps = static_cast<std::size_t>(std::llround(t_end / h));
    for (std::size_t s = 0; s < steps; ++s) {
      const double t = static_cast<double>(s) * h;
      rate(t, y, k1);
      for (std::size_t i = 0; i < m; ++i) tmp[i] = y[i] + 0.5 * h * k1[i];
      rate(t + 0.5 * h, tmp, k2);
      for (std::size_t i = 0; i < m; ++i) tmp[i] = y[i] + 0.5 * h * k2[i];
      rate(t + 0.5 * h, tmp, k3);
      for (std::size_t i = 0; i < m; ++i) tmp[i] = y[i] + h * k3[i];
      rate(t + h, tmp, k4);
      for (std::size_t i = 0; i < m; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
      if (observe && !observe(t + h, y)) return;
    }
  }
};

TEST(Rig, IdealRigReproducesTheReducedModelForBothControllers) {
  for (const std::string controller : {"pid", "dobapc"}) {
    Scenario sc = load_scenario(scenario_path("paper.toml"));
    const RunOutput reduced = run_scenario(sc, controller);
    sc.plant_model = "rig";
    make_ideal(sc.rig);
    const RunOutput rig = run_scenario(sc, controller);
    ASSERT_TRUE(reduced.result.complete && rig.result.complete) << controller;
    const double max_error = max_abs(reduced.result.trajectory.column_values("error_m"));
    ASSERT_GT(max_error, 0.0);
    const double diff = max_abs_diff(reduced.result.trajectory.column_values("x_m"), rig.result.trajectory.column_values("x_m"));
    EXPECT_LT(diff, 0.01 * max_error) << controller << ": max |x_rig − x_reduced| = " << diff
                                      << " m, reduced max |e| = " << max_error << " m";
  }
}

// Mass in a node is ρ(p)·V with dρ/ρ = dp/β(p). Integrating ρ(p)·Q_in along the trajectory must
// give the change of ρV, where V comes from the geometry (not from the lever the model uses).
TEST(Rig, MassIsConservedInEveryChamber) {
  const Scenario sc = load_scenario(scenario_path("paper-rig.toml"));
  const RigPlant plant = make_rig(sc);
  // ln ρ(p) tabulated by the trapezoid rule on a 50 Pa grid.
  const double p_lo = -1e6, p_hi = 2.7e7, dp = 50.0;
  const auto cells = static_cast<std::size_t>((p_hi - p_lo) / dp);
  std::vector<double> log_rho(cells + 1, 0.0);
  for (std::size_t i = 1; i <= cells; ++i) {
    const double a = p_lo + static_cast<double>(i - 1) * dp;
    log_rho[i] = log_rho[i - 1] + 0.5 * dp * (1.0 / plant.bulk_modulus_pa(a) + 1.0 / plant.bulk_modulus_pa(a + dp));
  }
  auto rho = [&](double p) {
    const double f = std::clamp((p - p_lo) / dp, 0.0, static_cast<double>(cells) - 1e-9);
    const auto i = static_cast<std::size_t>(f);
    return std::exp(log_rho[i] + (f - static_cast<double>(i)) * (log_rho[i + 1] - log_rho[i]));
  };
  const std::size_t n = plant.state_size();
  OpenLoop ol{plant, [](double t) { return 3.0 * std::sin(2.0 * 3.14159265358979 * 3.0 * t); }, {}, 2 * kRigNodes};
  ol.extra = [&](double t, const std::vector<double>& y, double u, std::span<double> dm) {
    const RigTerms k = plant.terms(t, std::span<const double>(y.data(), n), u);
    for (std::size_t j = 0; j < kRigNodes; ++j) {
      dm[j] = rho(y[2 + j]) * k.inflow_m3_per_s[j];
      dm[kRigNodes + j] = std::abs(dm[j]);
    }
  };
  std::vector<double> y(n + 2 * kRigNodes, 0.0);
  plant.initial_state(std::span<double>(y.data(), n));
  auto mass = [&](double t, const std::vector<double>& s, std::size_t j) {
    return rho(s[2 + j]) * plant.terms(t, std::span<const double>(s.data(), n), 0.0).volume_m3[j];
  };
  std::array<double, kRigNodes> m0{};
  for (std::size_t j = 0; j < kRigNodes; ++j) m0[j] = mass(0.0, y, j);
  const double t_end = 0.4;
  ol.run(y, t_end, 5e-6, {});
  const char* names[] = {"cap I+IV", "cap II+III", "rod I+IV", "rod II+III", "valve line", "low-pressure line"};
  for (std::size_t j = 0; j < kRigNodes; ++j) {
    const double change = mass(t_end, y, j) - m0[j];
    const double flowed = y[n + j];
    const double scale = m0[j] + y[n + kRigNodes + j];
    // The net flow through each node must be far above the residual allowed below.
    EXPECT_GT(y[n + kRigNodes + j], 1e-6 * m0[j]) << names[j] << ": the test must move oil through the node";
    EXPECT_NEAR(change, flowed, 1e-9 * scale) << names[j] << ": Δ(ρV) = " << change << ", ∫ρQ dt = " << flowed;
    std::printf("%-18s m0 %.6e  throughput %.6e  residual %.3e\n", names[j], m0[j], y[n + kRigNodes + j], change - flowed);
  }
}

// The node balances against the circuit's boundary: every flow between two nodes must leave one
// and enter the other, so the node inflows sum to what crosses the boundary. A sign error in an
// internal flow (directional valve, internal leakage) breaks this; the chamber test above, which
// integrates the model's own inflows, would not see it.
TEST(Rig, InternalFlowsCancelInTheGlobalBalance) {
  const Scenario sc = load_scenario(scenario_path("paper-rig.toml"), {"rig.circuit.reversal_time_s=1"});
  const RigPlant rig = make_rig(sc);
  std::mt19937_64 rng(44);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> x(rig.state_size());
    x[0] = 2e-4 * (unit(rng) - 0.5);
    x[1] = 2e-3 * (unit(rng) - 0.5);
    for (std::size_t n = 2; n < 8; ++n) x[n] = 2.5e7 * unit(rng);
    x[8] = 20.0 * (unit(rng) - 0.5);
    x[9] = 0.0;
    const double t = 2.0 * unit(rng);  // before, during and after the reversal at 1 s
    const RigTerms k = rig.terms(t, x, 10.0 * (unit(rng) - 0.5));
    double sum = 0.0, size = std::abs(k.boundary_inflow_m3_per_s);
    for (double q : k.inflow_m3_per_s) {
      sum += q;
      size += std::abs(q);
    }
    ASSERT_NEAR(sum, k.boundary_inflow_m3_per_s, 1e-12 * size) << "trial " << trial << ", seed 44, t = " << t;
  }
}

TEST(Rig, ClockwiseWithMirroredLoadMirrorsCounterclockwise) {
  Scenario ccw = load_scenario(scenario_path("paper-rig.toml"));
  // Quantizing sensors turn rounding differences into whole steps: they are ideal here. The two
  // load cylinders are a couple, not mirror images of each other, but their asymmetry is third
  // order in φ (about 1e-14 at the φ < 3e-5 rad of this run), so they stay real.
  ccw.rig.sensors.ideal = true;
  Scenario cw = ccw;
  cw.rig.circuit.rotation = Rotation::clockwise;
  for (const std::string controller : {"pid", "dobapc"}) {
    const RunOutput a = run_scenario(ccw, controller);
    const RunOutput b = run_scenario(cw, controller);
    ASSERT_TRUE(a.result.complete && b.result.complete);
    const auto& ta = a.result.trajectory;
    const auto& tb = b.result.trajectory;
    const double x_scale = max_abs(ta.column_values("x_m"));
    EXPECT_LT(max_abs_diff(ta.column_values("x_m"), tb.column_values("x_m")), 1e-4 * x_scale) << controller;
    EXPECT_LT(max_abs_diff(ta.column_values("p1_pa"), tb.column_values("p1_pa")), 1e-4 * max_abs(ta.column_values("p1_pa")));
    EXPECT_LT(max_abs_diff(ta.column_values("p2_pa"), tb.column_values("p2_pa")), 1e-4 * max_abs(ta.column_values("p2_pa")));
    EXPECT_LT(max_abs_diff(ta.column_values("u_v"), tb.column_values("u_v")), 1e-4 * max_abs(ta.column_values("u_v")));
    // The drive box turns the other way: φ_cw = −φ_ccw; the load torque is reversed.
    const double phi_a = a.result.final_state[0], phi_b = b.result.final_state[0];
    EXPECT_GT(std::abs(phi_a), 0.0);
    EXPECT_NEAR(phi_b, -phi_a, 1e-4 * std::abs(phi_a)) << controller;
    EXPECT_NEAR(tb.column_values("load_torque_nm").back(), -ta.column_values("load_torque_nm").back(), 1e-6);
  }
}

TEST(Rig, ReliefValveHoldsThePassivePairInItsBand) {
  const Scenario sc = load_scenario(scenario_path("paper-rig.toml"));
  const RigCircuit& c = sc.rig.circuit;
  // Closed loop on the paper's test.
  for (const std::string controller : {"pid", "dobapc"}) {
    const RunOutput out = run_scenario(sc, controller);
    ASSERT_TRUE(out.result.complete);
    const std::vector<double> p2 = out.result.trajectory.column_values("p2_pa");
    EXPECT_GE(*std::min_element(p2.begin(), p2.end()), c.relief_cracking_pressure_pa) << controller;
    EXPECT_LE(*std::max_element(p2.begin(), p2.end()), c.relief_full_open_pressure_pa) << controller;
  }
  // Open loop, no load, the command ramped to 1.2 V over 0.1 s: the active pair extends at about
  // 1.5 mm/s and squeezes the passive pair into the relief valve, which must pass most of its
  // rated flow (the displaced oil plus the fixed orifice's) and still hold the band.
  Scenario open = sc;
  open.load_force_n = Signal::constant(0.0);
  const RigPlant plant = make_rig(open);
  auto u = [](double t) { return 1.2 * std::min(t / 0.1, 1.0); };
  OpenLoop ol{plant, u, {}, 0};
  std::vector<double> y(plant.state_size());
  plant.initial_state(y);
  double p_min = 1e300, p_max = -1e300, line_min = 1e300, line_max = -1e300, q_max = 0.0, q_pair_max = 0.0, x_02 = 0.0;
  ol.run(y, 0.4, 1e-5, [&](double t, const std::vector<double>& s) {
    const RigTerms k = plant.terms(t, s, u(t));
    q_max = std::max(q_max, k.relief_flow_m3_per_s);
    q_pair_max = std::max(q_pair_max, -k.inflow_m3_per_s[cap_b]);  // out through the directional valve
    p_min = std::min(p_min, s[3]);
    p_max = std::max(p_max, s[3]);
    line_min = std::min(line_min, s[7]);
    line_max = std::max(line_max, s[7]);
    if (std::abs(t - 0.2) < 5e-6) x_02 = k.x_m[0];
    return true;
  });
  const double v_mean = (plant.cylinder_displacement_m(0, y[0]) - x_02) / 0.2;
  EXPECT_GT(v_mean, 1e-3) << "the active pair must be extending";
  EXPECT_GT(q_max, 0.5 * c.relief_rated_flow_m3_per_s) << "the relief valve must be working hard";
  // The relief valve's own pressure stays in its band; the passive pair sits above it by the
  // directional valve's drop at the flow the pair pushes out: Q = K·Δp/(Δp² + Δp_tr²)^¼ with
  // K = Q_rated/√Δp_rated (turbulent above Δp_tr, laminar below), solved for Δp by bisection.
  EXPECT_GE(line_min, c.relief_cracking_pressure_pa);
  EXPECT_LE(line_max, c.relief_full_open_pressure_pa);
  const double k_dir = c.directional_rated_flow_m3_per_s / std::sqrt(c.directional_rated_pressure_drop_pa);
  double lo = 0.0, hi = c.directional_rated_pressure_drop_pa;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double q = k_dir * mid / std::sqrt(std::sqrt(mid * mid + c.laminar_transition_pa * c.laminar_transition_pa));
    (q < q_pair_max ? lo : hi) = mid;
  }
  const double valve_drop = hi;
  EXPECT_GE(p_min, c.relief_cracking_pressure_pa);
  EXPECT_LE(p_max, c.relief_full_open_pressure_pa + 1.05 * valve_drop);
  std::printf("relief: v %.3e m/s, q_max %.3e m3/s, line %.4e..%.4e Pa, passive pair %.4e..%.4e Pa (valve drop %.3e Pa)\n",
              v_mean, q_max, line_min, line_max, p_min, p_max, valve_drop);
}

TEST(Rig, EndStopsStopThePiston) {
  Scenario sc = load_scenario(scenario_path("paper-rig.toml"));
  sc.load_force_n = Signal::constant(0.0);
  sc.initial.x_m = 0.19;  // 10 mm before the end of stroke: about 1 s at full opening
  const double half = sc.rig.cylinders.stroke_m / 2.0;
  auto run = [&](bool stops) {
    Scenario s = sc;
    s.rig.end_stops.ideal = !stops;
    const RigPlant plant = make_rig(s);
    OpenLoop ol{plant, [](double) { return 10.0; }, {}, 0};
    std::vector<double> y(plant.state_size());
    plant.initial_state(y);
    double x_max = 0.0;
    ol.run(y, 3.0, 1e-5, [&](double, const std::vector<double>& st) {
      x_max = std::max(x_max, plant.cylinder_displacement_m(0, st[0]));
      std::string_view why;
      return !plant.diverged(st, why);  // without stops the passive chambers empty out
    });
    return std::pair{x_max, plant.terms(3.0, y, 10.0).v_mps[0]};
  };
  const auto [x_free, v_free] = run(false);
  EXPECT_GT(x_free, half + 0.01) << "without stops full valve opening must drive the piston past the stroke";
  const auto [x_stop, v_stop] = run(true);
  // Full supply pressure on two pistons against four stops of 1e9 N/m: a few millimetres.
  EXPECT_LT(x_stop, half + 5e-3);
  EXPECT_GT(x_stop, half);
  EXPECT_GT(std::abs(v_free), 1e-3) << "without stops the piston is still moving at the end";
  EXPECT_LT(std::abs(v_stop), 0.01 * std::abs(v_free)) << "the piston must be at rest on its stop (1 % of its free speed)";
  std::printf("end stops: free %.4f m, stopped %.4f m at %.2e m/s\n", x_free, x_stop, v_stop);
}

TEST(Rig, GeometryReducesToLPhiForSmallAngles) {
  const Scenario sc = load_scenario(scenario_path("paper-rig.toml"));
  const RigPlant plant = make_rig(sc);
  const double L = sc.reduced.lever_arm_m;
  const double side[] = {1.0, -1.0, -1.0, 1.0};
  for (std::size_t i = 0; i < 4; ++i) {
    const Strut& s = sc.rig.geometry.cylinders[i];
    EXPECT_NEAR(RigPlant::strut_lever_m(s, 0.0), side[i] * L, 1e-12 * L) << "cylinder " << i + 1;
    EXPECT_NEAR(plant.cylinder_displacement_m(i, 0.0), 0.0, 1e-12);
    double previous = 1.0;
    for (double phi : {1e-2, 1e-3, 1e-4}) {
      const double rel = std::abs(plant.cylinder_displacement_m(i, phi) - side[i] * L * phi) / (L * phi);
      EXPECT_LT(rel, 0.2 * previous) << "cylinder " << i + 1 << " at φ = " << phi << ": error must fall ∝ φ";
      previous = rel;
      // The lever is the derivative of the length.
      const double h = 1e-6;
      const double fd = (RigPlant::strut_length_m(s, phi + h) - RigPlant::strut_length_m(s, phi - h)) / (2.0 * h);
      EXPECT_NEAR(RigPlant::strut_lever_m(s, phi), fd, 1e-6 * L);
    }
    EXPECT_LT(previous, 1e-3);
  }
}

std::vector<double> key_metrics(const RunOutput& o) {
  return {metric(o.metrics, "max_abs_error_m"), metric(o.metrics, "max_abs_error_after_0p3s_m"),
          metric(o.metrics, "rms_error_m"), metric(o.metrics, "max_abs_u_v")};
}

// Halving CVODE's tolerances on paper-rig.toml. With ideal (smooth) sensors every metric is
// continuous in the tolerance: measured at most 6.9e-7 relative (dobapc's max |e|); the bound
// 1e-5 leaves a factor 14 for other compilers and libm. With the 1 µm sensors the max errors are
// whole micrometres and must not move at all; RMS e moved 4.5e-5 and dobapc's max |u| 2.3e-3
// (0.6328 → 0.6342 V: u reacts to which sample a step of the staircase falls on), bounded here at
// about 10× and 4× those.
TEST(Rig, HalvingTheCvodeToleranceMovesTheSmoothPaperRigMetricsLessThan1e5Relative) {
  const Scenario paper_rig = load_scenario(scenario_path("paper-rig.toml"));
  ASSERT_EQ(paper_rig.sim.integrator.method, IntegratorMethod::cvode);
  const char* names[] = {"max |e|", "max |e| after 0.3 s", "RMS e", "max |u|"};
  const double quantised_bound[] = {1e-12, 1e-12, 5e-4, 1e-2};
  for (const bool ideal_sensors : {true, false})
  for (const std::string controller : {"pid", "dobapc"}) {
    Scenario sc = paper_rig;
    sc.rig.sensors.ideal = ideal_sensors;
    Scenario fine = sc;
    fine.sim.integrator.rel_tol /= 2.0;
    fine.sim.integrator.abs_tol /= 2.0;
    const RunOutput a = run_scenario(sc, controller);
    const RunOutput b = run_scenario(fine, controller);
    ASSERT_TRUE(a.result.complete && b.result.complete);
    const auto ma = key_metrics(a), mb = key_metrics(b);
    for (std::size_t i = 0; i < ma.size(); ++i) {
      const double bound = ideal_sensors ? 1e-5 : quantised_bound[i];
      EXPECT_LE(std::abs(ma[i] - mb[i]), bound * std::abs(ma[i]))
          << controller << (ideal_sensors ? " (ideal sensors) " : " (1 µm sensors) ") << names[i] << ": " << ma[i]
          << " vs " << mb[i] << ", relative " << std::abs(ma[i] - mb[i]) / std::abs(ma[i]);
    }
  }
}

TEST(Rig, CvodeAgreesWithDopri5OnTheReducedPaperScenario) {
  Scenario sc = load_scenario(scenario_path("paper.toml"));
  for (const std::string controller : {"pid", "dobapc"}) {
    const RunOutput ref = run_scenario(sc, controller);
    Scenario s = sc;
    s.sim.integrator.method = IntegratorMethod::cvode;
    const RunOutput cv = run_scenario(s, controller);
    ASSERT_TRUE(ref.result.complete && cv.result.complete) << cv.result.error;
    const double max_error = max_abs(ref.result.trajectory.column_values("error_m"));
    const double diff = max_abs_diff(ref.result.trajectory.column_values("x_m"), cv.result.trajectory.column_values("x_m"));
    EXPECT_LT(diff, 0.01 * max_error) << controller;
    // Sampled mode restarts CVODE at every sample (2 s of 1 ms samples: each restart begins
    // again at first order, so many short intervals cost CVODE accuracy, not dopri5).
    s.sim.mode = ControlMode::sampled;
    s.sim.sample_period_s = 1e-3;
    s.sim.duration_s = 2.0;
    Scenario d = s;
    d.sim.integrator.method = IntegratorMethod::dopri5;
    const RunOutput cs = run_scenario(s, controller);
    const RunOutput ds = run_scenario(d, controller);
    ASSERT_TRUE(cs.result.complete && ds.result.complete) << cs.result.error;
    EXPECT_LT(max_abs_diff(ds.result.trajectory.column_values("x_m"), cs.result.trajectory.column_values("x_m")),
              0.01 * max_abs(ds.result.trajectory.column_values("error_m")))
        << controller << " sampled";
  }
}

// The cutterhead reversing between two output instants (the rig declares the reversal and the
// end of the directional valve's travel as breakpoints): CVODE agrees with a tight dopri5 run.
// Ideal sensors, so x is the true displacement.
TEST(Rig, CvodeAgreesWithDopri5AcrossAReversalOffTheOutputGrid) {
  const std::vector<std::string> set = {"rig.circuit.reversal_time_s=2.0003", "rig.sensors.ideal=true",
                                        "scenario.duration_s=3"};
  Scenario cv = load_scenario(scenario_path("rig-reversal.toml"), set);
  Scenario dp = cv;
  cv.sim.integrator.method = IntegratorMethod::cvode;
  dp.sim.integrator.method = IntegratorMethod::dopri5;
  dp.sim.integrator.rel_tol = dp.sim.integrator.abs_tol = 1e-10;
  const RigPlant plant = make_rig(cv);
  const std::vector<double> breaks = plant.breakpoints_s();
  ASSERT_EQ(breaks.size(), 2u);
  EXPECT_DOUBLE_EQ(breaks[0], 2.0003);
  for (const std::string controller : {"pid", "dobapc"}) {
    const RunOutput a = run_scenario(cv, controller);
    const RunOutput b = run_scenario(dp, controller);
    ASSERT_TRUE(a.result.complete && b.result.complete) << a.result.error << b.result.error;
    const double max_error = max_abs(b.result.trajectory.column_values("error_m"));
    EXPECT_LT(max_abs_diff(a.result.trajectory.column_values("x_m"), b.result.trajectory.column_values("x_m")),
              0.01 * max_error)
        << controller;
  }
}

TEST(Rig, DirectionalValveSwitchesThePairsOverItsTransitionTime) {
  const Scenario sc = load_scenario(scenario_path("rig-reversal.toml"));
  const RigPlant plant = make_rig(sc);
  const double t0 = sc.rig.circuit.reversal_time_s;
  const double tr = sc.rig.circuit.directional_transition_s;
  ASSERT_GT(t0, 0.0);
  ASSERT_GT(tr, 0.0);
  EXPECT_TRUE(plant.pair_a_active(t0 - 1e-6));
  EXPECT_FALSE(plant.pair_a_active(t0 + 1e-6));
  EXPECT_DOUBLE_EQ(plant.directional_position(t0 - 1e-6), 0.0);
  EXPECT_NEAR(plant.directional_position(t0 + 0.5 * tr), 0.5, 1e-12);  // a linear stroke
  EXPECT_NEAR(plant.directional_position(t0 + tr), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(plant.directional_position(t0 + 2.0 * tr), 1.0);
  for (const std::string controller : {"pid", "dobapc"}) {
    const RunOutput run = run_scenario(sc, controller);
    ASSERT_TRUE(run.result.complete) << controller << ": " << run.result.error;
    EXPECT_LT(metric(run.metrics, "max_abs_error_m"), 0.5e-3) << controller;
  }
  const RunOutput cw = run_scenario(load_scenario(scenario_path("rig-clockwise.toml")), "dobapc");
  ASSERT_TRUE(cw.result.complete) << cw.result.error;
}

// `cats linearize scenarios/paper-rig.toml --controller pid --at 5` said UNSTABLE (+2.1e-4 1/s):
// its central differences crossed the 1 µm displacement staircase. Linearised without the
// quantisers (linearize_scenario), the rig's PID loop has no eigenvalue in the right half-plane,
// while the reduced model's PID instability (the 27.4 Hz oil-column mode, +0.188 1/s) is still found.
TEST(Rig, PidLinearisationAtFiveSecondsIsNotSpuriouslyUnstableFromTheSensorStaircase) {
  const ScenarioLinearization rig = linearize_scenario(load_scenario(scenario_path("paper-rig.toml")), "pid", 5.0, false);
  EXPECT_TRUE(rig.quantisers_removed);
  ASSERT_FALSE(rig.continuous.modes.empty());
  const std::complex<double> top = rig.continuous.modes.front().eigenvalue;
  EXPECT_FALSE(rig.continuous.unstable()) << "least stable eigenvalue " << top << " 1/s";
  const ScenarioLinearization reduced = linearize_scenario(load_scenario(scenario_path("paper.toml")), "pid", 5.0, false);
  EXPECT_FALSE(reduced.quantisers_removed);
  ASSERT_TRUE(reduced.continuous.unstable());
  const Eigenmode& oil = reduced.continuous.modes.front();
  EXPECT_NEAR(oil.eigenvalue.real(), 0.188, 0.005);
  EXPECT_NEAR(oil.natural_frequency_hz, 27.41, 0.05);
}

TEST(Rig, ScenarioRejectsUnknownRigKeysAndBadReliefBand) {
  const std::string file = scenario_path("paper-rig.toml");
  EXPECT_THAT([&] { (void)load_scenario(file, {"rig.seals.stiction_n=1"}); },
              testing::ThrowsMessage<ScenarioError>(testing::HasSubstr("[rig.seals]: unknown key 'stiction_n'")));
  EXPECT_THAT([&] { (void)load_scenario(file, {"rig.circuit.relief_full_open_pressure_pa=4e5"}); },
              testing::ThrowsMessage<ScenarioError>(testing::HasSubstr("rig.circuit.relief_full_open_pressure_pa")));
  EXPECT_THAT([&] { (void)load_scenario(file, {"rig.geometry.box_pin_x_m=[1.0, 2.0]"}); },
              testing::ThrowsMessage<ScenarioError>(testing::HasSubstr("expected 4 numbers")));
  const Scenario cat = load_scenario(file, {"rig.servo_valve.catalog=\"4WRPH6C4B40L\""});
  // 40 l/min at 35 bar and 10 V on one edge.
  EXPECT_NEAR(cat.rig.servo_valve.flow_gain_m3_per_s_v_sqrt_pa * 10.0 * std::sqrt(35e5), 40.0 / 60000.0, 1e-12);
}

}  // namespace
}  // namespace cats
