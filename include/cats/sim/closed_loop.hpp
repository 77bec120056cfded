#pragma once
// The closed loop as one right-hand side: z = [plant state, controller memory].
// Continuous control: rhs() integrates the controller's memory with the plant. Sampled control:
// between samples the plant runs under the held command, which is not part of the loop but of the
// sampled loop's own explicit state (SampledLoopState, sampling.hpp), given to rhs_held().
#include <span>
#include <vector>

#include "cats/control/controller.hpp"
#include "cats/plant/plant.hpp"
#include "cats/sim/faults.hpp"
#include "cats/signal.hpp"

namespace cats {

enum class ControlMode { continuous, sampled };

// The reference at t_s with its derivatives up to `order` (the rest 0).
[[nodiscard]] inline Reference reference_at(const Signal& reference_m, double t_s, int order = 3) noexcept {
  const SignalValue r = reference_m.eval(t_s, order);
  return {r.value, r.d1, r.d2, r.d3};
}

class ClosedLoop {
 public:
  ClosedLoop(const Plant& plant, const Controller& controller, const Signal& reference_m, double command_limit_v)
      : plant_(plant),
        controller_(controller),
        reference_(reference_m),
        limit_v_(command_limit_v),
        reference_order_(controller.reference_derivatives()) {}

  [[nodiscard]] std::size_t size() const noexcept { return plant_.state_size() + controller_.state_size(); }
  [[nodiscard]] std::size_t plant_size() const noexcept { return plant_.state_size(); }

  [[nodiscard]] std::span<const double> plant_part(std::span<const double> z) const noexcept {
    return z.first(plant_.state_size());
  }
  [[nodiscard]] std::span<const double> controller_part(std::span<const double> z) const noexcept {
    return z.subspan(plant_.state_size(), controller_.state_size());
  }

  void initial_state(std::span<double> z) const noexcept;
  void state_scale(std::span<double> scale) const noexcept;

  // Continuous control: the command the valve receives at (t, z), the controller's limited output.
  [[nodiscard]] double applied_command(double t_s, std::span<const double> z) const noexcept;

  // Continuous control: the limited command the controller gives at (t, z), before valve faults.
  [[nodiscard]] double controller_command(double t_s, std::span<const double> z) const noexcept;

  // Faults (faults.hpp): the closed loop reads their state, which simulate() owns and updates at
  // the instants it stops at. Null: none (the loop is then exactly the fault-free one).
  void attach_faults(const FaultRuntime* faults) noexcept { faults_ = faults; }
  [[nodiscard]] const FaultRuntime* faults() const noexcept { return faults_; }
  // What the controller sees in continuous mode, and what the valve receives for command u_v.
  [[nodiscard]] Measurement sensed(double t_s, const Measurement& y) const noexcept {
    return faults_ != nullptr ? faults_->sensed(t_s, y) : y;
  }
  [[nodiscard]] double received(double u_v) const noexcept { return faults_ != nullptr ? faults_->received(u_v) : u_v; }
  // What plant-side faults change at t (nominal without), and the load torque the plant then has.
  [[nodiscard]] PlantCondition plant_condition(double t_s) const noexcept {
    return faults_ != nullptr && faults_->changes_plant() ? faults_->condition(t_s) : PlantCondition{};
  }
  [[nodiscard]] double load_torque_nm(double t_s) const noexcept {
    return faults_ != nullptr && faults_->changes_plant() ? plant_.conditioned_load_torque_nm(t_s, faults_->condition(t_s))
                                                          : plant_.load_torque_nm(t_s);
  }
  // The plant's dx/dt under the plant-side faults active at t (the plain derivative without).
  void plant_derivative(double t_s, std::span<const double> x, double u_v, std::span<double> dx) const noexcept;

  // Continuous control: dz/dt.
  void rhs(double t_s, std::span<const double> z, std::span<double> dz) const noexcept;

  // Sampled control between samples: the plant under the held command, the controller memory frozen.
  void rhs_held(double t_s, std::span<const double> z, double held_u_v, std::span<double> dz) const noexcept;

  // Boost.Odeint system signature (continuous control).
  void operator()(const std::vector<double>& z, std::vector<double>& dz, double t_s) const noexcept {
    rhs(t_s, z, dz);
  }

  [[nodiscard]] const Plant& plant() const noexcept { return plant_; }
  [[nodiscard]] const Controller& controller() const noexcept { return controller_; }
  [[nodiscard]] const Signal& reference() const noexcept { return reference_; }
  [[nodiscard]] double command_limit_v() const noexcept { return limit_v_; }

 private:
  const Plant& plant_;
  const Controller& controller_;
  const Signal& reference_;
  double limit_v_;
  int reference_order_;  // the reference derivatives the controller reads
  const FaultRuntime* faults_ = nullptr;
};

}  // namespace cats
