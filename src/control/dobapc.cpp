#include "cats/control/dobapc.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "cats/scenario/scenario.hpp"
#include "embedded_bridge.hpp"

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
  d.precision = dob.enumeration("precision", d.precision, precision_names(),
                                {"sampled mode's scalar type: float runs the law as a single-precision FPU would"});
  d.min_valve_pressure_drop_pa =
      dob.number("min_valve_pressure_drop_pa", d.min_valve_pressure_drop_pa, kPressureDrop, {"R >= √(this drop)"});
  // The controller's nominal model: the plant's parameters unless [dobapc.model] says otherwise.
  const auto model = dob.sub_table("model", "a table of plant parameters");
  d.model = read_reduced_params(*model, sc.reduced, context.warnings);
  model->finish();
  if (const auto problems = d.validate(); !problems.empty()) dob.fail(problems);
  return d;
}

// cats_embedded's dobapc for these parameters, sampled every period_s, limited to ±limit_v.
template <class R>
typename embedded::Api<R>::DobapcParams embedded_dobapc_params(const DobapcParams& p, double period_s, double limit_v) noexcept {
  using A = embedded::Api<R>;
  constexpr double inf = std::numeric_limits<double>::infinity();
  const auto real = [](double v) { return static_cast<R>(v); };
  typename A::DobapcParams q{};
  A::dobapc_defaults(&q);
  q.beta1 = real(p.beta1);
  q.beta2 = real(p.beta2);
  q.beta3 = real(p.beta3);
  q.beta4 = real(p.beta4);
  q.eta1 = real(p.eta1);
  q.eta2 = real(p.eta2);
  q.alpha = real(p.alpha);
  q.lambda = real(p.lambda);
  q.t_hat0_nm = real(p.t_hat0_nm);
  q.b_hat0_n_m_s = real(p.b_hat0_n_m_s);
  const double bound = default_torque_bound_nm(p.model);
  q.t_min_nm = real(p.t_min_nm.value_or(-bound));
  q.t_max_nm = real(p.t_max_nm.value_or(bound));
  q.b_bounded = p.b_min_n_m_s || p.b_max_n_m_s ? 1 : 0;
  q.b_min_n_m_s = real(p.b_min_n_m_s.value_or(-inf));
  q.b_max_n_m_s = real(p.b_max_n_m_s.value_or(inf));
  q.t_hat_rate_limit_nm_per_s = real(p.t_hat_rate_limit_nm_per_s.value_or(0.0));
  q.b_hat_rate_limit_n_m_s_per_s = real(p.b_hat_rate_limit_n_m_s_per_s.value_or(0.0));
  q.min_valve_pressure_drop_pa = real(p.min_valve_pressure_drop_pa);
  q.acceleration = p.acceleration == AccelerationSource::none ? CATS_ACCELERATION_NONE : CATS_ACCELERATION_OBSERVER;
  q.discretisation = p.discretisation == DobapcDiscretisation::zoh ? CATS_DOBAPC_ZOH : CATS_DOBAPC_EULER;
  const ReducedParams& m = p.model;
  q.model = {real(m.inertia_kg_m2), real(m.piston_area_m2), real(m.initial_volume_m3), real(m.lever_arm_m),
             real(m.supply_pressure_pa), real(m.tank_pressure_pa), real(m.passive_pressure_pa),
             real(m.valve_gain_m3_per_s_v_sqrt_pa), real(m.bulk_modulus_pa), real(m.leakage_m3_per_s_pa)};
  q.sample_period_s = real(period_s);
  q.command_limit_v = real(limit_v);
  q.range = embedded::unlimited_range<R>();
  return q;
}

template <class R>
typename embedded::Api<R>::Dobapc embedded_dobapc(const DobapcParams& p, double period_s, double limit_v) noexcept {
  using A = embedded::Api<R>;
  const typename A::DobapcParams q = embedded_dobapc_params<R>(p, period_s, limit_v);
  typename A::Dobapc c{};
  if (A::dobapc_init(&c, &q, nullptr) != CATS_OK) {
    assert(false && "cats_dobapc_init rejected validated parameters");
    c.p.model.valve_gain_m3_per_s_v_sqrt_pa = static_cast<R>(embedded::kNaN);
  }
  return c;
}

template <class R>
typename embedded::Api<R>::DobapcMemory dobapc_memory(std::span<const double> xc) noexcept {
  return {static_cast<R>(xc[0]), static_cast<R>(xc[1]), static_cast<R>(xc[2])};
}

template <class R>
void store(const typename embedded::Api<R>::DobapcMemory& m, std::span<double> xc) noexcept {
  xc[0] = static_cast<double>(m.v_hat_mps);
  xc[1] = static_cast<double>(m.t_hat_nm);
  xc[2] = static_cast<double>(m.b_hat_n_m_s);
}

constexpr double kNoLimit = std::numeric_limits<double>::infinity();

