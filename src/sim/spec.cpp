#include "cats/sim/spec.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace cats {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double metric_or_nan(const Metrics& metrics, std::string_view name) {
  for (const auto& [key, value] : metrics) {
    if (key == name) return value;
  }
  return kNaN;
}
}  // namespace

const std::array<SpecKey, 8>& spec_keys() noexcept {
  static const std::array<SpecKey, 8> keys = {{
      {"max_abs_error_after_settle_m", false, &SpecLimits::max_abs_error_after_settle_m},
      {"rms_error_m", false, &SpecLimits::rms_error_m},
      {"max_abs_u_v", false, &SpecLimits::max_abs_u_v},
      {"rms_u_v", false, &SpecLimits::rms_u_v},
      {"saturated_fraction", false, &SpecLimits::saturated_fraction},
      {"u_variation_v_per_s", false, &SpecLimits::u_variation_v_per_s},
      {"rms_du_per_sample_v", false, &SpecLimits::rms_du_per_sample_v},
      {"pressure_excursion_pa", true, &SpecLimits::pressure_excursion_pa},
  }};
  return keys;
}

std::vector<SpecLimits::Problem> SpecLimits::validate() const {
  std::vector<Problem> out;
  if (!(std::isfinite(settle_time_s) && settle_time_s >= 0.0)) {
    out.push_back({"settle_time_s", "a finite number >= 0", settle_time_s});
  }
  for (const SpecKey& k : spec_keys()) {
    const std::optional<double>& v = this->*k.limit;
    if (!v) continue;
    const bool ok = std::isfinite(*v) && (k.zero_allowed ? *v >= 0.0 : *v > 0.0);
    if (!ok) out.push_back({std::string(k.name), k.zero_allowed ? "a finite number >= 0 or off" : "a finite number > 0 or off", *v});
  }
  return out;
}

std::vector<std::pair<std::string, double>> spec_values(const Trajectory& trajectory, const Metrics& metrics,
                                                        const SpecLimits& limits, const SpecContext& context) {
  const std::size_t t_col = trajectory.column("t_s");
  const std::size_t e_col = trajectory.column("error_m");
  const std::size_t p1_col = trajectory.column("p1_pa");
  const std::size_t p2_col = trajectory.column("p2_pa");
  double max_e = kNaN;
  double excursion = trajectory.rows() ? 0.0 : kNaN;
  const double pt = context.tank_pressure_pa, ps = context.supply_pressure_pa;
  for (std::size_t row = 0; row < trajectory.rows(); ++row) {
    if (trajectory.at(row, t_col) >= limits.settle_time_s) {
      const double e = std::abs(trajectory.at(row, e_col));
      max_e = std::isnan(max_e) ? e : std::max(max_e, e);
    }
    for (const std::size_t c : {p1_col, p2_col}) {
      const double p = trajectory.at(row, c);
      excursion = std::max({excursion, pt - p, p - ps});
    }
  }
  return spec_values_of(max_e, excursion, metrics);
}

std::vector<std::pair<std::string, double>> spec_values_of(double max_e, double excursion, const Metrics& metrics) {
  return {
      {"max_abs_error_after_settle_m", max_e},
      {"rms_error_m", metric_or_nan(metrics, "rms_error_m")},
      {"max_abs_u_v", metric_or_nan(metrics, "max_abs_u_v")},
      {"rms_u_v", metric_or_nan(metrics, "rms_u_v")},
      {"saturated_fraction", metric_or_nan(metrics, "saturated_fraction")},
      {"u_variation_v_per_s", metric_or_nan(metrics, "u_variation_v_per_s")},
      {"rms_du_per_sample_v", metric_or_nan(metrics, "rms_du_per_sample_v")},
      {"pressure_excursion_pa", excursion},
  };
}

SpecResult evaluate_spec(const Trajectory& trajectory, const Metrics& metrics, const SimulationSettings& settings,
                         const SpecLimits& limits, const SpecContext& context) {
  return judge(spec_values(trajectory, metrics, limits, context), settings, limits, context);
}

SpecResult evaluate_spec(const SpecAccumulator& rows, const Metrics& metrics, const SimulationSettings& settings,
                         const SpecLimits& limits, const SpecContext& context) {
  return judge(spec_values_of(rows.max_abs_error_after_settle_m(), rows.pressure_excursion_pa(), metrics), settings,
               limits, context);
}

SpecResult judge(const std::vector<std::pair<std::string, double>>& values, const SimulationSettings& settings,
                 const SpecLimits& limits, const SpecContext& context) {
  SpecResult r;
  if (!context.complete) {
    r.violations.push_back({"complete", kNaN, context.end_time_s});
    const double missing = context.duration_s > 0.0 ? std::clamp(1.0 - context.end_time_s / context.duration_s, 0.0, 1.0) : 1.0;
    r.violation += 1.0 + missing;
  }
  for (std::size_t i = 0; i < spec_keys().size(); ++i) {
    const SpecKey& k = spec_keys()[i];
    const std::optional<double>& limit = limits.*k.limit;
    if (!limit) continue;
    const double value = values[i].second;
    if (k.name == "rms_du_per_sample_v" && settings.mode != ControlMode::sampled) continue;  // no samples
    if (std::isnan(value)) {
      r.violations.push_back({std::string(k.name), *limit, value});
      r.violation += 1.0;
      continue;
    }
    if (value <= *limit) continue;
    const double scale = k.name == "pressure_excursion_pa" ? std::max(context.supply_pressure_pa - context.tank_pressure_pa, 1.0)
                                                          : *limit;
    r.violations.push_back({std::string(k.name), *limit, value});
    r.violation += (value - *limit) / scale;
  }
  r.pass = r.violations.empty();
  return r;
}

SpecAccumulator::SpecAccumulator(const SpecLimits& limits, const SpecContext& context)
    : settle_time_s_(limits.settle_time_s), pt_(context.tank_pressure_pa), ps_(context.supply_pressure_pa) {}

void SpecAccumulator::begin(std::span<const std::string> columns, std::size_t /*expected_rows*/) {
  t_col_ = column_index(columns, "t_s");
  e_col_ = column_index(columns, "error_m");
  p1_col_ = column_index(columns, "p1_pa");
  p2_col_ = column_index(columns, "p2_pa");
  seen_ = false;
  max_e_ = kNaN;
  excursion_ = kNaN;
}

void SpecAccumulator::row(std::span<const double> v) noexcept {
  // spec_values' loop, row by row.
  if (!seen_) excursion_ = 0.0;  // over no rows it stays NaN
  seen_ = true;
  if (v[t_col_] >= settle_time_s_) {
    const double e = std::abs(v[e_col_]);
    max_e_ = std::isnan(max_e_) ? e : std::max(max_e_, e);
  }
  for (const std::size_t c : {p1_col_, p2_col_}) {
    const double p = v[c];
    excursion_ = std::max({excursion_, pt_ - p, p - ps_});
  }
}

std::string violated_keys(const SpecResult& result, std::string_view separator) {
  std::string out;
  for (const SpecViolation& v : result.violations) {
    if (!out.empty()) out += separator;
    out += v.key;
  }
  return out;
}

}  // namespace cats
