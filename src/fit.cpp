#include "cats/fit.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <unsupported/Eigen/NonLinearOptimization>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/sim/integrator.hpp"
#include "scenario/input.hpp"

namespace cats {
namespace {

constexpr std::size_t kMaxLogRows = 10'000'000;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Ours: a singular value below this fraction of the largest spans a direction the data cannot see.
constexpr double kNullSingularValue = 1e-8;
// Ours: the residual each row gets when a trial parameter set cannot be simulated (LM then
// rejects the step and shrinks its trust region).
constexpr double kFailedResidual = 1e10;

// The open-loop plant under a command held from one log row to the next.
class HeldCommand final : public OdeSystem {
 public:
  explicit HeldCommand(const Plant& plant) : plant_(plant) {}
  [[nodiscard]] std::size_t size() const noexcept override { return plant_.state_size(); }
  void rhs(double t_s, std::span<const double> z, std::span<double> dz) const noexcept override {
    plant_.derivative(t_s, z, u_v, dz);
  }
  double u_v = 0.0;

 private:
  const Plant& plant_;
};

double output_value(const Measurement& y, std::string_view name) noexcept {
  if (name == "x_m") return y.x_m;
  if (name == "v_mps") return y.v_mps;
  if (name == "p1_pa") return y.p1_pa;
  return y.p2_pa;
}

std::string override_text(const std::string& key, double value) { return fmt::format("{}={:.17e}", key, value); }

double parse_number(std::string_view text, std::string_view what, std::string_view whole) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v)) {
    throw ScenarioError(fmt::format("--param {}: {}: expected a finite number, got '{}'", whole, what, text));
  }
  return v;
}

}  // namespace

double FitEstimate::relative_sigma() const noexcept {
  return estimate != 0.0 ? sigma / std::abs(estimate) : kInf;
}

const char* fit_status_name(FitStatus s) noexcept {
  switch (s) {
    case FitStatus::converged: return "converged";
    case FitStatus::budget_exhausted: return "budget exhausted";
    case FitStatus::failed: return "failed";
  }
  return "?";
}

std::vector<std::string> FitResult::overrides() const {
  std::vector<std::string> out;
  for (const FitEstimate& e : parameters) out.push_back(override_text(e.key, e.estimate));
  return out;
}

FitLog read_fit_log(const std::filesystem::path& file) {
  std::vector<std::string> optional(std::begin(kFitOutputNames) + 2, std::end(kFitOutputNames));
  optional.emplace_back("load_torque_nm");
  detail::CsvColumns csv = detail::read_csv_columns(file, {"t_s", "u_v", "x_m", "p1_pa"}, optional);
  const std::string name = file.string();
  FitLog log;
  log.file = file;
  log.lines = std::move(csv.lines);
  const std::size_t n = log.lines.size();
  if (n > kMaxLogRows) {
    throw ScenarioError(fmt::format("{}:{}: column 't_s': expected at most {} rows, got {}", name, log.lines[kMaxLogRows],
                                    kMaxLogRows, n));
  }
  if (n < 3) throw ScenarioError(fmt::format("{}: column 't_s': expected at least 3 rows, got {}", name, n));
  for (std::size_t i = 0; i < csv.names.size(); ++i) {
    const std::string& col = csv.names[i];
    if (col == "t_s") {
      log.t_s = std::move(csv.columns[i]);
    } else if (col == "u_v") {
      log.u_v = std::move(csv.columns[i]);
    } else if (col == "load_torque_nm") {
      log.load_torque_nm = std::move(csv.columns[i]);
    }
  }
  for (std::string_view out : kFitOutputNames) {
    const auto it = std::find(csv.names.begin(), csv.names.end(), out);
    if (it == csv.names.end()) continue;
    log.outputs.emplace_back(out);
    log.measured.push_back(std::move(csv.columns[static_cast<std::size_t>(it - csv.names.begin())]));
  }
  for (std::size_t k = 0; k < n; ++k) {
    const double t = log.t_s[k];
    if (!(t >= 0.0 && t <= 1e9)) {
      throw ScenarioError(fmt::format("{}:{}: column 't_s': expected a time >= 0 and <= 1e+09 s, got {}", name,
                                      log.lines[k], t));
    }
    if (k > 0 && !(t > log.t_s[k - 1])) {
      throw ScenarioError(fmt::format("{}:{}: column 't_s': expected strictly increasing times, got {} after {}", name,
                                      log.lines[k], t, log.t_s[k - 1]));
    }
  }
  return log;
}

