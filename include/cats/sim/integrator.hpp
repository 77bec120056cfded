#pragma once
// The integrators as one unit: each advances the coupled state z' = f(t, z) one accepted step at
// a time, never past a stop time (where the right-hand side changes), and gives the state anywhere
// inside its last step (dense output), so that output instants never end a step.
//
//  - rk4:    fixed-step classical Runge–Kutta; equal steps no longer than step_s that end on the
//            stop time. Dense output: the cubic Hermite interpolant through both step ends and their
//            derivatives (the end derivative is the next step's first stage, so it costs nothing).
//  - dopri5: Dormand–Prince 5(4) with error control on the scaled states; dense output by its own
//            4th-order continuous extension (Boost.Odeint's runge_kutta_dopri5::calc_state).
//  - cvode:  SUNDIALS CVODE, variable-order BDF with Newton and a dense direct solver, stopped only
//            at stop times (CVodeSetStopTime) and restarted only there (CVodeReInit); dense output by
//            CVodeGetDky. Its Jacobian is CVODE's difference quotient with increments sized by each
//            state's error weight 1/(rel_tol·|z_i| + abs_tol·scale_i), i.e. by the state scales.
// See docs/integrators.md.
#include <cstddef>
#include <memory>
#include <span>
#include <string>

#include "cats/sim/simulate.hpp"

namespace cats {

// What an integrator advances. rhs() must be allocation-free and noexcept.
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  [[nodiscard]] virtual std::size_t size() const noexcept = 0;
  virtual void rhs(double t_s, std::span<const double> z, std::span<double> dz) const noexcept = 0;
};

class Integrator {
 public:
  virtual ~Integrator() = default;

  // (Re)starts at (t, z): at the beginning, and wherever the right-hand side jumped or z was changed
  // from outside (a sample, a breakpoint, a delayed command landing). Clears any step history.
  virtual RunStatus restart(double t_s, std::span<const double> z) = 0;
  // One accepted step, ending at t_stop_s at the latest (exactly on it when it gets there).
  // Rejected trial steps are retried inside. On ok, t() and state() are the step's end.
  virtual RunStatus step(double t_stop_s) = 0;
  // The state at t_s within the last accepted step [t_previous(), t()].
  virtual void state_at(double t_s, std::span<double> z) const = 0;

  [[nodiscard]] virtual double t() const noexcept = 0;
  [[nodiscard]] virtual double t_previous() const noexcept = 0;
  [[nodiscard]] virtual std::span<const double> state() const noexcept = 0;
  [[nodiscard]] std::size_t steps() const noexcept { return steps_; }
  // Why the last call did not return ok.
  [[nodiscard]] const std::string& message() const noexcept { return message_; }

 protected:
  std::size_t steps_ = 0;
  std::string message_;
};

// The integrator named by settings.method (integrator_names() in cats/names.hpp), on system, with
// error control weighing state i by scale[i]. system must outlive it.
[[nodiscard]] std::unique_ptr<Integrator> make_integrator(const OdeSystem& system, const IntegratorSettings& settings,
                                                          std::span<const double> scale);

}  // namespace cats
