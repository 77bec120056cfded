#include "cats/registry.hpp"

#include <mutex>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/names.hpp"
#include "cats/scenario/scenario.hpp"

namespace cats {

namespace detail {
// src/control/builtin.cpp: the controllers cats ships, one line each.
std::vector<ControllerEntry> builtin_controllers();
// src/plant/builtin.cpp: the plants cats ships.
std::vector<PlantEntry> builtin_plants();
}  // namespace detail

namespace {

std::vector<std::unique_ptr<const ControllerEntry>>& controllers() {
  static std::vector<std::unique_ptr<const ControllerEntry>> entries = [] {
    std::vector<std::unique_ptr<const ControllerEntry>> v;
    for (ControllerEntry& e : detail::builtin_controllers()) v.push_back(std::make_unique<const ControllerEntry>(std::move(e)));
    return v;
  }();
  return entries;
}

std::string name_problem(std::string_view name) {
  if (name.empty()) return "it is empty";
  if (name.size() > 64) return "it is longer than 64 bytes";
  for (char c : name) {
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) {
      return "only lower-case letters, digits and '_' may be used";
    }
  }
  for (const std::string& s : reserved_section_names()) {
    if (s == name) return "it is a section of the scenario format";
  }
  if (find_controller(name)) return "a controller of that name is registered";
  return {};
}

}  // namespace

std::string Range::text() const { return fmt::format("a finite number {} {:g} and <= {:g}", lo_open ? ">" : ">=", lo, hi); }

void Range::check(std::string_view key, double v, std::vector<ParamProblem>& problems) const {
  if (!contains(v)) problems.push_back({std::string(key), text(), fmt::format("{}", v)});
}

std::string describe_problems(std::string_view who, const std::vector<ParamProblem>& problems) {
  std::string what = fmt::format("{}: invalid parameters:", who);
  for (const ParamProblem& q : problems) what += fmt::format(" {} expected {}, got {};", q.key, q.expected, q.got);
  return what;
}

void throw_if_invalid(std::string_view who, const std::vector<ParamProblem>& problems) {
  if (!problems.empty()) throw std::invalid_argument(describe_problems(who, problems));
}

void SectionReader::fail(const std::vector<ParamProblem>& problems) const {
  if (problems.size() == 1) fail(problems[0].key, fmt::format("expected {}, got {}", problems[0].expected, problems[0].got));
  std::vector<std::string> lines;
  for (const ParamProblem& q : problems) lines.push_back(note(q.key, fmt::format("expected {}, got {}", q.expected, q.got)));
  throw ScenarioError(fmt::format("{}", fmt::join(lines, "\n")));
}

void register_controller(ControllerEntry entry) {
  if (const std::string why = name_problem(entry.name); !why.empty()) {
    throw std::invalid_argument(fmt::format("register_controller: cannot register '{}': {}", entry.name, why));
  }
  if (!entry.parse || !entry.make) {
    throw std::invalid_argument(fmt::format("register_controller: '{}' needs both parse and make", entry.name));
  }
  controllers().push_back(std::make_unique<const ControllerEntry>(std::move(entry)));
}

const ControllerEntry* find_controller(std::string_view name) {
  for (const auto& e : controllers()) {
    if (e->name == name) return e.get();
  }
  return nullptr;
}

const ControllerEntry& controller_entry_for(std::string_view name) {
  if (const ControllerEntry* e = find_controller(name)) return *e;
  throw ScenarioError(fmt::format("unknown controller '{}' (known: {})", name, fmt::join(controller_names(), ", ")));
}

std::vector<std::string> controller_names() {
  std::vector<std::string> out;
  for (const auto& e : controllers()) out.push_back(e->name);
  return out;
}

std::string default_controller_name() { return controllers().front()->name; }

std::string default_plant_name() { return plant_entries().front().name; }

std::vector<std::string> default_compare_controllers() {
  std::vector<std::string> out;
  for (const auto& e : controllers()) {
    if (e->default_compare) out.push_back(e->name);
  }
  return out;
}

const std::vector<PlantEntry>& plant_entries() {
  static const std::vector<PlantEntry> entries = detail::builtin_plants();
  return entries;
}

std::vector<std::string> plant_names() {
  std::vector<std::string> out;
  for (const PlantEntry& e : plant_entries()) out.push_back(e.name);
  return out;
}

std::unique_ptr<Controller> make_controller(const Scenario& sc, const std::string& name) {
  const ControllerEntry& e = controller_entry_for(name);
  const auto it = sc.controller_params.find(name);
  if (it == sc.controller_params.end()) {
    // Registered after the scenario was loaded: its section's defaults.
    throw ScenarioError(fmt::format("controller '{}' was registered after the scenario was loaded: load it again", name));
  }
  return e.make(it->second, sc);
}

std::unique_ptr<Plant> make_plant(const Scenario& sc) {
  for (const PlantEntry& e : plant_entries()) {
    if (e.name == sc.plant_model) return e.make(sc);
  }
  throw ScenarioError(fmt::format("unknown plant model '{}' (known: {})", sc.plant_model, fmt::join(plant_names(), ", ")));
}

const NameTable<IntegratorMethod>& integrator_names() {
  static const NameTable<IntegratorMethod> t = {
      {"rk4", IntegratorMethod::rk4}, {"dopri5", IntegratorMethod::dopri5}, {"cvode", IntegratorMethod::cvode},
      {"auto", IntegratorMethod::automatic}};
  return t;
}
const NameTable<ControlMode>& control_mode_names() {
  static const NameTable<ControlMode> t = {{"continuous", ControlMode::continuous}, {"sampled", ControlMode::sampled}};
  return t;
}
const NameTable<VelocitySource>& velocity_source_names() {
  static const NameTable<VelocitySource> t = {{"measured", VelocitySource::measured},
                                              {"differentiated", VelocitySource::differentiated}};
  return t;
}
std::vector<std::string> signal_type_names(bool load) {
  std::vector<std::string> kinds = {"constant", "step", "ramp", "sine", "table", "csv"};
  if (load) kinds.insert(kinds.begin(), "paper");
  return kinds;
}

}  // namespace cats
