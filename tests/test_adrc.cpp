// Linear ADRC (adrc.hpp): parameter validation, the observer's poles (continuous and zoh), the
// separation of the closed loop on the design model, tracking of a step and a ramp, rejection of
// a step load with the predicted recovery time, sampled vs continuous, and no allocation.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <new>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "cats/control/adrc.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/linearize.hpp"
#include "cats/sim/metrics.hpp"
#include "cats/sim/simulate.hpp"

#include "counting_new.hpp"

namespace cats {
namespace {

const std::string kPaper = std::string(CATS_SOURCE_DIR) + "/scenarios/paper.toml";

// The ESO's design model as a plant: a chain of three integrators, x⃛ = b·u, plus an acceleration
// disturbance d(t) in ẍ (as a load torque enters eq. 7) and optionally the hydraulic spring of
// eq. (7) linearised, −ω_h²·ẋ in x⃛. State [x (m), v (m/s), a_u (m/s²)]:
// ẋ = v, v̇ = a_u + d(t), ȧ_u = b·u − ω_h²·v.
class TripleIntegrator final : public Plant {
 public:
  static constexpr std::array<std::string_view, 3> kNames{"x_m", "v_mps", "a_mps2"};
  TripleIntegrator(double b, Signal d, double wh2 = 0.0) : b_(b), wh2_(wh2), d_(std::move(d)) {}
  std::size_t state_size() const noexcept override { return 3; }
  std::span<const std::string_view> state_names() const noexcept override { return kNames; }
  void initial_state(std::span<double> x) const noexcept override { x[0] = x[1] = x[2] = 0.0; }
  void state_scale(std::span<double> s) const noexcept override {
    s[0] = 1e-3;
    s[1] = 1e-2;
    s[2] = 1.0;
  }
  void derivative(double t, std::span<const double> x, double u, std::span<double> dx) const noexcept override {
    dx[0] = x[1];
    dx[1] = x[2] + d_.eval(t).value;
    dx[2] = b_ * u - wh2_ * x[1];
  }
  Measurement measure(double t, std::span<const double> x) const noexcept override {
    return {t, x[0], x[1], 0.0, 0.0};
  }
  double load_torque_nm(double) const noexcept override { return 0.0; }
  bool diverged(std::span<const double>, std::string_view&) const noexcept override { return false; }

 private:
  double b_;
  double wh2_;
  Signal d_;
};

// Coefficients (highest power first) of the monic polynomial with these roots.
std::vector<double> poly_from_roots(const std::vector<std::complex<double>>& roots) {
  std::vector<std::complex<double>> c{1.0};
  for (const auto& r : roots) {
    std::vector<std::complex<double>> next(c.size() + 1, 0.0);
    for (std::size_t i = 0; i < c.size(); ++i) {
      next[i] += c[i];
      next[i + 1] -= r * c[i];
    }
    c = next;
  }
  std::vector<double> out;
  for (const auto& v : c) out.push_back(v.real());
  return out;
}

// Compares polynomial coefficients, each relative to the size of its expected value.
void expect_same_polynomial(const std::vector<double>& got, const std::vector<double>& want, double rel) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(got[i], want[i], rel * std::abs(want[i])) << "coefficient of s^" << got.size() - 1 - i;
  }
}

std::vector<std::complex<double>> eigenvalues(const Eigen::MatrixXd& m) {
  const Eigen::EigenSolver<Eigen::MatrixXd> es(m, false);
  std::vector<std::complex<double>> out;
  for (const auto& v : es.eigenvalues()) out.push_back(v);
  return out;
}

// ω_h² = 2AL²/J · A·βe/V0: eq. (7) at x1 = 0 without leakage, x⃛1 = −ω_h²·ẋ1 + b·u + …
double hydraulic_spring_rad2_per_s2(const ReducedParams& m) {
  return 2.0 * m.piston_area_m2 * m.lever_arm_m * m.lever_arm_m / m.inertia_kg_m2 * m.piston_area_m2 *
         m.bulk_modulus_pa / m.initial_volume_m3;
}

// The loop's characteristic polynomial on x⃛ = −ω_h² ẋ + b0·u (docs/adrc.md): the ESO error
// ε1 = s·F/(s + ω_o)⁴ with F = −ω_h²·s·X gives
//   (s + ω_c)³(s + ω_o)⁴ + ω_h²·s²·N(s),
//   N(s) = s³ + (l1 + k3)s² + (l2 + k3 l1 + k2)s + (l3 + k3 l2 + k2 l1 + k1).
std::vector<double> predicted_polynomial(const Adrc& c, double wh2) {
  const auto& k = c.control_gains();
  const auto& l = c.observer_gain();
  const double wc = c.params().omega_c_rad_per_s, wo = c.params().omega_o_rad_per_s;
  std::vector<std::complex<double>> roots(3, -wc);
  roots.insert(roots.end(), 4, -wo);
  std::vector<double> p = poly_from_roots(roots);  // degree 7
  const double n[4] = {1.0, l[0] + k[2], l[1] + k[2] * l[0] + k[1], l[2] + k[2] * l[1] + k[1] * l[0] + k[0]};
  for (int i = 0; i < 4; ++i) p[2 + i] += wh2 * n[i];  // s²·N(s): powers 5 … 2
  return p;
}

