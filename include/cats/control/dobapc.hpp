#pragma once
// Disturbance-observer-based adaptive back-stepping sliding-mode position control, section 3.
//
// Memory xc = [x̂2 (m/s), T̂ (N·m), B̂ (N·m·s)]:
//   eq. (9)   dx̂2/dt = a(x3 − P2) − L·T̂/J − x2·B̂/J + α·x̃2,        a = 2AL²/J, x̃2 = x2 − x̂2
//   eq. (11)  dT̂/dt  = Proj_T̂(−β1·L·x̃2/J + γ1),   dB̂/dt = −β2·x2·x̃2/J + γ2
//   eq. (21)  γ1 = −β1·L·s/(β3·J),   γ2 = −β2·x2·s/(β3·J)
// Control, written for a general reference x_d (e = x1 − x_d; the paper's x_d = 0 is a special case):
//   eq. (15)  s  = ė + λe
//   eq. (17)  y3 = P2 + [L·T̂/J + x2·B̂/J + ẍ_d − λ(x2 − ẋ_d) − η1·s]/a,     z3 = x3 − y3
//   eq. (24)  u_x = A·x2 + Ct·x3 + h(x1)·(ẏ3 − η2·z3 − (β4/β3)·a·s),   u = 2u_x/(kq·kv·R)
// Remark 2: sign(u) = sign(u_x), and R takes the metering edge of that sign.
//
// Sampled mode (docs/sampling.md), advance() over Ts from the sample k:
//   euler  forward Euler of the rates above (the paper's laws run as written).
//   zoh    the observer error x̃2 of eq. (9) obeys dx̃2/dt = −α·x̃2 while the model acceleration
//          f = a(x3 − P2) − L·T̂/J − x2·B̂/J holds over the sample; its exact solution gives
//            x̂2_{k+1} = x̂2_k + Ts·f_k + (1 − e^{−αTs})·x̃2_k
//          and integrating the linear-in-x̃2 parts of eq. (11) along that decay,
//            T̂_{k+1} = clamp(T̂_k − β1·L/J·φ·x̃2_k + Ts·γ1_k),  φ = (1 − e^{−αTs})/α,
//          (B̂ alike). This is forward Euler with α replaced by α_d = (1 − e^{−αTs})/Ts, and the
//          command's acceleration estimate (in ẏ3) uses the same α_d, i.e. the discrete
//          observer's actual rate. α_d ≤ min(α, 1/Ts): the update never overshoots.
// Both then clamp T̂ (and a bounded B̂) into its bounds, so eq. (12) holds after every update.
// The law is cats_embedded's (embedded/src/dobapc.inc): terms(), the sampled command and the
// update call it, in continuous and sampled mode alike.
#include <array>
#include <optional>
#include <vector>

#include "cats/control/controller.hpp"
#include "cats/params.hpp"
#include "cats/plant/reduced.hpp"
#include "cats/registry.hpp"
#include "cats_embedded/cats_embedded.h"

namespace cats {

// How ẏ3 (needed by eq. 24) gets the acceleration ẋ2, which no sensor measures.
enum class AccelerationSource {
  observer,  // ẋ2 ≈ dx̂2/dt, the right-hand side of eq. (9): the default, and the one that is stable
  none,      // ẋ2 ≈ 0 in ẏ3 (a plausible shortcut; kept to show that it destabilises the loop)
};
enum class DobapcDiscretisation { euler, zoh };
[[nodiscard]] const NameTable<AccelerationSource>& acceleration_source_names();
[[nodiscard]] const NameTable<DobapcDiscretisation>& dobapc_discretisation_names();

struct DobapcParams {
  // Table 2.
  double beta1 = 1.25e12;
  double beta2 = 1.25e12;
  double beta3 = 1e-3;
  double beta4 = 1e-2;
  double eta1 = 120.0;
  double eta2 = 12.0;
  double alpha = 2000.0;   // observer gain, 1/s
  double lambda = 250.0;   // sliding surface slope, 1/s
  double t_hat0_nm = 0.0;
  double b_hat0_n_m_s = 0.0;
  // eq. (12) projection bounds on T̂. The paper gives none: unset means ±2·A·L·(Ps − P2),
  // the largest torque the active cylinders can hold (our choice).
  std::optional<double> t_min_nm;
  std::optional<double> t_max_nm;
  // Optional bounds on B̂ (the paper has no projection on B̂); off by default.
  std::optional<double> b_min_n_m_s;
  std::optional<double> b_max_n_m_s;
  // Optional limits on the adaptation's rates |dT̂/dt| and |dB̂/dt| (docs/safety.md), off by
  // default (the paper has none): eq. (11)'s rates are clamped to ±limit after the projection, in
  // continuous and sampled mode alike, so that a sampled update moves T̂ by at most limit·Ts.
  std::optional<double> t_hat_rate_limit_nm_per_s;
  std::optional<double> b_hat_rate_limit_n_m_s_per_s;
  // R is never taken below √(this pressure drop), so u stays finite when P1 reaches Ps or Pt.
  // 1 bar is our assumption; the ±10 V valve limit bounds u anyway.
  double min_valve_pressure_drop_pa = 1e5;
  AccelerationSource acceleration = AccelerationSource::observer;
  DobapcDiscretisation discretisation = DobapcDiscretisation::euler;  // sampled mode only
  Precision precision = Precision::double_precision;  // the sampled law's scalar type (controller.hpp)
  // The controller's nominal model (Table 1 by default, the plant's values in a scenario).
  ReducedParams model;

