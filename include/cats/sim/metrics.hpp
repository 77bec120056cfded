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
//   max_abs_u_v, rms_u_v, saturated_fraction, and max_abs_<signal> / max_abs_<signal>_after_0p3s
//   for every controller signal column. RMS values are over the output samples; a statistic over
//   no samples (e.g. after 0.3 s of a run that stopped earlier) is NaN.
//   saturated_fraction: the fraction of the run's time [t_0, t_last] during which the applied
//   valve command is at its limit, |u| ≥ saturation_threshold_v(settings), with u held from each
//   output instant to the next (the logged u is the command applied from that instant on, so in
//   sampled mode with output instants on the command instants this is exact).
using Metrics = std::vector<std::pair<std::string, double>>;

// The smallest |u| that counts as saturated: command_limit_v, less one DAC LSB in sampled mode with
// a DAC (which turns +limit into limit − LSB), less 1e-9 of the limit for round-off.
[[nodiscard]] double saturation_threshold_v(const SimulationSettings& settings) noexcept;

[[nodiscard]] Metrics compute_metrics(const Trajectory& trajectory, std::size_t first_signal_column,
                                      const SimulationSettings& settings);

[[nodiscard]] double metric(const Metrics& metrics, std::string_view name);

}  // namespace cats
