// [safety]: the safety net of a sampled controller (docs/safety.md, include/cats/sim/safety.hpp).
// Off by default; read after [plant] (the pressure range) and [control] (the mode).
#include <fmt/format.h>

#include "cats/sim/safety.hpp"
#include "../sections.hpp"

namespace cats::detail {

void parse_safety_section(Section& sec, Scenario& sc) {
  SafetySettings& s = sc.sim.safety;
  s.enabled = sec.boolean("enabled", s.enabled, {"check the sensors and switch to the fail-safe on a trip (sampled mode)"});
  s.fail_safe = sec.choice("fail_safe", std::string(fail_safe_name(s.fail_safe)), {"hold", "zero"},
                           {"after a trip: zero = 0 V; hold = position loop on x (0 V if x tripped)"}) == "hold"
                    ? FailSafe::hold
                    : FailSafe::zero;
  // Plausible ranges (ours, docs/safety.md): x within ± half the rig's 400 mm stroke (section 4),
  // v within ±0.5 m/s (five times the 0.1 m/s of PID's limit cycle on paper-plc.toml), pressures
  // within [Pt − margin, Ps + margin].
  const double x_range = sec.number("x_range_m", s.max[0], Range::positive(10.0), {"|x| at most this", "m"});
  const double v_range = sec.number("v_range_mps", s.max[1], Range::positive(100.0), {"|v| at most this", "m/s"});
  const double margin =
      sec.number("pressure_margin_pa", 2e6, Range::non_negative(kMaxPressure_pa), {"p1, p2 within [Pt - margin, Ps + margin]", "Pa"});
  s.min = {-x_range, -v_range, sc.reduced.tank_pressure_pa - margin, sc.reduced.tank_pressure_pa - margin};
  s.max = {x_range, v_range, sc.reduced.supply_pressure_pa + margin, sc.reduced.supply_pressure_pa + margin};
  s.max_rate[0] = sec.number("max_rate_x_mps", s.max_rate[0], Range::positive(1e3), {"|Δx|/Ts at most this", "m/s"});
  s.max_rate[1] = sec.number("max_rate_v_mps2", s.max_rate[1], Range::positive(1e6), {"|Δv|/Ts at most this", "m/s²"});
  s.max_rate[2] = sec.number("max_rate_p1_pa_per_s", s.max_rate[2], Range::positive(1e15), {"|Δp1|/Ts at most this", "Pa/s"});
  s.max_rate[3] = sec.number("max_rate_p2_pa_per_s", s.max_rate[3], Range::positive(1e15), {"|Δp2|/Ts at most this", "Pa/s"});
  const char* units[kSafetySensors] = {"m", "mps", "pa", "pa"};
  const double band_bound[kSafetySensors] = {10.0, 100.0, kMaxPressure_pa, kMaxPressure_pa};
  // A velocity differentiated from the quantised x repeats whenever x does (a held position):
  // its stuck check is off by default, x's own checks cover it.
  if (sc.sim.sampling.sensors.velocity_source == VelocitySource::differentiated) s.stuck_samples[1] = 0;
  for (std::size_t i = 0; i < kSafetySensors; ++i) {
    const std::string name(kSafetySensorNames[i]);
    s.stuck_samples[i] = static_cast<int>(sec.integer("stuck_samples_" + name, s.stuck_samples[i], 0, 1000000000,
                                                      {"stuck after this many repeats in a row; 0: off"}));
    s.stuck_band[i] = sec.number(fmt::format("stuck_band_{}_{}", name, units[i]), s.stuck_band[i],
                                 Range::non_negative(band_bound[i]), {"a repeat: |Δ| at most this (0: bit-identical)", units[i]});
  }
  s.stuck_min_command_v = sec.number("stuck_min_command_v", s.stuck_min_command_v, Range::non_negative(sc.sim.command_limit_v),
                                     {"a repeat counts only while the previous |u| >= this", "V"});
  s.hold_kp_v_per_m = sec.number("hold_kp_v_per_m", s.hold_kp_v_per_m, Range::non_negative(1e7), {"hold: position gain", "V/m"});
  s.hold_kd_v_s_per_m =
      sec.number("hold_kd_v_s_per_m", s.hold_kd_v_s_per_m, Range::non_negative(1e7), {"hold: velocity gain (needs v)", "V·s/m"});
  if (s.enabled && sc.sim.mode != ControlMode::sampled) {
    sec.fail("enabled", "expected false in continuous mode (the net checks the PLC's samples: set control.mode = \"sampled\"), got true");
  }
}

}  // namespace cats::detail
