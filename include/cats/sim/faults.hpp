#pragma once
// Faults scheduled in a scenario's [[fault]] tables (docs/faults.md): a sensor (x, v, p1, p2),
// the servo valve, the hydraulics or the load misbehaving over [start_s, end_s). Sensor faults
// change what the controller sees (the Measurement, after the sampled mode's sensor chain); valve
// command faults change the limited command the plant receives (in sampled mode: the held
// command, after DAC and delay); plant-side faults (hydraulics, spool bandwidth, load) change the
// plant itself, through the PlantCondition its derivative is given (condition()).
// Several faults may overlap: those on one signal are applied in file order, each to what the
// ones before it deliver. Every onset and end is a breakpoint of the integrator (the right-hand
// side changes there), and whether a fault is active changes only at those instants, so that no
// step straddles one. Random faults (dropout, noise burst, spikes) draw from a counter-based
// generator keyed by (scenario seed, fault index, sample index): no state, no order dependence.
// After construction nothing here allocates or throws.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cats/plant/plant.hpp"
#include "cats/sim/sink.hpp"

namespace cats {

class ClosedLoop;
enum class ControlMode;

enum class FaultKind {
  // sensors
  stuck,        // holds the value at onset
  bias,         // + offset
  drift,        // + rate·(t − start)
  gain,         // × factor
  dropout,      // with a per-sample probability, the sample is lost: hold the last value or read 0
  noise_burst,  // + σ·N(0, 1) per sample
  spikes,       // ± amplitude at a rate (Poisson), one sample each
  // servo valve command
  stuck_spool,  // u held at its value at onset
  null_shift,   // u + offset
  dead_zone,    // sign(u)·max(|u| − band, 0)
  gain_loss,    // u × factor
  broken_wire,  // u = fail_safe_v
  // servo valve dynamics (the rig's spool)
  spool_bandwidth,  // natural frequency × factor
  // hydraulics
  supply_sag,    // Ps falls linearly to supply_pressure_pa over ramp_s, stays there
  leakage,       // internal leakage × factor
  air,           // entrained air fraction set to air_fraction (rig)
  relief_stuck,  // the passive side's relief valve fully open or closed (rig)
  // load
  load_step,  // + torque_nm on the drive box
  impacts,    // a train of half-sine torque pulses at Poisson arrivals
};
inline constexpr FaultKind kLastFaultKind = FaultKind::impacts;
enum class FaultTarget { x, v, p1, p2, valve, plant, load };

[[nodiscard]] std::string_view fault_kind_name(FaultKind kind) noexcept;
[[nodiscard]] std::string_view fault_target_name(FaultTarget target) noexcept;
// Kinds that change the valve's command (stuck_spool … broken_wire).
[[nodiscard]] bool is_valve_fault(FaultKind kind) noexcept;
// Kinds on a sensor (target x, v, p1 or p2); every other kind has one target, fixed_target().
[[nodiscard]] bool is_sensor_fault(FaultKind kind) noexcept;
[[nodiscard]] FaultTarget fixed_target(FaultKind kind) noexcept;
// Kinds that change the plant (spool bandwidth, hydraulics, load), and the PlantConditionBit
// (plant.hpp) each needs the plant to support; 0 for the others.
[[nodiscard]] unsigned plant_condition_bit(FaultKind kind) noexcept;
// Kinds that draw random numbers per sample: sampled mode only.
[[nodiscard]] bool needs_samples(FaultKind kind) noexcept;
// The SI unit suffix of a target's values: "m", "mps", "pa", "v".
[[nodiscard]] std::string_view fault_target_unit(FaultTarget target) noexcept;

// The most faults a scenario may have: trajectory.csv's faults_active is a bitmask written as a
// number, exact in a double up to 2^53.
inline constexpr std::size_t kMaxFaults = 32;
// The most impacts one `impacts` fault may expect (rate_hz × its active time within the run):
// each pulse is two breakpoints, where the integrator restarts. Our limit.
inline constexpr double kMaxExpectedImpacts = 1e5;
// Drawn impacts are stored up to twice that (a Poisson count beyond it is out of reach).
inline constexpr std::size_t kMaxDrawnImpacts = 200000;

struct Fault {
  FaultKind kind = FaultKind::bias;
  FaultTarget target = FaultTarget::x;
  double start_s = 0.0;
  double end_s = std::numeric_limits<double>::infinity();  // +∞: open-ended
  // The kind's size: bias/null_shift offset, drift rate (unit/s), gain/gain_loss factor, noise σ,
  // spike amplitude, dead-zone half band (V), broken wire's fail-safe command (V).
  double value = 0.0;
  double probability = 0.0;  // dropout: per sample
  double rate_hz = 0.0;      // spikes, impacts: mean rate
  bool hold_last = true;     // dropout: hold the last value delivered (true) or read 0
  // supply_sag: value is the supply pressure reached (Pa), ramp_s the time to reach it (0: a step).
  double ramp_s = 0.0;
  bool relief_open = true;  // relief_stuck: fully open (true) or closed
  // load_step: value is the torque (N·m). impacts: each pulse A·sin(π(t − t_k)/width_s) over
  // [t_k, t_k + width_s], |A| uniform in [amplitude_min_nm, amplitude_max_nm], sign as `sign`.
  double width_s = 0.0;
  double amplitude_min_nm = 0.0;
  double amplitude_max_nm = 0.0;
  int sign = 0;  // impacts: +1, −1, or 0 (each pulse's sign at random, ±1 with probability ½)
};

// Where faults are to run: the control mode, the plant (its name for messages, "" if unknown,
// and its Plant::supported_conditions()), and the run's length (impacts are counted over it).
struct FaultSetting {
  ControlMode mode;
  std::string_view plant_model;
  unsigned plant_conditions = 0;
  double duration_s = std::numeric_limits<double>::infinity();
};

// Why these faults cannot run in this setting, or "" (the loader reports the same with file and
// line; simulate() throws std::invalid_argument with it). A plant-side fault the plant cannot
// represent is one, naming the fault and the plant.
[[nodiscard]] std::string fault_problem(std::span<const Fault> faults, const FaultSetting& setting);

// Counter-based randomness: a uniform on [0, 1) from (seed, fault, sample, stream), by the
// SplitMix64 finaliser applied to their combination. Same arguments, same number, anywhere.
[[nodiscard]] double fault_uniform(std::uint64_t seed, std::uint64_t fault, std::uint64_t sample,
                                   std::uint64_t stream) noexcept;

// The faults of one run and their memory (held values, which are active). simulate() owns it;
// the closed loop reads it (const) in its right-hand side.
class FaultRuntime {
 public:
  // sample_period_s: 0 in continuous mode. duration_s: the run's length, over which an impacts
  // fault without an end draws its pulses (all drawn here, at construction).
  FaultRuntime(std::vector<Fault> faults, std::uint64_t seed, double sample_period_s,
               double duration_s = std::numeric_limits<double>::infinity());

