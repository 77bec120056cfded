#include "cats/fmu/fmu.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <utility>

#include <fmt/format.h>

namespace cats::fmu {

const NameTable<UnitKind>& unit_kind_names() {
  static const NameTable<UnitKind> t = {{"controller", UnitKind::controller}, {"plant", UnitKind::plant}};
  return t;
}

namespace {

// The unit a key's or state's SI suffix names (docs/scenario.md: every key carries its unit), as
// FMI unit name and SI base-unit exponents (kg, m, s, A, rad); the longest suffix wins.
struct UnitInfo {
  std::string_view suffix;
  std::string_view name;
  std::array<int, 5> exponents;  // kg, m, s, A, rad
};
constexpr std::array<UnitInfo, 16> kUnits{{
    {"_n_m_s", "N.s/m", {1, 0, -1, 0, 0}},
    {"_rad_s", "rad/s", {0, 0, -1, 0, 1}},
    {"_mps2", "m/s2", {0, 1, -2, 0, 0}},
    {"_mps3", "m/s3", {0, 1, -3, 0, 0}},
    {"_m_s", "m.s", {0, 1, 1, 0, 0}},
    {"_v_s", "V/s", {1, 2, -4, -1, 0}},
    {"_mps", "m/s", {0, 1, -1, 0, 0}},
    {"_rad", "rad", {0, 0, 0, 0, 1}},
    {"_pa", "Pa", {1, -1, -2, 0, 0}},
    {"_nm", "N.m", {1, 2, -2, 0, 0}},
    {"_hz", "Hz", {0, 0, -1, 0, 0}},
    {"_kg", "kg", {1, 0, 0, 0, 0}},
    {"_n", "N", {1, 1, -2, 0, 0}},
    {"_m", "m", {0, 1, 0, 0, 0}},
    {"_s", "s", {0, 0, 1, 0, 0}},
    {"_v", "V", {1, 2, -3, -1, 0}},
}};

std::string unit_of(std::string_view name) {
  // A compound unit ("kp_v_per_m", "gain_m3_per_s_v_sqrt_pa") is left undeclared: its name says it.
  if (name.find("_per_") != std::string_view::npos || name.find("_sqrt_") != std::string_view::npos) return {};
  const UnitInfo* best = nullptr;
  for (const UnitInfo& u : kUnits) {
    if (name.size() > u.suffix.size() && name.ends_with(u.suffix) && (best == nullptr || u.suffix.size() > best->suffix.size())) {
      best = &u;
    }
  }
  return best != nullptr ? std::string(best->name) : std::string();
}

const UnitInfo* unit_info(std::string_view unit) {
  for (const UnitInfo& u : kUnits) {
    if (u.name == unit) return &u;
  }
  return nullptr;
}

// 64-bit FNV-1a.
std::uint64_t fnv1a(std::string_view text, std::uint64_t h) {
  for (const unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

// A GUID-shaped fingerprint of everything the binary rebuilds the unit from.
std::string fingerprint(std::string_view scenario_text, const Description& d) {
  const std::string what = fmt::format("cats-fmu 1\n{}\n{}\n{}\n{}\n", enum_name(unit_kind_names(), d.unit), d.controller,
                                       d.model_name, d.model_identifier);
  const std::uint64_t a = fnv1a(scenario_text, fnv1a(what, 0xcbf29ce484222325ULL));
  const std::uint64_t b = fnv1a(what, fnv1a(scenario_text, 0x84222325cbf29ce4ULL));
  return fmt::format("{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}", a >> 32, (a >> 16) & 0xffff, a & 0xffff, b >> 48,
                     b & 0xffffffffffffULL);
}

// A C identifier from text: [A-Za-z0-9_], anything else '_'.
std::string identifier(std::string_view text) {
  std::string out;
  for (const char c : text) out += (std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_') ? c : '_';
  return out;
}

std::string xml_escape(std::string_view text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\n': out += "&#10;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string real_text(double v) { return fmt::format("{}", v); }  // shortest round-trip text

void add(Description& d, Variable v) {
  v.value_reference = static_cast<std::uint32_t>(d.variables.size());
  if (v.unit.empty()) v.unit = unit_of(v.name);
  d.variables.push_back(std::move(v));
}

Variable io(std::string name, Causality c, Variability var, Role role, std::size_t index, std::string unit,
            std::string description) {
  Variable v;
  v.name = std::move(name);
  v.causality = c;
  v.variability = var;
  v.role = role;
  v.index = index;
  v.unit = std::move(unit);
  v.description = std::move(description);
  v.has_start = c == Causality::input;
  return v;
}

// Every scenario number that `which` gives a variability (the others are not variables).
template <class Which>
void add_parameters(Description& d, const std::vector<NumericKeyValue>& numbers, Which which) {
  for (const NumericKeyValue& n : numbers) {
    const std::optional<Variability> variability = which(n);
    if (!variability) continue;
    const std::string name = fmt::format("{}.{}", n.section, n.key);
    if (std::any_of(d.variables.begin(), d.variables.end(), [&](const Variable& v) { return v.name == name; })) continue;
    Variable v;
    v.name = name;
    v.causality = Causality::parameter;
    v.variability = *variability;
    v.role = Role::scenario_number;
    v.key = name;
    v.has_start = true;
    v.start = n.value;
    v.range = n.range;
    v.unit = unit_of(n.key);
    v.description = fmt::format("scenario key [{}] {}: {}", n.section, n.key, n.range.text());
    add(d, std::move(v));
  }
}

}  // namespace

Description describe(const std::filesystem::path& scenario_file, std::string_view scenario_text, UnitKind unit,
                     const std::string& controller, const std::string& model_name) {
  const Scenario sc = load_scenario(scenario_file);
  const std::vector<NumericKeyValue> numbers = scenario_numbers(scenario_file);
  Description d;
  d.unit = unit;
  d.model_name = model_name;
  d.sample_period_s = sc.sim.sample_period_s;
  d.duration_s = sc.sim.duration_s;
  d.plant = sc.plant_model;
  using C = Causality;
  using V = Variability;
  if (unit == UnitKind::controller) {
    d.controller = controller.empty() ? sc.controller : controller;
    (void)controller_entry_for(d.controller);  // ScenarioError for an unknown name
    d.model_identifier = identifier(fmt::format("cats_controller_{}", d.controller));
    const std::unique_ptr<Controller> c = make_controller(sc, d.controller);
    const std::array<const char*, 4> y{"x", "v", "p1", "p2"};
    const std::array<const char*, 4> y_unit{"m", "m/s", "Pa", "Pa"};
    const std::array<const char*, 4> y_doc{"measured active cylinder displacement x1", "measured active cylinder velocity x2",
                                           "measured active rod-less chamber pressure x3", "measured passive rod-less chamber pressure P2"};
    for (std::size_t i = 0; i < 4; ++i) add(d, io(y[i], C::input, V::continuous, Role::measurement, i, y_unit[i], y_doc[i]));
    // The inputs start at the plant's initial state (what the first sample of a cats run reads
    // when the master sets nothing before initialisation).
    const std::unique_ptr<Plant> plant = make_plant(sc);
    std::vector<double> x0(plant->state_size());
    plant->initial_state(x0);
    const Measurement m0 = plant->measure(0.0, x0);
    d.variables[0].start = m0.x_m;
    d.variables[1].start = m0.v_mps;
    d.variables[2].start = m0.p1_pa;
    d.variables[3].start = m0.p2_pa;
    const std::array<const char*, 4> r{"x_d", "v_d", "a_d", "j_d"};
    const std::array<const char*, 4> r_unit{"m", "m/s", "m/s2", "m/s3"};
    const std::array<const char*, 4> r_doc{"position reference x_d", "dx_d/dt", "d2x_d/dt2", "d3x_d/dt3"};
    const Reference r0 = reference_at(sc.reference_m, 0.0);
    const std::array<double, 4> r0v{r0.x_m, r0.v_mps, r0.a_mps2, r0.j_mps3};
    for (std::size_t i = 0; i < 4; ++i) {
      add(d, io(r[i], C::input, V::continuous, Role::reference, i, r_unit[i], r_doc[i]));
      d.variables.back().start = r0v[i];
    }
    add(d, io("u", C::output, V::continuous, Role::command, 0, "V",
              "valve command of the sample at the inputs set, limited to +-control.command_limit_v (direct feedthrough)"));
    const auto names = c->state_names();
    for (std::size_t i = 0; i < names.size(); ++i) {
      add(d, io(fmt::format("state.{}", names[i]), C::output, V::discrete, Role::memory, i, "",
                "controller memory after the last doStep (cats' state column)"));
    }
    Variable ref;
    ref.name = "scenario_reference";
    ref.causality = C::parameter;
    ref.variability = V::fixed;
    ref.boolean = true;
    ref.has_start = true;
    ref.start = 0.0;
    ref.role = Role::scenario_reference;
    ref.description = "true: the reference is the scenario's [reference] at the communication point, and x_d ... j_d are ignored";
    add(d, std::move(ref));
    // The controller's gains are tunable between steps: every controller's memory holds physical
    // quantities (an integral of the error, observer estimates) whose meaning no gain changes, so a
    // rebuilt controller continues from it. The sample period is fixed (it is the step).
    const std::string own = d.controller;
    add_parameters(d, numbers, [&own](const NumericKeyValue& n) -> std::optional<Variability> {
      if (n.section == own || n.section.starts_with(own + ".")) return Variability::tunable;
      if (n.section == "control" && n.key == "command_limit_v") return Variability::tunable;
      if (n.section == "control" && n.key == "sample_period_s") return Variability::fixed;
      return std::nullopt;
    });
  } else {
    d.model_identifier = identifier(fmt::format("cats_plant_{}", sc.plant_model));
    const std::unique_ptr<Plant> plant = make_plant(sc);
    add(d, io("u", C::input, V::continuous, Role::command, 0, "V", "valve command, held over each communication step"));
    add(d, io("extra_load_torque", C::input, V::continuous, Role::extra_load, 0, "N.m",
              "load torque added to the scenario's, held over each communication step (+ resists the active cylinders)"));
    const std::array<const char*, 4> y{"x", "v", "p1", "p2"};
    const std::array<const char*, 4> y_unit{"m", "m/s", "Pa", "Pa"};
    const std::array<const char*, 4> y_doc{"sensor: active cylinder displacement x1", "sensor: active cylinder velocity x2",
                                           "sensor: active rod-less chamber pressure x3", "sensor: passive rod-less chamber pressure P2"};
    for (std::size_t i = 0; i < 4; ++i) add(d, io(y[i], C::output, V::continuous, Role::sensor, i, y_unit[i], y_doc[i]));
    add(d, io("load_torque", C::output, V::continuous, Role::load_torque, 0, "N.m",
              "the load torque on the drive box, the scenario's plus extra_load_torque (never shown to a controller)"));
    const auto names = plant->state_names();
    for (std::size_t i = 0; i < names.size(); ++i) {
      add(d, io(fmt::format("state.{}", names[i]), C::output, V::continuous, Role::plant_state, i, "", "true plant state"));
    }
    // The plant's parameters are fixed: set before initialisation, when the plant is built.
    std::set<std::string, std::less<>> sections{"plant", "initial", "load", "integrator"};
    for (const PlantEntry& e : plant_entries()) sections.insert(e.section);
    add_parameters(d, numbers, [&sections](const NumericKeyValue& n) -> std::optional<Variability> {
      const std::string top = n.section.substr(0, n.section.find('.'));
      if (sections.contains(top)) return Variability::fixed;
      return std::nullopt;
    });
  }
  d.guid = fingerprint(scenario_text, d);
  return d;
}

std::string model_description_xml(const Description& d) {
  const bool controller = d.unit == UnitKind::controller;
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  const std::string what = controller ? fmt::format("cats controller '{}' (sampled, Ts = {} s)", d.controller, d.sample_period_s)
                                      : fmt::format("cats plant '{}' with its own integrator", d.plant);
  x += fmt::format(
      "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{}\" description=\"{}\" generationTool=\"cats {}\" "
      "variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">\n",
      xml_escape(d.model_name), d.guid, xml_escape(what), CATS_VERSION_TEXT);
  // Only the capability flags that are true (every other defaults to false).
  x += fmt::format("  <CoSimulation modelIdentifier=\"{}\"{} canNotUseMemoryManagementFunctions=\"true\"/>\n",
                   d.model_identifier, controller ? "" : " canHandleVariableCommunicationStepSize=\"true\"");
  std::set<std::string> units;
  for (const Variable& v : d.variables) {
    if (!v.unit.empty()) units.insert(v.unit);
  }
  if (!units.empty()) {
    x += "  <UnitDefinitions>\n";
    static constexpr std::array<const char*, 5> base{"kg", "m", "s", "A", "rad"};
    for (const std::string& u : units) {
      x += fmt::format("    <Unit name=\"{}\">", xml_escape(u));
      if (const UnitInfo* info = unit_info(u)) {
        x += "<BaseUnit";
        for (std::size_t i = 0; i < base.size(); ++i) {
          if (info->exponents[i] != 0) x += fmt::format(" {}=\"{}\"", base[i], info->exponents[i]);
        }
        x += "/>";
      }
      x += "</Unit>\n";
    }
    x += "  </UnitDefinitions>\n";
  }
  x += fmt::format("  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>\n", real_text(d.duration_s),
                   real_text(d.sample_period_s));
  x += "  <ModelVariables>\n";
  static constexpr std::array<const char*, 3> causality{"parameter", "input", "output"};
  static constexpr std::array<const char*, 4> variability{"fixed", "tunable", "discrete", "continuous"};
  for (const Variable& v : d.variables) {
    x += fmt::format("    <ScalarVariable name=\"{}\" valueReference=\"{}\" causality=\"{}\" variability=\"{}\"", xml_escape(v.name),
                     v.value_reference, causality[static_cast<int>(v.causality)], variability[static_cast<int>(v.variability)]);
    // parameter: initial exact (the default); input: none allowed; output: calculated.
    if (v.causality == Causality::output) x += " initial=\"calculated\"";
    x += fmt::format(" description=\"{}\">", xml_escape(v.description));
    if (v.boolean) {
      x += fmt::format("<Boolean start=\"{}\"/>", v.start != 0.0 ? "true" : "false");
    } else {
      x += "<Real";
      if (!v.unit.empty()) x += fmt::format(" unit=\"{}\"", xml_escape(v.unit));
      if (v.role == Role::scenario_number) {
        if (std::isfinite(v.range.lo) && std::abs(v.range.lo) < 1e300) x += fmt::format(" min=\"{}\"", real_text(v.range.lo));
        if (std::isfinite(v.range.hi) && std::abs(v.range.hi) < 1e300) x += fmt::format(" max=\"{}\"", real_text(v.range.hi));
      }
      if (v.has_start) x += fmt::format(" start=\"{}\"", real_text(v.start));
      x += "/>";
    }
    x += "</ScalarVariable>\n";
  }
  x += "  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n";
  std::string inputs;
  for (const Variable& v : d.variables) {
    if (v.causality == Causality::input) inputs += fmt::format("{}{}", inputs.empty() ? "" : " ", v.value_reference + 1);
  }
  std::string outputs;
  for (const Variable& v : d.variables) {
    if (v.causality != Causality::output) continue;
    // The controller's u depends directly on every input, the plant's load torque on the extra
    // load; the memory and the plant's other outputs on none (they change in doStep only).
    std::string depends;
    if (v.role == Role::command) depends = inputs;
    if (v.role == Role::load_torque) {
      for (const Variable& in : d.variables) {
        if (in.role == Role::extra_load) depends = fmt::format("{}", in.value_reference + 1);
      }
    }
    outputs += fmt::format("      <Unknown index=\"{}\" dependencies=\"{}\"/>\n", v.value_reference + 1, depends);
  }
  x += outputs;
  x += "    </Outputs>\n    <InitialUnknowns>\n";
  x += outputs;
  x += "    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n";
  return x;
}

std::string manifest_text(const Description& d) {
  return fmt::format("unit {}\ncontroller {}\nmodel_name {}\n", enum_name(unit_kind_names(), d.unit), d.controller, d.model_name);
}

Manifest parse_manifest(std::string_view text) {
  Manifest m;
  std::map<std::string, std::string, std::less<>> kv;
  while (!text.empty()) {
    const std::size_t nl = text.find('\n');
    const std::string_view line = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view() : text.substr(nl + 1);
    if (line.empty()) continue;
    const std::size_t sp = line.find(' ');
    kv[std::string(line.substr(0, sp))] = sp == std::string_view::npos ? std::string() : std::string(line.substr(sp + 1));
  }
  const auto get = [&](const char* key) {
    const auto it = kv.find(key);
    if (it == kv.end()) throw ScenarioError(fmt::format("{}: no '{}' line", kManifestResource, key));
    return it->second;
  };
  const std::optional<UnitKind> unit = enum_value(unit_kind_names(), get("unit"));
  if (!unit) throw ScenarioError(fmt::format("{}: unit '{}' is neither controller nor plant", kManifestResource, get("unit")));
  m.unit = *unit;
  m.controller = get("controller");
  m.model_name = get("model_name");
  return m;
}

}  // namespace cats::fmu