template <class R>
double sampled_dobapc_command(const DobapcParams& p, std::span<const double> xc, const Measurement& y,
                              const Reference& r, double period_s) noexcept {
  using A = embedded::Api<R>;
  const auto c = embedded_dobapc<R>(p, period_s, kNoLimit);
  const auto m = dobapc_memory<R>(xc);
  const auto ym = embedded::measurement<R>(y);
  const auto rr = embedded::reference<R>(r);
  return static_cast<double>(A::dobapc_command(&c, &m, &ym, &rr));
}

template <class R>
void sampled_dobapc_advance(const DobapcParams& p, std::span<double> xc, const Measurement& y, const Reference& r,
                            double period_s) noexcept {
  using A = embedded::Api<R>;
  const auto c = embedded_dobapc<R>(p, period_s, kNoLimit);
  const auto m = dobapc_memory<R>(xc);
  const auto ym = embedded::measurement<R>(y);
  const auto rr = embedded::reference<R>(r);
  typename A::DobapcMemory next{};
  A::dobapc_advance(&c, &m, &ym, &rr, &next);
  store<R>(next, xc);
}

template <class R>
double sampled_dobapc_update(const DobapcParams& p, std::span<const double> xc, const Measurement& y,
                             const Reference& r, double limit_v, double period_s, std::span<double> xc_next) noexcept {
  using A = embedded::Api<R>;
  const auto c = embedded_dobapc<R>(p, period_s, limit_v);
  const auto m = dobapc_memory<R>(xc);
  const auto ym = embedded::measurement<R>(y);
  const auto rr = embedded::reference<R>(r);
  typename A::DobapcMemory next{};
  const R u = A::dobapc_update(&c, &m, &ym, &rr, &next);
  store<R>(next, xc_next);
  return static_cast<double>(u);
}

}  // namespace

cats_dobapc_params_d embedded_params(const DobapcParams& p, double period_s, double limit_v) noexcept {
  return embedded_dobapc_params<double>(p, period_s, limit_v);
}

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

std::vector<ParamProblem> Dobapc::validate(const ValidationContext& loop) const {
  std::vector<ParamProblem> out;
  if (p_.precision == Precision::single_precision && !loop.sampled) {
    out.push_back({"precision", "\"double\" in continuous mode (float is the sampled law's scalar type)", "float"});
  }
  return out;
}

double default_torque_bound_nm(const ReducedParams& m) noexcept {
  return 2.0 * m.piston_area_m2 * m.lever_arm_m * (m.supply_pressure_pa - m.passive_pressure_pa);
}

Dobapc::Dobapc(DobapcParams params) : p_(std::move(params)), law_{} {
  throw_if_invalid("dobapc", p_.validate());
  law_ = embedded_dobapc<double>(p_, 1.0, kNoLimit);  // any period: terms() give their own gain ratio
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
  if (!(period_s > 0.0)) return 1.0;
  return embedded_dobapc<double>(p_, period_s, kNoLimit).gain_ratio;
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
  // eqs. (9)–(24) are cats_dobapc_evaluate_d (embedded/src/dobapc.inc); x2_dot_given is NaN
  // unless an oracle supplies the true acceleration.
  const cats_dobapc_memory_d m = dobapc_memory<double>(xc);
  const cats_measurement_d ym = embedded::measurement<double>(y);
  const cats_reference_d rr = embedded::reference<double>(r);
  cats_dobapc_terms_d k{};
  cats_dobapc_evaluate_d(&law_, &m, &ym, &rr, rho, std::isnan(x2_dot_given) ? nullptr : &x2_dot_given, &k);
  return {k.x2_tilde, k.x2_hat_dot, k.t_hat_dot, k.b_hat_dot, k.e, k.e_dot, k.s, k.s_dot,
          k.y3, k.y3_dot, k.z3, k.u_x, k.r_sqrt_pa, k.u_v};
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
  return p_.precision == Precision::single_precision ? sampled_dobapc_command<float>(p_, xc, y, r, period_s)
                                                     : sampled_dobapc_command<double>(p_, xc, y, r, period_s);
}

void Dobapc::advance(std::span<double> xc, const Measurement& y, const Reference& r, double /*u_applied_v*/,
                     double period_s) const noexcept {
  if (p_.precision == Precision::single_precision) {
    sampled_dobapc_advance<float>(p_, xc, y, r, period_s);
  } else {
    sampled_dobapc_advance<double>(p_, xc, y, r, period_s);
  }
}

double Dobapc::sampled_command_and_advance(std::span<const double> xc, const Measurement& y, const Reference& r,
                                           double limit_v, double period_s, std::span<double> xc_next) const noexcept {
  return p_.precision == Precision::single_precision
             ? sampled_dobapc_update<float>(p_, xc, y, r, limit_v, period_s, xc_next)
             : sampled_dobapc_update<double>(p_, xc, y, r, limit_v, period_s, xc_next);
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
