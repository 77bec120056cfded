#pragma once
// The safety net of a deployed (sampled) controller, [safety] in a scenario (docs/safety.md).
// Per sample, between the sensed (faulty) sample and the controller, it checks each sensor
// s ∈ {x, v, p1, p2}:
//   range   y_k outside [min_s, max_s]
//   rate    |y_k − y_{k−1}| > max_rate_s·Ts                         (from the second sample on)
//   stuck   |y_k − y_{k−1}| ≤ band_s on N_s consecutive samples (N_s = 0: off), counting only
//           samples at which the previous command satisfied |u_{k−1}| ≥ stuck_min_command_v
// The first check that fails trips the net, latched to the end of the run (a real net needs an
// operator's reset), and from that sample on the controller's memory is frozen (its adaptation,
// observer and integrals stop) and the command is the fail-safe one:
//   zero   u = 0 V: the valve centres and the cylinders lock hydraulically
//   hold   u = kp·(x_d − x_k) + kd·(ẋ_d − v_k), a position loop that needs no pressure sensor
//          (kd = 0, the default: no velocity either); if the tripped check is on x, hold
//          cannot trust x and commands 0 V as zero does
// Off by default (enabled = false): the loop is then exactly the one without a net.
// Nothing here allocates or throws; the state is the sampled loop's (SampledLoopState).
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string_view>

#include "cats/plant/plant.hpp"

namespace cats {

struct Reference;

enum class FailSafe { hold, zero };
[[nodiscard]] std::string_view fail_safe_name(FailSafe f) noexcept;

// The sensors the net checks, in this order (the index into the arrays below).
inline constexpr std::size_t kSafetySensors = 4;  // x, v, p1, p2
inline constexpr std::array<std::string_view, kSafetySensors> kSafetySensorNames = {"x", "v", "p1", "p2"};

enum class SafetyCheck { none = 0, range = 1, rate = 2, stuck = 3 };
[[nodiscard]] std::string_view safety_check_name(SafetyCheck c) noexcept;

// The trip code logged in trajectory.csv's safety_tripped and metrics.json's safety_trip_code:
// 0 while nothing tripped, else 1 + 4·(check − 1) + sensor:
//   1–4 range x, v, p1, p2;  5–8 rate x, v, p1, p2;  9–12 stuck x, v, p1, p2.
[[nodiscard]] constexpr int safety_trip_code(SafetyCheck check, std::size_t sensor) noexcept {
  return check == SafetyCheck::none ? 0 : 1 + 4 * (static_cast<int>(check) - 1) + static_cast<int>(sensor);
}

struct SafetySettings {
  bool enabled = false;
  // Plausible range per sensor, SI units (m, m/s, Pa, Pa). The loader sets the pressure range
  // from the plant: [Pt − margin, Ps + margin]. Defaults: docs/safety.md (ours).
  std::array<double, kSafetySensors> min = {-0.2, -0.5, -2e6, -2e6};
  std::array<double, kSafetySensors> max = {0.2, 0.5, 2.7e7, 2.7e7};
  // Largest plausible rate of change per sensor: m/s, m/s², Pa/s, Pa/s (ours, docs/safety.md).
  std::array<double, kSafetySensors> max_rate = {0.5, 200.0, 5e9, 5e9};
  // Stuck: this many consecutive samples within the band (0: the check is off). Off on x (a held
  // position legitimately repeats on a quantised encoder) and on p2 (the relief valve holds P2:
  // on the reduced plant it is exactly constant); the loader turns v's off for a differentiated v.
  std::array<int, kSafetySensors> stuck_samples = {0, 50, 50, 0};
  std::array<double, kSafetySensors> stuck_band = {0.0, 0.0, 0.0, 0.0};
  double stuck_min_command_v = 0.0;
  FailSafe fail_safe = FailSafe::zero;  // docs/safety.md: why zero, not hold
  double hold_kp_v_per_m = 500.0;
  double hold_kd_v_s_per_m = 0.0;
};

// What the net remembers between samples (owned by the sampled loop).
struct SafetyState {
  std::array<double, kSafetySensors> last{};
  std::array<int, kSafetySensors> stuck_count{};
  double last_u_v = 0.0;     // the previous sample's limited command
  bool primed = false;       // a previous sample exists
  bool tripped = false;
  int code = 0;              // safety_trip_code of the check that tripped
  double trip_s = std::numeric_limits<double>::quiet_NaN();
};

// The values of one sample, in kSafetySensorNames order.
[[nodiscard]] inline std::array<double, kSafetySensors> safety_values(const Measurement& y) noexcept {
  return {y.x_m, y.v_mps, y.p1_pa, y.p2_pa};
}

class SafetyNet {
 public:
  SafetyNet(const SafetySettings& settings, double period_s) noexcept : s_(settings), ts_(period_s) {}
  [[nodiscard]] const SafetySettings& settings() const noexcept { return s_; }

  // Checks the sample y at t_s (unless already tripped) and updates the state; true once tripped.
  bool check(SafetyState& state, double t_s, const Measurement& y) const noexcept;
  // The fail-safe command (limited to ±limit_v) for the sample y after a trip.
  [[nodiscard]] double fail_safe_command(const SafetyState& state, const Measurement& y, const Reference& r,
                                         double limit_v) const noexcept;
  // Records the limited command of the sample (the stuck check's excitation condition).
  static void record_command(SafetyState& state, double u_v) noexcept { state.last_u_v = u_v; }

 private:
  SafetySettings s_;
  double ts_;
};

}  // namespace cats
