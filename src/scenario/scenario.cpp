// The scenario loader: reads the file, applies --set, rejects unknown sections, and gives each
// section to its owner, in an order in which every parser finds the sections it depends on
// already read: the simulation's own sections (sections.hpp), the plants' and the controllers'
// (their registry entries).
#include "cats/scenario/scenario.hpp"

#include <optional>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include "toml.hpp"

#include "cats/names.hpp"
#include "input.hpp"
#include "sections.hpp"

namespace cats {
namespace {
using detail::Section;
using detail::section;

// "[i]" with a decimal i of at most 6 digits (no sign, no spaces), or nothing.
std::optional<std::size_t> parse_index(std::string_view text) {
  if (text.size() < 3 || text.size() > 8 || text.front() != '[' || text.back() != ']') return std::nullopt;
  std::size_t i = 0;
  for (const char c : text.substr(1, text.size() - 2)) {
    if (c < '0' || c > '9') return std::nullopt;
    i = i * 10 + static_cast<std::size_t>(c - '0');
  }
  return i;
}

void apply_override(toml::table& root, const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ScenarioError(fmt::format("--set {}: expected section.key=value", text));
  }
  const std::string path = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  // One --set is one value: a line break would let it add keys and sections of its own.
  if (value.find_first_of("\r\n") != std::string::npos) {
    throw ScenarioError(fmt::format("--set {}: expected a single value on one line, got a line break in it", path));
  }
  if (!detail::valid_utf8(value)) throw ScenarioError(fmt::format("--set {}: the value is not valid UTF-8", path));
  const std::string where = fmt::format("--set {}", path);
  toml::table parsed;
  bool is_toml = false;
  // toml++ only sees text the guard passes (a bare N·m would reach its undefined behaviour).
  if (detail::toml_text_problem(value, where).empty()) {
    try {
      parsed = toml::parse("v = " + value, where);
      is_toml = true;
    } catch (const toml::parse_error&) {
    }
  }
  if (!is_toml) {
    // A bare word is taken as a string, so that --set control.mode=sampled works. It is stored
    // as it is, never parsed again.
    parsed = toml::table{};
    parsed.insert_or_assign("v", value);
  }
  if (parsed.size() != 1) {
    throw ScenarioError(fmt::format("--set {}: expected a single value, got '{}', which is more than one", path, value));
  }
  toml::table* target = &root;
  std::string_view rest = path;
  for (auto dot = rest.find('.'); dot != std::string_view::npos; dot = rest.find('.')) {
    const std::string part(rest.substr(0, dot));
    rest.remove_prefix(dot + 1);
    // name[i]: the i-th table of an array of tables the scenario has ([[fault]]); --set changes
    // a key of a table that exists, it never adds one.
    if (const auto open = part.find('['); open != std::string::npos) {
      const std::string name = part.substr(0, open);
      const std::optional<std::size_t> index = parse_index(std::string_view(part).substr(open));
      if (name.empty() || !index) {
        throw ScenarioError(fmt::format("--set {}: '{}': expected name[index] with a decimal index", path, part));
      }
      toml::array* arr = target->get(name) != nullptr ? target->get(name)->as_array() : nullptr;
      if (arr == nullptr || !arr->is_array_of_tables()) {
        throw ScenarioError(fmt::format("--set {}: the scenario has no [[{}]] tables", path, name));
      }
      if (*index >= arr->size()) {
        throw ScenarioError(fmt::format("--set {}: expected an index below {} (the scenario's [[{}]] tables), got {}", path,
                                        arr->size(), name, *index));
      }
      target = arr->get(*index)->as_table();
      continue;
    }
    toml::node* n = target->get(part);
    if (!n) n = &target->insert_or_assign(part, toml::table{}).first->second;
    if (!n->is_table()) throw ScenarioError(fmt::format("--set {}: '{}' is not a table", path, part));
    target = n->as_table();
  }
  if (rest.empty() || target == &root) throw ScenarioError(fmt::format("--set {}: expected section.key=value", path));
  const std::string key(rest);
  parsed.get("v")->visit([&](auto&& v) { target->insert_or_assign(key, v); });
}

}  // namespace

