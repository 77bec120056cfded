// Dormand–Prince 5(4) (Boost.Odeint), error control on the scaled states, first-same-as-last
// derivatives kept here so that the step's continuous extension (calc_state) can be evaluated.
#include <algorithm>
#include <cmath>

#include <boost/numeric/odeint.hpp>
#include <fmt/format.h>

#include "integrators.hpp"

namespace cats::integrators {
namespace {
namespace odeint = boost::numeric::odeint;

// Error norm: each component against abs_tol·scale_i + rel_tol·|z_i|, so that metres, pascals and
// newton-metres are weighed by their own typical size.
struct ScaledErrorChecker {
  using value_type = double;
  using algebra_type = odeint::range_algebra;
  using operations_type = odeint::default_operations;

  State scale;
  double abs_tol = 1e-8;
  double rel_tol = 1e-8;

  template <class St, class Deriv, class Err, class Time>
  double error(algebra_type& /*algebra*/, const St& x_old, const Deriv& /*dxdt*/, Err& x_err, Time /*dt*/) const {
    double worst = 0.0;
    for (std::size_t i = 0; i < x_err.size(); ++i) {
      worst = std::max(worst, std::abs(x_err[i]) / (abs_tol * scale[i] + rel_tol * std::abs(x_old[i])));
    }
    return worst;
  }
};

using Stepper = odeint::runge_kutta_dopri5<State>;
using Controlled = odeint::controlled_runge_kutta<Stepper, ScaledErrorChecker, odeint::default_step_adjuster<double, double>,
                                                  odeint::initially_resizer, odeint::explicit_error_stepper_fsal_tag>;

class Dopri5 final : public Integrator {
 public:
  Dopri5(const OdeSystem& system, const IntegratorSettings& s, std::span<const double> scale)
      : system_{&system},
        max_step_(s.max_step_s),
        dt_(std::min(s.step_s, s.max_step_s)),
        stepper_(ScaledErrorChecker{State(scale.begin(), scale.end()), s.abs_tol, s.rel_tol},
                 odeint::default_step_adjuster<double, double>(s.max_step_s)) {
    for (State* v : {&z_, &dz_, &z0_, &dz0_, &z_new_, &dz_new_, &work_}) v->resize(system.size());
  }

  RunStatus restart(double t_s, std::span<const double> z) override {
    std::copy(z.begin(), z.end(), z_.begin());
    t_ = t0_ = t_s;
    system_.system->rhs(t_, z_, dz_);
    return RunStatus::ok;
  }

  RunStatus step(double t_stop_s) override {
    for (;;) {
      const double remaining = t_stop_s - t_;
      const bool landing = dt_ >= remaining;
      double dt = landing ? remaining : dt_;
      double t_try = t_;
      if (stepper_.try_step(system_, z_, dz_, t_try, z_new_, dz_new_, dt) == odeint::success) {
        z0_.swap(z_);
        z_.swap(z_new_);
        dz0_.swap(dz_);
        dz_.swap(dz_new_);
        t0_ = t_;
        t_ = landing ? t_stop_s : t_try;
        if (!landing) dt_ = std::min(dt, max_step_);
        ++steps_;
        return RunStatus::ok;
      }
      dt_ = dt;
      if (dt_ < 1e-14 * (1.0 + std::abs(t_))) {
        message_ = fmt::format("step size underflow at t = {:.6g} s, dt = {:.3g} s", t_, dt_);
        return RunStatus::step_too_small;
      }
    }
  }

  void state_at(double t_s, std::span<double> z) const override {
    stepper_.stepper().calc_state(t_s, work_, z0_, dz0_, t0_, z_, dz_, t_);
    std::copy(work_.begin(), work_.end(), z.begin());
  }

  [[nodiscard]] double t() const noexcept override { return t_; }
  [[nodiscard]] double t_previous() const noexcept override { return t0_; }
  [[nodiscard]] std::span<const double> state() const noexcept override { return z_; }

 private:
  OdeintSystem system_;
  double max_step_;
  double dt_;  // the next trial step
  Controlled stepper_;
  State z_, dz_, z0_, dz0_, z_new_, dz_new_;
  mutable State work_;
  double t_ = 0.0, t0_ = 0.0;
};

}  // namespace

std::unique_ptr<Integrator> make_dopri5(const OdeSystem& system, const IntegratorSettings& settings,
                                        std::span<const double> scale) {
  return std::make_unique<Dopri5>(system, settings, scale);
}

}  // namespace cats::integrators
