#pragma once
// Monte Carlo sampling for `cats sweep --sample KEY=DIST --runs N [--seed S] [--lhs]`
// (docs/montecarlo.md): distributions of a scenario key, draws that depend on (seed, key index,
// run index) only, and the statistics of the summary.
//
// Distributions, by their inverse CDF F⁻¹ applied to a uniform u ∈ (0, 1):
//   uniform(a, b)                   x = a + (b − a)·u                               a < b
//   normal(mu, sigma)               x = mu + sigma·Φ⁻¹(u)                           sigma > 0
//   truncnormal(mu, sigma, lo, hi)  normal(mu, sigma) conditioned on lo ≤ x ≤ hi:
//                                   x = mu + sigma·Φ⁻¹(Φ(α) + u·(Φ(β) − Φ(α))),   α = (lo − mu)/sigma, β = (hi − mu)/sigma
//   lognormal(mu_log, sigma_log)    ln x ~ normal(mu_log, sigma_log): x = exp(mu_log + sigma_log·Φ⁻¹(u)),
//                                   median exp(mu_log), mean exp(mu_log + sigma_log²/2)
// Φ⁻¹ is ours (Acklam's rational approximation and one Halley step on std::erfc, |error| ~1e-15),
// not std::normal_distribution, whose algorithm the standard leaves to the implementation. The
// uniforms come from a counter-based hash (splitmix64's finaliser) of (seed, stream, index), so a
// draw does not depend on the order in which anything is drawn, nor on --jobs. The only libm calls
// are std::erfc, std::exp and std::log; with the same libm the draws are bit-identical.
//
// Latin-hypercube sampling: for each key k a permutation π_k of 0 … N−1 (Fisher–Yates on its own
// stream), and u = (π_k(r) + u_kr)/N, so that each of the N equiprobable strata of every key holds
// exactly one draw.
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "cats/params.hpp"
#include "cats/scenario/scenario.hpp"

namespace cats {

enum class DistributionKind { uniform, normal, truncnormal, lognormal };
[[nodiscard]] const NameTable<DistributionKind>& distribution_names();

struct Distribution {
  DistributionKind kind = DistributionKind::uniform;
  // uniform: a, b; normal: mu, sigma; truncnormal: mu, sigma, lo, hi; lognormal: mu_log, sigma_log
  std::array<double, 4> p{};

  [[nodiscard]] static std::size_t arity(DistributionKind kind) noexcept;
  // Every problem: a non-finite parameter, sigma ≤ 0, a ≥ b, lo ≥ hi, a truncation interval that
  // holds less than 1e-12 of the normal's mass.
  [[nodiscard]] std::vector<ParamProblem> validate() const;
  // The smallest interval that holds every draw ([lo, hi] for the bounded ones, ±inf or 0 else).
  [[nodiscard]] std::array<double, 2> support() const noexcept;
  [[nodiscard]] double quantile(double u) const noexcept;  // F⁻¹(u), u ∈ (0, 1)
  [[nodiscard]] double cdf(double x) const noexcept;
  [[nodiscard]] std::string text() const;  // "normal(1e+09, 1e+08)", each number round-trip exact
};

// One --sample: "section.key=name(p1, p2, …)".
struct SampledKey {
  std::string key;
  Distribution dist;
};

// Throws ScenarioError naming the key for a missing '=', an unknown distribution (listing the
// known ones), a wrong number of parameters, a parameter that is not a number, or validate()'s problems.
[[nodiscard]] SampledKey parse_sampled_key(const std::string& text);

struct MonteCarloSpec {
  std::vector<SampledKey> keys;  // empty: no Monte Carlo
  std::uint64_t runs = 0;        // draws per grid point
  std::uint64_t seed = 1;        // of the draws (the sensor noise keeps its own: [scenario] seed, --seeds)
  bool lhs = false;              // Latin-hypercube sampling across all keys

  [[nodiscard]] bool active() const noexcept { return !keys.empty(); }
};

// draws[r][k]: run r's value of keys[k]. Throws ScenarioError when runs is 0.
[[nodiscard]] std::vector<std::vector<double>> draw_samples(const MonteCarloSpec& spec);

// A uniform in (0, 1) (53 bits, never 0 or 1) from the counter (seed, stream, index).
[[nodiscard]] double counter_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) noexcept;
[[nodiscard]] double standard_normal_cdf(double z) noexcept;
[[nodiscard]] double standard_normal_quantile(double u) noexcept;  // Φ⁻¹, u ∈ (0, 1)

// The 95 % Wilson score interval of a binomial proportion (Wilson 1927; Newcombe 1998, method 3):
// (p̂ + z²/2n ± z·√(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n). n = 0 gives [0, 1].
struct Interval {
  double lo = 0.0;
  double hi = 1.0;
};
inline constexpr double kZ95 = 1.959963984540054;  // Φ⁻¹(0.975)
[[nodiscard]] Interval wilson_interval(std::uint64_t successes, std::uint64_t n, double z = kZ95) noexcept;

// The p-quantile of sorted values by linear interpolation between order statistics (Hyndman and
// Fan's type 7, R's and NumPy's default): x[h] with h = (n − 1)·p. NaN for no value.
[[nodiscard]] double sample_quantile(const std::vector<double>& sorted, double p) noexcept;

// Each key's range from the registry: ScenarioError naming the key when it is not a real-valued
// key, when a bounded distribution's support leaves the range, or when a draw does (its run and value).
// A key of an array of tables (fault[i].start_s: is_array_table_key) has no registry entry: the
// sweep checks it by loading the scenario with its smallest and largest draw (validate_sweep).
void check_draws(const MonteCarloSpec& spec, const std::vector<std::vector<double>>& draws);

// Whether "name[i].key" names a key of the i-th table of an array of tables ([[fault]]).
[[nodiscard]] bool is_array_table_key(std::string_view key);

// Whether "section.key" is a key of a registered controller's own section (pid.*, dobapc.model.*).
[[nodiscard]] bool is_controller_key(std::string_view key);

// The scenario with `overrides` (--set) and `perturbations` (--perturb) applied, whose controllers'
// parameters are read without the perturbations of non-controller keys: a perturbed plant key
// changes the plant only, and a controller whose section defaults to the plant's values (dobapc's
// [dobapc.model]) keeps the nominal ones. A perturbation of a controller's own key is an override.
// overlays: as load_scenario's, under both.
[[nodiscard]] Scenario load_perturbed_scenario(const std::filesystem::path& file, const std::vector<std::string>& overrides,
                                               const std::vector<std::string>& perturbations,
                                               const std::vector<std::filesystem::path>& overlays = {});
// The same for a scenario that load(overrides) reads (e.g. from TOML text, load_scenario_text).
using ScenarioLoader = std::function<Scenario(const std::vector<std::string>& overrides)>;
[[nodiscard]] Scenario load_perturbed_scenario(const ScenarioLoader& load, const std::vector<std::string>& overrides,
                                               const std::vector<std::string>& perturbations);

}  // namespace cats
