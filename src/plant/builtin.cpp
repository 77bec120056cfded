// The plants cats ships: one registration line each (registry.hpp). Each entry is defined beside
// its section's parser.
#include "entries.hpp"

namespace cats::detail {

std::vector<PlantEntry> builtin_plants() {
  return {
      reduced_registry_entry(),
      rig_registry_entry(),
  };
}

}  // namespace cats::detail
