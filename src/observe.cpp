#include "cats/observe.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "cats/registry.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/closed_loop.hpp"
#include "scenario/input.hpp"

namespace cats {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The model's a = 2AL²/J and L/J (reduced.hpp, eq. 2).
double model_a(const ReducedParams& m) noexcept {
  return 2.0 * m.piston_area_m2 * m.lever_arm_m * m.lever_arm_m / m.inertia_kg_m2;
}
double model_k(const ReducedParams& m) noexcept { return m.lever_arm_m / m.inertia_kg_m2; }

}  // namespace

double critical_beta1(const ReducedParams& model, double alpha, double period_s) noexcept {
  const double k = model_k(model);
  return alpha * (1.0 - std::exp(-alpha * period_s)) / (4.0 * k * k * period_s);
}

TorqueObserver::TorqueObserver(TorqueObserverParams p, double period_s) : p_(std::move(p)), ts_(period_s) {
  if (!(period_s > 0.0) || !std::isfinite(period_s))
    throw std::invalid_argument("torque observer: period_s must be > 0");
  if (!(p_.alpha > 0.0) || !(p_.beta1 >= 0.0) || !(p_.beta2 >= 0.0)) {
    throw std::invalid_argument("torque observer: expected alpha > 0, beta1 >= 0, beta2 >= 0");
  }
  if (p_.beta1 == 0.0) p_.beta1 = critical_beta1(p_.model, p_.alpha, period_s);
  c_ = std::exp(-p_.alpha * ts_);
  phi_ = (1.0 - c_) / p_.alpha;
  a_ = model_a(p_.model);
  k_ = model_k(p_.model);
}

void TorqueObserver::initial_state(std::span<double, 3> xo, const Measurement& first) const noexcept {
  xo[0] = first.v_mps;
  xo[1] = std::clamp(0.0, p_.t_min_nm, p_.t_max_nm);
  xo[2] = 0.0;
}

void TorqueObserver::advance(std::span<double, 3> xo, const Measurement& y) const noexcept {
  const double x2_tilde = y.v_mps - xo[0];
  const double j = p_.model.inertia_kg_m2;
  // eq. (9) with the model acceleration held over the sample and the x̃2 decay solved exactly.
  const double f = a_ * (y.p1_pa - p_.model.passive_pressure_pa) - k_ * xo[1] - y.v_mps * xo[2] / j;
  xo[0] += ts_ * f + (1.0 - c_) * x2_tilde;
  // eq. (11) with γ1 = γ2 = 0, integrated along that decay; eq. (12) projection.
  xo[1] = std::clamp(xo[1] - p_.beta1 * k_ * phi_ * x2_tilde, p_.t_min_nm, p_.t_max_nm);
  xo[2] -= p_.beta2 * y.v_mps * phi_ * x2_tilde / j;
}

double torque_error_bound(const TorqueObserver& observer, std::span<const double> v_mps, std::span<const double> p1_pa,
                          std::span<const double> load_torque_nm, std::span<const double> b_hat_n_m_s,
                          std::size_t first, std::size_t last) {
  const TorqueObserverParams& p = observer.params();
  const double ts = observer.period_s();
  const double a = model_a(p.model), k = model_k(p.model), j = p.model.inertia_kg_m2;
  double max_dt = 0.0, max_w = 0.0;
  last = std::min(last, v_mps.size() - 1);
  for (std::size_t i = first; i < last; ++i) {
    max_dt = std::max(max_dt, std::abs(load_torque_nm[i + 1] - load_torque_nm[i]));
    const double f =
        a * (p1_pa[i] - p.model.passive_pressure_pa) - k * load_torque_nm[i] - v_mps[i] * b_hat_n_m_s[i] / j;
    max_w = std::max(max_w, std::abs(v_mps[i + 1] - v_mps[i] - ts * f));
  }
  return 4.0 / (1.0 - observer.decay()) * max_dt + max_w / (ts * k);
}