FitParameter parse_fit_parameter(std::string_view text) {
  const auto eq = text.find('=');
  const auto colon = text.find(':', eq == std::string_view::npos ? 0 : eq);
  if (eq == std::string_view::npos || eq == 0 || colon == std::string_view::npos ||
      text.find(':', colon + 1) != std::string_view::npos) {
    throw ScenarioError(fmt::format("--param {}: expected KEY=LO:HI, e.g. plant.bulk_modulus_pa=5e8:2e9", text));
  }
  FitParameter p;
  p.key = std::string(text.substr(0, eq));
  p.lo = parse_number(text.substr(eq + 1, colon - eq - 1), "LO", text);
  p.hi = parse_number(text.substr(colon + 1), "HI", text);
  if (!(p.lo < p.hi)) throw ScenarioError(fmt::format("--param {}: expected LO < HI, got {} and {}", text, p.lo, p.hi));
  return p;
}

FitProblem::FitProblem(std::filesystem::path scenario, std::vector<std::string> overrides, FitLog log,
                       std::vector<FitParameter> parameters, FitSettings settings)
    : scenario_(std::move(scenario)),
      overrides_(std::move(overrides)),
      log_(std::move(log)),
      parameters_(std::move(parameters)),
      settings_(std::move(settings)) {
  const std::string lname = log_.file.string();
  if (settings_.initial_from_log) {
    overrides_.push_back(override_text("initial.x_m", log_.measured[0][0]));
    overrides_.push_back(override_text("initial.p1_pa", log_.measured[1][0]));
    const auto v = std::find(log_.outputs.begin(), log_.outputs.end(), "v_mps");
    if (v != log_.outputs.end()) {
      overrides_.push_back(override_text("initial.v_mps", log_.measured[static_cast<std::size_t>(v - log_.outputs.begin())][0]));
    }
  }
  const Scenario sc = load_scenario(scenario_, overrides_);
  if (!sc.sim.faults.empty()) {
    throw ScenarioError(fmt::format("{}: [[fault]]: cats fit replays the plant without faults; remove the {} fault "
                                    "table(s) from the scenario",
                                    sc.file.string(), sc.sim.faults.size()));
  }
  // The plant's own sections: [plant] (Table 1, which every plant starts from) and its entry's.
  std::vector<std::string> sections = {"plant"};
  for (const PlantEntry& e : plant_entries()) {
    if (e.name == sc.plant_model && e.section != "plant") sections.push_back(e.section);
  }
  auto plant_section = [&](const std::string& s) {
    return std::any_of(sections.begin(), sections.end(),
                       [&](const std::string& p) { return s == p || s.rfind(p + ".", 0) == 0; });
  };
  const std::vector<NumericKeyValue> values = scenario_numbers(scenario_, overrides_);
  std::vector<std::string> known;
  for (const NumericKeyValue& v : values) {
    const std::string k = v.section + "." + v.key;
    if (plant_section(v.section) && std::find(known.begin(), known.end(), k) == known.end()) known.push_back(k);
  }
  if (parameters_.empty()) throw ScenarioError("cats fit: expected at least one --param KEY=LO:HI");
  std::set<std::string> seen;
  for (const FitParameter& p : parameters_) {
    if (!seen.insert(p.key).second) throw ScenarioError(fmt::format("--param {}: the key is given twice", p.key));
    const auto it = std::find_if(values.begin(), values.end(),
                                 [&](const NumericKeyValue& v) { return v.section + "." + v.key == p.key; });
    if (it == values.end() || !plant_section(it->section)) {
      throw UnknownKeyError(fmt::format("--param {}: not a numeric key of the {} plant (known: {})", p.key,
                                        sc.plant_model, fmt::join(known, ", ")));
    }
    if (!it->range.contains(p.lo) || !it->range.contains(p.hi)) {
      throw ScenarioError(fmt::format("--param {}={}:{}: expected bounds within the key's range, {}", p.key, p.lo, p.hi,
                                      it->range.text()));
    }
    if (!(it->value >= p.lo && it->value <= p.hi)) {
      throw ScenarioError(fmt::format("--param {}={}:{}: the fit starts from the scenario's value {}, which is outside "
                                      "the bounds (set a start with --set {}=V)",
                                      p.key, p.lo, p.hi, it->value, p.key));
    }
    initial_.push_back(it->value);
  }
  // Outputs and their scales.
  if (settings_.outputs.empty()) {
    for (std::size_t i = 0; i < log_.outputs.size(); ++i) {
      const auto [lo, hi] = std::minmax_element(log_.measured[i].begin(), log_.measured[i].end());
      const bool named = std::any_of(settings_.scales.begin(), settings_.scales.end(),
                                     [&](const auto& s) { return s.first == log_.outputs[i]; });
      if (i < 2 || *hi > *lo || named) outputs_.push_back(log_.outputs[i]);
    }
  } else {
    outputs_ = settings_.outputs;
  }
  std::set<std::string> seen_out;
  for (const std::string& o : outputs_) {
    if (std::find(std::begin(kFitOutputNames), std::end(kFitOutputNames), o) == std::end(kFitOutputNames)) {
      throw ScenarioError(fmt::format("--outputs: '{}' is not an output (known: {})", o, fmt::join(kFitOutputNames, ", ")));
    }
    if (!seen_out.insert(o).second) throw ScenarioError(fmt::format("--outputs: '{}' is named twice", o));
    const auto it = std::find(log_.outputs.begin(), log_.outputs.end(), o);
    if (it == log_.outputs.end()) {
      throw ScenarioError(fmt::format("{}:1: no column '{}' in header, which --outputs names", lname, o));
    }
    output_index_.push_back(static_cast<std::size_t>(it - log_.outputs.begin()));
  }
  for (const auto& [name, s] : settings_.scales) {
    if (std::find(outputs_.begin(), outputs_.end(), name) == outputs_.end()) {
      throw ScenarioError(fmt::format("--scale {}: not one of the fitted outputs ({})", name, fmt::join(outputs_, ", ")));
    }
    if (!(std::isfinite(s) && s > 0.0)) throw ScenarioError(fmt::format("--scale {}: expected a scale > 0, got {}", name, s));
  }
  for (std::size_t c = 0; c < outputs_.size(); ++c) {
    const auto named = std::find_if(settings_.scales.begin(), settings_.scales.end(),
                                    [&](const auto& s) { return s.first == outputs_[c]; });
    if (named != settings_.scales.end()) {
      scales_.push_back(named->second);
      continue;
    }
    const std::vector<double>& y = log_.measured[output_index_[c]];
    const auto [lo, hi] = std::minmax_element(y.begin(), y.end());
    if (!(*hi > *lo)) {
      throw ScenarioError(fmt::format("{}: column '{}' is constant ({}), so it gives no scale: name one with --scale "
                                      "{}=S or leave it out of --outputs",
                                      lname, outputs_[c], *lo, outputs_[c]));
    }
    scales_.push_back(*hi - *lo);
  }
  // The commands: the plant receives them as logged, so they must lie in the valve's range.
  const double limit = sc.sim.command_limit_v;
  for (std::size_t k = 0; k < log_.u_v.size(); ++k) {
    if (!(std::abs(log_.u_v[k]) <= limit)) {
      throw ScenarioError(fmt::format("{}:{}: column 'u_v': expected a command within ±{} V (the scenario's "
                                      "command_limit_v), got {}",
                                      lname, log_.lines[k], limit, log_.u_v[k]));
    }
  }
  if (residual_count() <= parameter_count()) {
    throw ScenarioError(fmt::format("{}: column 't_s': {} rows give {} residuals for {} parameters; expected more", lname,
                                    log_.t_s.size(), residual_count(), parameter_count()));
  }
}

