#include "cats/control/pid.hpp"

namespace cats {
namespace {

// c in S_k = I_k + c·Ts·e_k (see pid.hpp).
double current_sample_weight(PidDiscretisation d) noexcept {
  switch (d) {
    case PidDiscretisation::backward_euler: return 1.0;
    case PidDiscretisation::tustin: return 0.5;
    case PidDiscretisation::euler: break;
  }
  return 0.0;
}

}  // namespace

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
  return command_at(xc, y, r, period_s);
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
  xc[0] += period_s * integral_rate(xc, y, r, u_applied_v, period_s);  // S += Ts·e for every rule (pid.hpp)
  if (filtered()) {
    const double v = velocity_mps(xc, y, period_s);
    xc[1] = y.x_m - p_.derivative_filter_time_constant_s * v;  // w_k = x_k − τ·v_k
  }
}

}  // namespace cats
