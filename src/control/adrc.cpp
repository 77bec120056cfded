#include "cats/control/adrc.hpp"

#include <cmath>
#include <stdexcept>

#include <Eigen/LU>
#include <fmt/format.h>

#include "cats/scenario/scenario.hpp"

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
  p.initial_position_m = sc.initial.x_m;
  if (const auto problems = p.validate(validation_context(sc.sim)); !problems.empty()) sec.fail(problems);
  return p;
}

bool positive_finite(double v) noexcept { return std::isfinite(v) && v > 0.0; }

std::string number(double v) { return fmt::format("{}", v); }

}  // namespace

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

Adrc::Adrc(AdrcParams params) : p_(params) {
  throw_if_invalid("adrc", p_.validate());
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
  const double u0 = r.j_mps3 + k_[2] * (r.a_mps2 - xc[2]) + k_[1] * (r.v_mps - xc[1]) + k_[0] * (r.x_m - xc[0]);
  return (u0 - xc[3] + spring2() * xc[1]) / p_.b0_mps3_per_v;
}

void Adrc::derivative(std::span<const double> xc, const Measurement& y, const Reference& /*r*/,
                      double u_applied_v, std::span<double> dxc) const noexcept {
  const double innovation = y.x_m - xc[0];
  dxc[0] = xc[1] + l_[0] * innovation;
  dxc[1] = xc[2] + l_[1] * innovation;
  dxc[2] = xc[3] + p_.b0_mps3_per_v * u_applied_v - spring2() * xc[1] + l_[2] * innovation;
  dxc[3] = l_[3] * innovation;
}

Adrc::Mat4 Adrc::scaled_transition(double period_s) const noexcept {
  // x = ω_m·Ts; f1 = sin x/x, f2 = (1 − cos x)/x², f3 = (x − sin x)/x³ (series below 0.1, where
  // f3's direct form loses digits; the series' remainder is below 1e-19 there).
  const double x = p_.model_spring_rad_per_s * period_s;
  const double x2 = x * x;
  double f1, f2, f3;
  if (x < 0.1) {
    f1 = 1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0)));
    f2 = 0.5 - x2 / 24.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0 * (1.0 - x2 / 90.0)));
    f3 = 1.0 / 6.0 - x2 / 120.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0 * (1.0 - x2 / 110.0)));
  } else {
    const double h = std::sin(0.5 * x);
    f1 = std::sin(x) / x;
    f2 = 2.0 * h * h / x2;
    f3 = (x - std::sin(x)) / (x2 * x);
  }
  const double c = std::cos(x);
  Mat4 phi;
  phi << 1.0, f1, f2, f3,      //
      0.0, c, f1, f2,          //
      0.0, -x * x * f1, c, f1,  // −x·sin x
      0.0, 0.0, 0.0, 1.0;
  return phi;
}

Adrc::Mat4 Adrc::zoh_transition(double period_s) const noexcept {
  // Φ_ij = Ts^{j−i}·Φ̃_ij
  Mat4 phi = scaled_transition(period_s);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) phi(i, j) *= std::pow(period_s, j - i);
  }
  return phi;
}

Adrc::Vec4 Adrc::scaled_gain(const Mat4& phi, double period_s) const noexcept {
  // Ackermann in the scaled coordinates (adrc.hpp): L̃ = (Φ̃ − βI)⁴·Õ⁻¹e4, Õ = [C; CΦ̃; CΦ̃²; CΦ̃³].
  Mat4 o;
  Eigen::RowVector4d row = observer_c();
  for (int i = 0; i < 4; ++i) {
    o.row(i) = row;
    row = row * phi;
  }
  const double beta = std::exp(-p_.omega_o_rad_per_s * period_s);
  const Mat4 m = phi - beta * Mat4::Identity();
  Vec4 l = o.inverse() * Vec4(0.0, 0.0, 0.0, 1.0);
  for (int i = 0; i < 4; ++i) l = m * l;
  return l;
}

Adrc::Vec4 Adrc::zoh_gain(double period_s) const noexcept {
  Vec4 l = scaled_gain(scaled_transition(period_s), period_s);
  double scale = 1.0;
  for (int i = 1; i < 4; ++i) {
    scale *= period_s;
    l[i] /= scale;  // L_d = D⁻¹·L̃
  }
  return l;
}

void Adrc::advance(std::span<double> xc, const Measurement& y, const Reference& r, double u_applied_v,
                   double period_s) const noexcept {
  if (p_.discretisation == AdrcDiscretisation::euler) {
    Controller::advance(xc, y, r, u_applied_v, period_s);
    return;
  }
  // In the scaled coordinates z̃ = D·z, D = diag(1, Ts, Ts², Ts³):
  //   z̃_{k+1} = Φ̃ (z̃_k + w e4) − w e4 + L̃ (y_k − z1_k),   w = b0·Ts³·u_k
  // (u enters ż3 beside z4, so Γ·u is Φ's last column less its 1, times b0·u).
  const double t = period_s;
  const Mat4 phi = scaled_transition(t);
  const Vec4 gain = scaled_gain(phi, t);
  const Vec4 d(1.0, t, t * t, t * t * t);
  const double w = p_.b0_mps3_per_v * d[3] * u_applied_v;
  Vec4 z(xc[0], d[1] * xc[1], d[2] * xc[2], d[3] * xc[3] + w);
  const double innovation = y.x_m - xc[0];
  Vec4 next = phi * z + gain * innovation;
  next[3] -= w;
  for (int i = 0; i < 4; ++i) xc[i] = next[i] / d[i];
}

void Adrc::signals(std::span<const double> xc, const Measurement& y, const Reference& /*r*/,
                   std::span<double> out) const noexcept {
  out[0] = y.x_m - xc[0];
  out[1] = -xc[3] / p_.b0_mps3_per_v;
}

}  // namespace cats