ShadowRunner::ShadowRunner(const Scenario& scenario, const std::string& controller, double period_s,
                           bool derive_velocity, bool with_load)
    : controller_(make_controller(scenario, controller)),
      reference_(&scenario.reference_m),
      observer_(
          [&] {
            const auto& dp = scenario.params<DobapcParams>("dobapc");
            const Dobapc bounds(dp);
            TorqueObserverParams p;
            p.alpha = dp.alpha;
            p.beta2 = dp.beta2;
            p.t_min_nm = bounds.t_min_nm();
            p.t_max_nm = bounds.t_max_nm();
            p.model = dp.model;
            return p;
          }(),
          period_s),
      ts_(period_s),
      limit_v_(scenario.sim.command_limit_v),
      derive_velocity_(derive_velocity),
      with_load_(with_load),
      diff_(scenario.sim.sampling.sensors.velocity_filter_time_constant_s, period_s) {
  throw_if_invalid(controller_->name(), controller_->validate(ValidationContext::sampled_every(period_s)));
  if (controller_->state_size() > kMaxControllerStates)
    throw std::invalid_argument("shadow: too many controller states");
  columns_ = {"t_s", "resampled", "xd_m", "x_m", "v_mps", "p1_pa", "p2_pa", "u_v", "u_shadow_v"};
  col_v = 4;
  col_u_shadow = 8;
  if (with_load_) columns_.emplace_back("load_torque_nm");
  col_v_hat = columns_.size();
  col_t_hat = col_v_hat + 1;
  col_b_hat = col_v_hat + 2;
  for (auto n : TorqueObserver::kStateNames) columns_.emplace_back(n);
  for (auto n : controller_->state_names()) columns_.push_back(fmt::format("shadow_{}", n));
  for (auto n : controller_->signal_names()) columns_.push_back(fmt::format("shadow_{}", n));
  xc_.resize(controller_->state_size());
  xc_next_.resize(controller_->state_size());
  signals_.resize(controller_->signal_names().size());
  controller_->initial_state(xc_);
}

double ShadowRunner::step(const MachineSample& s, double load_torque_nm, bool resampled,
                          std::span<double> out) noexcept {
  Measurement y = s.y;
  y.t_s = s.t_s;
  if (derive_velocity_) y.v_mps = diff_.update(diff_memory_, y.x_m);
  if (!started_) {
    observer_.initial_state(xo_, y);
    started_ = true;
  }
  // Order 3, as the simulator's sampled path evaluates the reference.
  const Reference r = reference_at(*reference_, s.t_s);
  const double u_shadow = controller_->sampled_command_and_advance(xc_, y, r, limit_v_, ts_, xc_next_);
  controller_->signals(xc_, y, r, signals_);
  std::size_t i = 0;
  for (double v : {s.t_s, resampled ? 1.0 : 0.0, r.x_m, y.x_m, y.v_mps, y.p1_pa, y.p2_pa, s.u_v, u_shadow})
    out[i++] = v;
  if (with_load_) out[i++] = load_torque_nm;
  for (double v : xo_) out[i++] = v;
  for (double v : xc_) out[i++] = v;
  for (double v : signals_) out[i++] = v;
  std::copy(xc_next_.begin(), xc_next_.end(), xc_.begin());
  observer_.advance(xo_, y);
  return u_shadow;
}

MachineLog read_machine_log(const std::filesystem::path& file) {
  const detail::CsvColumns csv =
      detail::read_csv_columns(file, {"t_s", "x_m", "p1_pa", "p2_pa", "u_v"}, {"v_mps", "load_torque_nm"}, true);
  MachineLog log;
  log.file = file;
  log.lines = csv.lines;
  for (std::size_t i = 0; i < csv.names.size(); ++i) {
    const std::string& n = csv.names[i];
    std::vector<double>* to = n == "t_s"     ? &log.t_s
                              : n == "x_m"   ? &log.x_m
                              : n == "p1_pa" ? &log.p1_pa
                              : n == "p2_pa" ? &log.p2_pa
                              : n == "u_v"   ? &log.u_v
                              : n == "v_mps" ? &log.v_mps
                                             : &log.load_torque_nm;
    *to = csv.columns[i];
  }
  return log;
}

