#pragma once
// PID on the position error, eq. (29):
//   u = kp·e + ki·∫e dt + kd·ė,   e = x_d − x1,   ė = ẋ_d − v
// v is the measured velocity, or (derivative_source = filtered_difference) the displacement
// passed through the first-order differentiator s/(τs + 1), for machines without a velocity
// sensor. Memory xc = [∫e (m·s)], plus w (m) with the differentiator, its low-passed position:
//   continuous  v = (x − w)/τ,  dw/dt = v
//   sampled     v_k = (x_k − w_{k−1})/(τ + Ts),  w_k = x_k − τ·v_k   (backward Euler of the same)
// Sampled mode integrates e by one of (docs/sampling.md):
//   euler           I_k = I_{k−1} + Ts·e_{k−1}              (u_k uses the integral up to t_{k−1})
//   backward_euler  I_k = I_{k−1} + Ts·e_k
//   tustin          I_k = I_{k−1} + Ts·(e_{k−1} + e_k)/2
// The state holds S_k = I_k + c·Ts·e_k (c = 0, 1, 1/2 resp.), so that advance() is the same
// S += Ts·e for all three and command() adds the part that needs the current sample.
// S starts at 0, i.e. I_0 = −c·Ts·e_0: zero whenever the run starts on its reference, as every
// shipped scenario does. Ts is the argument of sampled_command() and advance(); command() and
// derivative() are the continuous law (Ts = 0 in the formulas above).
// The sampled law is cats_embedded's (cats_pid_command/advance/update, embedded/src/pid.inc):
// sampled_command(), advance() and sampled_command_and_advance() call it; command() and
// derivative() are the continuous law here.
// Optional anti-windup by conditional integration (the integral stops while the command is
// limited and e would drive it further); off by default so that eq. (29) is what runs.
#include <array>
#include <vector>

#include "cats/control/controller.hpp"
#include "cats/params.hpp"
#include "cats/registry.hpp"
#include "cats_embedded/cats_embedded.h"

namespace cats {

enum class PidDiscretisation { euler, backward_euler, tustin };
enum class DerivativeSource { measured, filtered_difference };
[[nodiscard]] const NameTable<PidDiscretisation>& pid_discretisation_names();
[[nodiscard]] const NameTable<DerivativeSource>& derivative_source_names();

struct PidParams {
  double kp_v_per_m = 2000.0;
  double ki_v_per_m_s = 500.0;
  double kd_v_s_per_m = 100.0;
  bool anti_windup = false;
  PidDiscretisation discretisation = PidDiscretisation::euler;
  DerivativeSource derivative_source = DerivativeSource::measured;
  double derivative_filter_time_constant_s = 1e-3;  // τ; may be 0 in sampled mode only
  // The sampled law's scalar type (controller.hpp); float needs sampled mode.
  Precision precision = Precision::double_precision;
  // w(0): the differentiator starts settled at the initial position (scenario [initial] x_m).
  double initial_position_m = 0.0;

  // Every problem (key as in [pid], expected, got): gains within [pid]'s ranges, τ >= 0, enums
  // in range. Empty when valid.
  [[nodiscard]] std::vector<ParamProblem> validate() const;
  // validate()'s problems and the loop's: τ = 0 (a pure difference) divides by the sample period,
  // so it needs sampled mode.
  [[nodiscard]] std::vector<ParamProblem> validate(const ValidationContext& loop) const;
};

// The cats_embedded parameters (cats_embedded.h) the sampled mode runs for p, sampled every
// period_s and limited to ±limit_v, with no measurement range (the simulator checks none);
// `cats export c` writes them.
[[nodiscard]] cats_pid_params_d embedded_params(const PidParams& p, double period_s, double limit_v) noexcept;

// The registry entry: "pid", its [pid] section and its factory (src/control/builtin.cpp).
[[nodiscard]] ControllerEntry pid_registry_entry();

class Pid final : public Controller {
 public:
  static constexpr std::array<std::string_view, 2> kStateNames{"integral_error_m_s", "position_filter_m"};

  // Throws std::invalid_argument listing every problem of params.validate().
  explicit Pid(PidParams params);
  // The same for params.validate(loop): a PID for that loop.
  Pid(PidParams params, const ValidationContext& loop);

  [[nodiscard]] std::string_view name() const noexcept override { return "pid"; }
  [[nodiscard]] int reference_derivatives() const noexcept override { return 1; }  // x_d and dx_d/dt
  // The filter memory w exists only with derivative_source = filtered_difference.
  [[nodiscard]] std::size_t state_size() const noexcept override { return filtered() ? 2 : 1; }
  [[nodiscard]] std::vector<ParamProblem> validate(const ValidationContext& loop) const override { return p_.validate(loop); }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override {
    return std::span<const std::string_view>(kStateNames).first(state_size());
  }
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

  [[nodiscard]] bool filtered() const noexcept;
  // The velocity the derivative term uses (m/s): measured, or the differentiator's output, in
  // continuous mode (period_s = 0) or sampled every period_s.
  [[nodiscard]] double velocity_mps(std::span<const double> xc, const Measurement& y,
                                    double period_s = 0.0) const noexcept;
  [[nodiscard]] const PidParams& params() const noexcept { return p_; }

 private:
  PidParams p_;

  // eq. (29) with the current-sample part c·Ts·e of the integral; period_s = 0: continuous.
  [[nodiscard]] double command_at(std::span<const double> xc, const Measurement& y, const Reference& r,
                                  double period_s) const noexcept;
  // ∫e's rate, zeroed by anti-windup while the command (of the same mode) is limited.
  [[nodiscard]] double integral_rate(std::span<const double> xc, const Measurement& y, const Reference& r,
                                     double u_applied_v, double period_s) const noexcept;
};

}  // namespace cats
