// [[fault]]: the faults of a run, an array of tables in file order (docs/faults.md). Each table:
// kind, target, start_s, end_s or duration_s (neither: to the end of the run), and the kind's
// parameters, whose names carry the target's unit (offset_m, rate_pa_per_s, sigma_mps, …).
// Kinds on the valve, the plant (hydraulics) or the load have one target each, the default.
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "cats/names.hpp"
#include "cats/registry.hpp"
#include "cats/sim/faults.hpp"
#include "../sections.hpp"

namespace cats::detail {
namespace {

const std::vector<std::string>& kind_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (int k = 0; k <= static_cast<int>(kLastFaultKind); ++k) v.emplace_back(fault_kind_name(static_cast<FaultKind>(k)));
    return v;
  }();
  return names;
}

// A kind whose target has a default (every kind but the sensors').
bool has_default_target(const std::string& name) {
  for (int k = 0; k <= static_cast<int>(kLastFaultKind); ++k) {
    if (fault_kind_name(static_cast<FaultKind>(k)) == name) return !is_sensor_fault(static_cast<FaultKind>(k));
  }
  return false;
}

FaultKind kind_of(const std::string& name) {
  for (int k = 0;; ++k) {
    if (fault_kind_name(static_cast<FaultKind>(k)) == name) return static_cast<FaultKind>(k);
  }
}

// The largest size a sensor fault may have on a target, in its unit (far beyond any sensor).
double target_bound(FaultTarget t) {
  switch (t) {
    case FaultTarget::x: return 10.0;
    case FaultTarget::v: return 100.0;
    default: return kMaxPressure_pa;
  }
}

// plant_conditions: the scenario's plant's Plant::supported_conditions().
Fault parse_fault(Section& sec, const Scenario& sc, const std::string& table_at, unsigned plant_conditions) {
  Fault f;
  // A parameter the kind needs: missing is an error at the table's line.
  auto required = [&](const std::string& key, Range range, KeyDoc doc) {
    if (!sec.has(key)) {
      throw ScenarioError(fmt::format("{}: {}.{}: missing (fault kind \"{}\" needs it: expected {})", table_at, sec.name(), key,
                                      fault_kind_name(f.kind), range.text()));
    }
    return *sec.optional_number(key, range, doc);
  };
  const std::string kind = sec.choice("kind", "", kind_names(), {"what fails"});
  f.kind = kind_of(kind);
  const bool sensor = is_sensor_fault(f.kind);
  const std::string fixed(fault_target_name(fixed_target(f.kind)));
  const std::vector<std::string> targets =
      sensor ? std::vector<std::string>{"x", "v", "p1", "p2"} : std::vector<std::string>{fixed};
  const std::string target =
      sec.choice("target", sensor ? "" : fixed, targets, {"the sensor, or the valve, plant or load (one per kind)"});
  for (int t = 0; t <= static_cast<int>(FaultTarget::load); ++t) {
    if (fault_target_name(static_cast<FaultTarget>(t)) == target) f.target = static_cast<FaultTarget>(t);
  }
  const double horizon = 1e9;
  f.start_s = sec.number("start_s", 0.0, Range::non_negative(horizon), {"onset", "s"});
  const std::optional<double> end = sec.optional_number("end_s", Range::non_negative(horizon), {"end (exclusive)", "s"});
  const std::optional<double> duration = sec.optional_number("duration_s", Range::positive(horizon), {"length", "s"});
  if (end && duration) sec.fail("duration_s", "expected end_s or duration_s, not both");
  if (end && !(*end > f.start_s)) sec.fail("end_s", fmt::format("expected more than start_s = {} s, got {} s", f.start_s, *end));
  f.end_s = end ? *end : duration ? f.start_s + *duration : std::numeric_limits<double>::infinity();

  const std::string unit(fault_target_unit(f.target));
  const bool valve = f.target == FaultTarget::valve;
  const double bound = valve ? sc.sim.command_limit_v : target_bound(f.target);
  const double ps = sc.reduced.supply_pressure_pa, pt = sc.reduced.tank_pressure_pa;
  constexpr double kMaxTorque_nm = 1e10;  // far beyond any TBM's drive (ours)
  switch (f.kind) {
    case FaultKind::stuck:
    case FaultKind::stuck_spool: break;
    case FaultKind::bias:
    case FaultKind::null_shift:
      f.value = required("offset_" + unit, Range::symmetric(bound), {"added to the signal", unit});
      break;
    case FaultKind::drift:
      f.value = required("rate_" + unit + "_per_s", Range::symmetric(bound), {"slope of the added error", unit + "/s"});
      break;
    case FaultKind::gain:
      f.value = required("factor", Range::symmetric(100.0), {"the signal is multiplied by it"});
      break;
    case FaultKind::gain_loss:
      f.value = required("factor", Range::non_negative(1.0), {"the command is multiplied by it"});
      break;
    case FaultKind::dead_zone:
      f.value = required("band_" + unit, Range::positive(bound), {"half width: |u| <= band gives 0", unit});
      break;
    case FaultKind::broken_wire:
      f.value = sec.number("fail_safe_v", 0.0, Range::symmetric(bound), {"the command the valve then receives", "V"});
      break;
    case FaultKind::dropout: {
      f.probability = required("probability", Range::closed(0.0, 1.0), {"per sample"});
      const std::string hold = sec.choice("hold", "last", {"last", "zero"}, {"a lost sample reads the last value, or 0"});
      f.hold_last = hold == "last";
      break;
    }
    case FaultKind::noise_burst:
      f.value = required("sigma_" + unit, Range::positive(bound), {"standard deviation, per sample", unit});
      break;
    case FaultKind::spikes:
      f.value = required("amplitude_" + unit, Range::positive(bound), {"each spike's size, sign at random", unit});
      f.rate_hz = required("rate_hz", Range::positive(1e9), {"mean rate (Poisson)", "Hz"});
      break;
    case FaultKind::spool_bandwidth:
      f.value = required("factor", Range::closed(0.0, 1.0), {"the spool's natural frequency is multiplied by it, in (0, 1]"});
      if (!(f.value > 0.0)) sec.fail("factor", fmt::format("expected a factor in (0, 1], got {}", f.value));
      break;
    case FaultKind::supply_sag:
      f.value = required("supply_pressure_pa", Range::closed(pt, ps),
                         {"the supply pressure reached, within [tank, supply] pressure of [plant]", "Pa"});
      f.ramp_s = sec.number("ramp_s", 0.0, Range::non_negative(horizon), {"time to fall there linearly from the nominal (0: a step)", "s"});
      break;
    case FaultKind::leakage:
      f.value = required("factor", Range::non_negative(1e6), {"the internal leakage coefficient is multiplied by it"});
      break;
    case FaultKind::air:
      f.value = required("air_fraction", Range::closed(0.0, 0.5),
                         {"entrained air by volume at atmospheric pressure, in place of [rig.oil] air_fraction (ours: at most 0.5)"});
      break;
    case FaultKind::relief_stuck:
      f.relief_open = sec.choice("state", "", {"open", "closed"}, {"fully open whatever the pressure, or no flow"}) == "open";
      break;
    case FaultKind::load_step:
      f.value = required("torque_nm", Range::symmetric(kMaxTorque_nm),
                         {"extra torque on the drive box, + in the sense of the design load", "N·m"});
      break;
    case FaultKind::impacts: {
      f.rate_hz = required("rate_hz", Range::positive(1e6), {"mean arrival rate (Poisson)", "Hz"});
      f.width_s = required("width_s", Range::positive(1e3), {"each half-sine pulse's length", "s"});
      f.amplitude_min_nm = required("amplitude_min_nm", Range::non_negative(kMaxTorque_nm), {"smallest peak", "N·m"});
      f.amplitude_max_nm = required("amplitude_max_nm", Range::non_negative(kMaxTorque_nm), {"largest peak (uniform between)", "N·m"});
      if (!(f.amplitude_max_nm >= f.amplitude_min_nm)) {
        sec.fail("amplitude_max_nm", fmt::format("expected at least amplitude_min_nm = {} N·m, got {} N·m", f.amplitude_min_nm,
                                                 f.amplitude_max_nm));
      }
      const std::string sign = sec.choice("sign", "random", {"random", "positive", "negative"},
                                          {"each pulse's sign: + in the sense of the design load, or ± with probability ½"});
      f.sign = sign == "positive" ? 1 : sign == "negative" ? -1 : 0;
      break;
    }
  }
  // The mode and the plant, read before: checked here to name the line.
  if (const std::string why =
          fault_problem(std::span<const Fault>(&f, 1), {sc.sim.mode, sc.plant_model, plant_conditions, sc.sim.duration_s});
      !why.empty()) {
    sec.fail("kind", why.substr(why.find(':') + 2));
  }
  return f;
}

}  // namespace