namespace {

// The sections of the scenario format that are the simulation's own, in the order they are read.
const std::vector<std::string>& simulation_section_names() {
  static const std::vector<std::string> names = {"limits",  "scenario", "initial",    "load",
                                                 "reference", "control", "sensors", "integrator", "spec", "safety"};
  return names;
}

void reject_unknown_sections(const toml::table& root, const std::string& fname) {
  std::set<std::string, std::less<>> known(reserved_section_names().begin(), reserved_section_names().end());
  known.insert("fault");  // [[fault]] tables, an array (sections/faults.cpp)
  for (const std::string& c : controller_names()) known.insert(c);
  for (auto&& [key, node] : root) {
    if (!known.count(key.str())) {
      throw UnknownKeyError(fmt::format("{}: unknown section or key '{}' (known sections: {})", detail::where(fname, &node),
                                        key.str(), fmt::join(known, ", ")));
    }
  }
}

Scenario read_scenario(const toml::table& root, const std::filesystem::path& file) {
  const std::string fname = file.string();
  reject_unknown_sections(root, fname);
  Scenario sc;
  sc.file = file;
  // One section: its parser, then every key it did not read is an error.
  auto read = [&](std::string_view name, auto&& parse) {
    Section sec = section(root, name, fname);
    parse(sec, sc);
    sec.finish();
  };
  read("limits", detail::parse_limits_section);
  read("scenario", detail::parse_scenario_section);
  // [plant]: the model, and Table 1, which every plant and controller starts from, read by the
  // entry whose section it is.
  read("plant", [&](Section& plant, Scenario& s) {
    s.plant_model = plant.choice("model", default_plant_name(), plant_names(), {"the plant model (Plants above)"});
    for (const PlantEntry& e : plant_entries()) {
      if (e.section == "plant") e.parse(plant, s);
    }
  });
  read("initial", detail::parse_initial_section);
  read("load", detail::parse_load_section);
  read("reference", detail::parse_reference_section);
  Section control = section(root, "control", fname);
  detail::parse_control_section(control, sc);
  control.finish();
  Section sensors = section(root, "sensors", fname);
  detail::parse_sensors_section(sensors, sc);
  detail::check_sampling_needs_sampled_mode(control, sensors, sc);
  sensors.finish();
  // Every registered controller's section, whichever controller runs (so that a typo in one is
  // found on every run): the controller's own parser, over the sections read so far.
  for (const std::string& name : controller_names()) {
    const ControllerEntry& e = controller_entry_for(name);
    read(name, [&](Section& sec, Scenario& s) { s.controller_params[name] = e.parse(sec, ControllerContext{s, s.warnings}); });
  }
  read("integrator", detail::parse_integrator_section);
  // The plants' own sections ([rig]), after [plant] and [load], which they start from.
  for (const PlantEntry& e : plant_entries()) {
    if (e.section != "plant") read(e.section, e.parse);
  }
  read("spec", detail::parse_spec_section);
  read("safety", detail::parse_safety_section);  // after [plant] and [control]
  detail::parse_fault_tables(root, fname, sc);  // [[fault]], after the mode and the plant
  return sc;
}

}  // namespace

namespace {

// A TOML file (scenario or overlay) as a table whose nodes know their file and line.
toml::table parse_toml_text(std::string_view text, const std::string& fname) {
  detail::check_toml_text(text, fname);
  try {
    return toml::parse(text, fname);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(fmt::format("{}:{}: TOML syntax error: {}", fname, e.source().begin.line, e.description()));
  }
}

toml::table parse_toml_file(const std::filesystem::path& file, std::string_view what) {
  const std::string fname = file.string();
  return parse_toml_text(detail::read_input_file(file, what, detail::kMaxScenarioBytes), fname);
}

// Merges an overlay into the scenario: a table into a table key by key, anything else (a value,
// an array such as [[fault]]) replaces the scenario's. The nodes are moved, not copied, so that
// they keep their source (toml++ copies drop it) and errors name the overlay's file and line.
void merge_overlay(toml::table& into, toml::table& from) {
  for (auto&& [key, node] : from) {
    toml::node* existing = into.get(key.str());
    if (existing && existing->is_table() && node.is_table()) {
      merge_overlay(*existing->as_table(), *node.as_table());
      continue;
    }
    node.visit([&, k = std::string(key.str())](auto&& v) { into.insert_or_assign(k, std::move(v)); });
  }
}

// The scenario file, then each overlay merged in, then each --set.
// root, then each overlay merged in, then each --set.
void apply_overlays_and_overrides(toml::table& root, const std::vector<std::string>& overrides,
                                  const std::vector<std::filesystem::path>& overlays) {
  for (const auto& o : overlays) {
    toml::table overlay = parse_toml_file(o, "overlay");
    merge_overlay(root, overlay);
  }
  for (const std::string& o : overrides) apply_override(root, o);
}

toml::table parse_with_overrides(const std::filesystem::path& file, const std::vector<std::string>& overrides,
                                 const std::vector<std::filesystem::path>& overlays = {}) {
  toml::table root = parse_toml_file(file, "scenario");
  apply_overlays_and_overrides(root, overrides, overlays);
  return root;
}

}  // namespace

Scenario load_scenario(const std::filesystem::path& file, const std::vector<std::string>& overrides,
                       const std::vector<std::filesystem::path>& overlays) {
  return read_scenario(parse_with_overrides(file, overrides, overlays), file);
}

