#include "cats/control/pid.hpp"

#include <cassert>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "cats/scenario/scenario.hpp"
#include "embedded_bridge.hpp"

namespace cats {
namespace {

// [pid]'s ranges: 10 V per nm, per nm·s and per µm/s, far beyond any gain a 1 µm sensor can use.
constexpr Range kKp = Range::non_negative(1e10);
constexpr Range kKi = Range::non_negative(1e10);
constexpr Range kKd = Range::non_negative(1e7);
constexpr Range kTau = Range::non_negative(100.0);
constexpr const char* kTauContinuous = "> 0 in continuous mode (0 is a pure difference, sampled mode only)";

PidParams parse_pid(SectionReader& pid, const ControllerContext& context) {
  const Scenario& sc = context.scenario;
  PidParams p;
  p.kp_v_per_m = pid.number("kp_v_per_m", p.kp_v_per_m, kKp, {"kp, eq. (29)", "V/m"});
  p.ki_v_per_m_s = pid.number("ki_v_per_m_s", p.ki_v_per_m_s, kKi, {"ki, eq. (29)", "V/(m·s)"});
  p.kd_v_s_per_m = pid.number("kd_v_s_per_m", p.kd_v_s_per_m, kKd, {"kd, eq. (29)", "V·s/m"});
  p.anti_windup = pid.boolean("anti_windup", false, {"conditional integration while u is limited"});
  p.discretisation = pid.enumeration("discretisation", p.discretisation, pid_discretisation_names(),
                                     {"sampled mode's integral rule (docs/sampling.md)"});
  p.derivative_source = pid.enumeration("derivative_source", p.derivative_source, derivative_source_names(),
                                        {"the velocity sensor, or s/(τs + 1) of the displacement"});
  p.derivative_filter_time_constant_s = pid.number("derivative_filter_time_constant_s", p.derivative_filter_time_constant_s,
                                                   kTau, {"τ of the differentiator", "s"});
  p.precision = pid.enumeration("precision", p.precision, precision_names(),
                                {"sampled mode's scalar type: float runs the law as a single-precision FPU would"});
  p.initial_position_m = sc.initial.x_m;
  if (const auto problems = p.validate(validation_context(sc.sim)); !problems.empty()) pid.fail(problems);
  return p;
}

// c in S_k = I_k + c·Ts·e_k (see pid.hpp).
double current_sample_weight(PidDiscretisation d) noexcept {
  switch (d) {
    case PidDiscretisation::backward_euler: return 1.0;
    case PidDiscretisation::tustin: return 0.5;
    case PidDiscretisation::euler: break;
  }
  return 0.0;
}

// cats_embedded's PID for these parameters, sampled every period_s, limited to ±limit_v.
template <class R>
typename embedded::Api<R>::PidParams embedded_pid_params(const PidParams& p, double period_s, double limit_v) noexcept {
  using A = embedded::Api<R>;
  typename A::PidParams q{};
  A::pid_defaults(&q);
  q.kp_v_per_m = static_cast<R>(p.kp_v_per_m);
  q.ki_v_per_m_s = static_cast<R>(p.ki_v_per_m_s);
  q.kd_v_s_per_m = static_cast<R>(p.kd_v_s_per_m);
  q.anti_windup = p.anti_windup ? 1 : 0;
  switch (p.discretisation) {
    case PidDiscretisation::euler: q.discretisation = CATS_PID_EULER; break;
    case PidDiscretisation::backward_euler: q.discretisation = CATS_PID_BACKWARD_EULER; break;
    case PidDiscretisation::tustin: q.discretisation = CATS_PID_TUSTIN; break;
  }
  q.derivative_source = p.derivative_source == DerivativeSource::filtered_difference ? CATS_DERIVATIVE_FILTERED_DIFFERENCE
                                                                                      : CATS_DERIVATIVE_MEASURED;
  q.derivative_filter_time_constant_s = static_cast<R>(p.derivative_filter_time_constant_s);
  q.initial_position_m = static_cast<R>(p.initial_position_m);
  q.sample_period_s = static_cast<R>(period_s);
  q.command_limit_v = static_cast<R>(limit_v);
  q.range = embedded::unlimited_range<R>();
  return q;
}

template <class R>
typename embedded::Api<R>::Pid embedded_pid(const PidParams& p, double period_s, double limit_v) noexcept {
  using A = embedded::Api<R>;
  const typename A::PidParams q = embedded_pid_params<R>(p, period_s, limit_v);
  typename A::Pid c{};
  if (A::pid_init(&c, &q, nullptr) != CATS_OK) {
    assert(false && "cats_pid_init rejected validated parameters");
    c.p.kp_v_per_m = static_cast<R>(embedded::kNaN);
  }
  return c;
}

// The memory xc (∫e, and w when filtered) in the law's scalar type.
template <class R>
typename embedded::Api<R>::PidMemory pid_memory(std::span<const double> xc) noexcept {
  return {static_cast<R>(xc[0]), xc.size() > 1 ? static_cast<R>(xc[1]) : R{0}};
}

template <class R>
void store(const typename embedded::Api<R>::PidMemory& m, std::span<double> xc) noexcept {
  xc[0] = static_cast<double>(m.integral_m_s);
  if (xc.size() > 1) xc[1] = static_cast<double>(m.position_filter_m);
}

constexpr double kNoLimit = std::numeric_limits<double>::infinity();

template <class R>
double sampled_pid_command(const PidParams& p, std::span<const double> xc, const Measurement& y, const Reference& r,
                           double period_s) noexcept {
  using A = embedded::Api<R>;
  const auto c = embedded_pid<R>(p, period_s, kNoLimit);
  const auto m = pid_memory<R>(xc);
  const auto ym = embedded::measurement<R>(y);
  const auto rr = embedded::reference<R>(r);
  return static_cast<double>(A::pid_command(&c, &m, &ym, &rr));
}

template <class R>
void sampled_pid_advance(const PidParams& p, std::span<double> xc, const Measurement& y, const Reference& r,
                         double u_applied_v, double period_s) noexcept {
  using A = embedded::Api<R>;
  const auto c = embedded_pid<R>(p, period_s, kNoLimit);
  const auto m = pid_memory<R>(xc);
  const auto ym = embedded::measurement<R>(y);
  const auto rr = embedded::reference<R>(r);
  typename A::PidMemory next{};
  A::pid_advance(&c, &m, &ym, &rr, static_cast<R>(u_applied_v), &next);
  store<R>(next, xc);
}

template <class R>
double sampled_pid_update(const PidParams& p, std::span<const double> xc, const Measurement& y, const Reference& r,
                          double limit_v, double period_s, std::span<double> xc_next) noexcept {
  using A = embedded::Api<R>;
  const auto c = embedded_pid<R>(p, period_s, limit_v);
  const auto m = pid_memory<R>(xc);
  const auto ym = embedded::measurement<R>(y);
  const auto rr = embedded::reference<R>(r);
  typename A::PidMemory next{};
  const R u = A::pid_update(&c, &m, &ym, &rr, &next);
  store<R>(next, xc_next);
  return static_cast<double>(u);
}

}  // namespace

cats_pid_params_d embedded_params(const PidParams& p, double period_s, double limit_v) noexcept {
  return embedded_pid_params<double>(p, period_s, limit_v);
}

const NameTable<PidDiscretisation>& pid_discretisation_names() {
  static const NameTable<PidDiscretisation> t = {{"euler", PidDiscretisation::euler},
                                                 {"backward_euler", PidDiscretisation::backward_euler},
                                                 {"tustin", PidDiscretisation::tustin}};
  return t;
}

const NameTable<DerivativeSource>& derivative_source_names() {
  static const NameTable<DerivativeSource> t = {{"measured", DerivativeSource::measured},
                                                {"filtered_difference", DerivativeSource::filtered_difference}};
  return t;
}

std::vector<ParamProblem> PidParams::validate() const {
  std::vector<ParamProblem> out;
  kKp.check("kp_v_per_m", kp_v_per_m, out);
  kKi.check("ki_v_per_m_s", ki_v_per_m_s, out);
  kKd.check("kd_v_s_per_m", kd_v_s_per_m, out);
  kTau.check("derivative_filter_time_constant_s", derivative_filter_time_constant_s, out);
  if (!std::isfinite(initial_position_m)) out.push_back({"initial_position_m", "a finite number", fmt::format("{}", initial_position_m)});
  if (enum_name(pid_discretisation_names(), discretisation) == "?") {
    out.push_back({"discretisation", "one of euler, backward_euler, tustin", fmt::format("{}", static_cast<int>(discretisation))});
  }
  if (enum_name(derivative_source_names(), derivative_source) == "?") {
    out.push_back({"derivative_source", "one of measured, filtered_difference", fmt::format("{}", static_cast<int>(derivative_source))});
  }
  return out;
}

std::vector<ParamProblem> PidParams::validate(const ValidationContext& loop) const {
  std::vector<ParamProblem> out = validate();
  if (loop.sampled && !(loop.sample_period_s > 0.0 && std::isfinite(loop.sample_period_s))) {
    out.push_back({"sample_period_s", "a finite number > 0", fmt::format("{}", loop.sample_period_s)});
  }
  if (precision == Precision::single_precision && !loop.sampled) {
    out.push_back({"precision", "\"double\" in continuous mode (float is the sampled law's scalar type)", "float"});
  }
  if (derivative_source == DerivativeSource::filtered_difference && !loop.sampled &&
      !(derivative_filter_time_constant_s > 0.0)) {
    out.push_back({"derivative_filter_time_constant_s", kTauContinuous, fmt::format("{}", derivative_filter_time_constant_s)});
  }
  return out;
}

ControllerEntry pid_registry_entry() {
  return controller_entry<PidParams>(
      "pid", "PID on the position error, eq. (29) (docs/sampling.md for its sampled forms)", parse_pid,
      [](const PidParams& p, const Scenario& sc) { return std::make_unique<Pid>(p, validation_context(sc.sim)); }, true);
}

Pid::Pid(PidParams params) : p_(params) { throw_if_invalid("pid", p_.validate()); }

Pid::Pid(PidParams params, const ValidationContext& loop) : p_(params) { throw_if_invalid("pid", p_.validate(loop)); }

bool Pid::filtered() const noexcept { return p_.derivative_source == DerivativeSource::filtered_difference; }

void Pid::initial_state(std::span<double> xc) const noexcept {
  xc[0] = 0.0;
  if (filtered()) xc[1] = p_.initial_position_m;
}

void Pid::state_scale(std::span<double> scale) const noexcept {
  scale[0] = 1e-3;
  if (filtered()) scale[1] = 1e-3;
}

double Pid::velocity_mps(std::span<const double> xc, const Measurement& y, double period_s) const noexcept {
  if (!filtered()) return y.v_mps;
  const double tau = p_.derivative_filter_time_constant_s;
  return (y.x_m - xc[1]) / (tau + period_s);  // period_s = 0: the continuous form
}

double Pid::command_at(std::span<const double> xc, const Measurement& y, const Reference& r,
                       double period_s) const noexcept {
  const double e = r.x_m - y.x_m;
  const double de = r.v_mps - velocity_mps(xc, y, period_s);
  const double integral = xc[0] + current_sample_weight(p_.discretisation) * period_s * e;
  return p_.kp_v_per_m * e + p_.ki_v_per_m_s * integral + p_.kd_v_s_per_m * de;  // eq. (29)
}

double Pid::command(std::span<const double> xc, const Measurement& y, const Reference& r) const noexcept {
  return command_at(xc, y, r, 0.0);
}

double Pid::sampled_command(std::span<const double> xc, const Measurement& y, const Reference& r,
                            double period_s) const noexcept {
  return p_.precision == Precision::single_precision ? sampled_pid_command<float>(p_, xc, y, r, period_s)
                                                     : sampled_pid_command<double>(p_, xc, y, r, period_s);
}

double Pid::sampled_command_and_advance(std::span<const double> xc, const Measurement& y, const Reference& r,
                                        double limit_v, double period_s, std::span<double> xc_next) const noexcept {
  return p_.precision == Precision::single_precision ? sampled_pid_update<float>(p_, xc, y, r, limit_v, period_s, xc_next)
                                                     : sampled_pid_update<double>(p_, xc, y, r, limit_v, period_s, xc_next);
}

double Pid::integral_rate(std::span<const double> xc, const Measurement& y, const Reference& r,
                          double u_applied_v, double period_s) const noexcept {
  const double e = r.x_m - y.x_m;
  if (p_.anti_windup) {
    const double u = command_at(xc, y, r, period_s);
    const bool limited = u != u_applied_v;
    if (limited && e * u > 0.0) return 0.0;
  }
  return e;
}

void Pid::derivative(std::span<const double> xc, const Measurement& y, const Reference& r,
                     double u_applied_v, std::span<double> dxc) const noexcept {
  dxc[0] = integral_rate(xc, y, r, u_applied_v, 0.0);
  if (filtered()) dxc[1] = velocity_mps(xc, y);
}

void Pid::advance(std::span<double> xc, const Measurement& y, const Reference& r, double u_applied_v,
                  double period_s) const noexcept {
  if (p_.precision == Precision::single_precision) {
    sampled_pid_advance<float>(p_, xc, y, r, u_applied_v, period_s);
  } else {
    sampled_pid_advance<double>(p_, xc, y, r, u_applied_v, period_s);
  }
}

}  // namespace cats
