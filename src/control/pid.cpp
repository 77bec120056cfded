#include "cats/control/pid.hpp"

namespace cats {

double Pid::command(std::span<const double> xc, const Measurement& y, const Reference& r) const noexcept {
  const double e = r.x_m - y.x_m;
  const double de = r.v_mps - y.v_mps;
  return p_.kp_v_per_m * e + p_.ki_v_per_m_s * xc[0] + p_.kd_v_s_per_m * de;  // eq. (29)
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
}

}  // namespace cats
