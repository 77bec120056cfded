// [limits], [scenario], [control] and [integrator]: the run's own settings.
#include <fmt/format.h>

#include "cats/names.hpp"
#include "../input.hpp"
#include "../sections.hpp"

namespace cats::detail {
namespace {

constexpr const char* kFolderNameRule = "1 to 100 bytes, no '/', '\\' or control characters, not starting with '.'";

// Makes a file stem a valid name: the default name must load wherever the file does.
std::string safe_folder_name(std::string stem) {
  const bool utf8 = valid_utf8(stem);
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

}  // namespace

void parse_limits_section(Section& limits, Scenario& sc) {
  WorkLimits& lim = sc.sim.limits;
  for (auto [key, value] : {std::pair{"max_output_rows", &lim.max_output_rows}, std::pair{"max_samples", &lim.max_samples},
                            std::pair{"max_steps", &lim.max_steps}}) {
    *value = limits.number(key, *value, Range::positive(1e15));
  }
}

void parse_scenario_section(Section& meta, Scenario& sc) {
  if (meta.has("name")) {
    sc.name = meta.string("name", "");
    if (const std::string why = scenario_name_problem(sc.name); !why.empty()) {
      meta.expected("name", fmt::format("a folder name for results/<name>/ ({}: {})", kFolderNameRule, why));
    }
  } else {
    sc.name = safe_folder_name(sc.file.stem().string());
  }
  sc.description = meta.string("description", "");
  sc.sim.duration_s = meta.number("duration_s", 10.0, Range::positive(1e6));
  sc.sim.output_period_s = meta.number("output_period_s", 1e-3, Range::positive(1e3));
  // Bounds on the work a scenario asks for, so that a typo (1e-300) is an error, not a hang.
  const WorkLimits& lim = sc.sim.limits;
  if (sc.sim.duration_s / sc.sim.output_period_s > lim.max_output_rows) {
    meta.fail("output_period_s", fmt::format("expected at most {:g} output rows (duration_s / output_period_s; "
                                             "limits.max_output_rows), got {:.3g}",
                                             lim.max_output_rows, sc.sim.duration_s / sc.sim.output_period_s));
  }
  sc.seed = static_cast<std::uint64_t>(meta.integer("seed", 1, 0, 9007199254740992LL));
  sc.sim.sampling.seed = sc.seed;
}

void parse_control_section(Section& control, Scenario& sc) {
  sc.controller = control.choice("controller", default_controller_name(), controller_names());
  sc.sim.mode = control.enumeration("mode", ControlMode::continuous, control_mode_names());
  sc.sim.sample_period_s = control.number("sample_period_s", 1e-3, Range::positive(10.0));
  const WorkLimits& lim = sc.sim.limits;
  if (sc.sim.mode == ControlMode::sampled && sc.sim.duration_s / sc.sim.sample_period_s > lim.max_samples) {
    control.fail("sample_period_s", fmt::format("expected at most {:g} samples (duration_s / sample_period_s; "
                                                "limits.max_samples), got {:.3g}",
                                                lim.max_samples, sc.sim.duration_s / sc.sim.sample_period_s));
  }
  sc.sim.command_limit_v = control.number("command_limit_v", 10.0, Range::positive(1e3));
  // Sampling effects of the actuator side (docs/sampling.md); off by default.
  sc.sim.sampling.delay_samples = control.number("delay_samples", 0.0, Range::non_negative(1000.0));
  sc.sim.sampling.dac_bits = static_cast<int>(control.integer("dac_bits", 0, 0, 32));
}

void parse_integrator_section(Section& integ, Scenario& sc) {
  IntegratorSettings& is = sc.sim.integrator;
  is.method = integ.enumeration("method", IntegratorMethod::dopri5, integrator_names());
  // Tolerances: relative errors, between 1e-15 (a few ulp) and 0.1 (10 %).
  is.step_s = integ.number("step_s", is.step_s, Range::positive(1.0));
  is.rel_tol = integ.number("rel_tol", is.rel_tol, Range::closed(1e-15, 0.1));
  is.abs_tol = integ.number("abs_tol", is.abs_tol, Range::closed(1e-15, 0.1));
  is.max_step_s = integ.number("max_step_s", is.max_step_s, Range::positive(10.0));
  const double max_steps = sc.sim.limits.max_steps;
  if (is.method == IntegratorMethod::rk4 && sc.sim.duration_s / is.step_s > max_steps) {
    integ.fail("step_s", fmt::format("expected at least duration_s / {:g} = {:.3g} s (at most {:g} steps; "
                                     "limits.max_steps), got {:.3g} s",
                                     max_steps, sc.sim.duration_s / max_steps, max_steps, is.step_s));
  }
  if (is.method != IntegratorMethod::rk4 && sc.sim.duration_s / is.max_step_s > max_steps) {
    integ.fail("max_step_s", fmt::format("expected at least duration_s / {:g} = {:.3g} s (limits.max_steps), got {:.3g} s",
                                         max_steps, sc.sim.duration_s / max_steps, is.max_step_s));
  }
}

}  // namespace cats::detail
