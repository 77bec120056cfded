#pragma once
// Figures of merit of a run, computed from its output samples.
#include <string>
#include <utility>
#include <vector>

#include "cats/sim/simulate.hpp"

namespace cats {

// Time after which the paper judges the settled error (section 4: "after 0.3 seconds").
inline constexpr double kSettleTime_s = 0.3;

// Ordered (name, value) pairs:
//   max_abs_error_m, rms_error_m, max_abs_error_after_0p3s_m, rms_error_after_0p3s_m,
//   max_abs_u_v, rms_u_v, and max_abs_<signal> / max_abs_<signal>_after_0p3s for every
//   controller signal column. RMS values are over the output samples; a statistic over no
//   samples (e.g. after 0.3 s of a run that stopped earlier) is NaN.
using Metrics = std::vector<std::pair<std::string, double>>;

[[nodiscard]] Metrics compute_metrics(const Trajectory& trajectory, std::size_t first_signal_column);

[[nodiscard]] double metric(const Metrics& metrics, std::string_view name);

}  // namespace cats
