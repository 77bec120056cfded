// cats list [--markdown]: every controller, plant, integrator, discretisation, mode and
// load/reference type, and every key of every section with its unit, default and range, all read
// from the registry and the section parsers themselves (docs/scenario.md's tables can be made from it).
#include <algorithm>
#include <array>
#include <iostream>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/names.hpp"
#include "cats/registry.hpp"
#include "commands.hpp"

namespace cats::cli {
namespace {

struct Options {
  bool markdown = false;
};

// The unit a key's SI suffix names (longest suffix first); "" for a key without one.
std::string unit_of(std::string_view key) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 32> kSuffixes = {{
      {"_n_s_per_m", "N·s/m"}, {"_n_per_m", "N/m"}, {"_rad_s", "rad/s"}, {"_per_k", "1/K"}, {"_c", "°C"},
      {"_m3_per_s_v_sqrt_pa", "m³/(s·V·√Pa)"}, {"_m3_per_s_pa", "m³/(s·Pa)"}, {"_mps3_per_v", "m/s³/V"},
      {"_v_per_m_s", "V/(m·s)"}, {"_v_s_per_m", "V·s/m"}, {"_v_per_m", "V/m"}, {"_rad_per_s", "rad/s"},
      {"_m_per_s", "m/s"}, {"_n_per_s", "N/s"}, {"_n_m_s", "N·m·s"}, {"_kg_m2", "kg·m²"}, {"_m3_per_s", "m³/s"},
      {"_mps2", "m/s²"}, {"_mps", "m/s"}, {"_m2", "m²"}, {"_m3", "m³"}, {"_nm", "N·m"}, {"_pa", "Pa"},
      {"_hz", "Hz"}, {"_rad", "rad"}, {"_kg", "kg"}, {"_deg_c", "°C"}, {"_s", "s"}, {"_m", "m"}, {"_n", "N"},
      {"_v", "V"}, {"_bits", "bits"},
  }};
  std::string_view best_unit;
  std::size_t best = 0;
  for (const auto& [suffix, unit] : kSuffixes) {
    if (key.size() > suffix.size() && key.ends_with(suffix) && suffix.size() > best) {
      best = suffix.size();
      best_unit = unit;
    }
  }
  return std::string(best_unit);
}

std::string names_of(const std::vector<std::string>& names) { return fmt::format("{}", fmt::join(names, ", ")); }

void cmd_list(const Options& o) {
  const std::vector<KeyDescription> keys = describe_scenario_keys();
  std::string out;
  const bool md = o.markdown;
  auto heading = [&](std::string_view title) { out += md ? fmt::format("\n## {}\n\n", title) : fmt::format("\n{}\n", title); };
  auto item = [&](std::string_view name, std::string_view text) {
    out += md ? fmt::format("- `{}`: {}\n", name, text) : fmt::format("  {:<16} {}\n", name, text);
  };
  out += md ? "# cats: what a scenario can name\n" : "cats: what a scenario can name\n";
  heading("Controllers ([control] controller, --controller, --controllers; each has its own [section])");
  for (const std::string& name : controller_names()) {
    const ControllerEntry& e = controller_entry_for(name);
    item(name, fmt::format("{}{}", e.summary, e.default_compare ? " (compared by default)" : ""));
  }
  heading("Plants ([plant] model)");
  for (const PlantEntry& p : plant_entries()) {
    item(p.name, p.section.empty() ? p.summary : fmt::format("{} [{}]", p.summary, p.section));
  }
  heading("Integrators ([integrator] method)");
  item("method", names_of(enum_names(integrator_names())));
  heading("Control modes ([control] mode)");
  item("mode", names_of(enum_names(control_mode_names())));
  heading("Discretisations (sampled mode; each controller's own)");
  for (const KeyDescription& k : keys) {
    if (k.key == "discretisation") item(fmt::format("{}.{}", k.section, k.key), k.allowed);
  }
  heading("Load and reference types ([load] type, [reference] type)");
  item("load", names_of(signal_type_names(true)));
  item("reference", names_of(signal_type_names(false)));

  // Keys, section by section, in the order the loader reads them.
  std::vector<std::string> order;
  std::map<std::string, std::vector<const KeyDescription*>> by_section;
  for (const KeyDescription& k : keys) {
    if (!by_section.count(k.section)) order.push_back(k.section);
    by_section[k.section].push_back(&k);
  }
  heading("Keys (every key is optional unless its default says \"required\")");
  for (const std::string& section : order) {
    if (md) {
      out += fmt::format("\n### [{}]\n\n| key | unit | default | allowed | meaning |\n|---|---|---|---|---|\n", section);
    } else {
      out += fmt::format("\n[{}]\n", section);
    }
    for (const KeyDescription* k : by_section[section]) {
      const std::string unit = k->unit.empty() ? unit_of(k->key) : k->unit;
      if (md) {
        out += fmt::format("| `{}` | {} | {} | {} | {} |\n", k->key, unit, k->default_value, k->allowed, k->doc);
      } else {
        out += fmt::format("  {:<36} {:<14} default {:<14} {}{}\n", k->key, unit.empty() ? "-" : unit, k->default_value,
                           k->allowed, k->doc.empty() ? "" : fmt::format("; {}", k->doc));
      }
    }
  }
  std::cout << out;
}

}  // namespace

void register_list(CLI::App& app) {
  static Options o;
  CLI::App* cmd = app.add_subcommand(
      "list", "List every controller, plant, integrator, mode, discretisation and load/reference type, and every "
              "scenario key with its unit, default and range.");
  cmd->add_flag("--markdown", o.markdown, "Markdown tables instead of plain text");
  cmd->callback([] { guarded([] { cmd_list(o); }); });
}

}  // namespace cats::cli