// Roots of a monic polynomial (highest power first), via its companion matrix in the variable
// s/scale so that the coefficients are of comparable size.
std::vector<std::complex<double>> polynomial_roots(const std::vector<double>& p, double scale) {
  const int n = static_cast<int>(p.size()) - 1;
  Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) comp(0, i) = -p[i + 1] / std::pow(scale, i + 1);
  for (int i = 1; i < n; ++i) comp(i, i - 1) = 1.0;
  std::vector<std::complex<double>> r = eigenvalues(comp);
  for (auto& v : r) v *= scale;
  return r;
}

// The slowest decay rate −max Re λ of the predicted loop.
double slowest_rate(const Adrc& c, double wh2) {
  double slowest = INFINITY;
  for (const auto& r : polynomial_roots(predicted_polynomial(c, wh2), c.params().omega_o_rad_per_s)) {
    slowest = std::min(slowest, -r.real());
  }
  return slowest;
}

// A scenario on the paper's plant with a constant load F0 (N) stepping to F1 at t_step_s,
// starting at rest with P1 holding F0, and the ADRC defaults.
Scenario constant_load_scenario(double f0_n, double f1_n, double t_step_s) {
  Scenario sc = load_scenario(kPaper);
  sc.load_force_n = Signal(Signal::Step{f0_n, f1_n, t_step_s});
  const ReducedPlant plant(sc.reduced, sc.initial, sc.load_force_n, sc.load_lever_arm_m);
  sc.initial.p1_pa = sc.reduced.passive_pressure_pa + plant.holding_pressure_difference_pa(sc.load_lever_arm_m * f0_n);
  sc.sim.duration_s = 2.0;
  sc.sim.output_period_s = 1e-4;
  sc.sim.integrator.max_step_s = 1e-4;
  return sc;
}

SimulationResult run_adrc(const Scenario& sc, const AdrcParams& p) {
  const auto plant = make_plant(sc);
  const Adrc c(p);
  return simulate(*plant, c, sc.reference_m, sc.sim);
}

// Largest |error_m| over the output samples with t in [from, to].
double max_abs_error(const Trajectory& tr, double from, double to = 1e300) {
  double m = 0.0;
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    const double t = tr.at(i, 0);
    if (t >= from && t <= to) m = std::max(m, std::abs(tr.at(i, tr.column("error_m"))));
  }
  return m;
}

TEST(Adrc, ValidateReportsEveryProblemWithItsKey) {
  EXPECT_TRUE(AdrcParams{}.validate().empty());
  AdrcParams p;
  p.omega_c_rad_per_s = 0.0;
  p.omega_o_rad_per_s = -1.0;
  p.b0_mps3_per_v = std::nan("");
  p.initial_position_m = INFINITY;
  const std::vector<ParamProblem> problems = p.validate();
  ASSERT_EQ(problems.size(), 4u);
  EXPECT_EQ(problems[0].key, "omega_c_rad_per_s");
  EXPECT_EQ(problems[0].got, "0");
  EXPECT_EQ(problems[1].key, "omega_o_rad_per_s");
  EXPECT_EQ(problems[1].got, "-1");
  EXPECT_EQ(problems[2].key, "b0_mps3_per_v");
  EXPECT_EQ(problems[3].key, "initial_position_m");
  for (const auto& q : problems) EXPECT_FALSE(q.expected.empty());
  AdrcParams spring;
  spring.model_spring_rad_per_s = -170.0;
  ASSERT_EQ(spring.validate().size(), 1u);
  EXPECT_EQ(spring.validate()[0].key, "model_spring_rad_per_s");
  try {
    const Adrc c(p);
    ADD_FAILURE() << "the constructor accepted invalid parameters";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const char* key : {"omega_c_rad_per_s", "omega_o_rad_per_s", "b0_mps3_per_v", "initial_position_m"}) {
      EXPECT_NE(what.find(key), std::string::npos) << what;
    }
  }
}