void parse_fault_tables(const toml::table& root, const std::string& file, Scenario& sc) {
  const toml::node* n = root.get("fault");
  if (n == nullptr) return;
  const toml::array* arr = n->as_array();
  if (arr == nullptr || !arr->is_array_of_tables()) {
    throw ScenarioError(fmt::format("{}: fault: expected [[fault]] tables, got {}", where(file, n), describe_node(*n)));
  }
  if (arr->size() > kMaxFaults) {
    throw ScenarioError(fmt::format("{}: fault: expected at most {} [[fault]] tables, got {}", where(file, n), kMaxFaults,
                                    arr->size()));
  }
  // What the scenario's plant can represent (plant-side faults): the plant itself says.
  const unsigned plant_conditions = make_plant(sc)->supported_conditions();
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::table& t = *arr->get(i)->as_table();
    const bool valve_default = t.get("kind") && has_default_target(t.get("kind")->value_or(std::string()));
    for (const char* key : {"kind", "target"}) {
      if (t.get(key) == nullptr && (std::string_view(key) == "kind" || !valve_default)) {
        throw ScenarioError(fmt::format("{}: fault[{}].{}: missing (expected {})", where(file, &t), i, key,
                                        std::string_view(key) == "kind" ? fmt::format("one of {}", fmt::join(kind_names(), ", "))
                                                                        : std::string("one of x, v, p1, p2")));
      }
    }
    Section sec(&t, fmt::format("fault[{}]", i), file);
    sc.sim.faults.push_back(parse_fault(sec, sc, where(file, &t), plant_conditions));
    sec.finish();
  }
}

}  // namespace cats::detail
