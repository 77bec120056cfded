#include "cats/tune.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlopt.hpp>

namespace cats {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The real-valued keys of a controller's section and its sub-tables, as "section.key".
std::vector<std::pair<std::string, Range>> controller_number_keys(const std::string& controller) {
  std::vector<std::pair<std::string, Range>> keys;
  for (const KeyDescription& d : describe_scenario_keys()) {
    if (!d.range || !(d.section == controller || d.section.starts_with(controller + "."))) continue;
    keys.emplace_back(d.section + "." + d.key, *d.range);
  }
  return keys;
}

// In normalised coordinates: z → gain values.
std::vector<double> values_at(const std::vector<TuneGain>& gains, const double* z) {
  std::vector<double> v(gains.size());
  for (std::size_t i = 0; i < gains.size(); ++i) v[i] = gains[i].value(z[i]);
  return v;
}

}  // namespace

double TuneGain::value(double z) const noexcept {
  z = std::clamp(z, 0.0, 1.0);
  // The ends exactly: a bound given is a bound kept, whatever exp and log round to.
  if (z == 0.0) return lo;
  if (z == 1.0) return hi;
  const double v = log ? std::exp(std::log(lo) + z * (std::log(hi) - std::log(lo))) : lo + z * (hi - lo);
  return std::clamp(v, lo, hi);
}

double TuneGain::coordinate(double v) const noexcept {
  const double z = log ? (std::log(v) - std::log(lo)) / (std::log(hi) - std::log(lo)) : (v - lo) / (hi - lo);
  return std::isfinite(z) ? std::clamp(z, 0.0, 1.0) : 0.0;
}

