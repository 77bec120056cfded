#include "cats/sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace cats {

double saturation_threshold_v(const SimulationSettings& settings) noexcept {
  const double limit = settings.command_limit_v;
  const int bits = settings.sampling.dac_bits;
  // dac(): lsb = limit/2^(bits−1), and +limit comes out as limit − lsb.
  const double lsb = settings.mode == ControlMode::sampled && bits > 0 ? std::ldexp(limit, 1 - bits) : 0.0;
  return limit - lsb - 1e-9 * limit;
}

Metrics compute_metrics(const Trajectory& trajectory, std::size_t first_signal_column,
                        const SimulationSettings& settings) {
  const double saturated_v = saturation_threshold_v(settings);
  const std::size_t t_col = trajectory.column("t_s");
  const std::size_t e_col = trajectory.column("error_m");
  const std::size_t u_col = trajectory.column("u_v");
  const std::size_t cols = trajectory.columns.size();
  RunningStats error, error_settled, u;
  // Left-endpoint rule: the u logged at t_i is the command applied from t_i on.
  double saturated_s = 0.0;
  double variation_v = 0.0, du_sq = 0.0;  // Σ|Δu| and ΣΔu² between consecutive output rows
  std::vector<RunningStats> sig(cols - first_signal_column), sig_settled(cols - first_signal_column);
  for (std::size_t row = 0; row < trajectory.rows(); ++row) {
    const bool settled = trajectory.at(row, t_col) >= kSettleTime_s;
    error.add(trajectory.at(row, e_col));
    u.add(trajectory.at(row, u_col));
    if (row + 1 < trajectory.rows() && std::abs(trajectory.at(row, u_col)) >= saturated_v) {
      saturated_s += trajectory.at(row + 1, t_col) - trajectory.at(row, t_col);
    }
    if (row > 0) {
      const double du = trajectory.at(row, u_col) - trajectory.at(row - 1, u_col);
      variation_v += std::abs(du);
      du_sq += du * du;
    }
    if (settled) error_settled.add(trajectory.at(row, e_col));
    for (std::size_t c = first_signal_column; c < cols; ++c) {
      sig[c - first_signal_column].add(trajectory.at(row, c));
      if (settled) sig_settled[c - first_signal_column].add(trajectory.at(row, c));
    }
  }
  const double span_s = trajectory.rows() > 1
                            ? trajectory.at(trajectory.rows() - 1, t_col) - trajectory.at(0, t_col)
                            : 0.0;
  const MetricSums sums{error, error_settled, u, saturated_s, variation_v, du_sq, span_s, trajectory.rows()};
  return assemble_metrics(sums, trajectory.columns, first_signal_column, sig, sig_settled, settings);
}

Metrics assemble_metrics(const MetricSums& m, std::span<const std::string> columns, std::size_t first_signal_column,
                         std::span<const RunningStats> sig, std::span<const RunningStats> sig_settled,
                         const SimulationSettings& settings) {
  // Command samples in the span: one per period, or one per output interval when the output is
  // coarser than the period (each Δu then spans several samples) or in continuous mode.
  const double intervals = static_cast<double>(m.rows > 1 ? m.rows - 1 : 0);
  const double samples =
      settings.mode == ControlMode::sampled ? std::min(intervals, m.span_s / settings.sample_period_s) : intervals;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::string> names = metric_names(columns, first_signal_column);
  const double values[kFixedMetrics] = {
      m.error.max(),
      m.error.rms(),
      m.error_settled.max(),
      m.error_settled.rms(),
      m.u.max(),
      m.u.rms(),
      m.span_s > 0.0 ? m.saturated_s / m.span_s : nan,
      m.span_s > 0.0 ? m.variation_v / m.span_s : nan,
      samples > 0.0 ? std::sqrt(m.du_sq / samples) : nan,
  };
  Metrics out;
  out.reserve(names.size());
  for (std::size_t i = 0; i < kFixedMetrics; ++i) out.emplace_back(names[i], values[i]);
  for (std::size_t c = 0; c < sig.size(); ++c) {
    out.emplace_back(names[kFixedMetrics + 2 * c], sig[c].max());
    out.emplace_back(names[kFixedMetrics + 2 * c + 1], sig_settled[c].max());
  }
  return out;
}

std::vector<std::string> metric_names(std::span<const std::string> columns, std::size_t first_signal_column) {
  std::vector<std::string> names = {"max_abs_error_m",   "rms_error_m",        "max_abs_error_after_0p3s_m",
                                    "rms_error_after_0p3s_m", "max_abs_u_v", "rms_u_v",
                                    "saturated_fraction", "u_variation_v_per_s", "rms_du_per_sample_v"};
  for (std::size_t c = first_signal_column; c < columns.size(); ++c) {
    names.push_back("max_abs_" + columns[c]);
    names.push_back("max_abs_" + columns[c] + "_after_0p3s");
  }
  return names;
}

double metric(const Metrics& metrics, std::string_view name) {
  for (const auto& [key, value] : metrics) {
    if (key == name) return value;
  }
  throw std::out_of_range(fmt::format("no metric '{}'", name));
}

}  // namespace cats

namespace cats {

MetricsAccumulator::MetricsAccumulator(const SimulationSettings& settings, std::size_t first_signal_column)
    : settings_(settings), saturated_v_(saturation_threshold_v(settings)), first_(first_signal_column) {}

void MetricsAccumulator::begin(std::span<const std::string> columns, std::size_t /*expected_rows*/) {
  columns_.assign(columns.begin(), columns.end());
  t_col_ = column_index(columns, "t_s");
  e_col_ = column_index(columns, "error_m");
  u_col_ = column_index(columns, "u_v");
  sums_ = MetricSums{};
  sig_.assign(columns_.size() - first_, RunningStats{});
  sig_settled_.assign(columns_.size() - first_, RunningStats{});
}

void MetricsAccumulator::row(std::span<const double> v) noexcept {
  // The same operations in the same order as compute_metrics' loop over a recorded trajectory.
  const double t = v[t_col_], e = v[e_col_], u = v[u_col_];
  const bool settled = t >= kSettleTime_s;
  sums_.error.add(e);
  sums_.u.add(u);
  if (sums_.rows > 0) {
    if (std::abs(u_prev_) >= saturated_v_) sums_.saturated_s += t - t_prev_;
    const double du = u - u_prev_;
    sums_.variation_v += std::abs(du);
    sums_.du_sq += du * du;
  } else {
    t0_ = t;
  }
  if (settled) sums_.error_settled.add(e);
  for (std::size_t c = first_; c < v.size(); ++c) {
    sig_[c - first_].add(v[c]);
    if (settled) sig_settled_[c - first_].add(v[c]);
  }
  t_prev_ = t;
  u_prev_ = u;
  ++sums_.rows;
}

Metrics MetricsAccumulator::metrics() const {
  MetricSums sums = sums_;
  sums.span_s = sums.rows > 1 ? t_prev_ - t0_ : 0.0;
  return assemble_metrics(sums, columns_, first_, sig_, sig_settled_, settings_);
}

}  // namespace cats
