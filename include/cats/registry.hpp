#pragma once
// The registry: every controller and every plant a scenario, --controller, compare, sweep,
// metrics.json and `cats list` may name is one entry here, with its TOML section's parser (whose
// keys, defaults and ranges `cats list` prints), its validation and its factory. Nothing else
// names a controller.
//
// The built-in controllers register themselves in src/control/builtin.cpp (one line each). A
// library user adds one with register_controller() before loading scenarios (not concurrently
// with runs); its [name] section is then read from scenario files like a built-in's:
//
//   cats::register_controller(cats::controller_entry<MyParams>(
//       "mine", "one line for cats list",
//       [](cats::SectionReader& sec, const cats::ControllerContext&) { MyParams p; p.k = sec.number("k_v_per_m", p.k, cats::Range::non_negative(1e9), {"gain"}); return p; },
//       [](const MyParams& p, const cats::Scenario&) { return std::make_unique<Mine>(p); }));
#include <any>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cats/control/controller.hpp"
#include "cats/params.hpp"
#include "cats/plant/plant.hpp"
#include "cats/plant/reduced.hpp"

namespace cats {

struct Scenario;

// What a controller's section parser may read of the rest of the scenario: every section but the
// controllers' (plant, initial, load, reference, control, sensors), and where its warnings go.
struct ControllerContext {
  const Scenario& scenario;
  std::vector<std::string>& warnings;
};

struct ControllerEntry {
  std::string name;     // --controller, [control] controller, and the name of its [section]
  std::string summary;  // one line for `cats list` and --help
  bool default_compare = false;  // run by `cats compare` / `cats sweep` without --controllers
  // Reads [name] over its defaults (an absent section gives the defaults) and validates it
  // (SectionReader::fail lists the problems with file and line).
  std::function<std::any(SectionReader& sec, const ControllerContext& context)> parse;
  // Builds the controller from parse()'s result. Throws std::invalid_argument for invalid params.
  std::function<std::unique_ptr<Controller>(const std::any& params, const Scenario& scenario)> make;
};

// An entry from typed functions: parse returns P, make takes the P it returned.
template <class P>
[[nodiscard]] ControllerEntry controller_entry(
    std::string name, std::string summary, std::function<P(SectionReader&, const ControllerContext&)> parse,
    std::function<std::unique_ptr<Controller>(const P&, const Scenario&)> make, bool default_compare = false) {
  ControllerEntry e;
  e.name = std::move(name);
  e.summary = std::move(summary);
  e.default_compare = default_compare;
  e.parse = [parse = std::move(parse)](SectionReader& sec, const ControllerContext& c) { return std::any(parse(sec, c)); };
  e.make = [make = std::move(make)](const std::any& p, const Scenario& sc) { return make(std::any_cast<const P&>(p), sc); };
  return e;
}

// Adds a controller. Throws std::invalid_argument when the name is taken (by a controller or a
// section of the scenario format), empty, or not lower-case letters, digits and '_'.
void register_controller(ControllerEntry entry);
// nullptr for an unknown name.
[[nodiscard]] const ControllerEntry* find_controller(std::string_view name);
// Throws ScenarioError "unknown controller 'x' (known: …)" for an unknown name.
[[nodiscard]] const ControllerEntry& controller_entry_for(std::string_view name);
// In registration order (the built-ins first).
[[nodiscard]] std::vector<std::string> controller_names();
[[nodiscard]] std::vector<std::string> default_compare_controllers();
// Sections of the scenario format that are not a controller's ([plant], [control], [rig], …).
[[nodiscard]] const std::vector<std::string>& reserved_section_names();

// The controller a scenario runs when [control] controller is not given: the first registered
// (the built-ins come first, "pid").
[[nodiscard]] std::string default_controller_name();

struct PlantEntry {
  std::string name;     // [plant] model
  std::string summary;
  // The section its parser reads: "plant" for the reduced model, whose Table 1 parameters every
  // plant and controller starts from (its parser runs before [initial] and the controllers'),
  // or a section of its own ("rig"), read after the controllers'. Every entry's section is read
  // whichever model runs, so that a typo in one is found on every run.
  std::string section;
  // Reads the section over its defaults into the scenario (its own field: reduced, rig) and
  // validates it; plausibility warnings go to scenario.warnings. The scenario holds every
  // section read before it ([plant] and [load] for the rig).
  std::function<void(SectionReader& sec, Scenario& scenario)> parse;
  // Builds the plant. Throws std::invalid_argument for parameters that fail validation.
  std::function<std::unique_ptr<Plant>(const Scenario& scenario)> make;
};
[[nodiscard]] const std::vector<PlantEntry>& plant_entries();
[[nodiscard]] std::vector<std::string> plant_names();
// [plant] model when not given: the first entry ("reduced").
[[nodiscard]] std::string default_plant_name();

// Builds the scenario's plant / the named controller. Throw ScenarioError for an unknown name,
// std::invalid_argument for parameters that fail validate().
[[nodiscard]] std::unique_ptr<Controller> make_controller(const Scenario& scenario, const std::string& name);
[[nodiscard]] std::unique_ptr<Plant> make_plant(const Scenario& scenario);

// Table 1 parameters read over defaults p, each within its range, then related (Pt < Ps, P2 in
// [Pt, Ps]); plausibility warnings are appended. [plant] uses it, and dobapc's [dobapc.model].
ReducedParams read_reduced_params(SectionReader& sec, ReducedParams p, std::vector<std::string>& warnings);

// One key of the scenario format, as `cats list` prints it.
struct KeyDescription {
  std::string section;  // "pid", "dobapc.model", "load (type = \"step\")"
  std::string key;
  std::string unit;
  std::string default_value;
  std::string allowed;  // the range, or the names a choice takes
  std::string doc;
  std::optional<Range> range;  // a real-valued key's range (cats sweep --sample checks draws against it)
};
// Every key of every section (each registered controller's included), read from the parsers
// themselves: what they read from an empty file, and each load/reference type's keys.
[[nodiscard]] std::vector<KeyDescription> describe_scenario_keys();

}  // namespace cats
