#pragma once
// Tuning a controller's numeric keys to the spec (`cats tune`, docs/tune.md): derivative-free
// optimisation over a box, a global stage then a local one (NLopt), of an objective that is robust
// over a fixed set of cases (scenarios × grid points × Monte Carlo draws).
//
// Each case is judged by its scenario's [spec] (docs/spec.md) and scored
//   J_case = 1 + violation                      when the run fails the spec (violation > 0),
//   J_case = c / (1 + c)  ∈ [0, 1)              when it passes,
//   c = w_e·(rms_error_m / e_ref)² + w_u·(rms_u_v / u_ref)²,
// e_ref, u_ref the spec's rms_error_m and rms_u_v limits (5e-5 m and 5 V when "off"; ours): the
// violation first (every passing point beats every failing one), then the quadratic cost, which the
// map c/(1+c) keeps in order. The objective of a point is the q-quantile of J_case over the cases
// (sample_quantile, type 7; q = 1: the worst case).
//
// The search runs in normalised coordinates z ∈ [0, 1]ⁿ (value = lo + z·(hi − lo), or
// lo·(hi/lo)^z for a log-scaled key): GN_CRS2_LM (controlled random search with local mutation,
// Kaelo and Ali 2006) for global_fraction of the budget from the box, then LN_SBPLX (Rowan's
// subplex, the default) or LN_BOBYQA (Powell) from the best point found. The cases of one
// evaluation run in parallel, each into its own slot, and are reduced in case order: the result
// is a function of (problem, seed) only, not of `jobs`.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "cats/montecarlo.hpp"
#include "cats/sweep.hpp"

namespace cats {

// One tuned key, --gain KEY=LO:HI[:log]: "section.key" (the controller's section or a sub-table of
// it, e.g. "dobapc.model.bulk_modulus_pa") and its bounds.
struct TuneGain {
  std::string key;
  double lo = 0.0;
  double hi = 1.0;
  bool log = false;

