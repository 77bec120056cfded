#pragma once
// FMI 2.0 co-simulation units of a scenario (docs/fmu.md): what `cats export fmu` writes into
// modelDescription.xml and what the FMU's binary (fmu/cats_fmu.cpp) serves, from one description
// that both build from the same embedded scenario, so that the value references agree by
// construction.
//
//  - controller: the scenario's controller in its sampled form, one sample per doStep of exactly
//    the sample period Ts. Inputs are the measurement (x, v, p1, p2) and the reference (x_d and its
//    first three derivatives); output u is the limited command of the sample at the inputs set,
//    with direct feedthrough (u_k = f(memory_k, y_k, r_k), as cats' sampled loop with no delay);
//    doStep(t_k, Ts) then advances the memory to t_k + Ts.
//  - plant: the scenario's plant (reduced or rig) with its own integrator, the scenario's load
//    profile inside; inputs u and an extra load torque held over each step; outputs the sensors
//    and the true state.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "cats/params.hpp"
#include "cats/scenario/scenario.hpp"

namespace cats::fmu {

enum class UnitKind { controller, plant };
[[nodiscard]] const NameTable<UnitKind>& unit_kind_names();

enum class Causality { parameter, input, output };
enum class Variability { fixed, tunable, discrete, continuous };

// What a variable stands for in the binary.
enum class Role {
  measurement,        // controller input: index 0..3 = x, v, p1, p2
  reference,          // controller input: index 0..3 = x_d and its derivatives
  command,            // controller output u; plant input u
  memory,             // controller output: memory state `index`
  sensor,             // plant output: index 0..3 = measured x, v, p1, p2
  plant_state,        // plant output: true state `index`
  load_torque,        // plant output: the load torque (the scenario's plus extra_load)
  extra_load,         // plant input: a load torque added to the scenario's
  scenario_number,    // parameter: a real-valued scenario key (key), applied as a --set override
  scenario_reference, // Boolean parameter: the controller reads the scenario's reference, not its inputs
};

struct Variable {
  std::string name;  // structured name ("x", "pid.kp_v_per_m", "state.x1_m")
  std::uint32_t value_reference = 0;
  Causality causality = Causality::output;
  Variability variability = Variability::continuous;
  bool boolean = false;  // a Boolean (the only one: scenario_reference); every other is a Real
  std::string unit;      // "" when none is declared
  bool has_start = false;
  double start = 0.0;
  std::string description;
  Role role = Role::command;
  std::size_t index = 0;
  std::string key;  // scenario_number: "section.key" for the override
  Range range{-1e300, 1e300};  // scenario_number: the key's range
};

struct Description {
  UnitKind unit = UnitKind::controller;
  std::string controller;  // the controller's registry name (controller unit)
  std::string plant;       // the plant model (plant unit)
  std::string model_name;
  std::string model_identifier;  // the binary's name: binaries/linux64/<model_identifier>.so
  std::string guid;              // from the embedded scenario's text, the unit and the controller
  double sample_period_s = 0.0;  // the controller's communication step; the default experiment's step
  double duration_s = 0.0;
  std::vector<Variable> variables;  // in value-reference order (value_reference == position)
};

// The description of a unit of the scenario whose merged TOML text (merged_scenario_toml) is in
// scenario_file. controller: the registry name (controller unit; "" for [control] controller).
// model_name: the FMU's modelName. Throws ScenarioError for an unknown controller or a scenario
// that does not load.
[[nodiscard]] Description describe(const std::filesystem::path& scenario_file, std::string_view scenario_text,
                                   UnitKind unit, const std::string& controller, const std::string& model_name);

// modelDescription.xml for d (FMI 2.0, co-simulation).
[[nodiscard]] std::string model_description_xml(const Description& d);

// The manifest the binary reads from resources/ (cats-fmu.txt): unit, controller and model name,
// one "key value" line each.
[[nodiscard]] std::string manifest_text(const Description& d);
struct Manifest {
  UnitKind unit = UnitKind::controller;
  std::string controller;
  std::string model_name;
};
// Throws ScenarioError for a malformed manifest.
[[nodiscard]] Manifest parse_manifest(std::string_view text);

// The file names inside resources/.
inline constexpr std::string_view kScenarioResource = "scenario.toml";
inline constexpr std::string_view kManifestResource = "cats-fmu.txt";

}  // namespace cats::fmu
