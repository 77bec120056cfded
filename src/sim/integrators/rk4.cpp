// Classical RK4 in equal steps no longer than step_s that end exactly on each stop time, with the
// cubic Hermite interpolant as dense output. The derivative at a step's end is the next step's
// first stage, so the interpolant costs no extra evaluation (4 per step, as without it).
#include <algorithm>
#include <cmath>

#include <boost/numeric/odeint.hpp>

#include "integrators.hpp"

namespace cats::integrators {
namespace {

class Rk4 final : public Integrator {
 public:
  Rk4(const OdeSystem& system, const IntegratorSettings& s)
      : system_{&system}, h_(s.step_s), z_(system.size()), dz_(system.size()), z0_(system.size()), dz0_(system.size()) {}

  RunStatus restart(double t_s, std::span<const double> z) override {
    std::copy(z.begin(), z.end(), z_.begin());
    t_ = t0_ = t_s;
    system_.system->rhs(t_, z_, dz_);
    segment_end_ = t_s;  // no segment yet
    return RunStatus::ok;
  }

  RunStatus step(double t_stop_s) override {
    if (t_stop_s != segment_end_ || index_ == count_) {
      // A new segment: equal steps from here that end exactly on t_stop_s.
      segment_start_ = t_;
      segment_end_ = t_stop_s;
      const double span = t_stop_s - t_;
      count_ = static_cast<std::size_t>(std::max(1.0, std::ceil(span / h_ * (1.0 - 1e-9))));
      dt_ = span / static_cast<double>(count_);
      index_ = 0;
    }
    z0_.swap(z_);
    dz0_.swap(dz_);
    t0_ = t_;
    stepper_.do_step(system_, z0_, dz0_, t0_, z_, dt_);
    ++index_;
    t_ = index_ == count_ ? segment_end_ : segment_start_ + static_cast<double>(index_) * dt_;
    system_.system->rhs(t_, z_, dz_);
    ++steps_;
    return RunStatus::ok;
  }

  void state_at(double t_s, std::span<double> z) const override {
    const double h = t_ - t0_;
    const double th = (t_s - t0_) / h;
    const double w = 1.0 - th;
    const double h00 = (1.0 + 2.0 * th) * w * w;
    const double h10 = th * w * w * h;
    const double h01 = th * th * (3.0 - 2.0 * th);
    const double h11 = -th * th * w * h;
    for (std::size_t i = 0; i < z.size(); ++i) z[i] = h00 * z0_[i] + h10 * dz0_[i] + h01 * z_[i] + h11 * dz_[i];
  }

  [[nodiscard]] double t() const noexcept override { return t_; }
  [[nodiscard]] double t_previous() const noexcept override { return t0_; }
  [[nodiscard]] std::span<const double> state() const noexcept override { return z_; }

 private:
  OdeintSystem system_;
  double h_;
  State z_, dz_, z0_, dz0_;
  double t_ = 0.0, t0_ = 0.0;
  double segment_start_ = 0.0, segment_end_ = 0.0, dt_ = 0.0;
  std::size_t count_ = 0, index_ = 0;
  boost::numeric::odeint::runge_kutta4<State> stepper_;
};

}  // namespace

std::unique_ptr<Integrator> make_rk4(const OdeSystem& system, const IntegratorSettings& settings) {
  return std::make_unique<Rk4>(system, settings);
}

}  // namespace cats::integrators
