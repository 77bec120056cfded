#pragma once
// The plant interface: a pure right-hand side in Boost.Odeint's shape plus its sensors.
#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

namespace cats {

// What the sensors deliver to a controller. Nothing else of the plant (load torque, damping)
// ever reaches a controller.
struct Measurement {
  double t_s = 0.0;
  double x_m = 0.0;     // active cylinder displacement x1
  double v_mps = 0.0;   // active cylinder velocity x2
  double p1_pa = 0.0;   // active rod-less chamber pressure x3
  double p2_pa = 0.0;   // passive rod-less chamber pressure P2
};

// A plant: dx/dt = f(t, x, u). Implementations are immutable after construction; every
// member below is const, allocation-free and noexcept, so any integrator can call them
// from any thread.
class Plant {
 public:
  virtual ~Plant() = default;

  [[nodiscard]] virtual std::size_t state_size() const noexcept = 0;
  [[nodiscard]] virtual std::span<const std::string_view> state_names() const noexcept = 0;
  virtual void initial_state(std::span<double> x) const noexcept = 0;
  // Typical magnitude of each state, used to weigh the integrator's error control.
  virtual void state_scale(std::span<double> scale) const noexcept = 0;

  // dx/dt at (t, x) for valve command u_v (already limited to the valve's input range).
  virtual void derivative(double t_s, std::span<const double> x, double u_v,
                          std::span<double> dxdt) const noexcept = 0;

  // Ideal sensors at (t, x).
  [[nodiscard]] virtual Measurement measure(double t_s, std::span<const double> x) const noexcept = 0;

  // The true load torque acting on the drive box (logged, never shown to a controller).
  [[nodiscard]] virtual double load_torque_nm(double t_s) const noexcept = 0;

  // Times at which the right-hand side jumps or kinks by design (a valve switching, say): the
  // simulator stops there and restarts its integrator, as at a new sample. Called once per run.
  [[nodiscard]] virtual std::vector<double> breakpoints_s() const { return {}; }
  // Whether the plant's own dynamics are stiff (the rig's hose volumes, relief valve and seals):
  // [integrator] method = "auto" then runs it with CVODE whatever the controller (Controller::
  // stiff_loop(), docs/integrators.md). Default false.
  [[nodiscard]] virtual bool stiff() const noexcept { return false; }

  // True when x has left the region where the model means anything (beyond the check for
  // non-finite values, which the simulator does itself). Writes a short reason.
  [[nodiscard]] virtual bool diverged(std::span<const double> x, std::string_view& why) const noexcept = 0;
};

}  // namespace cats
