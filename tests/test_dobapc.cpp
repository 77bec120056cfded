// The paper's controller (section 3): Lyapunov decrease, projection, Remark 2, the reduction of
// the general-reference form to eq. (15)-(24), tracking, sampled vs continuous, and stability of
// the acceleration estimate used in ẏ3.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "cats/control/dobapc.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/linearize.hpp"
#include "cats/sim/simulate.hpp"

namespace cats {
namespace {

const std::string kPaper = std::string(CATS_SOURCE_DIR) + "/scenarios/paper.toml";

// The paper's assumptions: constant T and B, exact model, continuous control, no saturation.
Scenario constant_load_scenario(double force_n, double damping_n_m_s) {
  Scenario sc = load_scenario(kPaper);
  sc.load_force_n = Signal::constant(force_n);
  sc.reduced.damping_n_m_s = damping_n_m_s;
  sc.params<DobapcParams>("dobapc").model = sc.reduced;  // exact model
  sc.sim.duration_s = 2.0;
  sc.sim.output_period_s = 1e-4;
  sc.sim.integrator.rel_tol = 1e-11;
  sc.sim.integrator.abs_tol = 1e-11;
  sc.sim.integrator.max_step_s = 1e-4;
  return sc;
}

// dobapc with ẏ3 computed from the true acceleration ẋ2 (which the test, unlike a controller,
// knows): the controller of the paper's proof, for which eq. (25) and (27) hold exactly.
class OracleDobapc final : public Controller {
 public:
  OracleDobapc(const Dobapc& inner, const ReducedPlant& plant) : inner_(inner), plant_(plant) {}
  std::string_view name() const noexcept override { return "dobapc-oracle"; }
  std::size_t state_size() const noexcept override { return inner_.state_size(); }
  std::span<const std::string_view> state_names() const noexcept override { return inner_.state_names(); }
  void initial_state(std::span<double> xc) const noexcept override { inner_.initial_state(xc); }
  void state_scale(std::span<double> s) const noexcept override { inner_.state_scale(s); }
  double command(std::span<const double> xc, const Measurement& y, const Reference& r) const noexcept override {
    return terms(xc, y, r).u_v;
  }
  void derivative(std::span<const double> xc, const Measurement& y, const Reference& r, double u,
                  std::span<double> dxc) const noexcept override {
    inner_.derivative(xc, y, r, u, dxc);  // the adaptation laws do not involve ẏ3
  }
  std::span<const std::string_view> signal_names() const noexcept override { return inner_.signal_names(); }
  void signals(std::span<const double> xc, const Measurement& y, const Reference& r,
               std::span<double> out) const noexcept override {
    Dobapc::write_signals(terms(xc, y, r), out);
  }

