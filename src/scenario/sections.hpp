#pragma once
// Internal: the parsers of the simulation's own sections, one each. Each reads its [section]
// over the defaults into the scenario, checking every value (Section's getters throw with file,
// line, section.key, expected and got) and its relations to the sections read before it, which
// the scenario already holds (scenario.cpp: the order). The loader finishes each section.
#include "section.hpp"

namespace cats::detail {

void parse_limits_section(Section& sec, Scenario& sc);      // [limits]: bounds on the work of a run
void parse_scenario_section(Section& sec, Scenario& sc);    // [scenario]: name, duration, output, seed
void parse_initial_section(Section& sec, Scenario& sc);     // [initial]: the plant's state at t = 0
void parse_load_section(Section& sec, Scenario& sc);        // [load]: F(t) and its lever arm
void parse_reference_section(Section& sec, Scenario& sc);   // [reference]: x_d(t)
void parse_control_section(Section& sec, Scenario& sc);     // [control]: controller, mode, period, DAC
void parse_sensors_section(Section& sec, Scenario& sc);     // [sensors]: sampled mode's sensors
void parse_integrator_section(Section& sec, Scenario& sc);  // [integrator]
void parse_spec_section(Section& sec, Scenario& sc);        // [spec]: what a run must keep to pass
void parse_safety_section(Section& sec, Scenario& sc);      // [safety]: the sampled loop's safety net
// [[fault]] (an array of tables, so not a Section): each table's fault, in file order, into sc.sim.faults.
void parse_fault_tables(const toml::table& root, const std::string& file, Scenario& sc);

// The sampling effects ([control] delay_samples and dac_bits, [sensors]) act at the sample instants
// only: each one set in continuous mode is an error.
void check_sampling_needs_sampled_mode(const Section& control, const Section& sensors, const Scenario& sc);

}  // namespace cats::detail
