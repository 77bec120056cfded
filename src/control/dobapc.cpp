#include "cats/control/dobapc.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cats {

double default_torque_bound_nm(const ReducedParams& m) noexcept {
  return 2.0 * m.piston_area_m2 * m.lever_arm_m * (m.supply_pressure_pa - m.passive_pressure_pa);
}

Dobapc::Dobapc(DobapcParams params) : p_(std::move(params)) {
  const double bound = default_torque_bound_nm(p_.model);
  constexpr double inf = std::numeric_limits<double>::infinity();
  t_min_ = p_.t_min_nm.value_or(-bound);
  t_max_ = p_.t_max_nm.value_or(bound);
  b_min_ = p_.b_min_n_m_s.value_or(-inf);
  b_max_ = p_.b_max_n_m_s.value_or(inf);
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
  k.t_hat_dot = t_rate;
  k.b_hat_dot = b_rate;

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
  const double t_old = xc[1], b_old = xc[2];
  // Forward Euler on the rates, with α_d for zoh (dobapc.hpp).
  const Terms k = terms(xc, y, r, observer_gain_ratio(period_s));
  xc[0] += period_s * k.x2_hat_dot;
  xc[1] += period_s * k.t_hat_dot;
  xc[2] += period_s * k.b_hat_dot;
  // eq. (12) after a discrete step: clamp into the bounds. An update that is not a number (the
  // observer has already diverged, which the simulator reports) keeps the previous, bounded value.
  xc[1] = std::isnan(xc[1]) ? t_old : std::clamp(xc[1], t_min_, t_max_);
  xc[2] = std::isnan(xc[2]) ? b_old : std::clamp(xc[2], b_min_, b_max_);
}

void Dobapc::signals(std::span<const double> xc, const Measurement& y, const Reference& r,
                     std::span<double> out) const noexcept {
  write_signals(terms(xc, y, r), xc, out);
}

void Dobapc::write_signals(const Terms& k, std::span<const double> xc, std::span<double> out) noexcept {
  out[0] = k.s;
  out[1] = k.y3;
  out[2] = k.z3;
  out[3] = xc[0];
  out[4] = k.x2_tilde;
  out[5] = xc[1];
  out[6] = xc[2];
}

}  // namespace cats
