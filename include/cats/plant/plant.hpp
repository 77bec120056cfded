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

// The passive side's relief valve as a plant-side fault leaves it (PlantCondition).
enum class ReliefState { normal, stuck_open, stuck_closed };

// What plant-side faults (docs/faults.md, FaultRuntime::condition) change at an instant; the
// default is the nominal plant, no change. A plant reads only what it supports
// (Plant::supported_conditions()); fault_problem() refuses the rest before a run.
struct PlantCondition {
  // Supply pressure Ps' = Ps + supply_weight·(supply_target_pa − Ps): 0 is the nominal Ps.
  double supply_weight = 0.0;
  double supply_target_pa = 0.0;
  double leakage_factor = 1.0;          // × the internal leakage coefficient
  double air_fraction = -1.0;           // entrained air by volume at 1 atm; < 0: the plant's own
  ReliefState relief = ReliefState::normal;
  double spool_bandwidth_factor = 1.0;  // × the servo spool's natural frequency
  // Added to the load torque, in the sense of load_torque_nm(): + resists the active cylinders.
  double extra_load_torque_nm = 0.0;
};

// Bits of Plant::supported_conditions(): which fields of PlantCondition the plant can represent.
enum PlantConditionBit : unsigned {
  kConditionSupply = 1U << 0,
  kConditionLeakage = 1U << 1,
  kConditionAir = 1U << 2,
  kConditionRelief = 1U << 3,
  kConditionSpoolBandwidth = 1U << 4,
  kConditionLoad = 1U << 5,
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
  // The same under a plant-side fault condition. The default ignores it (a plant that supports
  // none: supported_conditions() is 0, and fault_problem() refuses every plant-side fault on it).
  virtual void conditioned_derivative(double t_s, std::span<const double> x, double u_v, const PlantCondition& /*c*/,
                                      std::span<double> dxdt) const noexcept {
    derivative(t_s, x, u_v, dxdt);
  }
  // PlantConditionBit flags: what conditioned_derivative() represents. Default none.
  [[nodiscard]] virtual unsigned supported_conditions() const noexcept { return 0; }

  // Ideal sensors at (t, x).
  [[nodiscard]] virtual Measurement measure(double t_s, std::span<const double> x) const noexcept = 0;

  // The true load torque acting on the drive box (logged, never shown to a controller).
  [[nodiscard]] virtual double load_torque_nm(double t_s) const noexcept = 0;
  // The same with a load fault's extra torque (PlantCondition::extra_load_torque_nm), in the
  // sense of the design load: what trajectory.csv logs while a load fault is active.
  [[nodiscard]] virtual double conditioned_load_torque_nm(double t_s, const PlantCondition& c) const noexcept {
    return c.extra_load_torque_nm != 0.0 ? load_torque_nm(t_s) + c.extra_load_torque_nm : load_torque_nm(t_s);
  }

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