TuneGain parse_gain(const std::string& text, const std::string& controller) {
  (void)controller_entry_for(controller);  // an unknown controller, listing the known ones
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ScenarioError(fmt::format("--gain {}: expected KEY=LO:HI or KEY=LO:HI:log", text));
  }
  TuneGain g;
  g.key = text.substr(0, eq);
  if (!g.key.starts_with(controller + ".")) g.key = controller + "." + g.key;
  const auto keys = controller_number_keys(controller);
  const auto it = std::find_if(keys.begin(), keys.end(), [&](const auto& k) { return k.first == g.key; });
  if (it == keys.end()) {
    std::vector<std::string> names;
    for (const auto& k : keys) names.push_back(k.first);
    throw UnknownKeyError(fmt::format("--gain {}: '{}' is not a real-valued key of [{}] (its keys: {})", text, g.key,
                                      controller, fmt::join(names, ", ")));
  }
  std::vector<std::string> parts;
  const std::string rest = text.substr(eq + 1);
  for (std::size_t start = 0;;) {
    const auto colon = rest.find(':', start);
    parts.push_back(rest.substr(start, colon == std::string::npos ? std::string::npos : colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  const bool log_given = parts.size() == 3 && parts[2] == "log";
  if (parts.size() != 2 && !log_given) {
    throw ScenarioError(fmt::format("--gain {}: expected {}=LO:HI or {}=LO:HI:log, got '{}'", text, g.key, g.key, rest));
  }
  const auto lo = finite_number(parts[0]), hi = finite_number(parts[1]);
  if (!lo || !hi) {
    throw ScenarioError(fmt::format("--gain {}: expected finite numbers LO:HI, got '{}' and '{}'", text, parts[0], parts[1]));
  }
  g.lo = *lo;
  g.hi = *hi;
  g.log = log_given;
  if (!(g.lo < g.hi)) throw ScenarioError(fmt::format("--gain {}: expected LO < HI, got {} and {}", text, g.lo, g.hi));
  const Range& range = it->second;
  for (const double b : {g.lo, g.hi}) {
    if (!range.contains(b)) {
      throw ScenarioError(fmt::format("--gain {}: the bound {} is outside the key's range: expected {}", text, b, range.text()));
    }
  }
  if (g.log && g.lo <= 0.0) {
    throw ScenarioError(fmt::format("--gain {}: a log-scaled key needs LO > 0, got {}", text, g.lo));
  }
  return g;
}

double case_objective(const CaseScore& s) noexcept {
  if (s.violation > 0.0 || std::isnan(s.violation)) return 1.0 + (std::isnan(s.violation) ? kRejectedViolation : s.violation);
  if (!std::isfinite(s.cost)) return 1.0;  // passes, with no cost: no better than any failing point
  return s.cost / (1.0 + s.cost);
}

const NameTable<LocalMethod>& local_method_names() {
  static const NameTable<LocalMethod> names = {{"sbplx", LocalMethod::sbplx}, {"bobyqa", LocalMethod::bobyqa}};
  return names;
}

void TuneSettings::validate() const {
  if (budget < 2) throw ScenarioError(fmt::format("--budget: expected an integer >= 2, got {}", budget));
  if (!(global_fraction >= 0.0 && global_fraction <= 1.0)) {
    throw ScenarioError(fmt::format("--global-fraction: expected a number in [0, 1], got {}", global_fraction));
  }
  if (!(quantile >= 0.0 && quantile <= 1.0)) {
    throw ScenarioError(fmt::format("--quantile: expected a number in [0, 1], got {}", quantile));
  }
  if (!(local_xtol > 0.0 && local_xtol < 1.0)) {
    throw ScenarioError(fmt::format("--local-xtol: expected a number in (0, 1), got {}", local_xtol));
  }
}

void parallel_for(std::size_t n, unsigned jobs, const std::function<void(std::size_t)>& f) {
  std::vector<std::exception_ptr> errors(n);
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      try {
        f(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const auto threads = static_cast<unsigned>(std::min<std::size_t>(jobs == 0 ? hw : jobs, std::max<std::size_t>(n, 1)));
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < threads; ++k) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

TuneEvaluation aggregate(std::span<const CaseScore> scores, double quantile) {
  TuneEvaluation ev;
  std::vector<double> objectives;
  objectives.reserve(scores.size());
  for (const CaseScore& s : scores) {  // in case order, so that --jobs changes nothing
    objectives.push_back(case_objective(s));
    ev.worst_violation = std::max(ev.worst_violation, std::isnan(s.violation) ? kRejectedViolation : s.violation);
    ev.worst_cost = std::isnan(ev.worst_cost) || std::isnan(s.cost) ? kNaN : std::max(ev.worst_cost, s.cost);
    ev.passing += s.violation == 0.0 ? 1 : 0;
  }
  std::sort(objectives.begin(), objectives.end());
  ev.objective = sample_quantile(objectives, quantile);
  return ev;
}

TuneEvaluation evaluate_point(std::size_t cases, const CaseFn& f, std::span<const double> values,
                              const TuneSettings& settings) {
  std::vector<CaseScore> scores(cases);
  parallel_for(cases, settings.jobs, [&](std::size_t i) { scores[i] = f(i, values); });
  TuneEvaluation ev = aggregate(scores, settings.quantile);
  ev.values.assign(values.begin(), values.end());
  return ev;
}

TuneResult tune(const std::vector<TuneGain>& gains, std::size_t cases, const CaseFn& f, const TuneSettings& settings,
                const TuneProgressFn& progress) {
  settings.validate();
  if (gains.empty()) throw ScenarioError("--gain KEY=LO:HI is required (at least one tuned key)");
  if (cases == 0) throw ScenarioError("no case to tune on");
  const auto n = static_cast<unsigned>(gains.size());
  TuneResult result;
  result.best_objective = std::numeric_limits<double>::infinity();
  std::exception_ptr failure;
  std::string stage;

  struct Context {
    TuneResult* result;
    const std::vector<TuneGain>* gains;
    std::size_t cases;
    const CaseFn* f;
    const TuneSettings* settings;
    const TuneProgressFn* progress;
    std::exception_ptr* failure;
    std::string* stage;
    std::size_t limit;  // the evaluations this stage may reach (in all)
    nlopt::opt* opt;
  };
  auto objective = [](unsigned, const double* z, double*, void* data) -> double {
    auto& c = *static_cast<Context*>(data);
    if (stop_requested() != 0 || c.result->history.size() >= c.limit) {
      c.opt->force_stop();
      return std::numeric_limits<double>::max();
    }
    try {
      const std::vector<double> values = values_at(*c.gains, z);
      TuneEvaluation ev = evaluate_point(c.cases, *c.f, values, *c.settings);
      if (stop_requested() != 0) {  // its runs were cut short: not a value of the objective
        c.opt->force_stop();
        return std::numeric_limits<double>::max();
      }
      ev.index = c.result->history.size() + 1;
      ev.stage = *c.stage;
      if (ev.objective < c.result->best_objective) {
        c.result->best_objective = ev.objective;
        c.result->best = ev.values;
      }
      ev.best_objective = c.result->best_objective;
      c.result->history.push_back(ev);
      if (*c.progress) (*c.progress)(c.result->history.back());
      return ev.objective;
    } catch (...) {
      *c.failure = std::current_exception();
      c.opt->force_stop();
      return std::numeric_limits<double>::max();
    }
  };

  auto run_stage = [&](nlopt::algorithm algorithm, std::vector<double>& z, std::size_t limit, double xtol) {
    if (limit <= result.history.size()) return;
    nlopt::opt opt(algorithm, n);
    opt.set_lower_bounds(std::vector<double>(n, 0.0));
    opt.set_upper_bounds(std::vector<double>(n, 1.0));
    Context context{&result, &gains, cases, &f, &settings, &progress, &failure, &stage, limit, &opt};
    opt.set_min_objective(objective, &context);
    opt.set_maxeval(static_cast<int>(limit - result.history.size()));
    if (xtol > 0.0) {
      opt.set_xtol_abs(xtol);
      opt.set_initial_step(0.1);  // a tenth of the box (normalised)
    }
    double fz = 0.0;
    try {
      (void)opt.optimize(z, fz);
    } catch (const nlopt::forced_stop&) {
    } catch (const nlopt::roundoff_limited&) {  // the best point so far stands
    }
    if (failure) std::rethrow_exception(failure);
  };

  std::vector<double> z(n, 0.5);  // the centre of the box
  const auto global = static_cast<std::size_t>(std::llround(settings.global_fraction * static_cast<double>(settings.budget)));
  nlopt::srand(settings.seed);  // CRS2's random population: the only randomness
  stage = "global";
  if (global > 0) run_stage(nlopt::GN_CRS2_LM, z, global, 0.0);
  result.stopped = stop_requested() != 0;
  if (!result.stopped && !result.best.empty()) {
    for (unsigned i = 0; i < n; ++i) z[i] = gains[i].coordinate(result.best[i]);
  }
  stage = "local";
  if (!result.stopped) {
    run_stage(settings.local == LocalMethod::bobyqa ? nlopt::LN_BOBYQA : nlopt::LN_SBPLX, z, settings.budget,
              settings.local_xtol);
  }
  result.stopped = stop_requested() != 0;
  return result;
}

std::vector<TuneCase> make_tune_cases(const std::vector<std::filesystem::path>& scenarios,
                                      const std::vector<SweepAxis>& axes, const MonteCarloSpec& mc) {
  if (scenarios.empty()) throw ScenarioError("expected at least one scenario file");
  if (mc.active() && mc.runs == 0) throw ScenarioError("--runs: expected an integer >= 1 with --sample");
  const std::vector<std::vector<double>> draws = mc.active() ? draw_samples(mc) : std::vector<std::vector<double>>{};
  if (mc.active()) check_draws(mc, draws);
  for (const SweepAxis& a : axes) {
    if (a.values.empty()) throw ScenarioError(fmt::format("--set {}: no value", a.key));
  }
  std::vector<TuneCase> cases;
  for (const auto& file : scenarios) {
    std::vector<std::size_t> index(axes.size(), 0);
    while (true) {
      std::vector<std::string> overrides;
      std::string point;
      for (std::size_t a = 0; a < axes.size(); ++a) {
        overrides.push_back(axes[a].key + "=" + axes[a].values[index[a]]);
        if (axes[a].values.size() > 1) point += " " + overrides.back();
      }
      for (std::size_t d = 0; d < std::max<std::size_t>(draws.size(), 1); ++d) {
        TuneCase c{file, overrides, {}, file.filename().string() + point};
        if (mc.active()) {
          for (std::size_t k = 0; k < mc.keys.size(); ++k) {
            c.perturbations.push_back(fmt::format("{}={}", mc.keys[k].key, draws[d][k]));
          }
          c.label += fmt::format(" draw {}", d);
        }
        cases.push_back(std::move(c));
      }
      std::size_t k = axes.size();
      while (k > 0) {
        if (++index[k - 1] < axes[k - 1].values.size()) break;
        index[k - 1] = 0;
        --k;
      }
      if (k == 0) break;
    }
  }
  return cases;
}

std::vector<std::string> gain_overrides(const std::vector<TuneGain>& gains, std::span<const double> values) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < gains.size() && i < values.size(); ++i) {
    out.push_back(fmt::format("{}={}", gains[i].key, values[i]));
  }
  return out;
}

CaseRun run_case(const TuneCase& c, const std::string& controller, const std::vector<TuneGain>& gains,
                 std::span<const double> values, const CostWeights& weights) {
  CaseRun r;
  std::optional<Scenario> sc;
  std::vector<std::string> overrides = c.overrides;
  for (auto& o : gain_overrides(gains, values)) overrides.push_back(std::move(o));
  try {
    sc = load_perturbed_scenario(c.scenario, overrides, c.perturbations);
    RunOutput out = run_scenario(*sc, controller, RunOptions{false, nullptr, {}});
    r.ran = true;
    r.complete = out.result.complete;
    r.error = out.result.error;
    r.spec = std::move(out.spec);
    auto metric = [&](std::string_view name) {
      const auto it = std::find_if(out.metrics.begin(), out.metrics.end(), [&](const auto& kv) { return kv.first == name; });
      return it == out.metrics.end() ? kNaN : it->second;
    };
    r.max_abs_error_after_0p3s_m = metric("max_abs_error_after_0p3s_m");
    r.rms_error_m = metric("rms_error_m");
    r.rms_u_v = metric("rms_u_v");
  } catch (const std::exception& e) {  // ScenarioError, or a controller's std::invalid_argument
    r.error = e.what();
    r.score = {kRejectedViolation, kNaN};
    r.spec.pass = false;
    r.spec.violation = kRejectedViolation;
    r.max_abs_error_after_0p3s_m = r.rms_error_m = r.rms_u_v = kNaN;
    return r;
  }
  const double e_ref = sc->spec.rms_error_m.value_or(5e-5), u_ref = sc->spec.rms_u_v.value_or(5.0);
  const double ce = r.rms_error_m / e_ref, cu = r.rms_u_v / u_ref;
  r.score = {r.spec.violation, weights.error * ce * ce + weights.effort * cu * cu};
  return r;
}

std::vector<CaseRun> run_cases(const std::vector<TuneCase>& cases, const std::string& controller,
                               const std::vector<TuneGain>& gains, std::span<const double> values,
                               const CostWeights& weights, unsigned jobs) {
  std::vector<CaseRun> runs(cases.size());
  parallel_for(cases.size(), jobs, [&](std::size_t i) { runs[i] = run_case(cases[i], controller, gains, values, weights); });
  return runs;
}

TuneProblem prepare_tune(const TuneRequest& r) {
  TuneProblem problem;
  std::vector<TuneGain>& gains = problem.gains;
  std::set<std::string> seen;
  for (const auto& g : r.gains) {
    gains.push_back(parse_gain(g, r.controller));
    if (!seen.insert(gains.back().key).second) throw ScenarioError(fmt::format("--gain {}: key given twice", gains.back().key));
  }
  if (gains.empty()) throw ScenarioError("--gain KEY=LO:HI is required (at least one tuned key)");
  std::vector<SweepAxis> axes;
  for (const auto& s : r.sets) {
    axes.push_back(parse_sweep_axis(s));
    if (!seen.insert(axes.back().key).second) {
      throw ScenarioError(fmt::format("--set {}: key given twice, or also tuned (--gain)", axes.back().key));
    }
  }
  MonteCarloSpec mc;
  for (const auto& s : r.samples) {
    mc.keys.push_back(parse_sampled_key(s));
    if (!seen.insert(mc.keys.back().key).second) {
      throw ScenarioError(fmt::format("--sample {}: key given twice, or also --set or --gain", mc.keys.back().key));
    }
  }
  if (r.samples.empty() && (r.runs != 0 || r.lhs)) throw ScenarioError("--runs and --lhs need --sample KEY=DIST");
  mc.runs = r.runs;
  mc.seed = r.sample_seed;
  mc.lhs = r.lhs;
  problem.cases = make_tune_cases(r.scenarios, axes, mc);
  // Every case must load as it is, and with the gains at both ends of their bounds: an unknown
  // --set key, a bad value or bounds the controller rejects are input errors, before anything runs.
  std::vector<double> lo, hi;
  for (const auto& g : gains) {
    lo.push_back(g.lo);
    hi.push_back(g.hi);
  }
  for (const TuneCase& c : problem.cases) {
    const Scenario sc = load_perturbed_scenario(c.scenario, c.overrides, c.perturbations);
    (void)make_controller(sc, r.controller);
    for (const auto* ends : {&lo, &hi}) {
      std::vector<std::string> overrides = c.overrides;
      for (auto& g : gain_overrides(gains, *ends)) overrides.push_back(std::move(g));
      (void)load_perturbed_scenario(c.scenario, overrides, c.perturbations);
    }
  }
  return problem;
}

std::string overlay_toml(const std::vector<TuneGain>& gains, std::span<const double> values,
                         const std::vector<std::string>& header) {
  std::string text;
  for (const auto& line : header) text += "# " + line + "\n";
  std::map<std::string, std::vector<std::size_t>> by_section;  // sorted: [dobapc] before [dobapc.model]
  for (std::size_t i = 0; i < gains.size(); ++i) by_section[gains[i].key.substr(0, gains[i].key.rfind('.'))].push_back(i);
  for (const auto& [section, keys] : by_section) {
    text += fmt::format("\n[{}]\n", section);
    for (const std::size_t i : keys) {
      // A TOML float (never an integer literal), round-trip exact.
      std::string v = fmt::format("{}", values[i]);
      if (v.find_first_of(".eE") == std::string::npos) v += ".0";
      text += fmt::format("{} = {}\n", gains[i].key.substr(gains[i].key.rfind('.') + 1), v);
    }
  }
  return text;
}

}  // namespace cats