TEST(Adrc, EulerObserverIsRejectedWhereItsPolesLeaveTheUnitCircle) {
  AdrcParams p;
  p.discretisation = AdrcDiscretisation::euler;
  p.omega_o_rad_per_s = 400.0;
  EXPECT_TRUE(p.validate(ValidationContext::sampled_every(4.9e-3)).empty());
  const auto bad = p.validate(ValidationContext::sampled_every(5e-3));  // ω_o·Ts = 2: poles 1 − ω_o·Ts = −1
  ASSERT_EQ(bad.size(), 1u);
  EXPECT_EQ(bad[0].key, "omega_o_rad_per_s");
  p.discretisation = AdrcDiscretisation::zoh;  // e^{−ω_o Ts}: inside for every Ts
  EXPECT_TRUE(p.validate(ValidationContext::sampled_every(5e-3)).empty());
  EXPECT_EQ(p.validate(ValidationContext::sampled_every(0.0)).size(), 1u);
}

TEST(Adrc, DefaultInputGainIsTheFeedingEdgeGainAtTheMeanPaperLoad) {
  const double b0 = nominal_input_gain_mps3_per_v(ReducedParams{}, 3.5e6);
  // By hand from Table 1: 2AL²/J = 5.7755e-6, βe/V0 = 1.7668e10, kq·kv/2 = 7.15e-8,
  // P1 = 5e5 + 3.5e6/2.83 = 1.7367e6 Pa, √(Ps − P1) = 4823.2.
  EXPECT_NEAR(b0, 5.7755e-6 * 1.7668e10 * 7.15e-8 * 4823.2, 1e-3 * b0);
  EXPECT_NEAR(AdrcParams{}.b0_mps3_per_v, b0, 1e-3 * b0);
}

TEST(Adrc, ObserverErrorPolesAreAllAtMinusOmegaO) {
  for (const auto& [wo, wm] : {std::pair{100.0, 0.0}, {400.0, 0.0}, {2000.0, 0.0}, {400.0, 170.0}, {2000.0, 170.0}}) {
    AdrcParams p;
    p.omega_o_rad_per_s = wo;
    p.model_spring_rad_per_s = wm;
    const Adrc c(p);
    const Eigen::Matrix4d f = c.observer_a() - c.observer_gain() * c.observer_c();
    // In the coordinates diag(ω_o^−i)·z and time ω_o·t the matrix has entries of order 1 (F's own
    // span ω_o⁴: its eigenvalues come out with errors of 1e-3·ω_o from the solver alone).
    const Eigen::Vector4d d(1.0, 1.0 / wo, 1.0 / (wo * wo), 1.0 / (wo * wo * wo));
    const Eigen::Matrix4d fs = d.asDiagonal() * f * d.cwiseInverse().asDiagonal() / wo;
    const auto ev = eigenvalues(fs);
    // A 4-fold root splits by about ε^{1/4} ≈ 1e-4 when computed: compare the polynomial's
    // coefficients (well conditioned), and each root within 1e-3.
    expect_same_polynomial(poly_from_roots(ev), {1.0, 4.0, 6.0, 4.0, 1.0}, 1e-10);
    for (const auto& l : ev) EXPECT_LT(std::abs(l + 1.0), 1e-3) << l * wo;
    // Cayley–Hamilton for (s + ω_o)⁴: (F + ω_o I)⁴ = 0.
    const Eigen::Matrix4d n = fs + Eigen::Matrix4d::Identity();
    EXPECT_LT((n * n * n * n).norm(), 1e-12);
  }
}

TEST(Adrc, ZohObserverPolesAreTheContinuousOnesMappedByExpSTs) {
  for (double wm : {0.0, 170.0}) {
  AdrcParams p;  // zoh by default
  p.model_spring_rad_per_s = wm;
  const Adrc c(p);
  for (double ts : {1e-5, 1e-4, 5e-4, 1e-3, 5e-3, 2e-2}) {
    // Φ is e^{A·Ts}: check the closed form against Eigen's matrix exponential.
    const Eigen::Matrix4d phi = c.zoh_transition(ts);
    // Compared in the scaled coordinates D = diag(1, Ts, Ts², Ts³), where the entries are of order
    // 1: D·e^{A·Ts}·D⁻¹ = e^{D·A·Ts·D⁻¹}, whose argument Eigen exponentiates without loss.
    const Eigen::Vector4d sc(1.0, ts, ts * ts, ts * ts * ts);
    const Eigen::Matrix4d scaled_a = sc.asDiagonal() * c.observer_a() * ts * sc.cwiseInverse().asDiagonal();
    const Eigen::Matrix4d expm = scaled_a.exp();
    const Eigen::Matrix4d diff = sc.asDiagonal() * phi * sc.cwiseInverse().asDiagonal() - expm;
    EXPECT_LT(diff.cwiseAbs().maxCoeff(), 1e-13) << "Ts = " << ts << ", ω_m = " << wm;
    const Eigen::Vector4d ld = c.zoh_gain(ts);
    // In the coordinates diag(1, Ts, Ts², Ts³)·z, where Φ's entries are of order 1.
    const Eigen::Vector4d d(1.0, ts, ts * ts, ts * ts * ts);
    const Eigen::Matrix4d m = d.asDiagonal() * (phi - ld * c.observer_c()) * d.cwiseInverse().asDiagonal();
    const double beta = std::exp(-p.omega_o_rad_per_s * ts);
    // (z − β)⁴ = z⁴ − 4βz³ + 6β²z² − 4β³z + β⁴, coefficients of order 1: compare absolutely.
    const std::vector<double> got = poly_from_roots(eigenvalues(m));
    const std::vector<double> want{1.0, -4 * beta, 6 * beta * beta, -4 * beta * beta * beta, std::pow(beta, 4)};
    for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(got[i], want[i], 1e-10) << "Ts = " << ts << ", i = " << i;
    // As Ts → 0 the discrete gain approaches Ts·L (euler's).
    if (ts <= 1e-5) {
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(ld[i], ts * c.observer_gain()[i], 0.05 * ts * std::abs(c.observer_gain()[i]));
    }
  }
  }
}

