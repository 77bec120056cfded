#include "cats/sim/closed_loop.hpp"

namespace cats {

void ClosedLoop::initial_state(std::span<double> z) const noexcept {
  plant_.initial_state(z.first(plant_.state_size()));
  controller_.initial_state(z.subspan(plant_.state_size(), controller_.state_size()));
}

void ClosedLoop::state_scale(std::span<double> scale) const noexcept {
  plant_.state_scale(scale.first(plant_.state_size()));
  controller_.state_scale(scale.subspan(plant_.state_size(), controller_.state_size()));
}

double ClosedLoop::controller_command(double t_s, std::span<const double> z) const noexcept {
  const Measurement y = sensed(t_s, plant_.measure(t_s, plant_part(z)));
  return limit_command(controller_.command(controller_part(z), y, reference_at(reference_, t_s, reference_order_)), limit_v_);
}

double ClosedLoop::applied_command(double t_s, std::span<const double> z) const noexcept {
  return received(controller_command(t_s, z));
}

void ClosedLoop::rhs(double t_s, std::span<const double> z, std::span<double> dz) const noexcept {
  const std::size_t n = plant_.state_size();
  const std::size_t m = controller_.state_size();
  const auto xp = z.first(n);
  const Measurement y = sensed(t_s, plant_.measure(t_s, xp));
  const Reference r = reference_at(reference_, t_s, reference_order_);
  const double u_v = controller_.limited_command_and_derivative(z.subspan(n, m), y, r, limit_v_, dz.subspan(n, m));
  plant_derivative(t_s, xp, received(u_v), dz.first(n));
}

void ClosedLoop::rhs_held(double t_s, std::span<const double> z, double held_u_v, std::span<double> dz) const noexcept {
  const std::size_t n = plant_.state_size();
  for (double& d : dz.subspan(n, controller_.state_size())) d = 0.0;
  plant_derivative(t_s, z.first(n), received(held_u_v), dz.first(n));
}

void ClosedLoop::plant_derivative(double t_s, std::span<const double> x, double u_v, std::span<double> dx) const noexcept {
  if (faults_ != nullptr && faults_->changes_plant()) {
    plant_.conditioned_derivative(t_s, x, u_v, faults_->condition(t_s), dx);
  } else {
    plant_.derivative(t_s, x, u_v, dx);
  }
}

}  // namespace cats
