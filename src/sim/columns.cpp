#include "cats/sim/columns.hpp"

#include "cats/control/controller.hpp"

namespace cats {

std::vector<std::string> trajectory_columns(const Controller& controller) {
  std::vector<std::string> columns(kBaseColumnNames.begin(), kBaseColumnNames.end());
  for (const std::string_view name : controller.state_names()) columns.emplace_back(name);
  for (const std::string_view name : controller.signal_names()) columns.emplace_back(name);
  return columns;
}

std::span<const ColumnRename> column_renames() noexcept {
  // Issue 9 item 4: the sliding surface and B̂ got their units.
  static constexpr ColumnRename kRenames[] = {
      {"s", "s_mps", "dobapc"},
      {"b_hat", "b_hat_n_m_s", "dobapc"},
  };
  return kRenames;
}

}  // namespace cats