// On its design model (a chain of integrators with b = b0) the closed loop separates: its
// linearisation has the characteristic polynomial (s + ω_c)³(s + ω_o)⁴.
TEST(Adrc, LinearisedLoopOnTheDesignModelHasThePolesOmegaCAndOmegaO) {
  const AdrcParams p;
  const Adrc c(p);
  const TripleIntegrator plant(p.b0_mps3_per_v, Signal::constant(0.0));
  const Signal r = Signal::constant(0.0);
  const ClosedLoop loop(plant, c, r, 10.0);
  std::vector<double> z(loop.size(), 0.0), scale(loop.size());
  loop.state_scale(scale);
  const Linearization lin = linearize(loop, 0.0, z, scale);
  ASSERT_EQ(lin.modes.size(), 7u);
  std::vector<std::complex<double>> roots;
  for (const auto& mode : lin.modes) roots.push_back(mode.eigenvalue);
  // Expected: the product of (s + ω_c)³ and (s + ω_o)⁴.
  std::vector<std::complex<double>> want_roots(3, -p.omega_c_rad_per_s);
  want_roots.insert(want_roots.end(), 4, -p.omega_o_rad_per_s);
  expect_same_polynomial(poly_from_roots(roots), poly_from_roots(want_roots), 1e-5);
  // Central differences carry a relative error of ~1e-10; a 4-fold root splits by its fourth root.
  int near_wo = 0, near_wc = 0;
  for (const auto& l : roots) {
    near_wo += std::abs(l + p.omega_o_rad_per_s) < 0.02 * p.omega_o_rad_per_s;
    near_wc += std::abs(l + p.omega_c_rad_per_s) < 0.02 * p.omega_c_rad_per_s;
  }
  EXPECT_EQ(near_wo, 4);
  EXPECT_EQ(near_wc, 3);
}

// With the hydraulic spring the loop no longer separates: ω_h ≈ 170 rad/s is inside the bandwidths,
// and −ω_h²·ẋ is a disturbance ten times the control action at ω_c. Its linearisation has the
// poles of predicted_polynomial(), on the design model with the spring exactly and on the paper's
// plant (where b, leakage and h(x1) differ slightly) within a few per cent.
TEST(Adrc, LinearisedLoopWithTheHydraulicSpringHasThePredictedPoles) {
  const AdrcParams p;
  const Adrc c(p);
  Scenario sc = load_scenario(kPaper);
  const double wh2 = hydraulic_spring_rad2_per_s2(sc.reduced);
  EXPECT_NEAR(std::sqrt(wh2), 170.0, 1.0);
  const std::vector<double> want = predicted_polynomial(c, wh2);
  const std::vector<std::complex<double>> want_roots = polynomial_roots(want, p.omega_o_rad_per_s);
  {
    const TripleIntegrator plant(p.b0_mps3_per_v, Signal::constant(0.0), wh2);
    const Signal r = Signal::constant(0.0);
    const ClosedLoop loop(plant, c, r, 10.0);
    std::vector<double> z(loop.size(), 0.0), scale(loop.size());
    loop.state_scale(scale);
    const Linearization lin = linearize(loop, 0.0, z, scale);
    std::vector<std::complex<double>> roots;
    for (const auto& mode : lin.modes) roots.push_back(mode.eigenvalue);
    expect_same_polynomial(poly_from_roots(roots), want, 1e-5);
  }
  // The paper run at 2 s (u > 0: the feeding edge, b ≈ b0).
  const auto plant = make_plant(sc);
  sc.sim.duration_s = 2.0;
  sc.sim.output_period_s = 2.0;
  const SimulationResult r = simulate(*plant, c, sc.reference_m, sc.sim);
  ASSERT_TRUE(r.complete) << r.error;
  ASSERT_GT(r.trajectory.at(r.trajectory.rows() - 1, r.trajectory.column("u_v")), 0.0);
  const ClosedLoop loop(*plant, c, sc.reference_m, sc.sim.command_limit_v);
  std::vector<double> scale(loop.size());
  loop.state_scale(scale);
  const Linearization lin = linearize(loop, 2.0, r.final_state, scale);
  EXPECT_FALSE(lin.unstable()) << "largest Re = " << lin.modes.front().eigenvalue.real();
  ASSERT_EQ(lin.modes.size(), want_roots.size());
  for (const auto& m : lin.modes) {
    double nearest = INFINITY;
    for (const auto& w : want_roots) nearest = std::min(nearest, std::abs(m.eigenvalue - w) / std::abs(w));
    EXPECT_LT(nearest, 0.05) << "pole " << m.eigenvalue << " is not one of the predicted";
  }
  std::printf("predicted poles:");
  for (const auto& w : want_roots) std::printf(" %.4g%+.4gi", w.real(), w.imag());
  std::printf("\nlinearised poles:");
  for (const auto& m : lin.modes) std::printf(" %.4g%+.4gi", m.eigenvalue.real(), m.eigenvalue.imag());
  std::printf("\n");
}

