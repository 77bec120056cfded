#include "cats/sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace cats {
namespace {

struct Stats {
  double max_abs = 0.0;
  double sum_sq = 0.0;
  std::size_t count = 0;
  void add(double v) {
    max_abs = std::max(max_abs, std::abs(v));
    sum_sq += v * v;
    ++count;
  }
  // Over no samples (a run that stopped before the settle time) there is no value: NaN, which
  // metrics.json writes as null, rather than a 0 that reads as perfect tracking.
  [[nodiscard]] double max() const { return count ? max_abs : std::numeric_limits<double>::quiet_NaN(); }
  [[nodiscard]] double rms() const {
    return count ? std::sqrt(sum_sq / static_cast<double>(count)) : std::numeric_limits<double>::quiet_NaN();
  }
};

}  // namespace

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
  Stats error, error_settled, u;
  // Left-endpoint rule: the u logged at t_i is the command applied from t_i on.
  double saturated_s = 0.0;
  double variation_v = 0.0, du_sq = 0.0;  // Σ|Δu| and ΣΔu² between consecutive output rows
  std::vector<Stats> sig(cols - first_signal_column), sig_settled(cols - first_signal_column);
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
  // Command samples in the span: one per period, or one per output interval when the output is
  // coarser than the period (each Δu then spans several samples) or in continuous mode.
  const double intervals = static_cast<double>(trajectory.rows() > 1 ? trajectory.rows() - 1 : 0);
  const double samples =
      settings.mode == ControlMode::sampled ? std::min(intervals, span_s / settings.sample_period_s) : intervals;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Metrics out = {
      {"max_abs_error_m", error.max()},
      {"rms_error_m", error.rms()},
      {"max_abs_error_after_0p3s_m", error_settled.max()},
      {"rms_error_after_0p3s_m", error_settled.rms()},
      {"max_abs_u_v", u.max()},
      {"rms_u_v", u.rms()},
      {"saturated_fraction", span_s > 0.0 ? saturated_s / span_s : nan},
      {"u_variation_v_per_s", span_s > 0.0 ? variation_v / span_s : nan},
      {"rms_du_per_sample_v", samples > 0.0 ? std::sqrt(du_sq / samples) : nan},
  };
  for (std::size_t c = first_signal_column; c < cols; ++c) {
    const std::string& name = trajectory.columns[c];
    out.emplace_back("max_abs_" + name, sig[c - first_signal_column].max());
    out.emplace_back("max_abs_" + name + "_after_0p3s", sig_settled[c - first_signal_column].max());
  }
  return out;
}

double metric(const Metrics& metrics, std::string_view name) {
  for (const auto& [key, value] : metrics) {
    if (key == name) return value;
  }
  throw std::out_of_range(fmt::format("no metric '{}'", name));
}

}  // namespace cats
