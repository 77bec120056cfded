#include "cats/control/dobapc.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "cats/scenario/scenario.hpp"

namespace cats {
namespace {

// [dobapc]'s ranges. Adaptation gains (Table 2: 1e-3 to 1.25e12) up to 1e20; observer and surface
// rates (1/s) and the η gains up to 1e7, far above what a 1 ms loop or a 100 Hz valve can follow;
// torques within 1e12 N·m and B within 1e15 N·m·s (eq. 28's peak torque is 5e6 N·m).
constexpr Range kAdaptation = Range::positive(1e20);
constexpr Range kRate = Range::positive(1e7);
constexpr Range kTorque = Range::symmetric(1e12);
constexpr Range kDamping = Range::symmetric(1e15);
constexpr Range kPressureDrop = Range::positive(1e9);
constexpr Range kTorqueRate = Range::positive(1e15);   // N·m/s
constexpr Range kDampingRate = Range::positive(1e18);  // N·m·s/s

DobapcParams parse_dobapc(SectionReader& dob, const ControllerContext& context) {
  const Scenario& sc = context.scenario;
  DobapcParams d;
  const std::pair<const char*, double DobapcParams::*> adaptation[] = {
      {"beta1", &DobapcParams::beta1}, {"beta2", &DobapcParams::beta2}, {"beta3", &DobapcParams::beta3}, {"beta4", &DobapcParams::beta4}};
  const char* adaptation_doc[] = {"β1, T̂ adaptation, eq. (11), Table 2", "β2, B̂ adaptation, eq. (11), Table 2",
                                  "β3, eq. (21), Table 2", "β4, eq. (24), Table 2"};
  for (std::size_t i = 0; i < 4; ++i) {
    auto [key, field] = adaptation[i];
    d.*field = dob.number(key, d.*field, kAdaptation, {adaptation_doc[i]});
  }
  const std::pair<const char*, double DobapcParams::*> rates[] = {
      {"eta1", &DobapcParams::eta1}, {"eta2", &DobapcParams::eta2}, {"alpha", &DobapcParams::alpha}, {"lambda", &DobapcParams::lambda}};
  const char* rate_doc[] = {"η1, eq. (17)", "η2, eq. (24)", "α, observer gain, eq. (9)", "λ, sliding surface slope, eq. (15)"};
  for (std::size_t i = 0; i < 4; ++i) {
    auto [key, field] = rates[i];
    d.*field = dob.number(key, d.*field, kRate, {rate_doc[i], "1/s"});
  }
  d.t_hat0_nm = dob.number("t_hat0_nm", d.t_hat0_nm, kTorque, {"T̂(0)"});
  d.b_hat0_n_m_s = dob.number("b_hat0_n_m_s", d.b_hat0_n_m_s, kDamping, {"B̂(0)"});
  d.t_min_nm = dob.optional_number("t_min_nm", kTorque, {"T̂ projection bound, eq. (12); unset: -2·A·L·(Ps - P2)"});
  d.t_max_nm = dob.optional_number("t_max_nm", kTorque, {"T̂ projection bound, eq. (12); unset: 2·A·L·(Ps - P2)"});
  d.b_min_n_m_s = dob.optional_number("b_min_n_m_s", kDamping, {"B̂ bound; unset: none"});
  d.b_max_n_m_s = dob.optional_number("b_max_n_m_s", kDamping, {"B̂ bound; unset: none"});
  d.t_hat_rate_limit_nm_per_s =
      dob.optional_number("t_hat_rate_limit_nm_per_s", kTorqueRate, {"|dT̂/dt| at most this (docs/safety.md); unset: no limit", "N·m/s"});
  d.b_hat_rate_limit_n_m_s_per_s = dob.optional_number("b_hat_rate_limit_n_m_s_per_s", kDampingRate,
                                                       {"|dB̂/dt| at most this; unset: no limit", "N·m·s/s"});
  d.acceleration = dob.enumeration("acceleration_source", d.acceleration, acceleration_source_names(),
                                   {"ẋ2 in ẏ3: the observer's, or 0"});
  d.discretisation = dob.enumeration("discretisation", d.discretisation, dobapc_discretisation_names(),
                                     {"sampled mode's update (dobapc.hpp)"});
  d.min_valve_pressure_drop_pa =
      dob.number("min_valve_pressure_drop_pa", d.min_valve_pressure_drop_pa, kPressureDrop, {"R >= √(this drop)"});
  // The controller's nominal model: the plant's parameters unless [dobapc.model] says otherwise.
  const auto model = dob.sub_table("model", "a table of plant parameters");
  d.model = read_reduced_params(*model, sc.reduced, context.warnings);
  model->finish();
  if (const auto problems = d.validate(); !problems.empty()) dob.fail(problems);
  return d;
}

}  // namespace

const NameTable<AccelerationSource>& acceleration_source_names() {
  static const NameTable<AccelerationSource> t = {{"observer", AccelerationSource::observer}, {"none", AccelerationSource::none}};
  return t;
}

const NameTable<DobapcDiscretisation>& dobapc_discretisation_names() {
  static const NameTable<DobapcDiscretisation> t = {{"euler", DobapcDiscretisation::euler}, {"zoh", DobapcDiscretisation::zoh}};
  return t;
}

std::vector<ParamProblem> DobapcParams::validate() const {
  std::vector<ParamProblem> out;
  // β1 = β2 = 0 turns adaptation off, which tests of the observer use; a scenario file needs > 0.
  for (auto [key, v] : {std::pair{"beta1", beta1}, {"beta2", beta2}}) Range::non_negative(kAdaptation.hi).check(key, v, out);
  for (auto [key, v] : {std::pair{"beta3", beta3}, {"beta4", beta4}}) kAdaptation.check(key, v, out);
  for (auto [key, v] : {std::pair{"eta1", eta1}, {"eta2", eta2}, {"alpha", alpha}, {"lambda", lambda}}) kRate.check(key, v, out);
  kTorque.check("t_hat0_nm", t_hat0_nm, out);
  kDamping.check("b_hat0_n_m_s", b_hat0_n_m_s, out);
  if (t_min_nm) kTorque.check("t_min_nm", *t_min_nm, out);
  if (t_max_nm) kTorque.check("t_max_nm", *t_max_nm, out);
  if (b_min_n_m_s) kDamping.check("b_min_n_m_s", *b_min_n_m_s, out);
  if (b_max_n_m_s) kDamping.check("b_max_n_m_s", *b_max_n_m_s, out);
  if (t_hat_rate_limit_nm_per_s) kTorqueRate.check("t_hat_rate_limit_nm_per_s", *t_hat_rate_limit_nm_per_s, out);
  if (b_hat_rate_limit_n_m_s_per_s) kDampingRate.check("b_hat_rate_limit_n_m_s_per_s", *b_hat_rate_limit_n_m_s_per_s, out);
  kPressureDrop.check("min_valve_pressure_drop_pa", min_valve_pressure_drop_pa, out);
  if (enum_name(acceleration_source_names(), acceleration) == "?") {
    out.push_back({"acceleration_source", "one of observer, none", fmt::format("{}", static_cast<int>(acceleration))});
  }
  if (enum_name(dobapc_discretisation_names(), discretisation) == "?") {
    out.push_back({"discretisation", "one of euler, zoh", fmt::format("{}", static_cast<int>(discretisation))});
  }
  const std::vector<ParamProblem> m = model.validate();
  for (const ParamProblem& q : m) out.push_back({"model." + q.key, q.expected, q.got});
  if (!m.empty()) return out;  // the bounds below are computed from the model
  const double bound = default_torque_bound_nm(model);
  const double lo = t_min_nm.value_or(-bound), hi = t_max_nm.value_or(bound);
  if (t_hat0_nm < lo || t_hat0_nm > hi) {
    out.push_back({"t_hat0_nm", fmt::format("an initial estimate within the projection bounds [{:.6g}, {:.6g}] N·m", lo, hi),
                   fmt::format("{:.6g}", t_hat0_nm)});
  }
  if (lo >= hi) out.push_back({t_max_nm ? "t_max_nm" : "t_min_nm", "t_min_nm < t_max_nm", fmt::format("[{}, {}]", lo, hi)});
  if (b_min_n_m_s && b_max_n_m_s && *b_min_n_m_s >= *b_max_n_m_s) {
    out.push_back({"b_max_n_m_s", "b_min_n_m_s < b_max_n_m_s", fmt::format("[{}, {}]", *b_min_n_m_s, *b_max_n_m_s)});
  }
  return out;
}

ControllerEntry dobapc_registry_entry() {
  return controller_entry<DobapcParams>(
      "dobapc", "the paper's disturbance-observer-based adaptive back-stepping sliding-mode control, section 3",
      parse_dobapc, [](const DobapcParams& p, const Scenario&) { return std::make_unique<Dobapc>(p); }, true);
}

double default_torque_bound_nm(const ReducedParams& m) noexcept {
  return 2.0 * m.piston_area_m2 * m.lever_arm_m * (m.supply_pressure_pa - m.passive_pressure_pa);
}

Dobapc::Dobapc(DobapcParams params) : p_(std::move(params)) {
  throw_if_invalid("dobapc", p_.validate());
  const double bound = default_torque_bound_nm(p_.model);
  constexpr double inf = std::numeric_limits<double>::infinity();
  t_min_ = p_.t_min_nm.value_or(-bound);
  t_max_ = p_.t_max_nm.value_or(bound);
  b_min_ = p_.b_min_n_m_s.value_or(-inf);
  b_max_ = p_.b_max_n_m_s.value_or(inf);
  t_rate_max_ = p_.t_hat_rate_limit_nm_per_s.value_or(inf);
  b_rate_max_ = p_.b_hat_rate_limit_n_m_s_per_s.value_or(inf);
}

double Dobapc::observer_gain_ratio(double period_s) const noexcept {
  const double alpha_ts = p_.alpha * period_s;
  if (p_.discretisation == DobapcDiscretisation::zoh && alpha_ts > 0.0) return -std::expm1(-alpha_ts) / alpha_ts;
  return 1.0;
}

void Dobapc::initial_state(std::span<double> xc) const noexcept {
  xc[0] = 0.0;  // x̂2(0): the drive box starts at rest
  xc[1] = std::clamp(p_.t_hat0_nm, t_min_, t_max_);
  xc[2] = std::clamp(p_.b_hat0_n_m_s, b_min_, b_max_);
}

void Dobapc::state_scale(std::span<double> scale) const noexcept {
  scale[0] = 1e-2;   // m/s, as the plant's velocity
  scale[1] = 1e6;    // N·m, a fifth of the paper's peak load torque
  scale[2] = 1e4;    // N·m·s
}

Dobapc::Terms Dobapc::terms(std::span<const double> xc, const Measurement& y, const Reference& r,
                            double gain_ratio) const noexcept {
  return terms_with_acceleration(xc, y, r, std::numeric_limits<double>::quiet_NaN(), gain_ratio);
}

Dobapc::Terms Dobapc::terms_with_acceleration(std::span<const double> xc, const Measurement& y, const Reference& r,
                                              double x2_dot_given, double rho) const noexcept {
  const ReducedParams& m = p_.model;
  const double J = m.inertia_kg_m2;
  const double A = m.piston_area_m2;
  const double L = m.lever_arm_m;
  const double a = 2.0 * A * L * L / J;
  const double x1 = y.x_m, x2 = y.v_mps, x3 = y.p1_pa, p2 = y.p2_pa;
  const double x2_hat = xc[0], t_hat = xc[1], b_hat = xc[2];
  Terms k{};

  // eq. (9): observer of x2, and its own estimate of the acceleration ẋ2.
  k.x2_tilde = x2 - x2_hat;
  // rho = 1 but for zoh sampling, where α_d = rho·α (dobapc.hpp).
  k.x2_hat_dot = a * (x3 - p2) - L / J * t_hat - x2 / J * b_hat + rho * p_.alpha * k.x2_tilde;

  // eq. (15), general reference.
  k.e = x1 - r.x_m;
  k.e_dot = x2 - r.v_mps;
  k.s = k.e_dot + p_.lambda * k.e;

  // eq. (21) correctors and eq. (11) adaptation, with the projection eq. (12) on T̂.
  const double gamma1 = -L * k.s * p_.beta1 / (p_.beta3 * J);
  const double gamma2 = -x2 * k.s * p_.beta2 / (p_.beta3 * J);
  double t_rate = -p_.beta1 * L / J * rho * k.x2_tilde + gamma1;
  if ((t_hat >= t_max_ && t_rate > 0.0) || (t_hat <= t_min_ && t_rate < 0.0)) t_rate = 0.0;
  double b_rate = -p_.beta2 * x2 / J * rho * k.x2_tilde + gamma2;
  if ((b_hat >= b_max_ && b_rate > 0.0) || (b_hat <= b_min_ && b_rate < 0.0)) b_rate = 0.0;
  // The optional rate limits (docs/safety.md); with none set, ±∞ leaves the rates as they are.
  k.t_hat_dot = std::clamp(t_rate, -t_rate_max_, t_rate_max_);
  k.b_hat_dot = std::clamp(b_rate, -b_rate_max_, b_rate_max_);

  // eq. (17): virtual pressure command y3 and the inner-loop error z3.
  k.y3 = p2 + (L / J * t_hat + x2 / J * b_hat + r.a_mps2 - p_.lambda * k.e_dot - p_.eta1 * k.s) / a;
  k.z3 = x3 - k.y3;

  // ẏ3, needed by eq. (24). It contains the acceleration ẋ2, which no sensor gives. We use the
  // observer's estimate (the right-hand side of eq. 9) rather than differentiating the measured
  // velocity: the estimate is noise-free, has no filter lag, and carries the T̂ and B̂ that the
  // adaptation has learned. A differentiated signal would add a lag inside the fastest loop,
  // and a true-model acceleration would need T and B, which the controller cannot know.
  // (x2_dot_given is NaN unless an oracle supplies the true acceleration.)
  double x2_dot = k.x2_hat_dot;
  if (p_.acceleration == AccelerationSource::none) x2_dot = 0.0;
  if (!std::isnan(x2_dot_given)) x2_dot = x2_dot_given;
  k.s_dot = x2_dot - r.a_mps2 + p_.lambda * k.e_dot;
  k.y3_dot = (L / J * k.t_hat_dot + x2_dot / J * b_hat + x2 / J * k.b_hat_dot + r.j_mps3 -
              p_.lambda * (x2_dot - r.a_mps2) - p_.eta1 * k.s_dot) /
             a;

  // eq. (24) with Remark 2.
  const double h = (m.initial_volume_m3 + A * x1) / m.bulk_modulus_pa;
  k.u_x = A * x2 + m.leakage_m3_per_s_pa * x3 +
          h * (k.y3_dot - p_.eta2 * k.z3 - p_.beta4 / p_.beta3 * a * k.s);
  const double drop = k.u_x >= 0.0 ? m.supply_pressure_pa - x3 : x3 - m.tank_pressure_pa;
  k.r_sqrt_pa = std::sqrt(std::max(drop, p_.min_valve_pressure_drop_pa));
  k.u_v = 2.0 * k.u_x / (m.valve_gain_m3_per_s_v_sqrt_pa * k.r_sqrt_pa);
  return k;
}

double Dobapc::command(std::span<const double> xc, const Measurement& y, const Reference& r) const noexcept {
  return terms(xc, y, r).u_v;
}

void Dobapc::derivative(std::span<const double> xc, const Measurement& y, const Reference& r,
                        double /*u_applied_v*/, std::span<double> dxc) const noexcept {
  const Terms k = terms(xc, y, r);
  dxc[0] = k.x2_hat_dot;
  dxc[1] = k.t_hat_dot;
  dxc[2] = k.b_hat_dot;
}

double Dobapc::limited_command_and_derivative(std::span<const double> xc, const Measurement& y, const Reference& r,
                                              double limit_v, std::span<double> dxc) const noexcept {
  const Terms k = terms(xc, y, r);
  dxc[0] = k.x2_hat_dot;
  dxc[1] = k.t_hat_dot;
  dxc[2] = k.b_hat_dot;
  return limit_command(k.u_v, limit_v);
}

double Dobapc::sampled_command(std::span<const double> xc, const Measurement& y, const Reference& r,
                               double period_s) const noexcept {
  return terms(xc, y, r, observer_gain_ratio(period_s)).u_v;
}

void Dobapc::advance(std::span<double> xc, const Measurement& y, const Reference& r, double /*u_applied_v*/,
                     double period_s) const noexcept {
  const double x_old[3] = {xc[0], xc[1], xc[2]};
  euler_step(x_old, terms(xc, y, r, observer_gain_ratio(period_s)), period_s, xc);
}

double Dobapc::sampled_command_and_advance(std::span<const double> xc, const Measurement& y, const Reference& r,
                                           double limit_v, double period_s, std::span<double> xc_next) const noexcept {
  const Terms k = terms(xc, y, r, observer_gain_ratio(period_s));
  euler_step(xc, k, period_s, xc_next);
  return limit_command(k.u_v, limit_v);
}

void Dobapc::euler_step(std::span<const double> xc, const Terms& k, double period_s, std::span<double> xc_next) const noexcept {
  // Forward Euler on the rates, with α_d for zoh (dobapc.hpp).
  xc_next[0] = xc[0] + period_s * k.x2_hat_dot;
  xc_next[1] = xc[1] + period_s * k.t_hat_dot;
  xc_next[2] = xc[2] + period_s * k.b_hat_dot;
  // eq. (12) after a discrete step: clamp into the bounds. An update that is not a number (the
  // observer has already diverged, which the simulator reports) keeps the previous, bounded value.
  xc_next[1] = std::isnan(xc_next[1]) ? xc[1] : std::clamp(xc_next[1], t_min_, t_max_);
  xc_next[2] = std::isnan(xc_next[2]) ? xc[2] : std::clamp(xc_next[2], b_min_, b_max_);
}

void Dobapc::signals(std::span<const double> xc, const Measurement& y, const Reference& r,
                     std::span<double> out) const noexcept {
  write_signals(terms(xc, y, r), out);
}

double Dobapc::command_and_signals(std::span<const double> xc, const Measurement& y, const Reference& r,
                                   std::span<double> out) const noexcept {
  const Terms k = terms(xc, y, r);
  write_signals(k, out);
  return k.u_v;
}

void Dobapc::write_signals(const Terms& k, std::span<double> out) noexcept {
  out[0] = k.s;
  out[1] = k.y3;
  out[2] = k.z3;
  out[3] = k.x2_tilde;
}

}  // namespace cats
