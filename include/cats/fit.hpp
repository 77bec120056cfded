#pragma once
// `cats fit`: plant parameters estimated from a logged run of a machine (docs/fit.md).
//
// The logged valve command u(t) is replayed open loop through the scenario's plant, held
// constant from each log row to the next (zero-order hold: what cats logs as u_v, "the command
// applied from this instant on"), and the weighted output error
//   S(p) = Σ_k Σ_c [(y_c(t_k; p) − ŷ_c,k) / s_c]²,   k = 1 … N−1, c ∈ outputs
// is minimised over the parameters p within their bounds by Levenberg–Marquardt (Eigen's
// MINPACK port, unsupported/Eigen/NonLinearOptimization) on bounded coordinates p = lo +
// (hi − lo)(1 + sin θ)/2 (MINUIT's transform; a linear scaling clamped at the bounds stuck at them). At the optimum, with J = ∂r/∂p by central
// differences and the residual variance σ² = S/(m − n):
//   cov(p) = σ² (JᵀJ)⁻¹ (by the SVD of J·diag(|p|)), correlations cov_ij / (σ_i σ_j).
// A direction whose singular value is below 1e-8 of the largest (ours) makes the parameters in it
// unidentifiable (σ infinite); a parameter is reported identifiable when its relative σ is at
// most kIdentifiableRelativeSigma and it is not correlated with another by kInseparableCorrelation.
// LM runs over growing windows of the log (its first 1/16, 1/8, … then all of it), each from the
// last one's optimum: the open-loop replay of an integrating plant drifts, so that the whole log's
// S(p) has valleys away from the truth.
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cats/scenario/scenario.hpp"

namespace cats {

// Our thresholds: a parameter whose 1σ is more than 10 % of its estimate is not identified by the
// log; nor is one correlated with another by |ρ| >= 0.9999, where the linearised σ cannot be
// trusted (docs/fit.md measures βe and V0 at ρ = 0.9999998, the estimates 12σ from the truth).
inline constexpr double kIdentifiableRelativeSigma = 0.1;
inline constexpr double kInseparableCorrelation = 0.9999;

// The columns a log may hold (cats' own trajectory.csv names, docs/columns.md).
inline constexpr std::string_view kFitOutputNames[] = {"x_m", "p1_pa", "v_mps", "p2_pa"};

// A logged run: t_s, u_v, x_m and p1_pa required; v_mps, p2_pa and load_torque_nm when present.
struct FitLog {
  std::filesystem::path file;
  std::vector<double> t_s, u_v;
  std::vector<std::string> outputs;              // measured columns present, in kFitOutputNames order
  std::vector<std::vector<double>> measured;     // one per output, one value per row
  std::vector<double> load_torque_nm;            // empty when the log has none
  std::vector<std::size_t> lines;                // the file line of each row
};

// Reads and checks a log: at least 3 rows, at most 1e7, times finite, >= 0 and strictly
// increasing. Throws ScenarioError naming file, line and column.
[[nodiscard]] FitLog read_fit_log(const std::filesystem::path& file);

// One --param: a numeric key of the plant's section ("plant.bulk_modulus_pa", "rig.valve.…").
struct FitParameter {
  std::string key;
  double lo = 0.0, hi = 0.0;
};
// "KEY=LO:HI" -> {KEY, LO, HI}; throws ScenarioError for another shape or non-numbers.
[[nodiscard]] FitParameter parse_fit_parameter(std::string_view text);

// --scale COLUMN=SCALE items -> FitSettings::scales; throws ScenarioError for another shape, a
// value that is not a number, or a column given twice.
[[nodiscard]] std::vector<std::pair<std::string, double>> parse_fit_scales(const std::vector<std::string>& items);

struct FitSettings {
  std::vector<std::string> outputs;  // empty: x_m, p1_pa, and v_mps, p2_pa when logged and not constant
  // s_c per output by name; an output not named here is scaled by its measured range (max − min).
  std::vector<std::pair<std::string, double>> scales;
  bool load_from_log = true;     // the logged load_torque_nm (linear between rows) when present; else the scenario's
  bool initial_from_log = true;  // x, p1 (and v when logged) of the first row as the initial state; else [initial]
  std::size_t max_simulations = 2000;
};

struct FitEstimate {
  std::string key;
  double lo = 0.0, hi = 0.0;
  double initial = 0.0;   // the scenario's value, the start
  double estimate = 0.0;
  double sigma = 0.0;     // 1σ; +inf when the data cannot determine it
  bool at_bound = false;  // within 1e-6 of the range of a bound
  bool identifiable = false;
  std::string inseparable_from;  // the key it is correlated with by |ρ| >= kInseparableCorrelation, if any
  [[nodiscard]] double relative_sigma() const noexcept;
};

enum class FitStatus {
  converged,         // Levenberg–Marquardt met its tolerances
  budget_exhausted,  // max_simulations reached first
  failed,            // the start itself could not be simulated
};
[[nodiscard]] const char* fit_status_name(FitStatus s) noexcept;

struct FitResult {
  FitStatus status = FitStatus::converged;
  std::string message;                   // LM's stop reason, or why the start failed
  std::vector<FitEstimate> parameters;
  std::vector<std::vector<double>> correlation;  // n × n; NaN where a σ is infinite
  std::vector<double> singular_values;   // of J·diag(|p|), largest first
  std::vector<std::string> outputs;
  std::vector<double> scales;            // s_c per output
  double initial_cost = 0.0;             // S at the start
  double cost = 0.0;                     // S at the estimate
  double residual_sigma = 0.0;           // √(S/(m − n)): the weighted residual's RMS
  std::size_t residuals = 0;             // m
  std::size_t simulations = 0;           // open-loop replays run (Jacobians included)
  std::size_t iterations = 0;
  // The continuation's windows (rows of the log) and the replays each used; a window gets an
  // equal share of what is left of the budget, the last one all of it.
  std::vector<std::size_t> window_rows, window_simulations;
  std::vector<std::vector<double>> fitted;  // per output, per log row, at the estimate
  // The --set overrides that give the estimates ("plant.bulk_modulus_pa=8.0000000000000000e+08").
  [[nodiscard]] std::vector<std::string> overrides() const;
};

// The problem: a scenario file (with --set overrides) whose plant replays the log.
// The constructor checks everything before any fit: each key is a real-valued key of the
// section of the scenario's plant ([plant] for both, [rig.*] for the rig), its bounds inside the
// key's range with lo < hi and the scenario's value within them, each key named once; the outputs
// are logged; the log's commands within ±command_limit_v; the scenario has no [[fault]]. Throws
// ScenarioError.
class FitProblem {
 public:
  FitProblem(std::filesystem::path scenario, std::vector<std::string> overrides, FitLog log,
             std::vector<FitParameter> parameters, FitSettings settings);

