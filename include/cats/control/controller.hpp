#pragma once
// The controller interface. A controller's memory (integrals, observer and adaptation states)
// is explicit state owned by the simulator, so the same controller runs
//  - continuous: its state integrated together with the plant (as the paper's analysis assumes),
//  - sampled: sampled_command() and advance() called every sample period Ts, u held in between (ZOH).
// The simulator gives the mode by the calls it makes and the period as their argument: it is the
// only way a controller learns either (nothing about the sampling is stored in its parameters),
// so one controller object runs in both modes and at any period, and a continuous-mode call
// (command, derivative, the linearisation's right-hand side) never depends on a sample period.
// A controller sees only Measurement (sensors) and Reference, never the load or the damping.
#include <algorithm>
#include <array>
#include <cassert>
#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

#include "cats/params.hpp"
#include "cats/plant/plant.hpp"

namespace cats {

// The position reference x_d and the derivatives a tracking controller needs.
struct Reference {
  double x_m = 0.0;
  double v_mps = 0.0;
  double a_mps2 = 0.0;
  double j_mps3 = 0.0;
};

// The scalar type of a controller's sampled law (cats_embedded's _d or _f functions): float runs
// it as on a single-precision FPU, to measure what that costs (docs/embedded.md). Continuous
// mode always runs in double.
enum class Precision { double_precision, single_precision };
[[nodiscard]] const NameTable<Precision>& precision_names();

// The most memory states a controller may have; sampled mode keeps its scratch on the stack.
inline constexpr std::size_t kMaxControllerStates = 16;

// The valve's input range: u limited to [−limit_v, limit_v].
[[nodiscard]] inline double limit_command(double u_v, double limit_v) noexcept {
  return u_v > limit_v ? limit_v : (u_v < -limit_v ? -limit_v : u_v);
}

class Controller {
 public:
  virtual ~Controller() = default;

  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  [[nodiscard]] virtual std::size_t state_size() const noexcept = 0;
  [[nodiscard]] virtual std::span<const std::string_view> state_names() const noexcept = 0;
  virtual void initial_state(std::span<double> xc) const noexcept = 0;
  // Typical magnitude of each memory state, for the integrator's error control.
  virtual void state_scale(std::span<double> scale) const noexcept = 0;

  // Continuous mode: the valve command (V) before the simulator limits it to the valve's input range.
  [[nodiscard]] virtual double command(std::span<const double> xc, const Measurement& y,
                                       const Reference& r) const noexcept = 0;

  // Sampled mode: the command at the sample y of a loop sampled every period_s, before the limit.
  // The default is command(): a controller whose discrete law has a part that needs the current
  // sample and the period (PID's backward-Euler and Tustin integral, dobapc's zoh observer rate)
  // overrides it.
  [[nodiscard]] virtual double sampled_command(std::span<const double> xc, const Measurement& y,
                                               const Reference& r, double /*period_s*/) const noexcept {
    return command(xc, y, r);
  }

  // Continuous-time memory dynamics. u_applied_v is the limited command the valve receives.
  virtual void derivative(std::span<const double> xc, const Measurement& y, const Reference& r,
                          double u_applied_v, std::span<double> dxc) const noexcept = 0;

  // Continuous mode in one call: the limited command (returned) and the memory's rate for it.
  // The default calls command() and derivative(); a controller whose two share their work
  // overrides it to compute that once.
  virtual double limited_command_and_derivative(std::span<const double> xc, const Measurement& y,
                                                const Reference& r, double limit_v,
                                                std::span<double> dxc) const noexcept;

  // Sampled mode: advance the memory over one sample period_s from the sample at y, u_applied_v
  // being the limited sampled_command(). Default: forward Euler on derivative().
  virtual void advance(std::span<double> xc, const Measurement& y, const Reference& r,
                       double u_applied_v, double period_s) const noexcept;

  // Sampled mode in one call, at a sample: the limited sampled_command() (returned) and the memory
  // advance() would leave for it, written to xc_next (xc's size; xc itself is unchanged, as the row
  // of the sample instant logs it). The default calls both; a controller whose two share their work
  // (dobapc's terms) overrides it to compute that once, with the same result to the bit.
  virtual double sampled_command_and_advance(std::span<const double> xc, const Measurement& y, const Reference& r,
                                             double limit_v, double period_s, std::span<double> xc_next) const noexcept;

  // Whether this controller makes the closed loop stiff: eigenvalues far faster than the motion
  // it tracks (a high-gain observer, a fast sliding surface), so that an explicit method's step is
  // bounded by stability, not accuracy. [integrator] method = "auto" runs a stiff loop with CVODE's
  // BDF and any other with dopri5 (docs/integrators.md); in sampled mode, where the memory is not
  // integrated, only Plant::stiff() counts. Default false.
  [[nodiscard]] virtual bool stiff_loop() const noexcept { return false; }

  // Problems its parameters have in this loop only (PID's τ = 0 needs sampled mode, ADRC's Euler
  // ESO ω_o·Ts < 2), each {key, expected, got}; empty by default. run_scenario() checks it, and
  // the registry's factories build with the scenario's loop.
  [[nodiscard]] virtual std::vector<ParamProblem> validate(const ValidationContext& /*loop*/) const { return {}; }

  // How many derivatives of the reference the continuous law reads (0–3): the right-hand side
  // evaluates no more. Default 3 (x_d, dx_d/dt, d2x_d/dt2, d3x_d/dt3).
  [[nodiscard]] virtual int reference_derivatives() const noexcept { return 3; }

  // Derived quantities for logging (e.g. the sliding surface), never the memory states themselves:
  // the simulator logs those under state_names() (cats/sim/columns.hpp). Names carry units.
  [[nodiscard]] virtual std::span<const std::string_view> signal_names() const noexcept { return {}; }
  virtual void signals(std::span<const double> /*xc*/, const Measurement& /*y*/, const Reference& /*r*/,
                       std::span<double> /*out*/) const noexcept {}

  // Continuous mode at an output instant: command() (before the limit) and signals() of the same
  // instant. The default calls both; a controller whose two share their work overrides it to
  // compute that once.
  [[nodiscard]] virtual double command_and_signals(std::span<const double> xc, const Measurement& y,
                                                   const Reference& r, std::span<double> out) const noexcept {
    signals(xc, y, r, out);
    return command(xc, y, r);
  }
};

inline double Controller::limited_command_and_derivative(std::span<const double> xc, const Measurement& y,
                                                         const Reference& r, double limit_v,
                                                         std::span<double> dxc) const noexcept {
  const double u_applied = limit_command(command(xc, y, r), limit_v);
  derivative(xc, y, r, u_applied, dxc);
  return u_applied;
}

inline void Controller::advance(std::span<double> xc, const Measurement& y, const Reference& r,
                                double u_applied_v, double period_s) const noexcept {
  assert(xc.size() <= kMaxControllerStates);
  std::array<double, kMaxControllerStates> rate{};
  const std::span<double> dxc(rate.data(), xc.size());
  derivative(xc, y, r, u_applied_v, dxc);
  for (std::size_t i = 0; i < xc.size(); ++i) xc[i] += period_s * dxc[i];
}

inline double Controller::sampled_command_and_advance(std::span<const double> xc, const Measurement& y,
                                                      const Reference& r, double limit_v, double period_s,
                                                      std::span<double> xc_next) const noexcept {
  const double u_applied = limit_command(sampled_command(xc, y, r, period_s), limit_v);
  std::copy(xc.begin(), xc.end(), xc_next.begin());
  advance(xc_next, y, r, u_applied, period_s);
  return u_applied;
}

}  // namespace cats