// With the spring in the ESO's model (model_spring_rad_per_s = ω_h) the loop separates again: on
// the design model with the spring exactly (s + ω_c)³(s + ω_o)⁴, and on the paper's plant the
// linearisation (the same as `cats linearize` computes) has four poles near −ω_o and three near −ω_c.
TEST(Adrc, ModelAssistedObserverRestoresThePolesOmegaCAndOmegaO) {
  Scenario sc = load_scenario(kPaper);
  const double wh2 = hydraulic_spring_rad2_per_s2(sc.reduced);
  AdrcParams p;
  p.model_spring_rad_per_s = std::sqrt(wh2);
  const Adrc c(p);
  std::vector<std::complex<double>> want_roots(3, -p.omega_c_rad_per_s);
  want_roots.insert(want_roots.end(), 4, -p.omega_o_rad_per_s);
  {
    const TripleIntegrator plant(p.b0_mps3_per_v, Signal::constant(0.0), wh2);
    const Signal r = Signal::constant(0.0);
    const ClosedLoop loop(plant, c, r, 10.0);
    std::vector<double> z(loop.size(), 0.0), scale(loop.size());
    loop.state_scale(scale);
    const Linearization lin = linearize(loop, 0.0, z, scale);
    std::vector<std::complex<double>> roots;
    for (const auto& mode : lin.modes) roots.push_back(mode.eigenvalue);
    expect_same_polynomial(poly_from_roots(roots), poly_from_roots(want_roots), 1e-5);
  }
  const auto plant = make_plant(sc);
  sc.sim.duration_s = 2.0;
  sc.sim.output_period_s = 2.0;
  const SimulationResult r = simulate(*plant, c, sc.reference_m, sc.sim);
  ASSERT_TRUE(r.complete) << r.error;
  const ClosedLoop loop(*plant, c, sc.reference_m, sc.sim.command_limit_v);
  std::vector<double> scale(loop.size());
  loop.state_scale(scale);
  const Linearization lin = linearize(loop, 2.0, r.final_state, scale);
  EXPECT_FALSE(lin.unstable());
  // Multiple roots are ill-conditioned: a relative change δ of the coefficients (b = 35.19 here
  // against b0 = 35.2, leakage, h(x1)) splits a 4-fold root by about δ^{1/4}. So the polynomial is
  // compared (1 %), and the roots only within 25 %.
  std::vector<std::complex<double>> roots;
  int near_wo = 0, near_wc = 0;
  std::printf("model-assisted, paper.toml at 2 s:");
  for (const auto& m : lin.modes) {
    roots.push_back(m.eigenvalue);
    std::printf(" %.4g%+.4gi", m.eigenvalue.real(), m.eigenvalue.imag());
    near_wo += std::abs(m.eigenvalue + p.omega_o_rad_per_s) < 0.25 * p.omega_o_rad_per_s;
    near_wc += std::abs(m.eigenvalue + p.omega_c_rad_per_s) < 0.25 * p.omega_c_rad_per_s;
  }
  std::printf("\n");
  expect_same_polynomial(poly_from_roots(roots), poly_from_roots(want_roots), 1e-2);
  EXPECT_EQ(near_wo, 4);
  EXPECT_EQ(near_wc, 3);
}