  [[nodiscard]] std::size_t parameter_count() const noexcept { return parameters_.size(); }
  [[nodiscard]] std::size_t residual_count() const noexcept;
  [[nodiscard]] const std::vector<double>& initial_values() const noexcept { return initial_; }
  [[nodiscard]] const std::vector<std::string>& outputs() const noexcept { return outputs_; }
  [[nodiscard]] const std::vector<double>& scales() const noexcept { return scales_; }
  [[nodiscard]] const FitLog& log() const noexcept { return log_; }

  // The outputs replayed with parameters p (one vector per output, per log row); false with
  // why set when the scenario rejects p or the replay diverges.
  bool simulate(const std::vector<double>& p, std::vector<std::vector<double>>& y, std::string& why) const;
  // The weighted residuals r (size residual_count()); false as simulate().
  bool residuals(const std::vector<double>& p, std::vector<double>& r, std::string& why) const;

  // Levenberg–Marquardt from the scenario's values, then the uncertainty at the optimum.
  [[nodiscard]] FitResult solve() const;

  // The residuals of the log's first `rows` rows only (solve()'s growing windows).
  bool window_residuals(const std::vector<double>& p, std::size_t rows, std::vector<double>& r, std::string& why) const;

 private:
  bool replay(const std::vector<double>& p, std::size_t rows, std::vector<std::vector<double>>& y, std::string& why) const;
  std::filesystem::path scenario_;
  std::vector<std::string> overrides_;  // the user's --set, then the log's initial state
  FitLog log_;
  std::vector<FitParameter> parameters_;
  FitSettings settings_;
  std::vector<double> initial_;
  std::vector<std::string> outputs_;
  std::vector<std::size_t> output_index_;  // into log_.outputs
  std::vector<double> scales_;
};

}  // namespace cats
