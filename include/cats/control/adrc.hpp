#pragma once
// Linear active disturbance rejection control (LADRC), bandwidth-parameterised as in
// Gao 2003, "Scaling and bandwidth-parameterization based controller tuning" (docs/adrc.md).
//
// The reduced plant eq. (1)–(8) is third order from the valve voltage u to the displacement x1:
//   x⃛1 = b0·u + f,   f = (b(x, u) − b0)·u + a·ẋ3-terms − (L/J)·Ṫ − (B/J)·ẍ1 + …
// b0 is the nominal input gain (see nominal_input_gain_mps3_per_v); f lumps everything else, the
// load torque's rate and the hydraulic spring −ω_h²·ẋ1 included ("total disturbance").
//
// Extended state observer, memory xc = z = [z1 ≈ x1 (m), z2 ≈ ẋ1 (m/s), z3 ≈ ẍ1 (m/s²), z4 ≈ f (m/s³)],
// fed by the displacement x1 alone and by the limited command u the valve receives:
//   ż = A·z + B·u + L·(x1 − z1),  A: ż1 = z2, ż2 = z3, ż3 = z4 + b0·u − ω_m²·z2, ż4 = 0;  C = [1 0 0 0]
//   L = [4ω_o, 6ω_o² − ω_m², 4ω_o³ − ω_m²·l1, ω_o⁴]:    det(sI − (A − LC)) = (s + ω_o)⁴
// ω_m (model_spring_rad_per_s) is 0 in Gao's LADRC, the default; ω_m > 0 puts a known hydraulic
// spring into the ESO's model ("model-assisted" ESO) so that f no longer has to carry it.
// Control law (a PD law on the estimates, with reference feed-forward r, ṙ, r̈, r⃛):
//   u0 = r⃛ + k3·(r̈ − z3) + k2·(ṙ − z2) + k1·(r − z1),   u = (u0 − z4 + ω_m²·z2)/b0
//   k = [k1, k2, k3] = [ω_c³, 3ω_c², 3ω_c]:        s³ + k3 s² + k2 s + k1 = (s + ω_c)³
// With a perfect estimate (z4 = f) the error e = r − x1 obeys e⃛ + k3 ë + k2 ė + k1 e = 0.
//
// Sampled mode, advance() over Ts from the sample k with y_k and u_k held over the period
// (docs/adrc.md, docs/sampling.md):
//   euler  z_{k+1} = z_k + Ts·(A z_k + B u_k + L (y_k − z1_k))      poles 1 − ω_o·Ts (4-fold):
//          stable only for ω_o·Ts < 2.
//   zoh    the ESO's model discretised exactly under the held command, Φ = e^{A·Ts},
//          Γ = ∫₀^Ts e^{Aτ}dτ·B, and its gain L_d placed so that the discrete error poles are the
//          continuous ones mapped by z = e^{s·Ts}:
//            z_{k+1} = Φ z_k + Γ u_k + L_d (y_k − z1_k),   det(zI − (Φ − L_d C)) = (z − e^{−ω_o Ts})⁴
//          (the discrete ESO of Miklosovic, Radke and Gao 2006, predictive form). In the scaled
//          coordinates D·z, D = diag(1, Ts, Ts², Ts³), Φ̃ = DΦD⁻¹ depends on x = ω_m·Ts only:
//            Φ̃ = [1 f1 f2 f3; 0 cos x f1 f2; 0 −x·sin x cos x f1; 0 0 0 1],
//            f1 = sin x/x, f2 = (1 − cos x)/x², f3 = (x − sin x)/x³   (1, 1/2, 1/6 for ω_m = 0),
//          and L_d comes from Ackermann's formula there: L_d = D⁻¹·(Φ̃ − βI)⁴·Õ⁻¹e4, β = e^{−ω_o Ts},
//          Õ = [C; CΦ̃; CΦ̃²; CΦ̃³]. Per call: a few 4×4 products and one 4×4 inverse on fixed-size
//          Eigen types. Nothing allocates and nothing is cached, so the period may change from call
//          to call and one const controller may serve several threads. As Ts → 0, L_d → Ts·L.
// The sampled law (command, both ESO updates, L_d's design) is cats_embedded's
// (embedded/src/adrc.inc), which the continuous command() calls too.
// In both, the command at sample k uses z_k, the estimate from the samples up to k − 1 (the
// "predictive" discrete ESO; the continuous one is strictly proper too).
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cats/control/controller.hpp"
#include "cats/params.hpp"
#include "cats/plant/reduced.hpp"
#include "cats/registry.hpp"
#include "cats_embedded/cats_embedded.h"

