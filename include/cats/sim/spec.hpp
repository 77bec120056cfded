#pragma once
// What "holds" means: limits a run must keep, the same for every controller and plant ([spec] of a
// scenario, docs/spec.md). Each limit is an upper bound on the value of the same name, computed
// from the run's trajectory; a limit can be switched off ("off" in TOML, std::nullopt here).
#include <array>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cats/sim/metrics.hpp"
#include "cats/sim/simulate.hpp"

namespace cats {

struct SpecLimits {
  // The time from which max_abs_error_after_settle_m is judged (the paper: "after 0.3 seconds").
  double settle_time_s = 0.3;
  std::optional<double> max_abs_error_after_settle_m = 5e-5;  // the paper's ±0.05 mm
  std::optional<double> rms_error_m = 5e-5;                   // over the whole run
  std::optional<double> max_abs_u_v = 10.0;                   // the valve's rated input
  std::optional<double> rms_u_v = 5.0;                        // half the rated input
  std::optional<double> saturated_fraction = 0.01;            // of the run's time at ±command limit
  std::optional<double> u_variation_v_per_s = 4000.0;         // total variation of u per second
  std::optional<double> rms_du_per_sample_v = 5.0;            // sampled mode only
  std::optional<double> pressure_excursion_pa = 0.0;          // how far p1, p2 leave [Pt, Ps]

  struct Problem {
    std::string key;
    std::string expected;
    double got;
  };
  // Every limit finite and > 0 (pressure_excursion_pa ≥ 0), settle_time_s finite and ≥ 0.
  [[nodiscard]] std::vector<Problem> validate() const;
};

// One limit of SpecLimits: its key (also the name of the value it bounds), whether 0 is allowed,
// and its member. The loader, the docs and evaluate_spec go through this table.
struct SpecKey {
  std::string_view name;
  bool zero_allowed;
  std::optional<double> SpecLimits::*limit;
};
[[nodiscard]] const std::array<SpecKey, 8>& spec_keys() noexcept;

struct SpecViolation {
  std::string key;
  double limit;  // NaN for "complete" (no limit: the run must reach duration_s)
  double value;  // NaN when the run gave no value (e.g. it stopped before the settle time)
};

struct SpecResult {
  bool pass = true;
  std::vector<SpecViolation> violations;
  // Σ over violated keys of (value − limit)/scale, scale = limit (Ps − Pt for pressure_excursion_pa);
  // 1 for a value that is missing (NaN), and 1 + the fraction of duration_s not simulated for a run
  // that stopped early. 0 exactly when pass. Continuous in every limit's value: for a tuner.
  double violation = 0.0;
};

// What evaluate_spec needs besides the trajectory.
struct SpecContext {
  double tank_pressure_pa = 0.0;
  double supply_pressure_pa = 0.0;
  bool complete = true;
  double end_time_s = 0.0;
  double duration_s = 0.0;
};

// The values the limits bound, by key, from the trajectory (columns t_s, error_m, u_v, p1_pa,
// p2_pa) and the run's metrics (rms_error_m, max_abs_u_v, rms_u_v, saturated_fraction,
// u_variation_v_per_s, rms_du_per_sample_v). rms_du_per_sample_v is not judged in continuous
// mode, which has no samples.
[[nodiscard]] std::vector<std::pair<std::string, double>> spec_values(const Trajectory& trajectory,
                                                                      const Metrics& metrics,
                                                                      const SpecLimits& limits,
                                                                      const SpecContext& context);

// The same from the two values that are not metrics.
[[nodiscard]] std::vector<std::pair<std::string, double>> spec_values_of(double max_abs_error_after_settle_m,
                                                                         double pressure_excursion_pa,
                                                                         const Metrics& metrics);

// spec_values()' own values (those that are not metrics), computed online, row by row, in
// constant memory; they equal spec_values() of the same rows bit for bit.
class SpecAccumulator final : public RowSink {
 public:
  SpecAccumulator(const SpecLimits& limits, const SpecContext& context);  // settle time, Pt and Ps
  void begin(std::span<const std::string> columns, std::size_t expected_rows) override;
  void row(std::span<const double> values) noexcept override;
  void end(const RunEnd& /*how*/) override {}
  [[nodiscard]] double max_abs_error_after_settle_m() const noexcept { return max_e_; }
  [[nodiscard]] double pressure_excursion_pa() const noexcept { return excursion_; }

 private:
  double settle_time_s_, pt_, ps_;
  std::size_t t_col_ = 0, e_col_ = 0, p1_col_ = 0, p2_col_ = 0;
  bool seen_ = false;
  double max_e_ = std::numeric_limits<double>::quiet_NaN();
  double excursion_ = std::numeric_limits<double>::quiet_NaN();
};

// The run judged: from a recorded trajectory, or from the rows as they came.
[[nodiscard]] SpecResult evaluate_spec(const Trajectory& trajectory, const Metrics& metrics,
                                       const SimulationSettings& settings, const SpecLimits& limits,
                                       const SpecContext& context);
[[nodiscard]] SpecResult evaluate_spec(const SpecAccumulator& rows, const Metrics& metrics,
                                       const SimulationSettings& settings, const SpecLimits& limits,
                                       const SpecContext& context);
// The verdict on the values spec_values() gives.
[[nodiscard]] SpecResult judge(const std::vector<std::pair<std::string, double>>& values,
                               const SimulationSettings& settings, const SpecLimits& limits,
                               const SpecContext& context);

// "max_abs_error_after_settle_m, saturated_fraction" (the violated keys), or "" when passing.
[[nodiscard]] std::string violated_keys(const SpecResult& result, std::string_view separator = ", ");

}  // namespace cats