std::size_t FitProblem::residual_count() const noexcept { return (log_.t_s.size() - 1) * outputs_.size(); }

bool FitProblem::simulate(const std::vector<double>& p, std::vector<std::vector<double>>& y, std::string& why) const {
  return replay(p, log_.t_s.size(), y, why);
}

bool FitProblem::replay(const std::vector<double>& p, std::size_t rows, std::vector<std::vector<double>>& y,
                        std::string& why) const {
  std::vector<std::string> overrides = overrides_;
  for (std::size_t j = 0; j < parameters_.size(); ++j) overrides.push_back(override_text(parameters_[j].key, p[j]));
  Scenario sc;
  std::unique_ptr<Plant> plant;
  try {
    sc = load_scenario(scenario_, overrides);
    if (settings_.load_from_log && !log_.load_torque_nm.empty()) {
      std::vector<double> force(log_.load_torque_nm.size());
      for (std::size_t k = 0; k < force.size(); ++k) force[k] = log_.load_torque_nm[k] / sc.load_lever_arm_m;
      sc.load_force_n = Signal(Signal::Table{log_.t_s, std::move(force)});
    }
    plant = make_plant(sc);
  } catch (const std::exception& e) {  // ScenarioError, std::invalid_argument: p is not a valid plant
    why = e.what();
    return false;
  }
  const std::size_t n = plant->state_size();
  HeldCommand system(*plant);
  std::vector<double> scale(n), x(n);
  plant->state_scale(scale);
  plant->initial_state(x);
  const std::unique_ptr<Integrator> integrator =
      make_integrator(system, resolve_integrator(sc.sim.integrator, plant->stiff()), scale);
  std::vector<double> breaks = plant->breakpoints_s();
  std::sort(breaks.begin(), breaks.end());
  auto next_break = breaks.begin();
  y.assign(outputs_.size(), std::vector<double>(rows));
  auto record = [&](std::size_t k) {
    const Measurement m = plant->measure(log_.t_s[k], x);
    for (std::size_t c = 0; c < outputs_.size(); ++c) y[c][k] = output_value(m, outputs_[c]);
  };
  record(0);
  bool fresh = true;  // the integrator must be (re)started at the current time
  for (std::size_t k = 0; k + 1 < rows; ++k) {
    if (k == 0 || log_.u_v[k] != log_.u_v[k - 1]) fresh = true;
    system.u_v = log_.u_v[k];
    double t = log_.t_s[k];
    const double t_end = log_.t_s[k + 1];
    while (t < t_end) {
      while (next_break != breaks.end() && *next_break <= t) ++next_break;
      const double stop = next_break != breaks.end() && *next_break < t_end ? *next_break : t_end;
      if (fresh) {
        if (integrator->restart(t, x) != RunStatus::ok) {
          why = fmt::format("t = {} s: {}", t, integrator->message());
          return false;
        }
        fresh = false;
      }
      while (integrator->t() < stop) {
        const RunStatus s = integrator->step(stop);
        if (s != RunStatus::ok) {
          why = fmt::format("t = {} s: {}: {}", integrator->t(), run_status_name(s), integrator->message());
          return false;
        }
        if (stop_requested() != 0) {
          why = "interrupted";
          return false;
        }
      }
      const std::span<const double> z = integrator->state();
      std::copy(z.begin(), z.end(), x.begin());
      t = stop;
      if (stop < t_end) fresh = true;  // a breakpoint: the right-hand side jumps or kinks there
    }
    std::string_view reason;
    if (!std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); }) || plant->diverged(x, reason)) {
      why = fmt::format("t = {} s: the replay diverged ({})", t_end, reason.empty() ? "non-finite state" : reason);
      return false;
    }
    record(k + 1);
  }
  return true;
}

