#pragma once
// PID on the position error, eq. (29):
//   u = kp·e + ki·∫e dt + kd·ė,   e = x_d − x1,   ė = ẋ_d − v (measured velocity)
// Memory: the integral of e (m·s). Optional anti-windup by conditional integration (the
// integral stops while the command is limited and e would drive it further); off by default
// so that eq. (29) is what runs.
#include <array>

#include "cats/control/controller.hpp"

namespace cats {

struct PidParams {
  double kp_v_per_m = 2000.0;
  double ki_v_per_m_s = 500.0;
  double kd_v_s_per_m = 100.0;
  bool anti_windup = false;
};

class Pid final : public Controller {
 public:
  static constexpr std::array<std::string_view, 1> kStateNames{"integral_error_m_s"};

  explicit Pid(PidParams params) : p_(params) {}

  [[nodiscard]] std::string_view name() const noexcept override { return "pid"; }
  [[nodiscard]] std::size_t state_size() const noexcept override { return 1; }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override { return kStateNames; }
  void initial_state(std::span<double> xc) const noexcept override { xc[0] = 0.0; }
  void state_scale(std::span<double> scale) const noexcept override { scale[0] = 1e-3; }
  [[nodiscard]] double command(std::span<const double> xc, const Measurement& y,
                               const Reference& r) const noexcept override;
  void derivative(std::span<const double> xc, const Measurement& y, const Reference& r,
                  double u_applied_v, std::span<double> dxc) const noexcept override;

  [[nodiscard]] const PidParams& params() const noexcept { return p_; }

 private:
  PidParams p_;
};

}  // namespace cats
