// 03: a controller of your own, run by the unchanged simulator.
//
// PositionVelocityP is a proportional position controller with velocity feedback,
//   u = kp·(x_d − x1) + kv·(ẋ_d − v),
// the PID of eq. (29) without its integral. It has no memory, so state_size() is 0; a
// controller with memory declares its states and rates instead (see cats::Pid). Compare its
// errors with those of the PID in example 02.
#include <array>
#include <cstdio>
#include <string_view>

#include "cats/control/controller.hpp"
#include "cats/plant/reduced.hpp"
#include "cats/run.hpp"
#include "cats/sim/metrics.hpp"
#include "cats/sim/simulate.hpp"

namespace {

class PositionVelocityP final : public cats::Controller {
 public:
  static constexpr std::array<std::string_view, 1> kSignalNames{"u_position_v"};

  PositionVelocityP(double kp_v_per_m, double kv_v_s_per_m) : kp_(kp_v_per_m), kv_(kv_v_s_per_m) {}

  [[nodiscard]] std::string_view name() const noexcept override { return "position_velocity_p"; }
  [[nodiscard]] std::size_t state_size() const noexcept override { return 0; }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override { return {}; }
  void initial_state(std::span<double> /*xc*/) const noexcept override {}
  void state_scale(std::span<double> /*scale*/) const noexcept override {}

  [[nodiscard]] double command(std::span<const double> /*xc*/, const cats::Measurement& y,
                               const cats::Reference& r) const noexcept override {
    return kp_ * (r.x_m - y.x_m) + kv_ * (r.v_mps - y.v_mps);
  }
  void derivative(std::span<const double> /*xc*/, const cats::Measurement& /*y*/, const cats::Reference& /*r*/,
                  double /*u_applied_v*/, std::span<double> /*dxc*/) const noexcept override {}

  // Optional: internal signals become trajectory columns after the simulator's own.
  [[nodiscard]] std::span<const std::string_view> signal_names() const noexcept override { return kSignalNames; }
  void signals(std::span<const double> /*xc*/, const cats::Measurement& y, const cats::Reference& r,
               std::span<double> out) const noexcept override {
    out[0] = kp_ * (r.x_m - y.x_m);
  }

 private:
  double kp_;
  double kv_;
};

}  // namespace

int main() {
  // Table 1 plant under the eq. (28) load, regulated to x_d = 0, as in the paper's test.
  const cats::ReducedPlant plant(cats::ReducedParams{}, cats::ReducedInitialState{}, cats::Signal::paper_load(), 5.0);
  const PositionVelocityP controller(2000.0, 100.0);  // the PID's kp and kd
  cats::SimulationSettings settings;
  settings.duration_s = 5.0;

  const cats::SimulationResult result = cats::simulate(plant, controller, cats::Signal::constant(0.0), settings);
  if (!result.complete) {
    std::fprintf(stderr, "run stopped: %s\n", result.error.c_str());
    return 1;
  }
  const cats::Metrics metrics = cats::compute_metrics(result.trajectory, cats::kBaseColumns, settings);
  std::printf("%s on the reduced plant, %.1f s, %zu steps\n", std::string(controller.name()).c_str(),
              result.end_time_s, result.steps);
  for (const auto& [name, value] : metrics) std::printf("  %-32s %.6g\n", name.c_str(), value);
  return 0;
}