namespace {

double median_step(const std::vector<double>& t) {
  std::vector<double> d;
  d.reserve(t.size());
  for (std::size_t i = 1; i < t.size(); ++i) d.push_back(t[i] - t[i - 1]);
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace

ConditionedLog condition_log(const MachineLog& log, const LogConditioning& settings) {
  const std::string name = log.file.string();
  ConditionedLog out;
  out.rows_read = log.t_s.size();
  const bool has_v = !log.v_mps.empty();
  const bool has_load = !log.load_torque_nm.empty();
  out.velocity_derived = !has_v;
  auto value_row = [&](std::size_t i) {
    std::vector<double> v = {log.t_s[i], log.x_m[i], log.p1_pa[i], log.p2_pa[i], log.u_v[i]};
    if (has_v) v.push_back(log.v_mps[i]);
    if (has_load) v.push_back(log.load_torque_nm[i]);
    return v;
  };
  std::vector<std::size_t> keep;
  keep.reserve(log.t_s.size());
  for (std::size_t i = 0; i < log.t_s.size(); ++i) {
    const std::vector<double> v = value_row(i);
    if (std::isnan(v[0])) {
      throw ScenarioError(fmt::format("{}:{}: column 't_s': expected a time, got a missing value", name, log.lines[i]));
    }
    if (std::any_of(v.begin(), v.end(), [](double x) { return std::isnan(x); })) {
      out.warnings.push_back(
          fmt::format("{}:{}: a missing value: row dropped (the instant is interpolated)", name, log.lines[i]));
      ++out.missing_dropped;
      continue;
    }
    if (!keep.empty()) {
      const std::size_t prev = keep.back();
      const double tp = log.t_s[prev];
      if (log.t_s[i] < tp) {
        throw ScenarioError(
            fmt::format("{}:{}: column 't_s': time {} goes back from {} at line {} (expected rows in time order)", name,
                        log.lines[i], log.t_s[i], tp, log.lines[prev]));
      }
      if (log.t_s[i] == tp) {
        if (value_row(prev) != v) {
          throw ScenarioError(
              fmt::format("{}:{}: time {} repeats line {} with different values (expected one row per instant)", name,
                          log.lines[i], log.t_s[i], log.lines[prev]));
        }
        out.warnings.push_back(fmt::format("{}:{}: repeats line {}: row dropped", name, log.lines[i], log.lines[prev]));
        ++out.duplicates_dropped;
        continue;
      }
    }
    keep.push_back(i);
  }
  if (keep.size() < 3)
    throw ScenarioError(fmt::format("{}: expected at least 3 usable rows, got {}", name, keep.size()));
  std::vector<double> t(keep.size());
  for (std::size_t i = 0; i < keep.size(); ++i) t[i] = log.t_s[keep[i]];
  double ts = median_step(t);
  if (const double rounded = std::stod(fmt::format("{:.6g}", ts)); std::abs(rounded - ts) <= 1e-9 * ts) ts = rounded;
  out.period_s = ts;
  const double tol = 0.01 * ts;
  const double max_gap_s = settings.max_gap_samples * ts;
  for (std::size_t i = 1; i < keep.size(); ++i) {
    if (t[i] - t[i - 1] > max_gap_s + tol) {
      throw ScenarioError(
          fmt::format("{}:{}: a gap of {} s after line {} ({:.1f} periods of {} s; at most {} are interpolated: "
                      "--max-gap-samples)",
                      name, log.lines[keep[i]], t[i] - t[i - 1], log.lines[keep[i - 1]], (t[i] - t[i - 1]) / ts, ts,
                      settings.max_gap_samples));
    }
  }
  const double span = t.back() - t.front();
  const auto n = static_cast<std::size_t>(std::floor(span / ts + 0.01)) + 1;
  out.samples.reserve(n);
  out.resampled.reserve(n);
  if (has_load) out.load_torque_nm.reserve(n);
  std::size_t j = 0;  // t[j] <= grid instant < t[j + 1]
  for (std::size_t k = 0; k < n; ++k) {
    const double tk = t.front() + static_cast<double>(k) * ts;
    while (j + 1 < t.size() && t[j + 1] <= tk + tol) ++j;
    const std::size_t r0 = keep[j];
    MachineSample s;
    double load = 0.0;
    bool interpolated = false;
    if (std::abs(t[j] - tk) <= tol || j + 1 == t.size()) {
      s.t_s = t[j];
      s.y = {t[j], log.x_m[r0], has_v ? log.v_mps[r0] : kNaN, log.p1_pa[r0], log.p2_pa[r0]};
      if (has_load) load = log.load_torque_nm[r0];
    } else {
      const std::size_t r1 = keep[j + 1];
      const double w = (tk - t[j]) / (t[j + 1] - t[j]);
      auto lerp = [w](double a, double b) { return a + w * (b - a); };
      s.t_s = tk;
      s.y = {tk, lerp(log.x_m[r0], log.x_m[r1]), has_v ? lerp(log.v_mps[r0], log.v_mps[r1]) : kNaN,
             lerp(log.p1_pa[r0], log.p1_pa[r1]), lerp(log.p2_pa[r0], log.p2_pa[r1])};
      if (has_load) load = lerp(log.load_torque_nm[r0], log.load_torque_nm[r1]);
      interpolated = true;
      ++out.resampled_count;
    }
    s.u_v = log.u_v[r0];  // held from the row before
    out.samples.push_back(s);
    out.resampled.push_back(interpolated ? 1 : 0);
    if (has_load) out.load_torque_nm.push_back(load);
  }
  return out;
}

ObserveStats observe_log(const ConditionedLog& log, ShadowRunner& runner, RowSink& sink) {
  const std::span<const std::string> cols = runner.columns();
  const std::size_t n = log.samples.size();
  const bool has_load = !log.load_torque_nm.empty();
  sink.begin(cols, n);
  std::vector<double> row(cols.size());
  std::vector<double> v(n), p1(n), t_hat(n), b_hat(n), u(n), us(n), shadow_t(n, kNaN);
  std::size_t shadow_t_col = cols.size();
  for (std::size_t c = 0; c < cols.size(); ++c) {
    if (cols[c] == "shadow_t_hat_nm") shadow_t_col = c;
  }
  for (std::size_t k = 0; k < n; ++k) {
    (void)runner.step(log.samples[k], has_load ? log.load_torque_nm[k] : 0.0, log.resampled[k] != 0, row);
    sink.row(row);
    v[k] = row[runner.col_v];
    p1[k] = log.samples[k].y.p1_pa;
    t_hat[k] = row[runner.col_t_hat];
    b_hat[k] = row[runner.col_b_hat];
    u[k] = log.samples[k].u_v;
    us[k] = row[runner.col_u_shadow];
    if (shadow_t_col < cols.size()) shadow_t[k] = row[shadow_t_col];
  }
  sink.end({true, false, {}, n == 0 ? 0.0 : log.samples.back().t_s});

  ObserveStats st;
  st.samples = n;
  st.period_s = log.period_s;
  st.has_load = has_load;
  double su = 0, sus = 0, suu = 0, susus = 0, suus = 0, sd2 = 0;
  for (std::size_t k = 0; k < n; ++k) {
    su += u[k];
    sus += us[k];
    suu += u[k] * u[k];
    susus += us[k] * us[k];
    suus += u[k] * us[k];
    sd2 += (us[k] - u[k]) * (us[k] - u[k]);
    st.max_abs_u_difference_v = std::max(st.max_abs_u_difference_v, std::abs(us[k] - u[k]));
  }
  const double nn = static_cast<double>(n);
  st.rms_u_v = std::sqrt(suu / nn);
  st.rms_u_shadow_v = std::sqrt(susus / nn);
  st.rms_u_difference_v = std::sqrt(sd2 / nn);
  const double cov = suus / nn - su / nn * sus / nn;
  const double var_u = suu / nn - su / nn * su / nn, var_us = susus / nn - sus / nn * sus / nn;
  st.correlation_u = var_u > 0.0 && var_us > 0.0 ? cov / std::sqrt(var_u * var_us) : kNaN;
  st.rms_shadow_torque_error_nm = st.max_abs_shadow_torque_error_nm = kNaN;
  st.rms_torque_error_nm = st.max_abs_torque_error_nm = st.rms_load_torque_nm = st.torque_error_bound_nm = kNaN;
  if (has_load && n > 1) {
    const auto first = static_cast<std::size_t>(std::llround(st.settle_s / log.period_s));
    if (first + 1 < n) {
      double se = 0, sl = 0, sse = 0, me = 0, mse = 0;
      for (std::size_t k = first; k < n; ++k) {
        const double e = t_hat[k] - log.load_torque_nm[k];
        se += e * e;
        me = std::max(me, std::abs(e));
        sl += log.load_torque_nm[k] * log.load_torque_nm[k];
        const double es = shadow_t[k] - log.load_torque_nm[k];
        sse += es * es;
        mse = std::max(mse, std::abs(es));
      }
      const double m = static_cast<double>(n - first);
      st.rms_torque_error_nm = std::sqrt(se / m);
      st.max_abs_torque_error_nm = me;
      st.rms_load_torque_nm = std::sqrt(sl / m);
      st.rms_shadow_torque_error_nm = std::sqrt(sse / m);  // NaN without the column
      st.max_abs_shadow_torque_error_nm = shadow_t_col < cols.size() ? mse : kNaN;
      st.torque_error_bound_nm = torque_error_bound(runner.observer(), v, p1, log.load_torque_nm, b_hat, first, n - 1);
    }
  }
  return st;
}

}  // namespace cats