namespace {

// A self-contained scenario names no other file: ScenarioError for a CSV signal.
void refuse_csv_signals(const toml::table& root, const std::filesystem::path& file) {
  for (const char* name : {"load", "reference"}) {
    const toml::table* sec = root[name].as_table();
    const std::optional<std::string> type = sec != nullptr ? (*sec)["type"].value<std::string>() : std::nullopt;
    if (type && *type == "csv") {
      throw ScenarioError(fmt::format("{}: [{}] type = \"csv\": a CSV signal's file is not embedded in a self-contained "
                                      "scenario; give it as type = \"table\" (time_s and value arrays)",
                                      file.string(), name));
    }
  }
}

std::string toml_text(const toml::table& root) {
  std::ostringstream out;
  out << toml::toml_formatter(root, toml::format_flags::none);
  out << "\n";
  return out.str();
}

toml::table parse_scenario_text(std::string_view text, const std::filesystem::path& file) {
  if (text.size() > detail::kMaxScenarioBytes) {
    throw ScenarioError(fmt::format("{}: scenario text is {} bytes, more than the {} a scenario may have", file.string(),
                                    text.size(), detail::kMaxScenarioBytes));
  }
  return parse_toml_text(text, file.string());
}

}  // namespace

std::string merged_scenario_toml(const std::filesystem::path& file, const std::vector<std::string>& overrides,
                                 const std::vector<std::filesystem::path>& overlays) {
  toml::table root = parse_with_overrides(file, overrides, overlays);
  (void)read_scenario(root, file);  // the merged scenario must load as it is
  refuse_csv_signals(root, file);
  return toml_text(root);
}

std::string merged_scenario_toml_text(std::string_view text, const std::filesystem::path& file,
                                      const std::vector<std::string>& overrides) {
  toml::table root = parse_scenario_text(text, file);
  apply_overlays_and_overrides(root, overrides, {});
  refuse_csv_signals(root, file);  // before reading: reading a CSV signal opens its file
  (void)read_scenario(root, file);
  return toml_text(root);
}

namespace {
// Every real-valued key read_scenario reads from root, with its value.
std::vector<NumericKeyValue> numbers_of(const toml::table& root, const std::filesystem::path& file) {
  std::vector<NumericKeyValue> values;
  detail::value_sink = &values;
  struct Reset {
    ~Reset() { detail::value_sink = nullptr; }
  } reset;
  (void)read_scenario(root, file);
  return values;
}
}  // namespace

std::vector<NumericKeyValue> scenario_numbers(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  return numbers_of(parse_with_overrides(file, overrides), file);
}

Scenario load_scenario_text(std::string_view text, const std::filesystem::path& file,
                            const std::vector<std::string>& overrides,
                            const std::vector<std::filesystem::path>& overlays) {
  toml::table root = parse_scenario_text(text, file);
  apply_overlays_and_overrides(root, overrides, overlays);
  return read_scenario(root, file);
}

std::vector<NumericKeyValue> scenario_numbers_text(std::string_view text, const std::filesystem::path& file) {
  return numbers_of(parse_scenario_text(text, file), file);
}

const std::vector<std::string>& reserved_section_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v = {"plant"};
    v.insert(v.end(), simulation_section_names().begin(), simulation_section_names().end());
    for (const PlantEntry& e : plant_entries()) {
      if (std::find(v.begin(), v.end(), e.section) == v.end()) v.push_back(e.section);
    }
    return v;
  }();
  return names;
}

std::vector<KeyDescription> describe_scenario_keys() {
  std::vector<KeyDescription> keys;
  detail::key_sink = &keys;
  struct Reset {
    ~Reset() { detail::key_sink = nullptr; }
  } reset;
  const std::string file = "(cats list)";
  (void)read_scenario(toml::table{}, file);
  // Each signal type's keys (the empty file showed the default types' only).
  for (const bool load : {true, false}) {
    for (const std::string& type : signal_type_names(load)) {
      toml::table t{{"type", type}};
      if (type == "csv") t.insert_or_assign("file", "/nonexistent/cats-list.csv");
      if (type == "table") {
        t.insert_or_assign("time_s", toml::array{0.0});
        t.insert_or_assign(load ? "value_n" : "value_m", toml::array{0.0});
      }
      Section sec(&t, fmt::format("{} (type = \"{}\")", load ? "load" : "reference", type), file);
      try {
        (void)detail::parse_signal(sec, load ? "n" : "m", "constant", "/");
      } catch (const ScenarioError&) {
        // a table or csv signal without its data: the keys asked for so far are recorded
      }
    }
  }
  return keys;
}

std::string scenario_name_problem(std::string_view name) {
  if (name.empty()) return "it is empty";
  if (name.size() > 100) return fmt::format("it is {} bytes long", name.size());
  if (name.front() == '.') return "it starts with '.'";
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '/' || c == '\\') return fmt::format("it contains '{}'", c);
    if (u < 0x20 || u == 0x7F) return fmt::format("it contains the control character 0x{:02X}", u);
  }
  return {};
}

}  // namespace cats
