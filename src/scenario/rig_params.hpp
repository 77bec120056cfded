#pragma once
// Internal: the [rig] section of a scenario file (docs/rig.md lists every key).
#include <string>
#include <vector>

#include "toml.hpp"

#include "cats/plant/rig.hpp"

namespace cats::detail {

// Reads [rig] and its sub-tables over default_rig_params(table1, load_lever_arm_m). Unknown keys
// are errors. Throws ScenarioError. Plausibility warnings ("file:line: key: ...", a relief
// pressure below 1 bar) are appended to warnings.
[[nodiscard]] RigParams parse_rig(const toml::table& root, const std::string& file, const ReducedParams& table1,
                                  double load_lever_arm_m, std::vector<std::string>& warnings);

}  // namespace cats::detail
