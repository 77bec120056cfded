#include "cats/montecarlo.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/registry.hpp"

namespace cats {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::uint64_t mix64(std::uint64_t z) noexcept {  // splitmix64's finaliser (Steele, Lea, Flood 2014)
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t counter_bits(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) noexcept {
  constexpr std::uint64_t kGamma = 0x9e3779b97f4a7c15ULL;
  return mix64(mix64(mix64(seed + kGamma) ^ (stream + 1) * kGamma) ^ (index + 1) * kGamma);
}

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}

// Standard normal truncated to [alpha, beta], at u; in the lower tail's orientation, so that Φ of
// both bounds keeps its precision.
double truncated_standard_normal(double alpha, double beta, double u) noexcept {
  if (alpha > 0.0) return -truncated_standard_normal(-beta, -alpha, 1.0 - u);
  const double fa = standard_normal_cdf(alpha), fb = standard_normal_cdf(beta);
  return std::clamp(standard_normal_quantile(fa + u * (fb - fa)), alpha, beta);
}

}  // namespace

const NameTable<DistributionKind>& distribution_names() {
  static const NameTable<DistributionKind> t = {{"uniform", DistributionKind::uniform},
                                                {"normal", DistributionKind::normal},
                                                {"truncnormal", DistributionKind::truncnormal},
                                                {"lognormal", DistributionKind::lognormal}};
  return t;
}

std::size_t Distribution::arity(DistributionKind kind) noexcept { return kind == DistributionKind::truncnormal ? 4 : 2; }

std::vector<ParamProblem> Distribution::validate() const {
  std::vector<ParamProblem> out;
  static constexpr std::array<std::array<const char*, 4>, 4> kNames = {
      {{"a", "b", "", ""}, {"mu", "sigma", "", ""}, {"mu", "sigma", "lo", "hi"}, {"mu_log", "sigma_log", "", ""}}};
  const auto& names = kNames[static_cast<std::size_t>(kind)];
  bool finite = true;
  for (std::size_t i = 0; i < arity(kind); ++i) {
    if (!std::isfinite(p[i])) {
      out.push_back({names[i], "a finite number", fmt::format("{}", p[i])});
      finite = false;
    }
  }
  if (!finite) return out;
  switch (kind) {
    case DistributionKind::uniform:
      if (!(p[0] < p[1])) out.push_back({"b", fmt::format("b > a = {} (a fixed value is --set)", p[0]), fmt::format("{}", p[1])});
      break;
    case DistributionKind::truncnormal:
      if (!(p[2] < p[3])) out.push_back({"hi", fmt::format("hi > lo = {}", p[2]), fmt::format("{}", p[3])});
      [[fallthrough]];
    case DistributionKind::normal:
    case DistributionKind::lognormal:
      if (!(p[1] > 0.0)) out.push_back({names[1], "a number > 0", fmt::format("{}", p[1])});
      break;
  }
  if (kind == DistributionKind::truncnormal && out.empty()) {
    double alpha = (p[2] - p[0]) / p[1], beta = (p[3] - p[0]) / p[1];
    if (alpha > 0.0) {  // in the lower tail's orientation: [−β, −α]
      const double t = alpha;
      alpha = -beta;
      beta = -t;
    }
    const double mass = standard_normal_cdf(beta) - standard_normal_cdf(alpha);
    if (!(mass >= 1e-12)) {
      out.push_back({"lo, hi", "an interval that holds at least 1e-12 of the normal's probability",
                     fmt::format("[{}, {}], {:.3g} of it", p[2], p[3], mass)});
    }
  }
  return out;
}

std::array<double, 2> Distribution::support() const noexcept {
  switch (kind) {
    case DistributionKind::uniform: return {p[0], p[1]};
    case DistributionKind::truncnormal: return {p[2], p[3]};
    case DistributionKind::lognormal: return {0.0, kInf};
    case DistributionKind::normal: break;
  }
  return {-kInf, kInf};
}

double Distribution::quantile(double u) const noexcept {
  switch (kind) {
    case DistributionKind::uniform: return std::min(p[0] + (p[1] - p[0]) * u, p[1]);
    case DistributionKind::normal: return p[0] + p[1] * standard_normal_quantile(u);
    case DistributionKind::truncnormal:
      return std::clamp(p[0] + p[1] * truncated_standard_normal((p[2] - p[0]) / p[1], (p[3] - p[0]) / p[1], u), p[2], p[3]);
    case DistributionKind::lognormal: return std::exp(p[0] + p[1] * standard_normal_quantile(u));
  }
  return std::numeric_limits<double>::quiet_NaN();
}

