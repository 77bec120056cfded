// cats list [--markdown]: every controller, plant, integrator, discretisation, mode and
// load/reference type, and every key of every section with its unit, default and range, all read
// from the registry and the section parsers themselves (docs/scenario.md's tables can be made from it).
#include <algorithm>
#include <iostream>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/names.hpp"
#include "cats/registry.hpp"
#include "commands.hpp"
#include "key_units.hpp"

namespace cats::cli {
namespace {

struct Options {
  bool markdown = false;
};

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