// Largest |e(t)| / e^{−σ(t − t0)} over t ∈ [t0 + delay, t1]: how far the error stays above a decay
// at the rate σ, relative to 1 at t0.
// Errors below floor_m (the integrator's tolerance, the valve's leakage offset) are not counted.
double decay_ratio(const Trajectory& tr, double sigma, double t0, double delay, double t1, double floor_m) {
  double worst = 0.0;
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    const double t = tr.at(i, 0);
    if (t < t0 + delay || t > t1) continue;
    const double e = std::abs(tr.at(i, tr.column("error_m")));
    if (e > floor_m) worst = std::max(worst, e / std::exp(-sigma * (t - t0)));
  }
  return worst;
}

// The load force (N) at which P1 holds halfway between Pt and Ps: there both metering edges have
// the same root, so the valve's gain does not depend on the sign of u and the loop is the linear
// one of predicted_polynomial() for either sign (with b0 set to that gain).
double symmetric_edge_force_n(const Scenario& sc) {
  const ReducedParams& m = sc.reduced;
  const double p1 = 0.5 * (m.supply_pressure_pa + m.tank_pressure_pa);
  return (p1 - m.passive_pressure_pa) * 2.0 * m.piston_area_m2 * m.lever_arm_m / sc.load_lever_arm_m;
}

AdrcParams symmetric_edge_params(const Scenario& sc, double force_n) {
  AdrcParams p;
  p.b0_mps3_per_v = nominal_input_gain_mps3_per_v(sc.reduced, sc.load_lever_arm_m * force_n);
  return p;
}

// The loop's slowest pole σ (predicted_polynomial with the spring: ≈ 6 s⁻¹ for the defaults)
// sets how fast a reference transient dies out. Where the valve's gain is the same for both signs
// of u, the test requires the error, from 2/σ after a step or a ramp's kink on, to stay below
// 3·(its size)·e^{−σ(t − t_kink)} (3: the complex pair's overshoot and the polynomial factors).
// On the paper's operating point (draining edge 3.7 times weaker) only the settled error is bounded.
TEST(Adrc, TracksAStepAndARampAtThePredictedRate) {
  const Scenario probe = load_scenario(kPaper);
  const double f_sym = symmetric_edge_force_n(probe);
  const AdrcParams p = symmetric_edge_params(probe, f_sym);
  const Adrc c(p);
  const double sigma = slowest_rate(c, hydraulic_spring_rad2_per_s2(probe.reduced));
  EXPECT_GT(sigma, 5.0);
  const double step = 1e-3, rate = 1e-3, t0 = 0.1, t1 = 1.6;
  {
    Scenario sc = constant_load_scenario(f_sym, f_sym, 0.0);
    sc.sim.duration_s = 3.0;
    sc.reference_m = Signal(Signal::Step{0.0, step, t0});
    const SimulationResult r = run_adrc(sc, p);
    ASSERT_TRUE(r.complete) << r.error;
    EXPECT_LT(decay_ratio(r.trajectory, sigma, t0, 2.0 / sigma, 3.0, 1e-6 * step), 3.0 * step);
    EXPECT_LT(max_abs_error(r.trajectory, t0 + 12.0 / sigma), 1e-3 * step);
    EXPECT_LT(metric(compute_metrics(r.trajectory, kBaseColumns, sc.sim), "max_abs_u_v"), sc.sim.command_limit_v);
  }
  {
    // 1 mm/s from 0.1 s to 1.6 s. A kink is a step of the velocity: the error it leaves scales as
    // (1 mm/s)/σ.
    Scenario sc = constant_load_scenario(f_sym, f_sym, 0.0);
    sc.sim.duration_s = 3.0;
    sc.reference_m = Signal(Signal::Ramp{0.0, rate, t0, t1});
    const SimulationResult r = run_adrc(sc, p);
    ASSERT_TRUE(r.complete) << r.error;
    EXPECT_LT(decay_ratio(r.trajectory, sigma, t0, 2.0 / sigma, t1, 1e-6 * step), 3.0 * rate / sigma);
    EXPECT_LT(decay_ratio(r.trajectory, sigma, t1, 2.0 / sigma, 3.0, 1e-6 * step), 3.0 * rate / sigma);
    EXPECT_LT(max_abs_error(r.trajectory, t0 + 6.0 / sigma, t1), 0.01 * rate / sigma);  // on the ramp
  }
  {
    // The paper's mean load, default b0: the same references settle, more slowly after the kinks
    // that make u change sign.
    const AdrcParams d;
    for (const Signal& ref : {Signal(Signal::Step{0.0, step, t0}), Signal(Signal::Ramp{0.0, rate, t0, t1})}) {
      Scenario sc = constant_load_scenario(7e5, 7e5, 0.0);
      sc.sim.duration_s = 4.0;
      sc.reference_m = ref;
      const SimulationResult r = run_adrc(sc, d);
      ASSERT_TRUE(r.complete) << r.error;
      EXPECT_LT(max_abs_error(r.trajectory, 3.5), 1e-3 * step) << ref.describe();
      std::printf("%s at 7e5 N: max |e| %.3g m, after 1.6 s %.3g m, after 3.5 s %.3g m\n", ref.describe().c_str(),
                  max_abs_error(r.trajectory, 0.0), max_abs_error(r.trajectory, 1.6), max_abs_error(r.trajectory, 3.5));
    }
  }
}