double Distribution::cdf(double x) const noexcept {
  switch (kind) {
    case DistributionKind::uniform: return std::clamp((x - p[0]) / (p[1] - p[0]), 0.0, 1.0);
    case DistributionKind::normal: return standard_normal_cdf((x - p[0]) / p[1]);
    case DistributionKind::truncnormal: {
      if (x <= p[2]) return 0.0;
      if (x >= p[3]) return 1.0;
      const double fa = standard_normal_cdf((p[2] - p[0]) / p[1]), fb = standard_normal_cdf((p[3] - p[0]) / p[1]);
      return (standard_normal_cdf((x - p[0]) / p[1]) - fa) / (fb - fa);
    }
    case DistributionKind::lognormal: return x <= 0.0 ? 0.0 : standard_normal_cdf((std::log(x) - p[0]) / p[1]);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

std::string Distribution::text() const {
  std::vector<double> args(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(arity(kind)));
  return fmt::format("{}({})", enum_name(distribution_names(), kind), fmt::join(args, ", "));
}

SampledKey parse_sampled_key(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw ScenarioError(fmt::format("--sample {}: expected section.key=DIST(…)", text));
  SampledKey s;
  s.key = trim(std::string_view(text).substr(0, eq));
  const std::string dist = trim(std::string_view(text).substr(eq + 1));
  const std::string known = fmt::format("{}", fmt::join(enum_names(distribution_names()), ", "));
  const auto open = dist.find('(');
  if (s.key.find('.') == std::string::npos) throw ScenarioError(fmt::format("--sample {}: expected section.key=DIST(…)", text));
  if (open == std::string::npos || dist.back() != ')') {
    throw ScenarioError(fmt::format("--sample {}: expected a distribution name(p1, p2, …) (one of {}), got '{}'", s.key,
                                    known, dist));
  }
  const std::string name = trim(std::string_view(dist).substr(0, open));
  const auto kind = enum_value(distribution_names(), name);
  if (!kind) throw ScenarioError(fmt::format("--sample {}: unknown distribution '{}' (known: {})", s.key, name, known));
  s.dist.kind = *kind;
  std::vector<double> args;
  std::string_view rest = std::string_view(dist).substr(open + 1, dist.size() - open - 2);
  while (true) {
    const auto comma = rest.find(',');
    const std::string item = trim(rest.substr(0, comma));
    double v = 0.0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size()) {
      throw ScenarioError(fmt::format("--sample {}: {}: expected a number, got '{}'", s.key, name, item));
    }
    args.push_back(v);
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  static constexpr std::array<const char*, 4> kParams = {"a, b", "mu, sigma", "mu, sigma, lo, hi", "mu_log, sigma_log"};
  const std::size_t n = Distribution::arity(*kind);
  if (args.size() != n) {
    throw ScenarioError(fmt::format("--sample {}: {} takes {} parameters ({}), got {}", s.key, name, n,
                                    kParams[static_cast<std::size_t>(*kind)], args.size()));
  }
  std::copy(args.begin(), args.end(), s.dist.p.begin());
  if (const auto problems = s.dist.validate(); !problems.empty()) {
    throw ScenarioError(fmt::format("--sample {}: {}", s.key, describe_problems(dist, problems)));
  }
  return s;
}

std::vector<std::vector<double>> draw_samples(const MonteCarloSpec& spec) {
  if (spec.runs == 0) throw ScenarioError("--runs: expected an integer >= 1");
  const std::size_t n = static_cast<std::size_t>(spec.runs), k = spec.keys.size();
  std::vector<std::vector<double>> draws(n, std::vector<double>(k));
  std::vector<std::uint64_t> perm(spec.lhs ? n : 0);
  for (std::size_t key = 0; key < k; ++key) {
    const std::uint64_t stream = 2 * key;
    if (spec.lhs) {
      // Fisher–Yates on stream 2k+1: j uniform in [0, i − 1] (modulo bias ≤ n/2⁶⁴).
      for (std::size_t i = 0; i < n; ++i) perm[i] = i;
      for (std::size_t i = n; i > 1; --i) {
        const auto j = static_cast<std::size_t>(counter_bits(spec.seed, stream + 1, i) % i);
        std::swap(perm[i - 1], perm[j]);
      }
    }
    for (std::size_t r = 0; r < n; ++r) {
      double u = counter_uniform(spec.seed, stream, r);
      if (spec.lhs) u = std::min((static_cast<double>(perm[r]) + u) / static_cast<double>(n), std::nextafter(1.0, 0.0));
      draws[r][key] = spec.keys[key].dist.quantile(u);
    }
  }
  return draws;
}

double counter_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) noexcept {
  return (static_cast<double>(counter_bits(seed, stream, index) >> 11) + 0.5) * 0x1.0p-53;
}

double standard_normal_cdf(double z) noexcept { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

double standard_normal_quantile(double u) noexcept {
  // Acklam's rational approximation (relative error 1.15e-9), then one Halley step on Φ(x) − u.
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01,  -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  if (!(u > 0.0)) return -kInf;
  if (!(u < 1.0)) return kInf;
  constexpr double kLow = 0.02425;
  double x = 0.0;
  if (u < kLow || u > 1.0 - kLow) {
    const double q = std::sqrt(-2.0 * std::log(u < kLow ? u : 1.0 - u));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
    if (u > kLow) x = -x;
  } else {
    const double q = u - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  }
  // Halley on the tail nearer to x, so that the residual keeps its digits: Φ(x) − u for x < 0, (1 − u) − Q(x) else.
  const double e = x < 0.0 ? standard_normal_cdf(x) - u : (1.0 - u) - 0.5 * std::erfc(x / std::numbers::sqrt2);
  const double g = e * std::sqrt(2.0 * std::numbers::pi) * std::exp(0.5 * x * x);
  return x - g / (1.0 + 0.5 * x * g);
}

Interval wilson_interval(std::uint64_t successes, std::uint64_t n, double z) noexcept {
  if (n == 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n), ph = static_cast<double>(successes) / nn, z2 = z * z;
  const double centre = ph + z2 / (2.0 * nn);
  const double half = z * std::sqrt(ph * (1.0 - ph) / nn + z2 / (4.0 * nn * nn));
  const double den = 1.0 + z2 / nn;
  // The exact ends for 0 and n (the formula's rounding would put them a few ulp off 0 and 1).
  return {successes == 0 ? 0.0 : (centre - half) / den, successes == n ? 1.0 : (centre + half) / den};
}

double sample_quantile(const std::vector<double>& sorted, double p) noexcept {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = (static_cast<double>(sorted.size()) - 1.0) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

void check_draws(const MonteCarloSpec& spec, const std::vector<std::vector<double>>& draws) {
  const std::vector<KeyDescription> described = describe_scenario_keys();
  for (std::size_t k = 0; k < spec.keys.size(); ++k) {
    const SampledKey& s = spec.keys[k];
    if (is_array_table_key(s.key)) continue;  // fault[i].key: ranges checked by loading (validate_sweep)
    const auto dot = s.key.rfind('.');
    const std::string_view section = std::string_view(s.key).substr(0, dot), name = std::string_view(s.key).substr(dot + 1);
    // "load (type = \"step\")" is a key of [load] too.
    const auto it = std::find_if(described.begin(), described.end(), [&](const KeyDescription& d) {
      return d.key == name && d.range && (d.section == section || d.section.starts_with(std::string(section) + " ("));
    });
    if (it == described.end()) {
      throw ScenarioError(fmt::format("--sample {}: not a real-valued scenario key (cats list shows the keys and their "
                                      "ranges; a choice, a string or an integer cannot be drawn)", s.key));
    }
    const Range range = *it->range;
    const auto [lo, hi] = s.dist.support();
    if (std::isfinite(lo) && std::isfinite(hi) && (!range.contains(lo) || !range.contains(hi))) {
      throw ScenarioError(fmt::format("--sample {}: {} draws in [{}, {}], outside the key's range: expected {}", s.key,
                                      s.dist.text(), lo, hi, range.text()));
    }
    for (std::size_t r = 0; r < draws.size(); ++r) {
      if (!range.contains(draws[r][k])) {
        throw ScenarioError(fmt::format("--sample {}: {}: draw {} is {}, outside the key's range: expected {}", s.key,
                                        s.dist.text(), r, draws[r][k], range.text()));
      }
    }
  }
}

bool is_array_table_key(std::string_view key) {
  const auto dot = key.rfind('.');
  return dot != std::string_view::npos && key.substr(0, dot).find('[') != std::string_view::npos;
}

bool is_controller_key(std::string_view key) {
  const auto names = controller_names();
  return std::find(names.begin(), names.end(), key.substr(0, key.find('.'))) != names.end();
}

Scenario load_perturbed_scenario(const ScenarioLoader& load, const std::vector<std::string>& overrides,
                                 const std::vector<std::string>& perturbations) {
  std::vector<std::string> all = overrides, nominal = overrides;
  bool plant_side = false;
  for (const std::string& p : perturbations) {
    all.push_back(p);
    if (is_controller_key(std::string_view(p).substr(0, p.find('=')))) {
      nominal.push_back(p);
    } else {
      plant_side = true;
    }
  }
  Scenario sc = load(all);
  if (plant_side) sc.controller_params = load(nominal).controller_params;
  return sc;
}

Scenario load_perturbed_scenario(const std::filesystem::path& file, const std::vector<std::string>& overrides,
                                 const std::vector<std::string>& perturbations,
                                 const std::vector<std::filesystem::path>& overlays) {
  return load_perturbed_scenario([&](const std::vector<std::string>& o) { return load_scenario(file, o, overlays); },
                                 overrides, perturbations);
}

}  // namespace cats
