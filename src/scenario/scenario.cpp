#include "cats/scenario/scenario.hpp"

#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include "toml.hpp"

#include "cats/names.hpp"
#include "input.hpp"
#include "rig_params.hpp"
#include "section.hpp"

namespace cats {
namespace {
using detail::Range;
using detail::Section;
using detail::section;
using detail::parse_reduced;
using detail::parse_signal;

constexpr const char* kFolderNameRule = "1 to 100 bytes, no '/', '\\' or control characters, not starting with '.'";

// Makes a file stem a valid name: the default name must load wherever the file does.
std::string safe_folder_name(std::string stem) {
  const bool utf8 = detail::valid_utf8(stem);
  for (char& c : stem) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '/' || c == '\\' || u < 0x20 || u == 0x7F || (u >= 0x80 && !utf8)) c = '_';
  }
  if (stem.empty() || stem.front() == '.') stem.insert(stem.begin(), '_');
  while (stem.size() > 100) {
    stem.pop_back();
    while (!stem.empty() && (static_cast<unsigned char>(stem.back()) & 0xC0) == 0x80) stem.pop_back();
    if (!stem.empty() && static_cast<unsigned char>(stem.back()) >= 0xC0) stem.pop_back();
  }
  return stem;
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

namespace detail {
// A load or reference signal. unit is the suffix its value keys carry: "n" or "m".
Signal parse_signal(Section& sec, const std::string& unit, const std::string& default_type,
                    const std::filesystem::path& base_dir) {
  const std::string type = sec.choice("type", default_type, signal_type_names(unit == "n"));
  auto key = [&unit](const char* stem) { return fmt::format("{}_{}", stem, unit); };
  // Values: |F| <= 1e12 N (2e5 times eq. 28's peak), |x| <= 100 m; slopes reach that in 1 ms;
  // times within 1e9 s; frequencies up to 10 kHz (100 times the servo valve's bandwidth).
  const Range value = unit == "n" ? Range::symmetric(1e12) : Range::symmetric(100.0);
  const Range slope = unit == "n" ? Range::symmetric(1e15) : Range::symmetric(1e5);
  constexpr Range time = Range::non_negative(1e9);
  if (type == "paper") return Signal::paper_load();
  if (type == "constant") return Signal::constant(sec.number(key("value"), 0.0, value));
  if (type == "step") {
    return Signal(Signal::Step{sec.number(key("initial"), 0.0, value), sec.number(key("final"), 0.0, value),
                               sec.number("time_s", 0.0, time)});
  }
  if (type == "ramp") {
    const double start = sec.number("start_s", 0.0, time);
    const double end = sec.number("end_s", std::numeric_limits<double>::max(), time);
    if (end < start) sec.fail("end_s", fmt::format("expected end_s >= start_s = {}, got {}", start, end));
    return Signal(Signal::Ramp{sec.number(key("initial"), 0.0, value),
                               sec.number(fmt::format("slope_{}_per_s", unit), 0.0, slope), start, end});
  }
  if (type == "sine") {
    return Signal(Signal::Sine{sec.number(key("offset"), 0.0, value), sec.number(key("amplitude"), 0.0, value),
                               sec.number("frequency_hz", 1.0, Range::non_negative(1e4)),
                               sec.number("phase_rad", 0.0, Range::symmetric(1e3))});
  }
  if (type == "table") {
    std::vector<double> t = sec.numbers("time_s", time);
    std::vector<double> v = sec.numbers(key("value"), value);
    if (t.size() != v.size()) {
      sec.fail(key("value"), fmt::format("expected as many values as time_s entries ({}), got {}", t.size(), v.size()));
    }
    for (std::size_t i = 1; i < t.size(); ++i) {
      if (!(t[i] > t[i - 1])) sec.fail("time_s", fmt::format("expected strictly increasing times, entry {} is {} after {}", i, t[i], t[i - 1]));
    }
    return Signal(Signal::Table{std::move(t), std::move(v)});
  }
  // csv
  const std::string file = sec.string("file", "");
  if (file.empty()) sec.fail("file", "missing (the CSV file of a csv signal is required)");
  const std::string time_col = sec.string("time_column", "t_s");
  const std::string value_col = sec.string("value_column", "");
  if (value_col.empty()) sec.fail("value_column", "missing (the CSV column holding the values is required)");
  const std::filesystem::path path = std::filesystem::path(file).is_absolute() ? std::filesystem::path(file) : base_dir / file;
  try {
    return load_csv_signal(path, time_col, value_col);
  } catch (const ScenarioError& e) {
    // The CSV's own file and line, prefixed by the scenario key that names it.
    sec.fail("file", e.what());
  }
}

ReducedParams parse_reduced(SectionReader& sec, ReducedParams p, std::vector<std::string>& warnings) {
  // Ranges: wide but physical (docs/scenario.md gives the reason for each bound).
  p.inertia_kg_m2 = sec.number("inertia_kg_m2", p.inertia_kg_m2, Range::positive(1e20));
  p.piston_area_m2 = sec.number("piston_area_m2", p.piston_area_m2, Range::positive(100.0));
  p.initial_volume_m3 = sec.number("initial_volume_m3", p.initial_volume_m3, Range::positive(1e3));
  p.lever_arm_m = sec.number("lever_arm_m", p.lever_arm_m, Range::positive(100.0));
  p.supply_pressure_pa = sec.number("supply_pressure_pa", p.supply_pressure_pa, Range::closed(kOneBar_pa, kMaxPressure_pa));
  p.tank_pressure_pa = sec.number("tank_pressure_pa", p.tank_pressure_pa, Range::non_negative(kMaxPressure_pa));
  p.passive_pressure_pa = sec.number("passive_pressure_pa", p.passive_pressure_pa, Range::non_negative(kMaxPressure_pa));
  p.valve_gain_m3_per_s_v_sqrt_pa =
      sec.number("valve_gain_m3_per_s_v_sqrt_pa", p.valve_gain_m3_per_s_v_sqrt_pa, Range::positive(1e-3));
  p.bulk_modulus_pa = sec.number("bulk_modulus_pa", p.bulk_modulus_pa, Range::closed(1e6, 1e11));
  p.leakage_m3_per_s_pa = sec.number("leakage_m3_per_s_pa", p.leakage_m3_per_s_pa, Range::non_negative(1e-6));
  p.damping_n_m_s = sec.number("damping_n_m_s", p.damping_n_m_s, Range::non_negative(1e12));
  // Relations between keys, each in range by now. Blame a key the file sets over one it defaults.
  if (!(p.supply_pressure_pa > p.tank_pressure_pa)) {
    sec.fail(sec.has("supply_pressure_pa") || !sec.has("tank_pressure_pa") ? "supply_pressure_pa" : "tank_pressure_pa",
             fmt::format("expected supply pressure > tank pressure ({} Pa), got {} Pa", p.tank_pressure_pa,
                         p.supply_pressure_pa));
  }
  if (p.passive_pressure_pa < p.tank_pressure_pa || p.passive_pressure_pa > p.supply_pressure_pa) {
    if (sec.has("passive_pressure_pa")) {
      sec.fail("passive_pressure_pa", fmt::format("expected a pressure within [Pt, Ps] = [{}, {}] Pa, got {} Pa",
                                                  p.tank_pressure_pa, p.supply_pressure_pa, p.passive_pressure_pa));
    }
    const bool above = p.passive_pressure_pa > p.supply_pressure_pa;
    sec.fail(above ? "supply_pressure_pa" : "tank_pressure_pa",
             fmt::format("expected {} passive_pressure_pa = {} Pa (its default), got {} Pa", above ? "at least" : "at most",
                         p.passive_pressure_pa, above ? p.supply_pressure_pa : p.tank_pressure_pa));
  }
  // Plausibility: a pressure (other than the tank's) below 1 bar is most likely bar given as Pa.
  // (Ps below 1 bar is out of its range.)
  if (sec.has("passive_pressure_pa") && p.passive_pressure_pa < kOneBar_pa) {
    warnings.push_back(sec.note("passive_pressure_pa", below_one_bar(p.passive_pressure_pa)));
  }
  return p;
}

std::string below_one_bar(double v_pa) {
  return fmt::format("{} Pa is below 1 bar (1e5 Pa): a value in bar given in Pa?", v_pa);
}

}  // namespace detail

Signal load_csv_signal(const std::filesystem::path& file, const std::string& time_column,
                       const std::string& value_column) {
  const std::string name = file.string();
  std::string text = detail::read_input_file(file, "CSV", detail::kMaxCsvBytes);
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // a UTF-8 byte order mark (spreadsheets write one)
  // Cells are trimmed and may be quoted ("t_s"); cats reads commas only.
  auto split = [](std::string_view line) {
    std::vector<std::string> cells;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      std::string_view cell = line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
      const auto b = cell.find_first_not_of(" \t\r");
      const auto e = cell.find_last_not_of(" \t\r");
      cell = b == std::string_view::npos ? std::string_view() : cell.substr(b, e - b + 1);
      if (cell.size() >= 2 && cell.front() == '"' && cell.back() == '"') cell = cell.substr(1, cell.size() - 2);
      cells.emplace_back(cell);
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    return cells;
  };
  auto delimiter_hint = [](std::string_view line) -> std::string {
    if (line.find(',') != std::string_view::npos) return "";
    if (line.find(';') != std::string_view::npos) return " (the line has ';' but no ',': cats reads comma-separated values)";
    if (line.find('\t') != std::string_view::npos) return " (the line has tabs but no ',': cats reads comma-separated values)";
    return "";
  };
  std::string_view rest = text;
  std::size_t line_no = 0;
  auto next_line = [&](std::string_view& line) {
    if (rest.empty()) return false;
    const std::size_t nl = rest.find('\n');
    line = rest.substr(0, nl);
    rest.remove_prefix(nl == std::string_view::npos ? rest.size() : nl + 1);
    ++line_no;
    return true;
  };
  std::string_view line;
  if (!next_line(line)) throw ScenarioError(fmt::format("{}:1: empty CSV file (expected a header row)", name));
  const std::vector<std::string> header = split(line);
  auto find = [&](const std::string& col) {
    const auto it = std::find(header.begin(), header.end(), col);
    if (it == header.end()) {
      throw ScenarioError(fmt::format("{}:1: no column '{}' in header (columns: {}){}", name, col, fmt::join(header, ", "),
                                      delimiter_hint(line)));
    }
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t tc = find(time_column);
  const std::size_t vc = find(value_column);
  std::vector<double> t, v;
  while (next_line(line)) {
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    if (line.rfind("# incomplete:", 0) == 0) {  // cats/io/results.hpp: a run that did not finish
      throw ScenarioError(fmt::format("{}:{}: the file is marked incomplete ({}); expected a complete table", name,
                                      line_no, line.substr(2)));
    }
    const std::vector<std::string> cells = split(line);
    auto cell = [&](std::size_t c, const std::string& col) {
      if (c >= cells.size()) {
        throw ScenarioError(fmt::format("{}:{}: missing column '{}'{}", name, line_no, col, delimiter_hint(line)));
      }
      std::size_t used = 0;
      double x = std::numeric_limits<double>::quiet_NaN();
      try {
        x = std::stod(cells[c], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != cells[c].size() || cells[c].empty() || !std::isfinite(x)) {
        throw ScenarioError(fmt::format("{}:{}: column '{}': expected a finite number, got '{}'{}", name, line_no, col,
                                        cells[c], delimiter_hint(line)));
      }
      return x;
    };
    const double ti = cell(tc, time_column);
    const double vi = cell(vc, value_column);
    if (!(ti >= 0.0 && ti <= 1e9)) {  // as for time_s of a table
      throw ScenarioError(fmt::format("{}:{}: column '{}': expected a time >= 0 and <= 1e+09 s, got {}", name, line_no,
                                      time_column, ti));
    }
    if (!t.empty() && !(ti > t.back())) {
      throw ScenarioError(fmt::format("{}:{}: column '{}': expected strictly increasing times, got {} after {}", name,
                                      line_no, time_column, ti, t.back()));
    }
    t.push_back(ti);
    v.push_back(vi);
  }
  if (t.empty()) throw ScenarioError(fmt::format("{}: no data rows after the header", name));
  return Signal(Signal::Table{std::move(t), std::move(v)});
}

namespace {
Scenario read_scenario(const toml::table& root, const std::filesystem::path& file);
}  // namespace

Scenario load_scenario(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  const std::string fname = file.string();
  const std::string text = detail::read_input_file(file, "scenario", detail::kMaxScenarioBytes);
  detail::check_toml_text(text, fname);
  toml::table root;
  try {
    root = toml::parse(text, fname);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(fmt::format("{}:{}: TOML syntax error: {}", fname, e.source().begin.line, e.description()));
  }
  for (const std::string& o : overrides) apply_override(root, o);
  return read_scenario(root, file);
}

namespace {

Scenario read_scenario(const toml::table& root, const std::filesystem::path& file) {
  const std::string fname = file.string();
  std::set<std::string, std::less<>> kSections(reserved_section_names().begin(), reserved_section_names().end());
  for (const std::string& c : controller_names()) kSections.insert(c);
  for (auto&& [key, node] : root) {
    if (!kSections.count(key.str())) {
      throw UnknownKeyError(fmt::format("{}: unknown section or key '{}' (known sections: {})", detail::where(fname, &node),
                                      key.str(), fmt::join(kSections, ", ")));
    }
  }

  Scenario sc;
  sc.file = file;
  const std::filesystem::path base = file.parent_path();

  Section limits = section(root, "limits", fname);
  WorkLimits& lim = sc.sim.limits;
  for (auto [key, value] : {std::pair{"max_output_rows", &lim.max_output_rows}, std::pair{"max_samples", &lim.max_samples},
                            std::pair{"max_steps", &lim.max_steps}}) {
    *value = limits.number(key, *value, Range::positive(1e15));
  }
  limits.finish();

  Section meta = section(root, "scenario", fname);
  if (meta.has("name")) {
    sc.name = meta.string("name", "");
    if (const std::string why = scenario_name_problem(sc.name); !why.empty()) {
      meta.expected("name", fmt::format("a folder name for results/<name>/ ({}: {})", kFolderNameRule, why));
    }
  } else {
    sc.name = safe_folder_name(file.stem().string());
  }
  sc.description = meta.string("description", "");
  sc.sim.duration_s = meta.number("duration_s", 10.0, Range::positive(1e6));
  sc.sim.output_period_s = meta.number("output_period_s", 1e-3, Range::positive(1e3));
  // Bounds on the work a scenario asks for, so that a typo (1e-300) is an error, not a hang.
  if (sc.sim.duration_s / sc.sim.output_period_s > lim.max_output_rows) {
    meta.fail("output_period_s", fmt::format("expected at most {:g} output rows (duration_s / output_period_s; "
                                             "limits.max_output_rows), got {:.3g}",
                                             lim.max_output_rows, sc.sim.duration_s / sc.sim.output_period_s));
  }
  sc.seed = static_cast<std::uint64_t>(meta.integer("seed", 1, 0, 9007199254740992LL));
  sc.sim.sampling.seed = sc.seed;
  meta.finish();

  Section plant = section(root, "plant", fname);
  sc.plant_model = plant.choice("model", "reduced", plant_names());
  sc.reduced = parse_reduced(plant, ReducedParams{}, sc.warnings);
  plant.finish();

  Section init = section(root, "initial", fname);
  sc.initial.x_m = init.number("x_m", 0.0, Range::symmetric(10.0));
  sc.initial.v_mps = init.number("v_mps", 0.0, Range::symmetric(100.0));
  sc.initial.p1_pa = init.number("p1_pa", sc.reduced.passive_pressure_pa, Range::non_negative(detail::kMaxPressure_pa));
  if (sc.initial.p1_pa < sc.reduced.tank_pressure_pa || sc.initial.p1_pa > sc.reduced.supply_pressure_pa) {
    init.fail("p1_pa", fmt::format("expected a pressure within [Pt, Ps] = [{}, {}] Pa, got {} Pa",
                                   sc.reduced.tank_pressure_pa, sc.reduced.supply_pressure_pa, sc.initial.p1_pa));
  }
  if (sc.reduced.initial_volume_m3 + sc.reduced.piston_area_m2 * sc.initial.x_m <= 0.0) {
    init.fail("x_m", fmt::format("expected V0 + A·x > 0, i.e. x > {} m, got {} m",
                                 -sc.reduced.initial_volume_m3 / sc.reduced.piston_area_m2, sc.initial.x_m));
  }
  if (init.has("p1_pa") && sc.initial.p1_pa < detail::kOneBar_pa) {
    sc.warnings.push_back(init.note("p1_pa", detail::below_one_bar(sc.initial.p1_pa)));
  }
  init.finish();

  Section load = section(root, "load", fname);
  sc.load_lever_arm_m = load.number("lever_arm_m", 5.0, Range::positive(100.0));
  sc.load_force_n = parse_signal(load, "n", "paper", base);
  load.finish();

  Section ref = section(root, "reference", fname);
  sc.reference_m = parse_signal(ref, "m", "constant", base);
  ref.finish();

  Section control = section(root, "control", fname);
  sc.controller = control.choice("controller", "pid", controller_names());
  sc.sim.mode = control.enumeration("mode", ControlMode::continuous, control_mode_names());
  sc.sim.sample_period_s = control.number("sample_period_s", 1e-3, Range::positive(10.0));
  if (sc.sim.mode == ControlMode::sampled && sc.sim.duration_s / sc.sim.sample_period_s > lim.max_samples) {
    control.fail("sample_period_s", fmt::format("expected at most {:g} samples (duration_s / sample_period_s; "
                                                "limits.max_samples), got {:.3g}",
                                                lim.max_samples, sc.sim.duration_s / sc.sim.sample_period_s));
  }
  sc.sim.command_limit_v = control.number("command_limit_v", 10.0, Range::positive(1e3));
  // Sampling effects of the actuator side (docs/sampling.md); off by default.
  sc.sim.sampling.delay_samples = control.number("delay_samples", 0.0, Range::non_negative(1000.0));
  sc.sim.sampling.dac_bits = static_cast<int>(control.integer("dac_bits", 0, 0, 32));
  const bool sampled = sc.sim.mode == ControlMode::sampled;
  control.finish();

  Section sens = section(root, "sensors", fname);
  SensorSettings& ss = sc.sim.sampling.sensors;
  ss.displacement_resolution_m = sens.number("displacement_resolution_m", 0.0, Range::non_negative(1.0));
  ss.displacement_noise_m = sens.number("displacement_noise_m", 0.0, Range::non_negative(1.0));
  ss.velocity_noise_mps = sens.number("velocity_noise_mps", 0.0, Range::non_negative(100.0));
  ss.pressure_adc_bits = static_cast<int>(sens.integer("pressure_adc_bits", 0, 0, 32));
  const Range pressure = Range::symmetric(detail::kMaxPressure_pa);
  ss.pressure_range_min_pa = sens.number("pressure_range_min_pa", ss.pressure_range_min_pa, pressure);
  ss.pressure_range_max_pa = sens.number("pressure_range_max_pa", ss.pressure_range_max_pa, pressure);
  if (!(ss.pressure_range_max_pa > ss.pressure_range_min_pa)) {
    sens.fail("pressure_range_max_pa", fmt::format("expected more than pressure_range_min_pa = {} Pa, got {} Pa",
                                                   ss.pressure_range_min_pa, ss.pressure_range_max_pa));
  }
  if (ss.pressure_adc_bits > 0 && (ss.pressure_range_min_pa > sc.reduced.tank_pressure_pa ||
                                   ss.pressure_range_max_pa < sc.reduced.supply_pressure_pa)) {
    // The transducers saturate inside the working range: y3 is wrong while max |e| may look fine.
    sc.warnings.push_back(sens.note(ss.pressure_range_max_pa < sc.reduced.supply_pressure_pa ? "pressure_range_max_pa"
                                                                                             : "pressure_range_min_pa",
                                    fmt::format("the pressure sensor range [{}, {}] Pa does not cover [Pt, Ps] = "
                                                "[{}, {}] Pa: the measured pressures saturate",
                                                ss.pressure_range_min_pa, ss.pressure_range_max_pa,
                                                sc.reduced.tank_pressure_pa, sc.reduced.supply_pressure_pa)));
  }
  ss.pressure_noise_pa = sens.number("pressure_noise_pa", 0.0, Range::non_negative(1e8));
  ss.velocity_source = sens.enumeration("velocity_source", VelocitySource::measured, velocity_source_names());
  ss.velocity_filter_time_constant_s = sens.number("velocity_filter_time_constant_s", 0.0, Range::non_negative(100.0));
  if (ss.velocity_source == VelocitySource::measured && ss.velocity_filter_time_constant_s > 0.0) {
    sens.fail("velocity_filter_time_constant_s", "has no effect unless velocity_source = \"differentiated\"");
  }
  if (!sampled && sc.sim.sampling.any()) {
    // Sensors, DAC and delay are modelled at the sample instants only.
    constexpr const char* why = "sampling effects need control.mode = \"sampled\" (the mode is continuous)";
    if (sc.sim.sampling.delay_samples > 0.0) control.fail("delay_samples", why);
    if (sc.sim.sampling.dac_bits > 0) control.fail("dac_bits", why);
    for (const char* key : {"displacement_resolution_m", "displacement_noise_m", "velocity_noise_mps",
                            "pressure_adc_bits", "pressure_noise_pa", "velocity_source"}) {
      if (sens.has(key)) sens.fail(key, why);
    }
  }
  sens.finish();

  // Every registered controller's section, whichever controller runs (so that a typo in one is
  // found on every run): the controller's own parser, over the sections read so far.
  for (const std::string& name : controller_names()) {
    Section sec = section(root, name, fname);
    sc.controller_params[name] = controller_entry_for(name).parse(sec, ControllerContext{sc, sc.warnings});
    sec.finish();
  }

  Section integ = section(root, "integrator", fname);
  IntegratorSettings& is = sc.sim.integrator;
  is.method = integ.enumeration("method", IntegratorMethod::dopri5, integrator_names());
  // Tolerances: relative errors, between 1e-15 (a few ulp) and 0.1 (10 %).
  is.step_s = integ.number("step_s", is.step_s, Range::positive(1.0));
  is.rel_tol = integ.number("rel_tol", is.rel_tol, Range::closed(1e-15, 0.1));
  is.abs_tol = integ.number("abs_tol", is.abs_tol, Range::closed(1e-15, 0.1));
  is.max_step_s = integ.number("max_step_s", is.max_step_s, Range::positive(10.0));
  const double max_steps = lim.max_steps;
  if (is.method == IntegratorMethod::rk4 && sc.sim.duration_s / is.step_s > max_steps) {
    integ.fail("step_s", fmt::format("expected at least duration_s / {:g} = {:.3g} s (at most {:g} steps; "
                                     "limits.max_steps), got {:.3g} s",
                                     max_steps, sc.sim.duration_s / max_steps, max_steps, is.step_s));
  }
  if (is.method != IntegratorMethod::rk4 && sc.sim.duration_s / is.max_step_s > max_steps) {
    integ.fail("max_step_s", fmt::format("expected at least duration_s / {:g} = {:.3g} s (limits.max_steps), got {:.3g} s",
                                         max_steps, sc.sim.duration_s / max_steps, is.max_step_s));
  }
  integ.finish();

  sc.rig = detail::parse_rig(root, fname, sc.reduced, sc.load_lever_arm_m, sc.warnings);

  // [spec]: each limit a number, or "off" (docs/spec.md).
  Section spec = section(root, "spec", fname);
  sc.spec.settle_time_s = spec.number("settle_time_s", sc.spec.settle_time_s, Range::non_negative(1e6));
  for (const SpecKey& k : spec_keys()) {
    std::optional<double>& limit = sc.spec.*k.limit;
    const Range range = k.zero_allowed ? Range::non_negative(1e15) : Range::positive(1e15);
    const toml::node* n = spec.raw(k.name);
    if (n && n->is_string()) {
      if (n->value_or(std::string()) != "off") spec.expected(k.name, fmt::format("{} or \"off\"", range.text()));
      spec.mark(k.name);
      limit.reset();
    } else {
      limit = spec.number(k.name, limit.value_or(0.0), range);
    }
  }
  spec.finish();
  return sc;
}

}  // namespace

const std::vector<std::string>& reserved_section_names() {
  static const std::vector<std::string> names = {"scenario", "limits",     "plant",   "initial", "load", "reference",
                                                 "control",  "integrator", "sensors", "rig",  "spec"};
  return names;
}

ReducedParams read_reduced_params(SectionReader& sec, ReducedParams p, std::vector<std::string>& warnings) {
  return parse_reduced(sec, p, warnings);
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
        (void)parse_signal(sec, load ? "n" : "m", "constant", "/");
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