// The design model's response to a step ΔA in ẍ, x(t) = C·M⁻¹(e^{Mt} − I)·B_d·ΔA for the
// 7-state loop (chain of integrators with b = b0 and the spring ω_h², ESO, control law): the
// prediction, whose poles are those of predicted_polynomial().
std::vector<double> predicted_step_load_error(const Adrc& c, double wh2, double delta_a,
                                              const std::vector<double>& times) {
  Eigen::Matrix<double, 7, 7> m = Eigen::Matrix<double, 7, 7>::Zero();
  const double b0 = c.params().b0_mps3_per_v;
  const Eigen::Vector3d k = c.control_gains();
  const Eigen::Vector4d l = c.observer_gain();
  // w = [x, v, a_u, z1, z2, z3, z4]; u = (−k1 z1 − k2 z2 − k3 z3 − z4)/b0 (r = 0).
  Eigen::Matrix<double, 1, 7> u = Eigen::Matrix<double, 1, 7>::Zero();
  u << 0, 0, 0, -k[0] / b0, -k[1] / b0, -k[2] / b0, -1.0 / b0;
  m(0, 1) = 1.0;
  m(1, 2) = 1.0;
  m.row(2) = b0 * u;
  m(2, 1) -= wh2;  // the hydraulic spring
  for (int i = 0; i < 4; ++i) m(3 + i, 0) += l[i];
  m(3, 3) -= l[0];
  m(4, 3) -= l[1];
  m(5, 3) -= l[2];
  m(6, 3) -= l[3];
  m(3, 4) += 1.0;
  m(4, 5) += 1.0;
  m(5, 6) += 1.0;
  m.row(5) += b0 * u;
  Eigen::Matrix<double, 7, 1> bd = Eigen::Matrix<double, 7, 1>::Zero();
  bd[1] = delta_a;
  const Eigen::Matrix<double, 7, 7> minv = m.inverse();
  std::vector<double> x;
  for (double t : times) {
    const Eigen::Matrix<double, 7, 7> e = (m * t).exp();
    x.push_back((minv * (e - Eigen::Matrix<double, 7, 7>::Identity()) * bd)[0]);
  }
  return x;
}

// Recovery time: from the step to the last sample with |e| above 10 % of the peak.
double recovery_time(const std::vector<double>& t, const std::vector<double>& e, double t_step) {
  double peak = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= t_step) peak = std::max(peak, std::abs(e[i]));
  }
  double last = t_step;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= t_step && std::abs(e[i]) > 0.1 * peak) last = t[i];
  }
  return last - t_step;
}

struct LoadStepOutcome {
  double recovery_sim_s, recovery_pred_s, peak_sim_m, peak_pred_m, residual_m;
};

LoadStepOutcome load_step(double f0, double f1, const AdrcParams& p) {
  const Adrc c(p);
  const double t_step = 0.5;
  Scenario sc = constant_load_scenario(f0, f1, t_step);
  sc.sim.duration_s = 2.5;
  const SimulationResult r = run_adrc(sc, p);
  EXPECT_TRUE(r.complete) << r.error;
  const Trajectory& tr = r.trajectory;
  std::vector<double> t, e;
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    t.push_back(tr.at(i, 0));
    e.push_back(tr.at(i, tr.column("error_m")));
  }
  // eq. (7): ẍ1 gets −(L/J)·ΔT with ΔT = L_load·ΔF.
  const double delta_a = -sc.reduced.lever_arm_m / sc.reduced.inertia_kg_m2 * sc.load_lever_arm_m * (f1 - f0);
  std::vector<double> after;
  for (double ti : t) after.push_back(std::max(0.0, ti - t_step));
  const double wh2 = hydraulic_spring_rad2_per_s2(sc.reduced);
  const std::vector<double> predicted = predicted_step_load_error(c, wh2, delta_a, after);
  LoadStepOutcome o{recovery_time(t, e, t_step), recovery_time(t, predicted, t_step), 0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= t_step) o.peak_sim_m = std::max(o.peak_sim_m, std::abs(e[i]));
    o.peak_pred_m = std::max(o.peak_pred_m, std::abs(predicted[i]));
  }
  o.residual_m = max_abs_error(tr, t_step + 2.0 * o.recovery_pred_s);
  std::printf("load step %.3g -> %.3g N: recovery simulated %.4g s, predicted %.4g s; peak |e| simulated %.4g m, "
              "predicted %.4g m; after 2 predicted recoveries %.3g m\n",
              f0, f1, o.recovery_sim_s, o.recovery_pred_s, o.peak_sim_m, o.peak_pred_m, o.residual_m);
  return o;
}

