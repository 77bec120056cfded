// The reduced plant's registry entry: its [plant] section's parser (Table 1), also used for
// dobapc's [dobapc.model]. Each key's plausible range is checked here; the relations between keys
// are ReducedParams::validate()'s, reported at the key the file sets.
#include <vector>

#include <fmt/format.h>

#include "cats/plant/reduced.hpp"
#include "cats/registry.hpp"
#include "cats/scenario/scenario.hpp"
#include "entries.hpp"
#include "../scenario/plausible.hpp"

namespace cats {
namespace {

using detail::kMaxPressure_pa;
using detail::kOneBar_pa;

struct Key {
  const char* key;
  double ReducedParams::*field;
  Range range;  // wide but physical (docs/scenario.md gives the reason for each bound)
  KeyDoc doc;
};

constexpr Key kKeys[] = {
    {"inertia_kg_m2", &ReducedParams::inertia_kg_m2, Range::positive(1e20), {"J, drive box and cutterhead inertia, Table 1"}},
    {"piston_area_m2", &ReducedParams::piston_area_m2, Range::positive(100.0), {"A, rod-less piston area, Table 1"}},
    {"initial_volume_m3", &ReducedParams::initial_volume_m3, Range::positive(1e3), {"V0, active chamber volume at x = 0, Table 1"}},
    {"lever_arm_m", &ReducedParams::lever_arm_m, Range::positive(100.0), {"L, drive box centre to cylinder axis, Table 1"}},
    {"supply_pressure_pa", &ReducedParams::supply_pressure_pa, Range::closed(kOneBar_pa, kMaxPressure_pa), {"Ps, Table 1 (> Pt)"}},
    {"tank_pressure_pa", &ReducedParams::tank_pressure_pa, Range::non_negative(kMaxPressure_pa), {"Pt, Table 1"}},
    {"passive_pressure_pa", &ReducedParams::passive_pressure_pa, Range::non_negative(kMaxPressure_pa), {"P2, the passive chambers' pressure, Table 1 (within [Pt, Ps])"}},
    {"valve_gain_m3_per_s_v_sqrt_pa", &ReducedParams::valve_gain_m3_per_s_v_sqrt_pa, Range::positive(1e-3), {"kq·kv, valve flow gain, Table 1"}},
    {"bulk_modulus_pa", &ReducedParams::bulk_modulus_pa, Range::closed(1e6, 1e11), {"βe, effective bulk modulus, Table 1"}},
    {"leakage_m3_per_s_pa", &ReducedParams::leakage_m3_per_s_pa, Range::non_negative(1e-6), {"Ct, leakage coefficient, Table 1"}},
    {"damping_n_m_s", &ReducedParams::damping_n_m_s, Range::non_negative(1e12), {"B, viscous damping (ours: the paper gives none)"}},
};

// validate()'s relation problems, blamed on a key the file sets rather than on one it defaults.
void blame_a_key_the_file_sets(const SectionReader& sec, const ReducedParams& p, ParamProblem& q) {
  if (q.key == "supply_pressure_pa") {
    if (!sec.has("supply_pressure_pa") && sec.has("tank_pressure_pa")) q.key = "tank_pressure_pa";
  } else if (q.key == "passive_pressure_pa" && !sec.has("passive_pressure_pa")) {
    const bool above = p.passive_pressure_pa > p.supply_pressure_pa;
    q = {above ? "supply_pressure_pa" : "tank_pressure_pa",
         fmt::format("{} passive_pressure_pa = {} Pa (its default)", above ? "at least" : "at most", p.passive_pressure_pa),
         fmt::format("{} Pa", above ? p.supply_pressure_pa : p.tank_pressure_pa)};
  }
}

}  // namespace

ReducedParams read_reduced_params(SectionReader& sec, ReducedParams p, std::vector<std::string>& warnings) {
  for (const Key& k : kKeys) p.*k.field = sec.number(k.key, p.*k.field, k.range, k.doc);
  std::vector<ParamProblem> problems = p.validate();
  if (!(p.supply_pressure_pa > p.tank_pressure_pa)) {
    // [Pt, Ps] is empty: P2 cannot lie in it, and saying so as well would only repeat Ps <= Pt.
    std::erase_if(problems, [](const ParamProblem& q) { return q.key == "passive_pressure_pa"; });
  }
  for (ParamProblem& q : problems) blame_a_key_the_file_sets(sec, p, q);
  if (!problems.empty()) sec.fail(problems);
  // Plausibility: a pressure (other than the tank's) below 1 bar is most likely bar given as Pa.
  // (Ps below 1 bar is out of its range.)
  if (sec.has("passive_pressure_pa") && p.passive_pressure_pa < kOneBar_pa) {
    warnings.push_back(sec.note("passive_pressure_pa", detail::below_one_bar(p.passive_pressure_pa)));
  }
  return p;
}

PlantEntry reduced_registry_entry() {
  return {"reduced", "the paper's reduced model, eq. (1)-(8): one lumped cylinder pair, [plant] parameters", "plant",
          [](SectionReader& sec, Scenario& sc) { sc.reduced = read_reduced_params(sec, sc.reduced, sc.warnings); },
          [](const Scenario& sc) -> std::unique_ptr<Plant> {
            return std::make_unique<ReducedPlant>(sc.reduced, sc.initial, sc.load_force_n, sc.load_lever_arm_m);
          }};
}

}  // namespace cats
