#pragma once
// Scenario files (TOML). Every key carries its SI unit in its name; every key is optional and
// defaults to the paper (Tables 1–2, eq. 28, x_d = 0), except that unknown keys are errors.
// See docs/scenario.md for the full list.
#include <any>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "cats/control/controller.hpp"
#include "cats/plant/reduced.hpp"
#include "cats/plant/rig.hpp"
#include "cats/registry.hpp"
#include "cats/signal.hpp"
#include "cats/sim/simulate.hpp"
#include "cats/sim/spec.hpp"

namespace cats {

// Invalid user input: the message names the file, line, key and what was expected.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A key or section the scenario format does not have (as opposed to a known key with a bad
// value): `cats sweep` refuses the whole sweep for this, but records a bad value as a failed run.
class UnknownKeyError : public ScenarioError {
 public:
  using ScenarioError::ScenarioError;
};

struct Scenario {
  std::filesystem::path file;
  std::string name;
  std::string description;
  std::string plant_model = default_plant_name();
  ReducedParams reduced;
  ReducedInitialState initial;
  Signal load_force_n = Signal::paper_load();
  double load_lever_arm_m = 5.0;  // L_load: T(t) = L_load·F(t)
  Signal reference_m = Signal::constant(0.0);
  std::string controller = default_controller_name();  // registry.hpp
  std::uint64_t seed = 1;  // [scenario] seed: the sensor noise generator's (sim.sampling.seed)
  SimulationSettings sim;
  // Every registered controller's parameters, read from its [name] section (registry.hpp), by
  // name. params<PidParams>("pid") is the typed view; make_controller builds from it.
  std::map<std::string, std::any, std::less<>> controller_params;
  RigParams rig;  // [rig]: used when plant_model == "rig" (docs/rig.md)
  SpecLimits spec;  // [spec]: what a run must keep to pass (docs/spec.md)
  // Values that load but look wrong (a pressure below 1 bar, a sensor range short of [Pt, Ps]),
  // each "file:line: section.key: ...": the CLI prints them and metrics.json keeps them.
  std::vector<std::string> warnings;

  // The parameters of controller `controller_name` as its registry entry's type P (std::bad_any_cast for
  // another type; std::out_of_range for a name without a section).
  template <class P>
  [[nodiscard]] P& params(std::string_view controller_name) {
    const auto it = controller_params.find(controller_name);
    if (it == controller_params.end()) throw std::out_of_range(std::string(controller_name));
    return std::any_cast<P&>(it->second);
  }
  template <class P>
  [[nodiscard]] const P& params(std::string_view controller_name) const {
    const auto it = controller_params.find(controller_name);
    if (it == controller_params.end()) throw std::out_of_range(std::string(controller_name));
    return std::any_cast<const P&>(it->second);
  }
};

// Reads and validates a scenario. overlays are TOML files merged into it in order (a table key by
// key, any other value replacing the scenario's; `cats run --overlay tuned.toml`), then overrides
// "section.key=value" (value in TOML syntax, e.g. "plant.bulk_modulus_pa=8e8" or
// "control.mode=\"sampled\"") are applied, all before validation. An error in a key an overlay
// gave names the overlay's file and line. Throws ScenarioError.
[[nodiscard]] Scenario load_scenario(const std::filesystem::path& file,
                                     const std::vector<std::string>& overrides = {},
                                     const std::vector<std::filesystem::path>& overlays = {});

// The scenario file with its overlays and overrides merged (as load_scenario reads them), as one
// TOML text that load_scenario reads back into the same scenario: what `cats export fmu` embeds.
// Every value keeps its full precision (toml++ writes 17 significant digits, which read back to
// the same double); comments and the file's order of keys are not kept. Throws ScenarioError as load_scenario does, and for a csv signal (its file is
// not part of the text).
[[nodiscard]] std::string merged_scenario_toml(const std::filesystem::path& file,
                                               const std::vector<std::string>& overrides = {},
                                               const std::vector<std::filesystem::path>& overlays = {});

// The same for a scenario given as TOML text (load_scenario_text's `file`), with overrides and no
// overlay; a CSV signal is refused before anything reads its file, so that the text names no file
// that is read (what `cats serve` relies on: docs/serve.md).
[[nodiscard]] std::string merged_scenario_toml_text(std::string_view text, const std::filesystem::path& file,
                                                    const std::vector<std::string>& overrides = {});

// A real-valued key of a scenario with the value the scenario gives it (its file, --set, or the
// default, derived defaults included) and its range.
struct NumericKeyValue {
  std::string section;  // "plant", "rig.valve", "pid"
  std::string key;
  double value = 0.0;
  Range range;
};
// Every real-valued key with a default (optional keys left unset are not listed) as `file` with
// `overrides` reads it, in reading order. Throws ScenarioError as load_scenario does.
[[nodiscard]] std::vector<NumericKeyValue> scenario_numbers(const std::filesystem::path& file,
                                                            const std::vector<std::string>& overrides = {});

// scenario_numbers for a scenario given as TOML text (as load_scenario_text reads it).
[[nodiscard]] std::vector<NumericKeyValue> scenario_numbers_text(std::string_view text, const std::filesystem::path& file);

// Reads a time series from CSV: a header row naming the columns, then numbers. Throws
// ScenarioError naming file, line and column.
[[nodiscard]] Signal load_csv_signal(const std::filesystem::path& file, const std::string& time_column,
                                     const std::string& value_column);

// Why name cannot be a scenario name, or "" if it can. A name is one folder below results/
// (cats writes results/<name>/ by default): 1 to 100 bytes, no '/', '\\' or control characters,
// not starting with '.' (so never "." or ".."). The name taken from a file's stem is made valid.
[[nodiscard]] std::string scenario_name_problem(std::string_view name);

// load_scenario for a scenario given as TOML text (the Python module's cats.loads): `file` names it in
// messages ("file:line: section.key: …"), gives the scenario its default name (its stem) and is
// the folder relative paths in it ([load] type = "csv") start from (none, relative to the working
// directory, for a bare name such as "<string>"). Text longer than a scenario file may be is an error.
[[nodiscard]] Scenario load_scenario_text(std::string_view text, const std::filesystem::path& file,
                                          const std::vector<std::string>& overrides = {},
                                          const std::vector<std::filesystem::path>& overlays = {});

// controller_names(), plant_names(), make_controller() and make_plant(): cats/registry.hpp.

}  // namespace cats
