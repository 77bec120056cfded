// [initial] and [sensors]: the plant's state at t = 0 and what sampled mode's sensors see, each
// checked against Table 1 ([plant], read before them).
#include <fmt/format.h>

#include "cats/names.hpp"
#include "../sections.hpp"

namespace cats::detail {

void parse_initial_section(Section& init, Scenario& sc) {
  const ReducedParams& p = sc.reduced;
  sc.initial.x_m = init.number("x_m", 0.0, Range::symmetric(10.0));
  sc.initial.v_mps = init.number("v_mps", 0.0, Range::symmetric(100.0));
  sc.initial.p1_pa = init.number("p1_pa", p.passive_pressure_pa, Range::non_negative(kMaxPressure_pa));
  if (sc.initial.p1_pa < p.tank_pressure_pa || sc.initial.p1_pa > p.supply_pressure_pa) {
    init.fail("p1_pa", fmt::format("expected a pressure within [Pt, Ps] = [{}, {}] Pa, got {} Pa", p.tank_pressure_pa,
                                   p.supply_pressure_pa, sc.initial.p1_pa));
  }
  if (p.initial_volume_m3 + p.piston_area_m2 * sc.initial.x_m <= 0.0) {
    init.fail("x_m", fmt::format("expected V0 + A·x > 0, i.e. x > {} m, got {} m", -p.initial_volume_m3 / p.piston_area_m2,
                                 sc.initial.x_m));
  }
  if (init.has("p1_pa") && sc.initial.p1_pa < kOneBar_pa) {
    sc.warnings.push_back(init.note("p1_pa", below_one_bar(sc.initial.p1_pa)));
  }
}

void parse_sensors_section(Section& sens, Scenario& sc) {
  SensorSettings& ss = sc.sim.sampling.sensors;
  ss.displacement_resolution_m = sens.number("displacement_resolution_m", 0.0, Range::non_negative(1.0));
  ss.displacement_noise_m = sens.number("displacement_noise_m", 0.0, Range::non_negative(1.0));
  ss.velocity_noise_mps = sens.number("velocity_noise_mps", 0.0, Range::non_negative(100.0));
  ss.pressure_adc_bits = static_cast<int>(sens.integer("pressure_adc_bits", 0, 0, 32));
  const Range pressure = Range::symmetric(kMaxPressure_pa);
  ss.pressure_range_min_pa = sens.number("pressure_range_min_pa", ss.pressure_range_min_pa, pressure);
  ss.pressure_range_max_pa = sens.number("pressure_range_max_pa", ss.pressure_range_max_pa, pressure);
  if (!(ss.pressure_range_max_pa > ss.pressure_range_min_pa)) {
    sens.fail("pressure_range_max_pa", fmt::format("expected more than pressure_range_min_pa = {} Pa, got {} Pa",
                                                   ss.pressure_range_min_pa, ss.pressure_range_max_pa));
  }
  const ReducedParams& p = sc.reduced;
  if (ss.pressure_adc_bits > 0 &&
      (ss.pressure_range_min_pa > p.tank_pressure_pa || ss.pressure_range_max_pa < p.supply_pressure_pa)) {
    // The transducers saturate inside the working range: y3 is wrong while max |e| may look fine.
    sc.warnings.push_back(sens.note(ss.pressure_range_max_pa < p.supply_pressure_pa ? "pressure_range_max_pa"
                                                                                    : "pressure_range_min_pa",
                                    fmt::format("the pressure sensor range [{}, {}] Pa does not cover [Pt, Ps] = "
                                                "[{}, {}] Pa: the measured pressures saturate",
                                                ss.pressure_range_min_pa, ss.pressure_range_max_pa, p.tank_pressure_pa,
                                                p.supply_pressure_pa)));
  }
  ss.pressure_noise_pa = sens.number("pressure_noise_pa", 0.0, Range::non_negative(1e8));
  ss.velocity_source = sens.enumeration("velocity_source", VelocitySource::measured, velocity_source_names());
  ss.velocity_filter_time_constant_s = sens.number("velocity_filter_time_constant_s", 0.0, Range::non_negative(100.0));
  if (ss.velocity_source == VelocitySource::measured && ss.velocity_filter_time_constant_s > 0.0) {
    sens.fail("velocity_filter_time_constant_s", "has no effect unless velocity_source = \"differentiated\"");
  }
}

void check_sampling_needs_sampled_mode(const Section& control, const Section& sens, const Scenario& sc) {
  if (sc.sim.mode == ControlMode::sampled || !sc.sim.sampling.any()) return;
  constexpr const char* why = "sampling effects need control.mode = \"sampled\" (the mode is continuous)";
  if (sc.sim.sampling.delay_samples > 0.0) control.fail("delay_samples", why);
  if (sc.sim.sampling.dac_bits > 0) control.fail("dac_bits", why);
  for (const char* key : {"displacement_resolution_m", "displacement_noise_m", "velocity_noise_mps", "pressure_adc_bits",
                          "pressure_noise_pa", "velocity_source"}) {
    if (sens.has(key)) sens.fail(key, why);
  }
}

}  // namespace cats::detail
