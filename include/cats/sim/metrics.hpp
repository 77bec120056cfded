#pragma once
// Figures of merit of a run, computed from its output samples.
#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "cats/sim/columns.hpp"
#include "cats/sim/simulate.hpp"

namespace cats {

// Time after which the paper judges the settled error (section 4: "after 0.3 seconds").
inline constexpr double kSettleTime_s = 0.3;

// Ordered (name, value) pairs:
//   max_abs_error_m, rms_error_m, max_abs_error_after_0p3s_m, rms_error_after_0p3s_m,
//   max_abs_u_v, rms_u_v, saturated_fraction, u_variation_v_per_s, rms_du_per_sample_v, and max_abs_<name> / max_abs_<name>_after_0p3s
//   for every controller state and signal column (columns.hpp). RMS values are over the output samples; a statistic over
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

// From a recorded trajectory.
[[nodiscard]] Metrics compute_metrics(const Trajectory& trajectory, std::size_t first_signal_column,
                                      const SimulationSettings& settings);

// The metrics' names, in order, for a trajectory with these columns: the 9 fixed ones, then two per
// column from first_signal_column on (the controller's states and signals).
inline constexpr std::size_t kFixedMetrics = 9;
[[nodiscard]] std::vector<std::string> metric_names(std::span<const std::string> columns,
                                                    std::size_t first_signal_column);

// Running max |v|, Σv² and count of one quantity.
struct RunningStats {
  double max_abs = 0.0;
  double sum_sq = 0.0;
  std::size_t count = 0;
  void add(double v) noexcept {
    max_abs = std::max(max_abs, std::abs(v));
    sum_sq += v * v;
    ++count;
  }
  // Over no samples (a run that stopped before the settle time) there is no value: NaN, which
  // metrics.json writes as null, rather than a 0 that reads as perfect tracking.
  [[nodiscard]] double max() const noexcept { return count ? max_abs : std::numeric_limits<double>::quiet_NaN(); }
  [[nodiscard]] double rms() const noexcept {
    return count ? std::sqrt(sum_sq / static_cast<double>(count)) : std::numeric_limits<double>::quiet_NaN();
  }
};

// The sums the metrics are made of (compute_metrics and MetricsAccumulator fill them the same way).
struct MetricSums {
  RunningStats error, error_settled, u;
  double saturated_s = 0.0;  // Σ output intervals that start with |u| at the limit
  double variation_v = 0.0;  // Σ|Δu| between consecutive rows
  double du_sq = 0.0;        // ΣΔu²
  double span_s = 0.0;       // t_last − t_0
  std::size_t rows = 0;
};
[[nodiscard]] Metrics assemble_metrics(const MetricSums& sums, std::span<const std::string> columns,
                                       std::size_t first_signal_column, std::span<const RunningStats> sig,
                                       std::span<const RunningStats> sig_settled, const SimulationSettings& settings);

// The metrics computed online, row by row, in constant memory: after the run, metrics() equals
// compute_metrics() of the same rows bit for bit (the same operations in the same order).
class MetricsAccumulator final : public RowSink {
 public:
  explicit MetricsAccumulator(const SimulationSettings& settings, std::size_t first_signal_column = kBaseColumns);
  void begin(std::span<const std::string> columns, std::size_t expected_rows) override;
  void row(std::span<const double> values) noexcept override;
  void end(const RunEnd& /*how*/) override {}
  [[nodiscard]] Metrics metrics() const;

 private:
  SimulationSettings settings_;
  double saturated_v_;
  std::size_t first_;
  std::vector<std::string> columns_;
  std::size_t t_col_ = 0, e_col_ = 0, u_col_ = 0;
  MetricSums sums_;
  std::vector<RunningStats> sig_, sig_settled_;
  double t0_ = 0.0, t_prev_ = 0.0, u_prev_ = 0.0;
};

[[nodiscard]] double metric(const Metrics& metrics, std::string_view name);

}  // namespace cats