// The prediction: the 7-state linear loop with the spring (predicted_step_load_error), whose
// recovery (|e| back below 10 % of its peak for good) is set by the slow pair of
// predicted_polynomial(). Where the valve's gain does not depend on the sign of u the simulated
// recovery time and peak match it within 10 %.
TEST(Adrc, StepLoadIsRejectedWithThePredictedRecoveryTime) {
  const Scenario probe = load_scenario(kPaper);
  const double f = symmetric_edge_force_n(probe);
  const LoadStepOutcome o = load_step(f, f + 1e5, symmetric_edge_params(probe, f));
  EXPECT_NEAR(o.recovery_sim_s, o.recovery_pred_s, 0.1 * o.recovery_pred_s);
  EXPECT_NEAR(o.peak_sim_m, o.peak_pred_m, 0.1 * o.peak_pred_m);
  EXPECT_LT(o.residual_m, 0.05 * o.peak_sim_m);  // rejected: the ESO's z4 acts as an integral
  // The paper's mean load with the default b0: the peak (u > 0 while it builds up) is the
  // predicted one; the tail, where u changes sign onto the 3.7 times weaker draining edge, is slower.
  const LoadStepOutcome q = load_step(7e5, 8e5, AdrcParams{});
  EXPECT_NEAR(q.peak_sim_m, q.peak_pred_m, 0.1 * q.peak_pred_m);
  EXPECT_LT(q.recovery_sim_s, 2.0 * q.recovery_pred_s);
}

TEST(Adrc, SampledRunApproachesTheContinuousOneAsThePeriodShrinks) {
  for (AdrcDiscretisation d : {AdrcDiscretisation::euler, AdrcDiscretisation::zoh}) {
    AdrcParams p;
    p.discretisation = d;
    Scenario sc = load_scenario(kPaper);
    sc.sim.duration_s = 3.0;
    const Trajectory cont = run_adrc(sc, p).trajectory;
    sc.sim.mode = ControlMode::sampled;
    double previous = INFINITY;
    for (double ts : {1e-3, 1e-4, 1e-5}) {
      sc.sim.sample_period_s = ts;
      const SimulationResult r = run_adrc(sc, p);
      ASSERT_TRUE(r.complete) << r.error;
      ASSERT_EQ(r.trajectory.rows(), cont.rows());
      double diff = 0.0, scale = 0.0;
      for (std::size_t i = 0; i < cont.rows(); ++i) {
        diff = std::max(diff, std::abs(r.trajectory.at(i, r.trajectory.column("x_m")) - cont.at(i, cont.column("x_m"))));
        scale = std::max(scale, std::abs(cont.at(i, cont.column("x_m"))));
      }
      // O(Ts): the difference shrinks with the period, and at 10 µs it is below 1 % of |x|.
      EXPECT_LT(diff, previous) << "Ts = " << ts;
      previous = diff;
      if (ts == 1e-5) {
        EXPECT_LT(diff, 0.01 * scale) << (d == AdrcDiscretisation::zoh ? "zoh" : "euler");
      }
    }
  }
}

TEST(Adrc, HotPathAllocatesNothing) {
  for (const auto& [d, wm] : {std::pair{AdrcDiscretisation::euler, 0.0}, {AdrcDiscretisation::zoh, 0.0},
                              {AdrcDiscretisation::zoh, 170.0}}) {
    AdrcParams p;
    p.discretisation = d;
    p.model_spring_rad_per_s = wm;
    const Adrc c(p);
    std::array<double, 4> xc{};
    std::array<double, 4> dxc{};
    std::array<double, 3> sig{};
    const Measurement y{0.1, 1e-5, 0.0, 1.7e6, 5e5};
    const Reference r{0.0, 1e-4, 0.0, 0.0};
    const Controller& base = c;
    const long before = g_allocations.load();
    c.initial_state(xc);
    double u = 0.0;
    for (int k = 0; k < 100; ++k) {
      u = base.limited_command_and_derivative(xc, y, r, 10.0, dxc);
      base.advance(xc, y, r, u, 1e-3 * (1 + k % 3));  // a different period each call
      base.signals(xc, y, r, sig);
      const Eigen::Vector4d g = c.zoh_gain(1e-3);
      u += g[0];
    }
    const long after = g_allocations.load();
    EXPECT_EQ(after - before, 0) << "allocations in the controller's hot path";
    EXPECT_TRUE(std::isfinite(u));
  }
  // The counter works: a vector allocates.
  const long before = g_allocations.load();
  std::vector<double> v(10);
  EXPECT_GT(g_allocations.load(), before);
  EXPECT_EQ(v.size(), 10u);
}

}  // namespace
}  // namespace cats
