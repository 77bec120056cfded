#pragma once
// The closed loop's Jacobian about a state, by central differences, and its eigenvalues: of the
// continuous loop's right-hand side, or of the sampled loop's map over one sample period.
#include <complex>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "cats/sim/closed_loop.hpp"

namespace cats {

struct Eigenmode {
  std::complex<double> eigenvalue;  // 1/s
  double natural_frequency_hz;      // |λ|/2π
  double damping_ratio;             // −Re λ/|λ|: 1 for a stable real pole, < 0 when unstable
};

struct Linearization {
  double t_s = 0.0;
  std::vector<std::string> state_names;
  std::vector<double> state;  // the point z about which the loop is linearised
  Eigen::MatrixXd jacobian;   // ∂(dz/dt)/∂z, continuous control, time frozen at t_s
  std::vector<Eigenmode> modes;  // sorted by real part, largest (least stable) first

  // Real parts within this of zero count as zero (round-off of the differences): 1e-9·max|λ|.
  [[nodiscard]] double zero_tolerance() const noexcept;
  // Any Re λ > zero_tolerance().
  [[nodiscard]] bool unstable() const noexcept;
  // Any |Re λ| <= zero_tolerance(): a direction the loop neither damps nor excites.
  [[nodiscard]] bool marginal() const noexcept;
};

// Linearises the continuous loop about z at time t_s. Each state is perturbed
// by ±1e-6 of max(|z_i|, scale_i).
[[nodiscard]] Linearization linearize(const ClosedLoop& loop, double t_s, std::span<const double> z,
                                      std::span<const double> scale);

// The sampled loop as a map over one sample period Ts, from sample instant t_k to t_k + Ts, with
// ideal sampling (the sensors as the plant's measure() gives them, no noise, ADC or DAC) and an
// integer computation delay of d samples:
//   z_k = [x_p, x_c, q_1 … q_d]      plant state, controller memory, the commands computed but not
//                                    yet applied (q_1 the oldest, applied over this period)
//   y_k = measure(t_k, x_p), u_k = limit(sampled_command(x_c, y_k, r(t_k), Ts)),
//   x_c ← advance(x_c, y_k, r_k, u_k, Ts)
//   x_p ← the plant integrated over [t_k, t_k + Ts] with q_1 held (u_k itself when d = 0)
//   q ← [q_2 … q_d, u_k]
// The plant is integrated by RK4 in equal steps of at most 1 µs (a smooth map to difference).
// The multipliers μ of ∂F/∂z decide stability: |μ| > 1 grows, μ ≈ −1 alternates at the Nyquist
// frequency 1/(2·Ts).
struct SampledEigenmode {
  std::complex<double> multiplier;  // μ, per sample
  double magnitude;                 // |μ|
  double frequency_hz;              // |arg μ|/(2π·Ts): 1/(2·Ts) for a real negative μ
  double growth_rate_per_s;         // ln|μ|/Ts: the continuous-time equivalent Re λ
};

struct SampledLinearization {
  double t_s = 0.0;
  double period_s = 0.0;
  int delay_samples = 0;
  std::vector<std::string> state_names;
  std::vector<double> state;
  Eigen::MatrixXd jacobian;             // ∂z_{k+1}/∂z_k
  std::vector<SampledEigenmode> modes;  // sorted by |μ|, largest first

  // |μ| within this of 1 counts as on the unit circle (round-off of the differences).
  static constexpr double kUnitCircleTolerance = 1e-7;
  [[nodiscard]] bool unstable() const noexcept;  // any |μ| > 1 + tolerance
  [[nodiscard]] bool marginal() const noexcept;  // any ||μ| − 1| ≤ tolerance
};

// Linearises the one-period map F about z = [x_p, x_c] at t_s; the queued commands start at u0_v.
// Each state is perturbed by ±1e-6 of max(|z_i|, scale_i) (1e-6 V for the commands).
[[nodiscard]] SampledLinearization linearize_sampled(const Plant& plant, const Controller& controller,
                                                     const Signal& reference_m, double command_limit_v,
                                                     double period_s, int delay_samples, double t_s,
                                                     std::span<const double> z, double u0_v);

struct Scenario;

// What `cats linearize` computes: the state a continuous-control run of the scenario reaches at
// at_s (its sensors as configured), then the loop linearised about that state with every sensor
// quantiser removed (the rig's rig.sensors resolutions set to 0). A quantiser's staircase has slope
// 0 between steps and an infinite one across them, so a central difference that happens to cross
// a step measures neither the sensor's gain (1) nor anything physical: on paper-rig.toml it gave
// PID a spurious +2.1e-4 1/s. sampled = true linearises the sampled map above instead, with the
// scenario's control.sample_period_s and (integer) control.delay_samples.
struct ScenarioLinearization {
  std::vector<std::string> state_names;
  bool quantisers_removed = false;  // the scenario had sensor quantisers, and they were removed
  Linearization continuous;         // when !sampled
  SampledLinearization sampled;     // when sampled
};

// Throws ScenarioError for a fractional delay or at_s outside [0, duration_s], std::runtime_error
// when the run to at_s fails.
[[nodiscard]] ScenarioLinearization linearize_scenario(const Scenario& scenario, const std::string& controller,
                                                       double at_s, bool sampled);

}  // namespace cats