  [[nodiscard]] double value(double z) const noexcept;       // z ∈ [0, 1] → [lo, hi]
  [[nodiscard]] double coordinate(double v) const noexcept;  // its inverse, clamped to [0, 1]
};

// "KEY=LO:HI[:log]" for `controller`. KEY may omit the controller's section ("kp_v_per_m" is
// "pid.kp_v_per_m"). Throws ScenarioError (an UnknownKeyError for the key) for a missing '=' or
// ':', a key that is not a real-valued key of the controller's section (listing those), bounds that
// are not numbers, lo ≥ hi, a bound outside the key's range, or log with lo ≤ 0.
[[nodiscard]] TuneGain parse_gain(const std::string& text, const std::string& controller);

// What one case gives at one point.
struct CaseScore {
  double violation = 0.0;  // SpecResult::violation (0: the run passes)
  double cost = 0.0;       // c above (NaN when the run has no RMS values)
};
// J_case above.
[[nodiscard]] double case_objective(const CaseScore& s) noexcept;
// The violation given to a point the scenario loader or the controller rejects (e.g. ADRC's
// ω_o·Ts ≥ 2): worse than any run (ours).
inline constexpr double kRejectedViolation = 100.0;

enum class LocalMethod { sbplx, bobyqa };
[[nodiscard]] const NameTable<LocalMethod>& local_method_names();

struct TuneSettings {
  std::size_t budget = 200;      // objective evaluations in all (each runs every case)
  double global_fraction = 0.6;  // of the budget for the global stage
  std::uint64_t seed = 1;        // nlopt::srand: the global stage's random points
  unsigned jobs = 0;             // threads over the cases of one evaluation (0: one per hardware thread)
  double quantile = 1.0;         // of J_case over the cases; 1 = the worst case
  LocalMethod local = LocalMethod::sbplx;
  double local_xtol = 1e-4;      // the local stage stops when a step changes z by less (normalised)
  // Throws ScenarioError: budget < 2, global_fraction or quantile outside [0, 1], local_xtol ≤ 0.
  void validate() const;
};

// One evaluation of the objective.
struct TuneEvaluation {
  std::size_t index = 0;  // 1, 2, …
  std::string stage;      // "global" or "local"
  std::vector<double> values;  // the gains, in --gain order
  double objective = 0.0;
  double worst_violation = 0.0;  // max over the cases
  double worst_cost = 0.0;       // max over the cases (NaN when any is)
  std::size_t passing = 0;       // cases that pass the spec
  double best_objective = 0.0;   // the smallest objective so far
};

// The objective's parts: each case's score at the gain values. Called from several threads at once.
using CaseFn = std::function<CaseScore(std::size_t case_index, std::span<const double> values)>;
// Called after each evaluation (from the calling thread).
using TuneProgressFn = std::function<void(const TuneEvaluation&)>;

struct TuneResult {
  std::vector<double> best;  // the gain values of the best evaluation
  double best_objective = 0.0;
  std::vector<TuneEvaluation> history;
  bool stopped = false;  // request_stop() (SIGINT, SIGTERM) ended the search early
};

// The q-quantile of J_case over the scores, with the worst violation and cost and the passing count
// (index, stage, values and best_objective left empty).
[[nodiscard]] TuneEvaluation aggregate(std::span<const CaseScore> scores, double quantile);

// f(i) for i = 0 … n − 1 on up to `jobs` threads (0: one per hardware thread); rethrows the
// first exception (by index) after every call has returned.
void parallel_for(std::size_t n, unsigned jobs, const std::function<void(std::size_t)>& f);

// The objective at `values`: q-quantile over the cases of J_case, with the cases run in parallel.
[[nodiscard]] TuneEvaluation evaluate_point(std::size_t cases, const CaseFn& f, std::span<const double> values,
                                            const TuneSettings& settings);

// Minimises the objective over the box of `gains`. Throws ScenarioError for invalid settings or
// no gain; never for a failing case (its score says so).
[[nodiscard]] TuneResult tune(const std::vector<TuneGain>& gains, std::size_t cases, const CaseFn& f,
                              const TuneSettings& settings, const TuneProgressFn& progress = {});

// --- Cases from scenario files -------------------------------------------------------------------

// One case: a scenario file, a grid point (--set, applied as overrides) and a Monte Carlo draw
// (applied as perturbations: the plant changes, the controllers' nominal model does not).
struct TuneCase {
  std::filesystem::path scenario;
  std::vector<std::string> overrides;
  std::vector<std::string> perturbations;
  std::string label;  // "paper-plc.toml control.sample_period_s=2e-3 draw 3"
};

// Every scenario × every point of the grid of `axes` (first slowest) × every draw of mc (one case
// per point when mc is inactive), in that order. Throws ScenarioError as validate_sweep would.
[[nodiscard]] std::vector<TuneCase> make_tune_cases(const std::vector<std::filesystem::path>& scenarios,
                                                    const std::vector<SweepAxis>& axes, const MonteCarloSpec& mc);

// The weights of the cost c above.
struct CostWeights {
  double error = 1.0;    // w_e
  double effort = 0.01;  // w_u (ours: the error dominates; effort breaks ties among accurate gains)
};

// One case run at some gain values (empty: the scenario's own).
struct CaseRun {
  bool ran = false;  // false: the loader or the controller rejected the point (error says why)
  bool complete = false;
  std::string error;
  SpecResult spec;
  double max_abs_error_after_0p3s_m = 0.0;
  double rms_error_m = 0.0;
  double rms_u_v = 0.0;
  CaseScore score;
};

// The gain overrides "key=value" (round-trip exact).
[[nodiscard]] std::vector<std::string> gain_overrides(const std::vector<TuneGain>& gains, std::span<const double> values);

[[nodiscard]] CaseRun run_case(const TuneCase& c, const std::string& controller, const std::vector<TuneGain>& gains,
                               std::span<const double> values, const CostWeights& weights);
// Every case at the same values, in parallel, in case order.
[[nodiscard]] std::vector<CaseRun> run_cases(const std::vector<TuneCase>& cases, const std::string& controller,
                                             const std::vector<TuneGain>& gains, std::span<const double> values,
                                             const CostWeights& weights, unsigned jobs);

// What `cats tune` is asked: its scenarios, controller, --gain, --set and --sample options.
struct TuneRequest {
  std::vector<std::filesystem::path> scenarios;
  std::string controller;
  std::vector<std::string> gains;    // --gain KEY=LO:HI[:log]
  std::vector<std::string> sets;     // --set KEY=V1,V2,…: grid axes, crossed with every scenario
  std::vector<std::string> samples;  // --sample KEY=DIST
  std::uint64_t runs = 0;            // --runs: draws per grid point
  std::uint64_t sample_seed = 1;
  bool lhs = false;
};
// The problem a request poses: its gains and its cases, each checked.
struct TuneProblem {
  std::vector<TuneGain> gains;
  std::vector<TuneCase> cases;
};
// Parses and checks a request before anything runs (the command's input errors, ScenarioError):
// every gain (parse_gain), no key tuned, swept or sampled twice, at least one gain, --runs/--lhs
// only with --sample, and every case loading with the controller, as it is and with every gain
// at both ends of its bounds (an unknown --set key, a bad value or bounds the controller rejects).
[[nodiscard]] TuneProblem prepare_tune(const TuneRequest& request);

// tuned.toml: the gains as an overlay (`cats run SCENARIO --overlay tuned.toml`), one [section] per
// section, each value round-trip exact; `header` lines become comments at the top.
[[nodiscard]] std::string overlay_toml(const std::vector<TuneGain>& gains, std::span<const double> values,
                                       const std::vector<std::string>& header);

}  // namespace cats