  [[nodiscard]] std::span<const Fault> faults() const noexcept { return faults_; }
  // Every onset and finite end after t = 0, the end of each supply sag's ramp, and each impact
  // pulse's start and end: every instant where the right-hand side jumps or kinks.
  [[nodiscard]] std::vector<double> breakpoints_s() const;

  // Plant-side faults: whether there are any, and the plant's condition at t (with the faults
  // active since the last begin_instant). Overlapping: leakage and spool factors multiply,
  // torques add; for the supply, air and relief the later fault in file order wins.
  [[nodiscard]] bool changes_plant() const noexcept { return changes_plant_; }
  [[nodiscard]] PlantCondition condition(double t_s) const noexcept;
  // One pulse of an impacts fault: its start (s) and signed amplitude (N·m).
  struct Impact {
    double start_s;
    double amplitude_nm;
  };
  // Fault i's impact pulses, in time order (empty for other kinds).
  [[nodiscard]] std::span<const Impact> impacts(std::size_t i) const noexcept;
  // Fault i's impact torque at t (the sum of its pulses covering t), whether it is active or not.
  [[nodiscard]] double impact_torque_nm(std::size_t i, double t_s) const noexcept;

  // At each instant the simulator stops at, before the sample: which faults are active at t
  // (start ≤ t + eps < end), and the values that stuck faults hold from an onset at t. z is
  // the closed-loop state, held_u_v the sampled loop's held command (null: continuous).
  void begin_instant(double t_s, double eps_s, const ClosedLoop& loop, std::span<const double> z,
                     const double* held_u_v) noexcept;

  // Continuous mode: the controller's measurement with the active sensor faults.
  [[nodiscard]] Measurement sensed(double t_s, const Measurement& y) const noexcept;
  // Sampled mode, once per sample: the sample with the active sensor faults; v_after_chain:
  // apply the v faults (false while the velocity is still to be differentiated from x).
  void sense_sample(double t_s, Measurement& y, bool x_p_channels, bool v_channel) noexcept;
  // Called once after each sample's sense_sample calls (advances the sample counter).
  void end_sample() noexcept { ++sample_; }
  // The command the plant receives for the limited (sampled: held) command u_v.
  [[nodiscard]] double received(double u_v) const noexcept;

  // Bit i set while fault i is active.
  [[nodiscard]] std::uint64_t active_mask() const noexcept { return mask_; }

 private:
  [[nodiscard]] double apply_continuous(std::size_t i, double t_s, double in) const noexcept;
  std::vector<Fault> faults_;
  std::uint64_t seed_;
  double ts_;
  std::vector<double> held_;   // stuck, stuck_spool: the value held; dropout: the last delivered
  std::vector<char> captured_;  // stuck in sampled mode: the onset sample has set held_
  std::vector<Impact> impacts_;  // every impacts fault's pulses, fault after fault
  std::vector<std::size_t> impacts_begin_;  // fault i's pulses: [impacts_begin_[i], impacts_begin_[i + 1])
  bool changes_plant_ = false;
  std::uint64_t mask_ = 0;
  std::uint64_t sample_ = 0;
};

// Per fault i, from the rows: fault<i>_max_abs_error_m, max |e| from its onset on, and
// fault<i>_recovery_s, the time from onset until |e| enters the spec's
// max_abs_error_after_settle_m and stays there to the run's end (0 if it never leaves; NaN if it
// is outside at the last row, or the spec has no such limit). Online, constant memory.
class FaultMetricsAccumulator final : public RowSink {
 public:
  FaultMetricsAccumulator(std::span<const Fault> faults, double error_limit_m);
  void begin(std::span<const std::string> columns, std::size_t expected_rows) override;
  void row(std::span<const double> values) noexcept override;
  void end(const RunEnd& /*how*/) override {}
  [[nodiscard]] std::vector<std::pair<std::string, double>> metrics() const;

 private:
  struct PerFault {
    double start_s;
    double max_abs_m = std::numeric_limits<double>::quiet_NaN();
    double inside_since_s = std::numeric_limits<double>::quiet_NaN();
    bool seen = false;
  };
  std::vector<PerFault> per_;
  double limit_m_;
  std::size_t t_col_ = 0, e_col_ = 0;
};

}  // namespace cats