bool FitProblem::residuals(const std::vector<double>& p, std::vector<double>& r, std::string& why) const {
  return window_residuals(p, log_.t_s.size(), r, why);
}

bool FitProblem::window_residuals(const std::vector<double>& p, std::size_t rows, std::vector<double>& r,
                                  std::string& why) const {
  std::vector<std::vector<double>> y;
  const std::size_t nc = outputs_.size();
  r.assign((rows - 1) * nc, kFailedResidual);
  if (!replay(p, rows, y, why)) return false;
  for (std::size_t k = 1; k < rows; ++k) {
    for (std::size_t c = 0; c < nc; ++c) {
      r[(k - 1) * nc + c] = (y[c][k] - log_.measured[output_index_[c]][k]) / scales_[c];
    }
  }
  return true;
}

namespace {

// Bounded coordinates (MINUIT): p = lo + (hi − lo)(1 + sin θ)/2.
double to_p(const FitParameter& q, double theta) { return q.lo + (q.hi - q.lo) * 0.5 * (1.0 + std::sin(theta)); }
double to_theta(const FitParameter& q, double p) {
  // A start on a bound is moved 1e-6 of the range inside: sin' = 0 there would freeze it.
  const double s = std::clamp(2.0 * (p - q.lo) / (q.hi - q.lo) - 1.0, -1.0 + 2e-6, 1.0 - 2e-6);
  return std::asin(s);
}

// The weighted residuals as a function of θ, for Eigen's Levenberg–Marquardt.
struct LmFunctor {
  using Scalar = double;
  LmFunctor(const FitProblem& p, const std::vector<FitParameter>& q, std::size_t budget)
      : problem(p), parameters(q), max_simulations(budget) {}
  std::size_t rows = 0;  // the window: the log's first rows
  const FitProblem& problem;
  const std::vector<FitParameter>& parameters;
  std::size_t max_simulations;
  std::size_t simulations = 0;
  std::size_t window_end = 0;  // the current window's share ends at this many simulations
  bool budget_hit = false;
  bool window_hit = false;
  std::string first_failure;
  Eigen::VectorXd last_theta, last_f;  // the last evaluation: df() at the point LM just evaluated reuses it