 private:
  Dobapc::Terms terms(std::span<const double> xc, const Measurement& y, const Reference& r) const noexcept {
    const double x[3] = {y.x_m, y.v_mps, y.p1_pa};
    double dx[3];
    plant_.derivative(y.t_s, x, 0.0, dx);  // ẋ2 does not depend on u
    return inner_.terms_with_acceleration(xc, y, r, dx[1]);
  }
  const Dobapc& inner_;
  const ReducedPlant& plant_;
};

// eq. (26): V3 = ½x̃2² + ½T̃²/β1 + ½B̃²/β2 + ½s²/β3 + ½z3²/β4 at every output sample.
std::vector<double> lyapunov_v3(const Trajectory& tr, const DobapcParams& p, double damping) {
  std::vector<double> v;
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    const double xt = tr.at(i, tr.column("v_tilde_mps"));
    const double tt = tr.at(i, tr.column("load_torque_nm")) - tr.at(i, tr.column("t_hat_nm"));
    const double bt = damping - tr.at(i, tr.column("b_hat_n_m_s"));
    const double s = tr.at(i, tr.column("s_mps"));
    const double z = tr.at(i, tr.column("z3_pa"));
    v.push_back(0.5 * xt * xt + 0.5 * tt * tt / p.beta1 + 0.5 * bt * bt / p.beta2 + 0.5 * s * s / p.beta3 +
                0.5 * z * z / p.beta4);
  }
  return v;
}

TEST(Dobapc, LyapunovFunctionNeverIncreasesUnderThePapersAssumptions) {
  for (const auto& [force, damping] : {std::pair{2e4, 0.0}, {2e4, 1e5}}) {
    const Scenario sc = constant_load_scenario(force, damping);
    const ReducedPlant plant(sc.reduced, sc.initial, sc.load_force_n, sc.load_lever_arm_m);
    const Dobapc inner(sc.params<DobapcParams>("dobapc"));
    const OracleDobapc oracle(inner, plant);
    const SimulationResult r = simulate(plant, oracle, sc.reference_m, sc.sim);
    ASSERT_TRUE(r.complete) << r.error;
    ASSERT_LT(metric(compute_metrics(r.trajectory, kBaseColumns, sc.sim), "max_abs_u_v"), sc.sim.command_limit_v)
        << "the proof assumes an unsaturated valve";
    const std::vector<double> v3 = lyapunov_v3(r.trajectory, sc.params<DobapcParams>("dobapc"), damping);
    for (std::size_t i = 1; i < v3.size(); ++i) {
      // Integration tolerance: a relative 1e-7 and an absolute 1e-9 of V3(0).
      ASSERT_LE(v3[i], v3[i - 1] * (1.0 + 1e-7) + 1e-9 * v3.front())
          << "V3 rose at t = " << r.trajectory.at(i, 0) << " s, F = " << force << " N, B = " << damping;
    }
    // All but ½B̃²/β2 decays: at rest (x2 → 0) nothing excites B̂, so B̃ stays where it was.
    const double b_part = 0.5 * damping * damping / sc.params<DobapcParams>("dobapc").beta2;
    EXPECT_LT(v3.back() - b_part, 1e-3 * (v3.front() - b_part));
    const std::size_t last = r.trajectory.rows() - 1;
    const double torque = sc.load_lever_arm_m * force;
    EXPECT_NEAR(r.trajectory.at(last, r.trajectory.column("t_hat_nm")), torque, 1e-4 * torque);
  }
}

TEST(Dobapc, ObserverAccelerationGivesAStableLoopAndTorqueEstimateConverges) {
  const Scenario sc = constant_load_scenario(1e5, 5e5);
  const RunOutput run = run_scenario(sc, "dobapc");
  ASSERT_TRUE(run.result.complete) << run.result.error;
  const Trajectory& tr = run.result.trajectory;
  const std::size_t last = tr.rows() - 1;
  EXPECT_NEAR(tr.at(last, tr.column("t_hat_nm")), 5e5, 1e-4 * 5e5);
  EXPECT_LT(std::abs(tr.at(last, tr.column("error_m"))), 1e-9);
  // V3 need not fall monotonically with the estimated acceleration, but it must decay.
  const std::vector<double> v3 = lyapunov_v3(tr, sc.params<DobapcParams>("dobapc"), 5e5);
  EXPECT_LT(v3.back(), 1e-6 * *std::max_element(v3.begin(), v3.end()));
}

// Eigenvalues of the closed loop about the state reached at t on paper.toml.
Linearization linearize_paper(const Scenario& sc, double t) {
  const auto plant = make_plant(sc);
  const auto ctrl = make_controller(sc, "dobapc");
  Scenario to = sc;
  to.sim.duration_s = t;
  to.sim.output_period_s = t;
  const SimulationResult r = simulate(*plant, *ctrl, to.reference_m, to.sim);
  EXPECT_TRUE(r.complete) << r.error;
  const ClosedLoop loop(*plant, *ctrl, sc.reference_m, sc.sim.command_limit_v);
  std::vector<double> scale(loop.size());
  loop.state_scale(scale);
  return linearize(loop, t, r.final_state, scale);
}

TEST(Dobapc, AccelerationFromTheObserverIsStableWhileDroppingItIsNot) {
  Scenario sc = load_scenario(kPaper);
  for (double t : {0.5, 2.0, 4.5, 7.0}) {
    const Linearization lin = linearize_paper(sc, t);
    EXPECT_FALSE(lin.unstable()) << "t = " << t << ", largest Re = " << lin.modes.front().eigenvalue.real();
    // λ and α appear as closed-loop poles: the error dynamics are linear by design.
    bool has_lambda = false, has_alpha = false;
    for (const auto& m : lin.modes) {
      has_lambda = has_lambda || std::abs(m.eigenvalue + 250.0) < 1.0;
      has_alpha = has_alpha || std::abs(m.eigenvalue + 2000.0) < 5.0;
    }
    EXPECT_TRUE(has_lambda && has_alpha) << "t = " << t;
  }
  sc.params<DobapcParams>("dobapc").acceleration = AccelerationSource::none;  // ẋ2 ≈ 0 in ẏ3
  const Linearization bad = linearize_paper(sc, 4.5);
  EXPECT_TRUE(bad.unstable());
}

TEST(Dobapc, ProjectionKeepsTorqueEstimateInsideItsBounds) {
  Scenario sc = constant_load_scenario(4e5, 0.0);  // T = 2e6 N·m, beyond the bound below
  sc.params<DobapcParams>("dobapc").t_min_nm = -1e6;
  sc.params<DobapcParams>("dobapc").t_max_nm = 1e6;
  sc.sim.duration_s = 0.5;
  for (ControlMode mode : {ControlMode::continuous, ControlMode::sampled}) {
    sc.sim.mode = mode;
    sc.sim.sample_period_s = 1e-4;
    const RunOutput run = run_scenario(sc, "dobapc");
    const std::vector<double> t_hat = run.result.trajectory.column_values("t_hat_nm");
    const double top = *std::max_element(t_hat.begin(), t_hat.end());
    // Continuous: the rate is zero at the bound, so only the last step's overshoot remains.
    EXPECT_LE(top, mode == ControlMode::sampled ? 1e6 : 1e6 * (1.0 + 1e-6));
    EXPECT_GT(top, 0.999e6) << "T̂ was pushed against the bound";
  }
}

TEST(Dobapc, DefaultTorqueBoundIsTheLargestTorqueTheCylindersHold) {
  const ReducedParams p;
  EXPECT_DOUBLE_EQ(default_torque_bound_nm(p), 2.0 * 0.283 * 5.0 * (2.5e7 - 5e5));
  const Dobapc c{DobapcParams{}};
  EXPECT_DOUBLE_EQ(c.t_max_nm(), -c.t_min_nm());
}

TEST(Dobapc, SignOfCommandAndValveRootFollowRemark2) {
  const DobapcParams p;
  const Dobapc c(p);
  const ReducedParams& m = p.model;
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> ux(-1, 1);
  int feeding = 0, draining = 0;
  for (int trial = 0; trial < 500; ++trial) {
    // P1 within a few bar of the pressure that holds T̂, so that both signs of u_x occur.
    const double t_hat = 3e6 * (1.0 + ux(rng));
    const double p1 = m.passive_pressure_pa + t_hat / (2 * m.piston_area_m2 * m.lever_arm_m) + 3e5 * ux(rng);
    const double xc[3] = {1e-3 * ux(rng), t_hat, 0.0};
    const Measurement y{0.0, 2e-4 * ux(rng), 2e-3 * ux(rng), p1, m.passive_pressure_pa};
    const Dobapc::Terms k = c.terms(xc, y, Reference{});
    // sign(u) = sign(u_x), and R is the root of the pressure drop across the edge of that sign.
    if (k.u_x >= 0.0) {
      ++feeding;
      EXPECT_GE(k.u_v, 0.0);
      EXPECT_DOUBLE_EQ(k.r_sqrt_pa, std::sqrt(m.supply_pressure_pa - p1));
    } else {
      ++draining;
      EXPECT_LT(k.u_v, 0.0);
      EXPECT_DOUBLE_EQ(k.r_sqrt_pa, std::sqrt(p1 - m.tank_pressure_pa));
    }
    // The plant's valve then passes exactly the flow 2·u_x that eq. (24) asks for.
    EXPECT_NEAR(valve_flow_m3_per_s(m, k.u_v, p1), 2.0 * k.u_x, 1e-12 * std::max(1e-6, std::abs(k.u_x)));
  }
  EXPECT_GT(feeding, 50);
  EXPECT_GT(draining, 50);
  // At P1 = Ps the root would be zero: it is floored, and u stays finite.
  // (T̂ at its bound and x 1 mm low put y3 above Ps, so the controller feeds.)
  const double xc[3] = {0.0, c.t_max_nm(), 0.0};
  const Measurement at_ps{0.0, -1e-3, 0.0, m.supply_pressure_pa, m.passive_pressure_pa};
  const Dobapc::Terms k = c.terms(xc, at_ps, Reference{});
  ASSERT_GE(k.u_x, 0.0);
  EXPECT_DOUBLE_EQ(k.r_sqrt_pa, std::sqrt(p.min_valve_pressure_drop_pa));
  EXPECT_TRUE(std::isfinite(k.u_v));
}

TEST(Dobapc, GeneralReferenceFormReducesToThePapersEquationsForZeroReference) {
  const DobapcParams p;
  const Dobapc c(p);
  const ReducedParams& m = p.model;
  const double J = m.inertia_kg_m2, A = m.piston_area_m2, L = m.lever_arm_m;
  const double a = 2 * A * L * L / J;
  std::mt19937_64 rng(20220501);
  std::uniform_real_distribution<double> ux(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const double x1 = 2e-4 * ux(rng), x2 = 2e-3 * ux(rng), x3 = 1.2e7 + 1e7 * ux(rng), p2 = 5e5;
    const double xc[3] = {x2 + 1e-4 * ux(rng), 3e6 + 2e6 * ux(rng), 1e3 * ux(rng)};
    const Dobapc::Terms k = c.terms(xc, Measurement{0.0, x1, x2, x3, p2}, Reference{});
    // eq. (9)-(24) as printed, with x_d = 0.
    const double x2t = x2 - xc[0];
    const double x2hd = a * (x3 - p2) - L / J * xc[1] - x2 / J * xc[2] + p.alpha * x2t;   // (9)
    const double s = x2 + p.lambda * x1;                                                    // (15)
    const double g1 = -L * s / p.beta3 / J * p.beta1, g2 = -x2 * s / p.beta3 / J * p.beta2;  // (21)
    const double td = -p.beta1 * L / J * x2t + g1, bd = -p.beta2 * x2 / J * x2t + g2;      // (11)
    const double y3 = p2 + (L / J * xc[1] + x2 / J * xc[2] - p.lambda * x2 - p.eta1 * s) * J / (2 * A * L * L);  // (17)
    const double sd = x2hd + p.lambda * x2;
    const double y3d = (L / J * td + x2hd / J * xc[2] + x2 / J * bd - p.lambda * x2hd - p.eta1 * sd) * J / (2 * A * L * L);
    const double h = (m.initial_volume_m3 + A * x1) / m.bulk_modulus_pa;                     // (8)
    const double uxp = A * x2 + m.leakage_m3_per_s_pa * x3 + h * (y3d - p.eta2 * (x3 - y3) - p.beta4 / p.beta3 * a * s);  // (24)
    const double R = uxp >= 0 ? std::sqrt(m.supply_pressure_pa - x3) : std::sqrt(x3 - m.tank_pressure_pa);
    const double u = 2 * uxp / (m.valve_gain_m3_per_s_v_sqrt_pa * R);
    auto near = [](double got, double want) { EXPECT_NEAR(got, want, 1e-9 * std::max(1.0, std::abs(want))); };
    near(k.x2_hat_dot, x2hd);
    near(k.s, s);
    near(k.t_hat_dot, td);
    near(k.b_hat_dot, bd);
    near(k.y3, y3);
    near(k.z3, x3 - y3);
    near(k.y3_dot, y3d);
    near(k.u_x, uxp);
    near(k.u_v, u);
  }
}

// The general-reference terms of eq. (17) and ẏ3 (eq. 24): ẍ_d enters y3, and x⃛_d and ẍ_d enter
// ẏ3. Two independent checks for references with non-zero second and third derivatives:
//   y3 against eq. (17) as printed, and ẏ3 against the time derivative of y3 along the motion the
//   controller assumes (ẋ1 = x2, ẋ2 = its observer's estimate, T̂ and B̂ at their rates, P2
//   constant, the reference moving with its own derivatives). y3 is quadratic in those states and
//   the path is linear in time, so a central difference is exact but for round-off. Dropping ẍ_d
//   from y3 (or everywhere) fails the first; dropping x⃛_d or ẍ_d from ẏ3 fails the second; u is
//   then eq. (24) with that ẏ3.
TEST(Dobapc, VirtualPressureAndItsRateCarryTheReferencesSecondAndThirdDerivatives) {
  const DobapcParams p;
  const Dobapc c(p);
  const ReducedParams& m = p.model;
  const double J = m.inertia_kg_m2, A = m.piston_area_m2, L = m.lever_arm_m;
  const double a = 2 * A * L * L / J;
  std::mt19937_64 rng(20220502);
  std::uniform_real_distribution<double> ux(-1, 1), mag(0.5, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    const double x1 = 2e-4 * ux(rng), x2 = 2e-3 * ux(rng), x3 = 1.2e7 + 1e7 * ux(rng), p2 = 5e5;
    const double xc[3] = {x2 + 1e-4 * ux(rng), 3e6 + 2e6 * ux(rng), 1e3 * ux(rng)};
    const double sign2 = ux(rng) < 0 ? -1.0 : 1.0, sign3 = ux(rng) < 0 ? -1.0 : 1.0;
    const Reference r{2e-4 * ux(rng), 2e-3 * ux(rng), sign2 * 1e-3 * mag(rng), sign3 * 5e-2 * mag(rng)};
    const Dobapc::Terms k = c.terms(xc, Measurement{0.0, x1, x2, x3, p2}, r);
    // eq. (15) and (17), general reference.
    const double s = (x2 - r.v_mps) + p.lambda * (x1 - r.x_m);
    const double y3 = p2 + (L / J * xc[1] + x2 / J * xc[2] + r.a_mps2 - p.lambda * (x2 - r.v_mps) - p.eta1 * s) / a;
    ASSERT_GT(std::abs(r.a_mps2 / a), 1e4 * 1e-9 * std::abs(y3)) << "ẍd must be visible in y3";
    EXPECT_NEAR(k.y3, y3, 1e-9 * std::abs(y3)) << "trial " << trial;
    // dy3/dt along the assumed motion, by a central difference of the controller's own y3.
    const double dt = 1e-4;
    auto y3_at = [&](double t) {
      const double xct[3] = {xc[0], xc[1] + t * k.t_hat_dot, xc[2] + t * k.b_hat_dot};
      const Reference rt{r.x_m + t * r.v_mps, r.v_mps + t * r.a_mps2, r.a_mps2 + t * r.j_mps3, r.j_mps3};
      return c.terms(xct, Measurement{t, x1 + t * x2, x2 + t * k.x2_hat_dot, x3, p2}, rt).y3;
    };
    const double y3_rate = (y3_at(dt) - y3_at(-dt)) / (2 * dt);
    const double tol = 1e-8 * std::abs(k.y3_dot) + 1e-9 * std::abs(y3) / dt;
    ASSERT_GT(std::abs(r.j_mps3 / a), 10 * tol) << "x⃛d must be visible in ẏ3";
    ASSERT_GT(std::abs((p.lambda + p.eta1) * r.a_mps2 / a), 10 * tol) << "ẍd must be visible in ẏ3";
    EXPECT_NEAR(k.y3_dot, y3_rate, tol) << "trial " << trial;
    // eq. (24) with that ẏ3.
    const double h = (m.initial_volume_m3 + A * x1) / m.bulk_modulus_pa;
    const double uxp = A * x2 + m.leakage_m3_per_s_pa * x3 + h * (y3_rate - p.eta2 * (x3 - y3) - p.beta4 / p.beta3 * a * s);
    EXPECT_NEAR(k.u_x, uxp, h * tol + 1e-9 * std::abs(uxp)) << "trial " << trial;
  }
}

TEST(Dobapc, TracksASineReferenceWithBoundedError) {
  // ±0.5 mm at 0.5 Hz under the eq. (28) load (a faster sine saturates the valve when retracting).
  const Scenario sc = load_scenario(std::string(CATS_SOURCE_DIR) + "/scenarios/sine-tracking.toml");
  const RunOutput run = run_scenario(sc, "dobapc");
  ASSERT_TRUE(run.result.complete) << run.result.error;
  EXPECT_LT(metric(run.metrics, "max_abs_u_v"), sc.sim.command_limit_v);
  EXPECT_LT(metric(run.metrics, "max_abs_error_after_0p3s_m"), 0.05e-3);
  const RunOutput pid = run_scenario(sc, "pid");
  EXPECT_LT(metric(run.metrics, "max_abs_error_m"), 0.1 * metric(pid.metrics, "max_abs_error_m"));
}

TEST(Dobapc, SampledAtAShortPeriodStaysCloseToContinuous) {
  Scenario sc = load_scenario(kPaper);
  const RunOutput cont = run_scenario(sc, "dobapc");
  sc.sim.mode = ControlMode::sampled;
  sc.sim.sample_period_s = 1e-5;
  const RunOutput samp = run_scenario(sc, "dobapc");
  ASSERT_TRUE(samp.result.complete) << samp.result.error;
  const auto xc = cont.result.trajectory.column_values("x_m");
  const auto xs = samp.result.trajectory.column_values("x_m");
  ASSERT_EQ(xc.size(), xs.size());
  double diff = 0.0;
  for (std::size_t i = 0; i < xc.size(); ++i) diff = std::max(diff, std::abs(xc[i] - xs[i]));
  EXPECT_LT(diff, 0.05 * metric(cont.metrics, "max_abs_error_m"));
}

}  // namespace
}  // namespace cats
