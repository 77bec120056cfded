#include "cats/control/adrc.hpp"

#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "cats/scenario/scenario.hpp"
#include "embedded_bridge.hpp"

namespace cats {
namespace {

// [adrc]: bandwidths up to 1e7 rad/s (far above any sampled loop), b0 up to 1e12 m/s³ per V.
AdrcParams parse_adrc(SectionReader& sec, const ControllerContext& context) {
  const Scenario& sc = context.scenario;
  AdrcParams p;
  p.omega_c_rad_per_s = sec.number("omega_c_rad_per_s", p.omega_c_rad_per_s, Range::positive(1e7), {"controller bandwidth ω_c"});
  p.omega_o_rad_per_s = sec.number("omega_o_rad_per_s", p.omega_o_rad_per_s, Range::positive(1e7), {"observer bandwidth ω_o"});
  p.b0_mps3_per_v = sec.number("b0_mps3_per_v", p.b0_mps3_per_v, Range::positive(1e12), {"nominal input gain b0 (docs/adrc.md)", "m/s³/V"});
  p.model_spring_rad_per_s = sec.number("model_spring_rad_per_s", p.model_spring_rad_per_s, Range::non_negative(1e7),
                                        {"ω_m, hydraulic spring in the ESO's model (0: Gao's LADRC)"});
  p.discretisation = sec.enumeration("discretisation", p.discretisation, adrc_discretisation_names(), {"sampled mode's ESO"});
  p.precision = sec.enumeration("precision", p.precision, precision_names(),
                                {"sampled mode's scalar type: float runs the law as a single-precision FPU would"});
  p.initial_position_m = sc.initial.x_m;
  if (const auto problems = p.validate(validation_context(sc.sim)); !problems.empty()) sec.fail(problems);
  return p;
}

bool positive_finite(double v) noexcept { return std::isfinite(v) && v > 0.0; }

std::string number(double v) { return fmt::format("{}", v); }

// cats_embedded's ADRC for these parameters, sampled every period_s, limited to ±limit_v.
template <class R>
typename embedded::Api<R>::AdrcParams embedded_adrc_params(const AdrcParams& p, double period_s, double limit_v) noexcept {
  using A = embedded::Api<R>;
  typename A::AdrcParams q{};
  A::adrc_defaults(&q);
  q.omega_c_rad_per_s = static_cast<R>(p.omega_c_rad_per_s);
  q.omega_o_rad_per_s = static_cast<R>(p.omega_o_rad_per_s);
  q.b0_mps3_per_v = static_cast<R>(p.b0_mps3_per_v);
  q.model_spring_rad_per_s = static_cast<R>(p.model_spring_rad_per_s);
  q.initial_position_m = static_cast<R>(p.initial_position_m);
  q.discretisation = p.discretisation == AdrcDiscretisation::euler ? CATS_ADRC_EULER : CATS_ADRC_ZOH;
  q.sample_period_s = static_cast<R>(period_s);
  q.command_limit_v = static_cast<R>(limit_v);
  q.range = embedded::unlimited_range<R>();
  return q;
}

template <class R>
typename embedded::Api<R>::Adrc embedded_adrc(const AdrcParams& p, double period_s, double limit_v) noexcept {
  using A = embedded::Api<R>;
  const typename A::AdrcParams q = embedded_adrc_params<R>(p, period_s, limit_v);
  typename A::Adrc c{};
  if (A::adrc_init(&c, &q, nullptr) != CATS_OK) {
    assert(false && "cats_adrc_init rejected validated parameters");
    c.p.b0_mps3_per_v = static_cast<R>(embedded::kNaN);
  }
  return c;
}

template <class R>
typename embedded::Api<R>::AdrcMemory adrc_memory(std::span<const double> xc) noexcept {
  return {{static_cast<R>(xc[0]), static_cast<R>(xc[1]), static_cast<R>(xc[2]), static_cast<R>(xc[3])}};
}

template <class R>
void store(const typename embedded::Api<R>::AdrcMemory& m, std::span<double> xc) noexcept {
  for (std::size_t i = 0; i < 4; ++i) xc[i] = static_cast<double>(m.z[i]);
}

constexpr double kNoLimit = std::numeric_limits<double>::infinity();
// The command reads no period: any valid one builds the law the continuous command() uses.
constexpr double kAnyPeriod = 1e-6;

template <class R>
double sampled_adrc_command(const AdrcParams& p, std::span<const double> xc, const Reference& r, double period_s) noexcept {
  using A = embedded::Api<R>;
  const auto c = embedded_adrc<R>(p, period_s, kNoLimit);
  const auto m = adrc_memory<R>(xc);
  const auto rr = embedded::reference<R>(r);
  return static_cast<double>(A::adrc_command(&c, &m, &rr));
}

template <class R>
void sampled_adrc_advance(const AdrcParams& p, std::span<double> xc, const Measurement& y, double u_applied_v,
                          double period_s) noexcept {
  using A = embedded::Api<R>;
  const auto c = embedded_adrc<R>(p, period_s, kNoLimit);
  const auto m = adrc_memory<R>(xc);
  const auto ym = embedded::measurement<R>(y);
  typename A::AdrcMemory next{};
  A::adrc_advance(&c, &m, &ym, static_cast<R>(u_applied_v), &next);
  store<R>(next, xc);
}

template <class R>
double sampled_adrc_update(const AdrcParams& p, std::span<const double> xc, const Measurement& y, const Reference& r,
                           double limit_v, double period_s, std::span<double> xc_next) noexcept {
  using A = embedded::Api<R>;
  const auto c = embedded_adrc<R>(p, period_s, limit_v);
  const auto m = adrc_memory<R>(xc);
  const auto ym = embedded::measurement<R>(y);
  const auto rr = embedded::reference<R>(r);
  typename A::AdrcMemory next{};
  const R u = A::adrc_update(&c, &m, &ym, &rr, &next);
  store<R>(next, xc_next);
  return static_cast<double>(u);
}

}  // namespace

cats_adrc_params_d embedded_params(const AdrcParams& p, double period_s, double limit_v) noexcept {
  return embedded_adrc_params<double>(p, period_s, limit_v);
}

double nominal_input_gain_mps3_per_v(const ReducedParams& m, double load_torque_nm) noexcept {
  // x⃛1 = a·ẋ3 + … with a = 2AL²/J (eq. 7), and ẋ3 = kq·kv·R·u/(2h) + … with h = V0/βe at x1 = 0.
  const double a = 2.0 * m.piston_area_m2 * m.lever_arm_m * m.lever_arm_m / m.inertia_kg_m2;
  const double p1 = m.passive_pressure_pa + load_torque_nm / (2.0 * m.piston_area_m2 * m.lever_arm_m);
  const double r = std::sqrt(m.supply_pressure_pa - p1);  // eq. (8), feeding edge
  return a * m.bulk_modulus_pa / m.initial_volume_m3 * 0.5 * m.valve_gain_m3_per_s_v_sqrt_pa * r;
}

const NameTable<AdrcDiscretisation>& adrc_discretisation_names() {
  static const NameTable<AdrcDiscretisation> t = {{"euler", AdrcDiscretisation::euler}, {"zoh", AdrcDiscretisation::zoh}};
  return t;
}

ControllerEntry adrc_registry_entry() {
  return controller_entry<AdrcParams>(
      "adrc", "linear active disturbance rejection control: ESO + PD on the estimates (Gao 2003, docs/adrc.md)",
      parse_adrc, [](const AdrcParams& p, const Scenario& sc) { return std::make_unique<Adrc>(p, validation_context(sc.sim)); });
}

std::vector<ParamProblem> AdrcParams::validate() const {
  std::vector<ParamProblem> out;
  if (!positive_finite(omega_c_rad_per_s)) {
    out.push_back({"omega_c_rad_per_s", "a finite number > 0", number(omega_c_rad_per_s)});
  }
  if (!positive_finite(omega_o_rad_per_s)) {
    out.push_back({"omega_o_rad_per_s", "a finite number > 0", number(omega_o_rad_per_s)});
  }
  if (!positive_finite(b0_mps3_per_v)) {
    out.push_back({"b0_mps3_per_v", "a finite number > 0 (the valve's input gain is positive)", number(b0_mps3_per_v)});
  }
  if (!std::isfinite(model_spring_rad_per_s) || model_spring_rad_per_s < 0.0) {
    out.push_back({"model_spring_rad_per_s", "a finite number >= 0", number(model_spring_rad_per_s)});
  }
  if (!std::isfinite(initial_position_m)) {
    out.push_back({"initial_position_m", "a finite number", number(initial_position_m)});
  }
  if (discretisation != AdrcDiscretisation::euler && discretisation != AdrcDiscretisation::zoh) {
    out.push_back({"discretisation", "\"euler\" or \"zoh\"", number(static_cast<int>(discretisation))});
  }
  return out;
}

std::vector<ParamProblem> AdrcParams::validate(const ValidationContext& loop) const {
  std::vector<ParamProblem> out = validate();
  if (precision == Precision::single_precision && !loop.sampled) {
    out.push_back({"precision", "\"double\" in continuous mode (float is the sampled law's scalar type)", "float"});
  }
  if (!loop.sampled) return out;
  const double sample_period_s = loop.sample_period_s;
  if (!positive_finite(sample_period_s)) {
    out.push_back({"sample_period_s", "a finite number > 0", number(sample_period_s)});
  } else if (discretisation == AdrcDiscretisation::euler && std::isfinite(omega_o_rad_per_s) &&
             omega_o_rad_per_s * sample_period_s >= 2.0) {
    // The Euler ESO's poles are 1 − ω_o·Ts: outside the unit circle from ω_o·Ts = 2 on.
    out.push_back({"omega_o_rad_per_s",
                   fmt::format("< 2/sample_period_s = {} with discretisation \"euler\" (or use \"zoh\")",
                               2.0 / sample_period_s),
                   number(omega_o_rad_per_s)});
  }
  return out;
}

Adrc::Adrc(AdrcParams params, const ValidationContext& loop) : Adrc(params) { throw_if_invalid("adrc", p_.validate(loop)); }

Adrc::Adrc(AdrcParams params) : p_(params), law_{} {
  throw_if_invalid("adrc", p_.validate());
  {
    AdrcParams zoh = p_;  // the command is the same for both ESOs; zoh takes any period
    zoh.discretisation = AdrcDiscretisation::zoh;
    law_ = embedded_adrc<double>(zoh, kAnyPeriod, kNoLimit);
  }
  const double wo = p_.omega_o_rad_per_s, wc = p_.omega_c_rad_per_s;
  const double w2 = p_.model_spring_rad_per_s * p_.model_spring_rad_per_s;
  a_.setZero();
  a_(0, 1) = a_(1, 2) = a_(2, 3) = 1.0;
  a_(2, 1) = -w2;
  b_ << 0.0, 0.0, p_.b0_mps3_per_v, 0.0;
  // det(sI − (A − LC)) = s⁴ + l1 s³ + (l2 + ω_m²) s² + (l3 + ω_m² l1) s + l4 = (s + ω_o)⁴
  l_[0] = 4.0 * wo;
  l_[1] = 6.0 * wo * wo - w2;
  l_[2] = 4.0 * wo * wo * wo - w2 * l_[0];
  l_[3] = wo * wo * wo * wo;
  k_ << wc * wc * wc, 3.0 * wc * wc, 3.0 * wc;  // (s + ω_c)³
}

void Adrc::initial_state(std::span<double> xc) const noexcept {
  xc[0] = p_.initial_position_m;
  xc[1] = xc[2] = xc[3] = 0.0;  // at rest, no disturbance known yet
}

void Adrc::state_scale(std::span<double> scale) const noexcept {
  // Ours, as the plant's: 1 mm, 10 mm/s; 1 m/s² and 10 m/s³ (the load rate of eq. 28 gives ≈ 5 m/s³).
  scale[0] = 1e-3;
  scale[1] = 1e-2;
  scale[2] = 1.0;
  scale[3] = 10.0;
}

double Adrc::command(std::span<const double> xc, const Measurement& /*y*/, const Reference& r) const noexcept {
  const cats_adrc_memory_d m = adrc_memory<double>(xc);
  const cats_reference_d rr = embedded::reference<double>(r);
  return cats_adrc_command_d(&law_, &m, &rr);
}

double Adrc::sampled_command(std::span<const double> xc, const Measurement& /*y*/, const Reference& r,
                             double period_s) const noexcept {
  return p_.precision == Precision::single_precision ? sampled_adrc_command<float>(p_, xc, r, period_s)
                                                     : sampled_adrc_command<double>(p_, xc, r, period_s);
}

double Adrc::sampled_command_and_advance(std::span<const double> xc, const Measurement& y, const Reference& r,
                                         double limit_v, double period_s, std::span<double> xc_next) const noexcept {
  return p_.precision == Precision::single_precision
             ? sampled_adrc_update<float>(p_, xc, y, r, limit_v, period_s, xc_next)
             : sampled_adrc_update<double>(p_, xc, y, r, limit_v, period_s, xc_next);
}

void Adrc::derivative(std::span<const double> xc, const Measurement& y, const Reference& /*r*/,
                      double u_applied_v, std::span<double> dxc) const noexcept {
  const double innovation = y.x_m - xc[0];
  dxc[0] = xc[1] + l_[0] * innovation;
  dxc[1] = xc[2] + l_[1] * innovation;
  dxc[2] = xc[3] + p_.b0_mps3_per_v * u_applied_v - spring2() * xc[1] + l_[2] * innovation;
  dxc[3] = l_[3] * innovation;
}

Adrc::Mat4 Adrc::zoh_transition(double period_s) const noexcept {
  // Φ_ij = Ts^{j−i}·Φ̃_ij, Φ̃ from the embedded init
  AdrcParams zoh = p_;
  zoh.discretisation = AdrcDiscretisation::zoh;
  const cats_adrc_d c = embedded_adrc<double>(zoh, period_s, kNoLimit);
  Mat4 phi;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) phi(i, j) = c.phi[i][j] * std::pow(period_s, j - i);
  }
  return phi;
}

Adrc::Vec4 Adrc::zoh_gain(double period_s) const noexcept {
  AdrcParams zoh = p_;
  zoh.discretisation = AdrcDiscretisation::zoh;
  const cats_adrc_d c = embedded_adrc<double>(zoh, period_s, kNoLimit);
  Vec4 l;
  for (int i = 0; i < 4; ++i) l[i] = c.gain[i] / c.d[i];  // L_d = D⁻¹·L̃
  return l;
}

void Adrc::advance(std::span<double> xc, const Measurement& y, const Reference& /*r*/, double u_applied_v,
                   double period_s) const noexcept {
  if (p_.precision == Precision::single_precision) {
    sampled_adrc_advance<float>(p_, xc, y, u_applied_v, period_s);
  } else {
    sampled_adrc_advance<double>(p_, xc, y, u_applied_v, period_s);
  }
}

void Adrc::signals(std::span<const double> xc, const Measurement& y, const Reference& /*r*/,
                   std::span<double> out) const noexcept {
  out[0] = y.x_m - xc[0];
  out[1] = -xc[3] / p_.b0_mps3_per_v;
}

}  // namespace cats
