#pragma once
// The columns of a run's rows, defined here only (docs/columns.md):
//   the base columns (kBaseColumnNames), then every controller memory state under its
//   state_names(), then the controller's derived signals under its signal_names().
// Every name carries its unit. Metrics (cats/sim/metrics.hpp) give max_abs_<name> and
// max_abs_<name>_after_0p3s for every column after the base ones.
#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cats {

class Controller;

inline constexpr std::array<std::string_view, 9> kBaseColumnNames = {
    "t_s",     // time
    "xd_m",    // reference x_d
    "x_m",     // cylinder displacement x1
    "v_mps",   // velocity x2
    "p1_pa",   // chamber pressures
    "p2_pa",
    "u_v",     // the valve command applied from this instant on (limited, held in sampled mode)
    "load_torque_nm",
    "error_m",  // x − x_d
};

// Number of trajectory columns before the controller's states and signals.
inline constexpr std::size_t kBaseColumns = kBaseColumnNames.size();

// Base columns, then controller.state_names(), then controller.signal_names().
[[nodiscard]] std::vector<std::string> trajectory_columns(const Controller& controller);

// The SI unit of a column, from its name's suffix (docs/columns.md), in ASCII for file formats
// that keep it beside the values (docs/formats.md): "_s" s, "_m" m, "_mps" m/s, "_mps2" m/s^2,
// "_mps3" m/s^3, "_pa" Pa, "_v" V, "_nm" N*m, "_m_s" m*s, "_n_m_s" N*m*s; "1" for the
// dimensionless codes faults_active and safety_tripped; empty for a name with no known suffix
// (a library user's own column). Metric names too: "<x>_per_s" is x's unit per second
// (u_variation_v_per_s: V/s), and "<x>_after_0p3s" is x's (max_abs_s_mps_after_0p3s: m/s).
[[nodiscard]] std::string column_unit(std::string_view name);

// A column renamed since an earlier release, and who logs it (docs/columns.md lists them).
struct ColumnRename {
  std::string_view before;
  std::string_view now;
  std::string_view controller;
};
[[nodiscard]] std::span<const ColumnRename> column_renames() noexcept;

}  // namespace cats