namespace cats {

enum class AdrcDiscretisation { euler, zoh };
[[nodiscard]] const NameTable<AdrcDiscretisation>& adrc_discretisation_names();

// The input gain of eq. (7) about x1 = 0, P1 holding load_torque_nm (P1 = P2 + T/(2AL)), on the
// feeding edge: b = 2AL²/J · βe/V0 · kq·kv·√(Ps − P1)/2 (m/s³ per V). The draining edge has
// √(P1 − Pt) instead, a smaller b.
[[nodiscard]] double nominal_input_gain_mps3_per_v(const ReducedParams& model, double load_torque_nm) noexcept;

struct AdrcParams {
  // Ours, chosen in docs/adrc.md: ω_o must stay well above the hydraulic resonance ω_h ≈ 170 rad/s,
  // which the ESO has to absorb into f; ω_c is then limited by the sensor noise it puts on u.
  double omega_c_rad_per_s = 50.0;    // controller bandwidth ω_c
  double omega_o_rad_per_s = 400.0;   // observer bandwidth ω_o = 8·ω_c
  // Ours: nominal_input_gain_mps3_per_v(Table 1, 3.5e6 N·m), the mean torque of eq. (28) for
  // t > 1 s, on the feeding edge (35.2); the draining edge's b is 9.6. Taking the larger keeps
  // b/b0 ≤ 1, the side on which ADRC tolerates a wrong b0 (docs/adrc.md).
  double b0_mps3_per_v = 35.2;
  double initial_position_m = 0.0;    // z1(0): the observer starts at the plant's initial position
  // ω_m ≥ 0: a hydraulic spring −ω_m²·ẋ1 put into the ESO's model and cancelled by the control law
  // (a "model-assisted" ESO). 0, the default, is Gao's LADRC as written. The paper's plant has
  // ω_h = √(2AL²/J·A·βe/V0) = 170 rad/s (docs/adrc.md: what it changes).
  double model_spring_rad_per_s = 0.0;
  // zoh by default: its poles are e^{−ω_o Ts} for every Ts, euler's leave the unit circle at ω_o·Ts = 2.
  AdrcDiscretisation discretisation = AdrcDiscretisation::zoh;
  Precision precision = Precision::double_precision;  // the sampled law's scalar type (controller.hpp)

  // Every problem with these values (empty when valid).
  [[nodiscard]] std::vector<ParamProblem> validate() const;
  // validate()'s problems and the loop's: sampled with discretisation euler needs ω_o·Ts < 2.
  [[nodiscard]] std::vector<ParamProblem> validate(const ValidationContext& loop) const;
};

// The cats_embedded parameters (cats_embedded.h) the sampled mode runs for p, sampled every
// period_s and limited to ±limit_v, with no measurement range (the simulator checks none);
// `cats export c` writes them.
[[nodiscard]] cats_adrc_params_d embedded_params(const AdrcParams& p, double period_s, double limit_v) noexcept;

// The registry entry: "adrc", its [adrc] section (the keys above but initial_position_m, which a
// scenario takes from [initial] x_m) and its factory (src/control/builtin.cpp).
[[nodiscard]] ControllerEntry adrc_registry_entry();

class Adrc final : public Controller {
 public:
  using Mat4 = Eigen::Matrix4d;
  using Vec4 = Eigen::Vector4d;

  static constexpr std::array<std::string_view, 4> kStateNames{"x_hat_m", "v_hat_mps", "a_hat_mps2", "f_hat_mps3"};
  // x_tilde_m = x1 − z1, the observer's innovation; u_disturbance_v = −z4/b0, the part of u
  // that cancels the estimated total disturbance (z4 itself is logged as the state f_hat_mps3).
  static constexpr std::array<std::string_view, 2> kSignalNames{"x_tilde_m", "u_disturbance_v"};

  // Throws std::invalid_argument listing every problem of params.validate().
  explicit Adrc(AdrcParams params);
  // The same for params.validate(loop): an ADRC for that loop.
  Adrc(AdrcParams params, const ValidationContext& loop);

  [[nodiscard]] std::string_view name() const noexcept override { return "adrc"; }
  [[nodiscard]] std::size_t state_size() const noexcept override { return 4; }
  [[nodiscard]] std::vector<ParamProblem> validate(const ValidationContext& loop) const override { return p_.validate(loop); }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override { return kStateNames; }
  void initial_state(std::span<double> xc) const noexcept override;
  void state_scale(std::span<double> scale) const noexcept override;
  [[nodiscard]] double command(std::span<const double> xc, const Measurement& y,
                               const Reference& r) const noexcept override;
  void derivative(std::span<const double> xc, const Measurement& y, const Reference& r,
                  double u_applied_v, std::span<double> dxc) const noexcept override;
  [[nodiscard]] double sampled_command(std::span<const double> xc, const Measurement& y, const Reference& r,
                                       double period_s) const noexcept override;
  void advance(std::span<double> xc, const Measurement& y, const Reference& r, double u_applied_v,
               double period_s) const noexcept override;
  double sampled_command_and_advance(std::span<const double> xc, const Measurement& y, const Reference& r,
                                     double limit_v, double period_s, std::span<double> xc_next) const noexcept override;
  [[nodiscard]] std::span<const std::string_view> signal_names() const noexcept override { return kSignalNames; }
  void signals(std::span<const double> xc, const Measurement& y, const Reference& r,
               std::span<double> out) const noexcept override;

  [[nodiscard]] const AdrcParams& params() const noexcept { return p_; }
  // The observer's A, B (4×1), C (1×4), L (4×1) and the control gains [k1, k2, k3].
  [[nodiscard]] const Mat4& observer_a() const noexcept { return a_; }
  [[nodiscard]] const Vec4& observer_b() const noexcept { return b_; }
  [[nodiscard]] Eigen::RowVector4d observer_c() const noexcept { return {1.0, 0.0, 0.0, 0.0}; }
  [[nodiscard]] const Vec4& observer_gain() const noexcept { return l_; }
  [[nodiscard]] const Eigen::Vector3d& control_gains() const noexcept { return k_; }
  // zoh: the transition Φ = e^{A·Ts} of the ESO's model and the discrete gain L_d over period_s.
  [[nodiscard]] Mat4 zoh_transition(double period_s) const noexcept;
  [[nodiscard]] Vec4 zoh_gain(double period_s) const noexcept;

 private:
  AdrcParams p_;
  cats_adrc_d law_;  // the embedded law for p_, for the command (which no period enters)
  Mat4 a_;
  Vec4 b_;
  Vec4 l_;
  Eigen::Vector3d k_;

  [[nodiscard]] double spring2() const noexcept { return p_.model_spring_rad_per_s * p_.model_spring_rad_per_s; }
};

}  // namespace cats
