#include "cats/control/pid.hpp"

#include <cassert>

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

double Pid::velocity_mps(std::span<const double> xc, const Measurement& y) const noexcept {
  if (!filtered()) return y.v_mps;
  const double tau = p_.derivative_filter_time_constant_s;
  return (y.x_m - xc[1]) / (tau + p_.sample_period_s);  // sample_period_s = 0: continuous form
}

double Pid::command(std::span<const double> xc, const Measurement& y, const Reference& r) const noexcept {
  const double e = r.x_m - y.x_m;
  const double de = r.v_mps - velocity_mps(xc, y);
  const double integral = xc[0] + current_sample_weight(p_.discretisation) * p_.sample_period_s * e;
  return p_.kp_v_per_m * e + p_.ki_v_per_m_s * integral + p_.kd_v_s_per_m * de;  // eq. (29)
}

void Pid::derivative(std::span<const double> xc, const Measurement& y, const Reference& r,
                     double u_applied_v, std::span<double> dxc) const noexcept {
  const double e = r.x_m - y.x_m;
  dxc[0] = e;
  if (p_.anti_windup) {
    const double u = command(xc, y, r);
    const bool limited = u != u_applied_v;
    if (limited && e * u > 0.0) dxc[0] = 0.0;
  }
  if (filtered()) dxc[1] = velocity_mps(xc, y);
}

void Pid::advance(std::span<double> xc, const Measurement& y, const Reference& r, double u_applied_v,
                  double period_s) const noexcept {
  assert((p_.sample_period_s == period_s ||
          (p_.discretisation == PidDiscretisation::euler && !filtered())) &&
         "PidParams::sample_period_s must be the sample period");
  std::array<double, 2> rate{};
  derivative(xc, y, r, u_applied_v, std::span<double>(rate.data(), xc.size()));
  xc[0] += period_s * rate[0];  // S += Ts·e for every rule (pid.hpp)
  if (filtered()) {
    xc[1] = y.x_m - p_.derivative_filter_time_constant_s * velocity_mps(xc, y);  // w_k = x_k − τ·v_k
  }
}

}  // namespace cats
