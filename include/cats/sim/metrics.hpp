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
//   max_abs_u_v, rms_u_v, saturated_fraction, u_variation_v_per_s, rms_du_per_sample_v, and max_abs_<signal> / max_abs_<signal>_after_0p3s
//   for every controller signal column. RMS values are over the output samples; a statistic over
//   no samples (e.g. after 0.3 s of a run that stopped earlier) is NaN.
//   saturated_fraction: the fraction of the run's time [t_0, t_last] during which the applied
//   valve command is at its limit, |u| ≥ saturation_threshold_v(settings), with u held from each
//   output instant to the next (the logged u is the command applied from that instant on, so in
//   sampled mode with output instants on the command instants this is exact).
//   u_variation_v_per_s: the total variation of u, Σ|u_{i+1} − u_i| over the output rows, per
//   second of [t_0, t_last]; the command's chatter whatever the mode.
//   rms_du_per_sample_v: √(ΣΔu² / N), Δu between output rows, N = in sampled mode the number of
//   sample periods in [t_0, t_last] (or of output intervals, if fewer): the RMS change of the
//   command from one sample to the next, exact when every sample instant is an output instant;
//   with a coarser output grid, the change over one output interval. In continuous mode N is the
//   number of output intervals (a figure that depends on output_period_s; the spec ignores it).
using Metrics = std::vector<std::pair<std::string, double>>;

// The smallest |u| that counts as saturated: command_limit_v, less one DAC LSB in sampled mode with
// a DAC (which turns +limit into limit − LSB), less 1e-9 of the limit for round-off.
[[nodiscard]] double saturation_threshold_v(const SimulationSettings& settings) noexcept;

[[nodiscard]] Metrics compute_metrics(const Trajectory& trajectory, std::size_t first_signal_column,
                                      const SimulationSettings& settings);

[[nodiscard]] double metric(const Metrics& metrics, std::string_view name);

}  // namespace cats
