// The controllers cats ships: one registration line each (registry.hpp). A controller's header
// declares its entry; its source defines the entry, its [section]'s parser and its validation.
#include "cats/control/adrc.hpp"
#include "cats/control/dobapc.hpp"
#include "cats/control/pid.hpp"

namespace cats {

const NameTable<Precision>& precision_names() {
  static const NameTable<Precision> t = {{"double", Precision::double_precision}, {"float", Precision::single_precision}};
  return t;
}

}  // namespace cats

namespace cats::detail {

std::vector<ControllerEntry> builtin_controllers() {
  return {
      pid_registry_entry(),
      dobapc_registry_entry(),
      adrc_registry_entry(),
  };
}

}  // namespace cats::detail
