#include "cats/sim/columns.hpp"

#include <utility>

#include "cats/control/controller.hpp"

namespace cats {

std::vector<std::string> trajectory_columns(const Controller& controller) {
  std::vector<std::string> columns(kBaseColumnNames.begin(), kBaseColumnNames.end());
  for (const std::string_view name : controller.state_names()) columns.emplace_back(name);
  for (const std::string_view name : controller.signal_names()) columns.emplace_back(name);
  return columns;
}

std::string column_unit(std::string_view name) {
  // A metric of a column after the settling time is in the column's unit (metrics.hpp).
  if (name.ends_with("_after_0p3s")) name.remove_suffix(std::string_view("_after_0p3s").size());
  // A rate: the unit of what changes, per second.
  if (name.ends_with("_per_s")) {
    const std::string unit = column_unit(name.substr(0, name.size() - std::string_view("_per_s").size()));
    return unit.empty() ? std::string() : unit + "/s";
  }
  if (name == "faults_active" || name == "safety_tripped") return "1";
  // Longest suffix first: "_n_m_s" before "_m_s" before "_s".
  static constexpr std::pair<std::string_view, std::string_view> kSuffixes[] = {
      {"_n_m_s", "N*m*s"}, {"_m_s", "m*s"}, {"_mps3", "m/s^3"}, {"_mps2", "m/s^2"}, {"_mps", "m/s"},
      {"_nm", "N*m"},      {"_pa", "Pa"},   {"_s", "s"},         {"_m", "m"},         {"_v", "V"},
  };
  for (const auto& [suffix, unit] : kSuffixes) {
    if (name.size() > suffix.size() && name.ends_with(suffix)) return std::string(unit);
  }
  return {};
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
