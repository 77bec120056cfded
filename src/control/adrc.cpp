#include "cats/control/adrc.hpp"

#include <cmath>
#include <stdexcept>

#include <Eigen/LU>
#include <fmt/format.h>

namespace cats {
namespace {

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
  if (!std::isfinite(initial_position_m)) {
    out.push_back({"initial_position_m", "a finite number", number(initial_position_m)});
  }
  if (discretisation != AdrcDiscretisation::euler && discretisation != AdrcDiscretisation::zoh) {
    out.push_back({"discretisation", "\"euler\" or \"zoh\"", number(static_cast<int>(discretisation))});
  }
  return out;
}

std::vector<ParamProblem> AdrcParams::validate_sampled(double sample_period_s) const {
  std::vector<ParamProblem> out = validate();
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

Adrc::Adrc(AdrcParams params) : p_(params) {
  const std::vector<ParamProblem> problems = p_.validate();
  if (!problems.empty()) {
    std::string what = "adrc: invalid parameters:";
    for (const ParamProblem& q : problems) what += fmt::format(" {} expected {}, got {};", q.key, q.expected, q.got);
    throw std::invalid_argument(what);
  }
  const double wo = p_.omega_o_rad_per_s, wc = p_.omega_c_rad_per_s;
  a_.setZero();
  a_(0, 1) = a_(1, 2) = a_(2, 3) = 1.0;
  b_ << 0.0, 0.0, p_.b0_mps3_per_v, 0.0;
  l_ << 4.0 * wo, 6.0 * wo * wo, 4.0 * wo * wo * wo, wo * wo * wo * wo;  // (s + ω_o)⁴
  k_ << wc * wc * wc, 3.0 * wc * wc, 3.0 * wc;                           // (s + ω_c)³
  // Õ = [C; CΦ̃; CΦ̃²; CΦ̃³] with Φ̃ the unit-period transition (zoh_transition(1)).
  const Mat4 phi1 = zoh_transition(1.0);
  Mat4 o;
  Eigen::RowVector4d row = observer_c();
  for (int i = 0; i < 4; ++i) {
    o.row(i) = row;
    row = row * phi1;
  }
  q_ = o.inverse() * Vec4(0.0, 0.0, 0.0, 1.0);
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
  return (u0 - xc[3]) / p_.b0_mps3_per_v;
}

void Adrc::derivative(std::span<const double> xc, const Measurement& y, const Reference& /*r*/,
                      double u_applied_v, std::span<double> dxc) const noexcept {
  const double innovation = y.x_m - xc[0];
  dxc[0] = xc[1] + l_[0] * innovation;
  dxc[1] = xc[2] + l_[1] * innovation;
  dxc[2] = xc[3] + p_.b0_mps3_per_v * u_applied_v + l_[2] * innovation;
  dxc[3] = l_[3] * innovation;
}

Adrc::Mat4 Adrc::zoh_transition(double period_s) noexcept {
  const double t = period_s;
  Mat4 phi;
  phi << 1.0, t, t * t / 2.0, t * t * t / 6.0,  //
      0.0, 1.0, t, t * t / 2.0,                 //
      0.0, 0.0, 1.0, t,                         //
      0.0, 0.0, 0.0, 1.0;
  return phi;
}

Adrc::Vec4 Adrc::zoh_gain(double period_s) const noexcept {
  // Ackermann in the scaled coordinates D·z (adrc.hpp): L̃ = (Φ̃ − βI)⁴·Õ⁻¹e4, L_d = D⁻¹·L̃.
  const double beta = std::exp(-p_.omega_o_rad_per_s * period_s);
  const Mat4 m = zoh_transition(1.0) - beta * Mat4::Identity();
  Vec4 l = q_;
  for (int i = 0; i < 4; ++i) l = m * l;
  double scale = 1.0;
  for (int i = 1; i < 4; ++i) {
    scale *= period_s;
    l[i] /= scale;
  }
  return l;
}

void Adrc::advance(std::span<double> xc, const Measurement& y, const Reference& r, double u_applied_v,
                   double period_s) const noexcept {
  if (p_.discretisation == AdrcDiscretisation::euler) {
    Controller::advance(xc, y, r, u_applied_v, period_s);
    return;
  }
  // z_{k+1} = Φ z_k + Γ u_k + L_d (y_k − z1_k), with Γ·u = Φ's last column (less its 1) times b0·u:
  // the command enters beside z4.
  const Vec4 gain = zoh_gain(period_s);
  const double t = period_s;
  const double innovation = y.x_m - xc[0];
  const double drive = xc[3] + p_.b0_mps3_per_v * u_applied_v;  // ż3 = z4 + b0·u
  const double z1 = xc[0] + t * xc[1] + t * t / 2.0 * xc[2] + t * t * t / 6.0 * drive + gain[0] * innovation;
  const double z2 = xc[1] + t * xc[2] + t * t / 2.0 * drive + gain[1] * innovation;
  const double z3 = xc[2] + t * drive + gain[2] * innovation;
  const double z4 = xc[3] + gain[3] * innovation;
  xc[0] = z1;
  xc[1] = z2;
  xc[2] = z3;
  xc[3] = z4;
}

void Adrc::signals(std::span<const double> xc, const Measurement& y, const Reference& /*r*/,
                   std::span<double> out) const noexcept {
  out[0] = y.x_m - xc[0];
  out[1] = xc[3];
  out[2] = -xc[3] / p_.b0_mps3_per_v;
}

}  // namespace cats
