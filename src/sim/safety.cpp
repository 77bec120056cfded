#include "cats/sim/safety.hpp"

#include <cmath>

#include "cats/control/controller.hpp"

namespace cats {

std::string_view fail_safe_name(FailSafe f) noexcept { return f == FailSafe::zero ? "zero" : "hold"; }

std::string_view safety_check_name(SafetyCheck c) noexcept {
  switch (c) {
    case SafetyCheck::range: return "range";
    case SafetyCheck::rate: return "rate";
    case SafetyCheck::stuck: return "stuck";
    default: return "none";
  }
}

bool SafetyNet::check(SafetyState& state, double t_s, const Measurement& y) const noexcept {
  if (state.tripped) return true;
  const std::array<double, kSafetySensors> v = safety_values(y);
  const bool excited = std::fabs(state.last_u_v) >= s_.stuck_min_command_v;
  SafetyCheck failed = SafetyCheck::none;
  std::size_t which = 0;
  auto fail = [&](SafetyCheck c, std::size_t i) {
    if (failed == SafetyCheck::none) {
      failed = c;
      which = i;
    }
  };
  for (std::size_t i = 0; i < kSafetySensors; ++i) {
    // !(inside) so that a NaN sample fails the range check.
    if (!(v[i] >= s_.min[i] && v[i] <= s_.max[i])) fail(SafetyCheck::range, i);
  }
  if (state.primed) {
    for (std::size_t i = 0; i < kSafetySensors; ++i) {
      const double step = std::fabs(v[i] - state.last[i]);
      if (step > s_.max_rate[i] * ts_) fail(SafetyCheck::rate, i);
      if (s_.stuck_samples[i] > 0) {
        state.stuck_count[i] = step <= s_.stuck_band[i] && excited ? state.stuck_count[i] + 1 : 0;
        if (state.stuck_count[i] >= s_.stuck_samples[i]) fail(SafetyCheck::stuck, i);
      }
    }
  }
  state.last = v;
  state.primed = true;
  if (failed != SafetyCheck::none) {
    state.tripped = true;
    state.code = safety_trip_code(failed, which);
    state.trip_s = t_s;
  }
  return state.tripped;
}

double SafetyNet::fail_safe_command(const SafetyState& state, const Measurement& y, const Reference& r,
                                    double limit_v) const noexcept {
  // The x checks' codes: 1 (range), 5 (rate), 9 (stuck): hold cannot trust x then.
  const bool x_failed = (state.code - 1) % 4 == 0;
  if (s_.fail_safe == FailSafe::zero || x_failed) return 0.0;
  const bool v_failed = (state.code - 1) % 4 == 1;
  double u = s_.hold_kp_v_per_m * (r.x_m - y.x_m);
  if (!v_failed && s_.hold_kd_v_s_per_m != 0.0) u += s_.hold_kd_v_s_per_m * (r.v_mps - y.v_mps);
  return limit_command(u, limit_v);
}

}  // namespace cats