  [[nodiscard]] Eigen::Index inputs() const { return static_cast<Eigen::Index>(parameters.size()); }
  [[nodiscard]] Eigen::Index values() const {
    return static_cast<Eigen::Index>((rows - 1) * problem.outputs().size());
  }

  std::vector<double> params(const Eigen::VectorXd& theta) const {
    std::vector<double> p(parameters.size());
    for (std::size_t j = 0; j < p.size(); ++j) p[j] = to_p(parameters[j], theta[static_cast<Eigen::Index>(j)]);
    return p;
  }
  // false when the budget is spent.
  bool eval(const Eigen::VectorXd& theta, Eigen::VectorXd& f) {
    if (simulations >= max_simulations || stop_requested() != 0) {
      budget_hit = simulations >= max_simulations;
      return false;
    }
    if (simulations >= window_end) {
      window_hit = true;
      return false;
    }
    ++simulations;
    std::vector<double> r;
    std::string why;
    if (!problem.window_residuals(params(theta), rows, r, why) && first_failure.empty()) first_failure = why;
    f = Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
    last_theta = theta;
    last_f = f;
    return true;
  }
  int operator()(const Eigen::VectorXd& theta, Eigen::VectorXd& f) { return eval(theta, f) ? 0 : -1; }
  // Forward differences in θ (ours: a step of 1e-6 rad, far above the replay's integration noise).
  int df(const Eigen::VectorXd& theta, Eigen::MatrixXd& jac) {
    Eigen::VectorXd f0 = last_f, f1;
    if (!(last_theta.size() == theta.size() && last_theta == theta) && !eval(theta, f0)) return -1;
    for (Eigen::Index j = 0; j < theta.size(); ++j) {
      Eigen::VectorXd t = theta;
      const double h = theta[j] >= 0.0 ? -1e-6 : 1e-6;  // towards the middle of the range
      t[j] += h;
      if (!eval(t, f1)) return -1;
      jac.col(j) = (f1 - f0) / h;
    }
    return 0;
  }
};

const char* lm_status_text(Eigen::LevenbergMarquardtSpace::Status s) {
  using namespace Eigen::LevenbergMarquardtSpace;
  switch (s) {
    case RelativeReductionTooSmall: return "relative reduction of the sum of squares below ftol";
    case RelativeErrorTooSmall: return "relative change of the parameters below xtol";
    case RelativeErrorAndReductionTooSmall: return "relative change of the parameters and of the sum of squares below tolerance";
    case CosinusTooSmall: return "residuals orthogonal to the Jacobian's columns";
    case TooManyFunctionEvaluation: return "too many function evaluations";
    case FtolTooSmall: return "no further reduction possible (ftol at machine precision)";
    case XtolTooSmall: return "no further improvement of the parameters possible (xtol at machine precision)";
    case GtolTooSmall: return "gradient orthogonal at machine precision";
    case UserAsked: return "stopped";
    default: return "improper input";
  }
}

double sum_of_squares(const std::vector<double>& r) {
  double s = 0.0;
  for (double v : r) s += v * v;
  return s;
}

}  // namespace

