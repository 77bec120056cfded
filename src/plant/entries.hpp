#pragma once
// Internal: the plants cats ships, each entry defined beside its section's parser.
#include "cats/registry.hpp"

namespace cats {

[[nodiscard]] PlantEntry reduced_registry_entry();  // src/plant/reduced_section.cpp: [plant]
[[nodiscard]] PlantEntry rig_registry_entry();      // src/plant/rig_section.cpp: [rig]

}  // namespace cats
