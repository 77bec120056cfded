// A plant's declared breakpoints: the simulator integrates up to each one and restarts there, so
// no step straddles a jump of the right-hand side.
#include <gtest/gtest.h>

#include "cats/control/pid.hpp"
#include "cats/sim/simulate.hpp"

namespace cats {
namespace {

// ẋ = t_b − t before t_b, 0 after: a kink at t_b, x(∞) = t_b²/2. (A kink, not a jump: at a jump
// the integrator's stage at the end of the left piece would see the right piece's value.)
class JumpPlant final : public Plant {
 public:
  explicit JumpPlant(double t_b, bool declare) : t_b_(t_b), declare_(declare) {}
  std::size_t state_size() const noexcept override { return 1; }
  std::span<const std::string_view> state_names() const noexcept override { return names_; }
  void initial_state(std::span<double> x) const noexcept override { x[0] = 0.0; }
  void state_scale(std::span<double> s) const noexcept override { s[0] = 1.0; }
  void derivative(double t, std::span<const double>, double, std::span<double> dx) const noexcept override {
    dx[0] = t < t_b_ ? t_b_ - t : 0.0;
  }
  Measurement measure(double t, std::span<const double> x) const noexcept override { return {t, x[0], 0, 0, 0}; }
  double load_torque_nm(double) const noexcept override { return 0.0; }
  std::vector<double> breakpoints_s() const override { return declare_ ? std::vector<double>{t_b_} : std::vector<double>{}; }
  bool diverged(std::span<const double>, std::string_view&) const noexcept override { return false; }

 private:
  static constexpr std::array<std::string_view, 1> names_{"x_m"};
  double t_b_;
  bool declare_;
};

double final_x(bool declare, IntegratorMethod method) {
  const JumpPlant plant(0.05, declare);
  const Pid idle(PidParams{0.0, 0.0, 0.0});
  SimulationSettings s;
  s.duration_s = 0.2;
  s.output_period_s = 0.1;
  s.integrator.method = method;
  s.integrator.step_s = 0.1;  // rk4: one step per output interval
  const SimulationResult r = simulate(plant, idle, Signal::constant(0.0), s);
  EXPECT_TRUE(r.complete) << r.error;
  return r.final_state[0];
}

TEST(Breakpoints, IntegrationStopsAtADeclaredKink) {
  const double exact = 0.5 * 0.05 * 0.05;
  // RK4 is exact on each linear piece once it stops at t_b.
  EXPECT_NEAR(final_x(true, IntegratorMethod::rk4), exact, 1e-15);
  EXPECT_NEAR(final_x(true, IntegratorMethod::dopri5), exact, 1e-12);
  EXPECT_NEAR(final_x(true, IntegratorMethod::cvode), exact, 1e-6);
  // Undeclared, the RK4 step of 0.1 s straddles the kink and misses by a third.
  EXPECT_GT(std::abs(final_x(false, IntegratorMethod::rk4) - exact), 0.3 * exact);
}

}  // namespace
}  // namespace cats
