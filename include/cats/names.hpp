#pragma once
// The one string <-> enum table of each simulator-wide choice (a controller's own choices, such
// as its discretisation, live in its header). The scenario loader, metrics.json and `cats list`
// read these.
#include <string>
#include <vector>

#include "cats/params.hpp"
#include "cats/sim/closed_loop.hpp"
#include "cats/sim/sampling.hpp"
#include "cats/sim/simulate.hpp"

namespace cats {

// [integrator] method
[[nodiscard]] const NameTable<IntegratorMethod>& integrator_names();
// [control] mode
[[nodiscard]] const NameTable<ControlMode>& control_mode_names();
// [sensors] velocity_source
[[nodiscard]] const NameTable<VelocitySource>& velocity_source_names();
// [load] / [reference] type: "paper" (the load of eq. 28, [load] only), then the shapes of Signal.
[[nodiscard]] std::vector<std::string> signal_type_names(bool load);

}  // namespace cats