FitResult FitProblem::solve() const {
  FitResult out;
  out.outputs = outputs_;
  out.scales = scales_;
  out.residuals = residual_count();
  const std::size_t n = parameters_.size();
  const auto ni = static_cast<Eigen::Index>(n);
  std::vector<double> r;
  std::string why;
  ++out.simulations;
  if (!residuals(initial_, r, why)) {
    out.status = FitStatus::failed;
    out.message = fmt::format("the start (the scenario's values) cannot be replayed: {}", why);
    return out;
  }
  out.initial_cost = sum_of_squares(r);

  LmFunctor functor(*this, parameters_, settings_.max_simulations > 1 ? settings_.max_simulations - 1 : 1);
  Eigen::VectorXd theta(ni);
  for (std::size_t j = 0; j < n; ++j) theta[static_cast<Eigen::Index>(j)] = to_theta(parameters_[j], initial_[j]);
  // Continuation over growing windows of the log (ours): an open-loop replay through the
  // integrating plant drifts further from the log the longer it runs with wrong parameters, so
  // that the full log's sum of squares has valleys far from the truth; each window's optimum is
  // the next one's start, the last window the whole log.
  const std::size_t all_rows = log_.t_s.size();
  std::vector<std::size_t> windows;
  for (std::size_t w = all_rows / 16; w < all_rows; w *= 2) {
    if ((w - 1) * outputs_.size() > 4 * n + 20) windows.push_back(w);
  }
  windows.push_back(all_rows);
  Eigen::LevenbergMarquardtSpace::Status status = Eigen::LevenbergMarquardtSpace::NotStarted;
  std::size_t iterations = 0;
  // Each window gets an equal share of what is left of the budget (ours): a window whose LM does
  // not converge in it (a model that cannot fit the log, a parameter the window hardly sees) hands
  // its point on to the next instead of spending the whole budget; the last window gets the rest.
  for (std::size_t i = 0; i < windows.size(); ++i) {
    functor.rows = windows[i];
    functor.last_theta.resize(0);
    const std::size_t left = functor.max_simulations - std::min(functor.simulations, functor.max_simulations);
    functor.window_end = functor.simulations + std::max<std::size_t>(1, left / (windows.size() - i));
    functor.window_hit = false;
    const Eigen::VectorXd start = theta;
    const std::size_t used_before = functor.simulations;
    Eigen::LevenbergMarquardt<LmFunctor> lm(functor);
    lm.parameters.ftol = 1e-14;  // ours: tight, so that a noise-free log is fitted to round-off
    lm.parameters.xtol = 1e-12;
    lm.parameters.maxfev = static_cast<Eigen::Index>(settings_.max_simulations);
    status = lm.minimize(theta);
    iterations += static_cast<std::size_t>(lm.iter);
    out.window_rows.push_back(windows[i]);
    out.window_simulations.push_back(functor.simulations - used_before);
    if (!theta.allFinite()) theta = start;
    if (functor.budget_hit || stop_requested() != 0) break;
    if (functor.window_hit && i + 1 == windows.size()) functor.budget_hit = true;
  }
  out.iterations = iterations;
  out.simulations += functor.simulations;
  out.status = functor.budget_hit ? FitStatus::budget_exhausted : FitStatus::converged;
  out.message = functor.budget_hit ? fmt::format("the budget of {} simulations was spent", settings_.max_simulations)
                                   : lm_status_text(status);
  if (stop_requested() != 0 && !functor.budget_hit) {
    out.status = FitStatus::failed;
    out.message = "interrupted";
  }
  std::vector<double> p = functor.params(theta);
  // LM returns its last accepted point; evaluate it (and keep the start if it is better, e.g. on a stop).
  ++out.simulations;
  if (!residuals(p, r, why) || sum_of_squares(r) > out.initial_cost) {
    p = initial_;
    ++out.simulations;
    (void)residuals(p, r, why);
  }
  out.cost = sum_of_squares(r);
  const std::size_t m = r.size();
  const double s2 = out.cost / static_cast<double>(m - n);
  out.residual_sigma = std::sqrt(s2);

  // The Jacobian in the physical parameters, by central differences (one-sided at a bound).
  Eigen::MatrixXd jac(static_cast<Eigen::Index>(m), ni);
  Eigen::VectorXd d(ni);
  bool jacobian_ok = true;
  for (std::size_t j = 0; j < n && jacobian_ok; ++j) {
    const FitParameter& q = parameters_[j];
    const double size = p[j] != 0.0 ? std::abs(p[j]) : q.hi - q.lo;
    d[static_cast<Eigen::Index>(j)] = size;
    const double h = 1e-5 * size;  // ours
    const double up = std::min(p[j] + h, q.hi);
    const double down = std::max(p[j] - h, q.lo);
    std::vector<double> pu = p, pd = p, ru, rd;
    pu[j] = up;
    pd[j] = down;
    out.simulations += 2;
    jacobian_ok = residuals(pu, ru, why) && residuals(pd, rd, why);
    for (std::size_t i = 0; i < m; ++i) {
      jac(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = (ru[i] - rd[i]) / (up - down);
    }
  }
  // SVD of J·D (D = diag |p|): relative sensitivities, so that singular values compare across units.
  const Eigen::MatrixXd scaled = jac * d.asDiagonal();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues();
  const Eigen::MatrixXd& v = svd.matrixV();
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(ni, ni);  // (DᵀJᵀJD)⁺
  std::vector<double> null_weight(n, 0.0);
  for (Eigen::Index i = 0; i < sv.size(); ++i) {
    out.singular_values.push_back(sv[i]);
    const bool null = !jacobian_ok || !(sv[i] > kNullSingularValue * sv[0]);
    for (Eigen::Index j = 0; j < ni; ++j) {
      if (null) null_weight[static_cast<std::size_t>(j)] += v(j, i) * v(j, i);
    }
    if (!null) c += v.col(i) * v.col(i).transpose() / (sv[i] * sv[i]);
  }
  for (std::size_t j = 0; j < n; ++j) {
    const FitParameter& q = parameters_[j];
    FitEstimate e;
    e.key = q.key;
    e.lo = q.lo;
    e.hi = q.hi;
    e.initial = initial_[j];
    e.estimate = p[j];
    const auto jj = static_cast<Eigen::Index>(j);
    e.sigma = null_weight[j] > 1e-12 ? kInf : d[jj] * std::sqrt(s2 * c(jj, jj));
    e.at_bound = p[j] - q.lo <= 1e-6 * (q.hi - q.lo) || q.hi - p[j] <= 1e-6 * (q.hi - q.lo);
    e.identifiable = std::isfinite(e.sigma) && !e.at_bound && e.relative_sigma() <= kIdentifiableRelativeSigma;
    out.parameters.push_back(e);
  }
  out.correlation.assign(n, std::vector<double>(n, std::numeric_limits<double>::quiet_NaN()));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const auto a = static_cast<Eigen::Index>(i), b = static_cast<Eigen::Index>(j);
      if (std::isfinite(out.parameters[i].sigma) && std::isfinite(out.parameters[j].sigma) && c(a, a) > 0.0 && c(b, b) > 0.0) {
        out.correlation[i][j] = c(a, b) / std::sqrt(c(a, a) * c(b, b));
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (i != j && std::abs(out.correlation[i][j]) >= kInseparableCorrelation) {
        out.parameters[i].identifiable = false;
        if (out.parameters[i].inseparable_from.empty()) out.parameters[i].inseparable_from = out.parameters[j].key;
      }
    }
  }
  ++out.simulations;
  if (!simulate(p, out.fitted, why)) out.fitted.clear();
  return out;
}

std::vector<std::pair<std::string, double>> parse_fit_scales(const std::vector<std::string>& items) {
  std::vector<std::pair<std::string, double>> out;
  for (const std::string& s : items) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw ScenarioError(fmt::format("--scale {}: expected COLUMN=SCALE", s));
    std::size_t used = 0;
    double v = std::nan("");
    try {
      v = std::stod(s.substr(eq + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != s.size() - eq - 1) throw ScenarioError(fmt::format("--scale {}: expected a number after '='", s));
    for (const auto& [name, value] : out) {
      if (name == s.substr(0, eq)) throw ScenarioError(fmt::format("--scale {}: the column is given twice", name));
    }
    out.emplace_back(s.substr(0, eq), v);
  }
  return out;
}

}  // namespace cats