  // Every problem (key as in [dobapc], the model's as "model.key"): values within [dobapc]'s
  // ranges (β1, β2 may be 0 here: no adaptation), T̂(0) within the projection bounds, t_min < t_max, b_min < b_max. Empty when valid.
  [[nodiscard]] std::vector<ParamProblem> validate() const;
};

// The cats_embedded parameters (cats_embedded.h) the sampled mode runs for p, sampled every
// period_s and limited to ±limit_v, with no measurement range (the simulator checks none);
// `cats export c` writes them.
[[nodiscard]] cats_dobapc_params_d embedded_params(const DobapcParams& p, double period_s, double limit_v) noexcept;

// The registry entry: "dobapc", its [dobapc] section and its factory (src/control/builtin.cpp).
[[nodiscard]] ControllerEntry dobapc_registry_entry();

class Dobapc final : public Controller {
 public:
  // x̂2 (the velocity estimate), T̂, B̂; logged by the simulator under these names.
  static constexpr std::array<std::string_view, 3> kStateNames{"v_hat_mps", "t_hat_nm", "b_hat_n_m_s"};
  // s (eq. 14, m/s), y3 (eq. 17), z3 = x3 − y3, x̃2 = x2 − x̂2: derived, not states.
  static constexpr std::array<std::string_view, 4> kSignalNames{"s_mps", "y3_pa", "z3_pa", "v_tilde_mps"};

  // Every intermediate of one evaluation, for logging and for tests that check the equations.
  struct Terms {
    double x2_tilde, x2_hat_dot, t_hat_dot, b_hat_dot;
    double e, e_dot, s, s_dot, y3, y3_dot, z3;
    double u_x, r_sqrt_pa, u_v;
  };

  // Throws std::invalid_argument listing every problem of params.validate().
  explicit Dobapc(DobapcParams params);

  [[nodiscard]] std::string_view name() const noexcept override { return "dobapc"; }
  // precision = float needs sampled mode.
  [[nodiscard]] std::vector<ParamProblem> validate(const ValidationContext& loop) const override;
  [[nodiscard]] std::size_t state_size() const noexcept override { return 3; }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override { return kStateNames; }
  void initial_state(std::span<double> xc) const noexcept override;
  void state_scale(std::span<double> scale) const noexcept override;
  [[nodiscard]] double command(std::span<const double> xc, const Measurement& y,
                               const Reference& r) const noexcept override;
  void derivative(std::span<const double> xc, const Measurement& y, const Reference& r,
                  double u_applied_v, std::span<double> dxc) const noexcept override;
  double limited_command_and_derivative(std::span<const double> xc, const Measurement& y, const Reference& r,
                                        double limit_v, std::span<double> dxc) const noexcept override;
  // zoh: the command with α_d in ẏ3; euler: command().
  [[nodiscard]] double sampled_command(std::span<const double> xc, const Measurement& y, const Reference& r,
                                       double period_s) const noexcept override;
  // Forward Euler on the (zoh: α_d-modified) rates, then T̂ (and B̂ if bounded) put back inside
  // their bounds so that the projection eq. (12) holds after a discrete update too.
  void advance(std::span<double> xc, const Measurement& y, const Reference& r, double u_applied_v,
               double period_s) const noexcept override;
  // One terms() for both.
  double sampled_command_and_advance(std::span<const double> xc, const Measurement& y, const Reference& r,
                                     double limit_v, double period_s, std::span<double> xc_next) const noexcept override;
  // α = 2000 1/s (observer) and λ = 250 1/s (sliding surface) against a 0.1 Hz load: stiff.
  [[nodiscard]] bool stiff_loop() const noexcept override { return true; }
  [[nodiscard]] std::span<const std::string_view> signal_names() const noexcept override { return kSignalNames; }
  void signals(std::span<const double> xc, const Measurement& y, const Reference& r,
               std::span<double> out) const noexcept override;
  // One terms() for both.
  [[nodiscard]] double command_and_signals(std::span<const double> xc, const Measurement& y, const Reference& r,
                                           std::span<double> out) const noexcept override;

  // The kSignalNames values of one evaluation.
  static void write_signals(const Terms& k, std::span<double> out) noexcept;

  // The continuous law's terms; gain_ratio = α_d/α (observer_gain_ratio) gives the zoh law's.
  [[nodiscard]] Terms terms(std::span<const double> xc, const Measurement& y, const Reference& r,
                            double gain_ratio = 1.0) const noexcept;
  // The same with ẋ2 in ẏ3 given explicitly: with the true acceleration this is the controller
  // of the paper's proof (eq. 25 holds exactly); tests use it as an oracle.
  [[nodiscard]] Terms terms_with_acceleration(std::span<const double> xc, const Measurement& y, const Reference& r,
                                              double x2_dot, double gain_ratio = 1.0) const noexcept;
  [[nodiscard]] const DobapcParams& params() const noexcept { return p_; }
  [[nodiscard]] double t_min_nm() const noexcept { return t_min_; }
  [[nodiscard]] double t_max_nm() const noexcept { return t_max_; }
  // α_d/α in a loop sampled every period_s: (1 − e^{−αTs})/(αTs) for zoh, 1 for euler (and in
  // continuous mode, which never asks).
  [[nodiscard]] double observer_gain_ratio(double period_s) const noexcept;

 private:
  DobapcParams p_;
  cats_dobapc_d law_;  // the embedded law for p_ (its period's gain ratio unused: terms() pass their own)
  double t_min_, t_max_;
  double b_min_, b_max_;
  double t_rate_max_, b_rate_max_;  // +∞ unless limited
};

// ±2·A·L·(Ps − P2): the default bound of T̂.
[[nodiscard]] double default_torque_bound_nm(const ReducedParams& model) noexcept;

}  // namespace cats
