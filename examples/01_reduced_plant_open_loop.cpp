// 01: the reduced plant on its own, driven open loop by a constant valve command.
//
// A plant is a pure right-hand side, so any integrator can drive it; here Boost.Odeint's
// classical Runge–Kutta. With a constant load and a constant command u the cylinder moves at
// the speed where the valve flow feeds the moving piston (eq. 7, third row with ẋ3 = 0):
//   v = (kq·kv·√(Ps − P1)·u/2 − Ct·P1)/A,   P1 = P2 + T/(2AL) holding the load.
// The hydraulic mode is barely damped (B = 0), so the speed oscillates about that value; the
// mean speed x(t_end)/t_end is what we check.
#include <array>
#include <cmath>
#include <cstdio>

#include <boost/numeric/odeint.hpp>

#include "cats/plant/reduced.hpp"

int main() {
  const cats::ReducedParams params;  // Table 1
  const double load_force_n = 1e5;
  const double load_lever_arm_m = 5.0;
  const double u_v = 1.0;
  // Start at rest with P1 already holding the load, so the piston does not fall back first.
  const double holding_pa = params.passive_pressure_pa +
                            load_lever_arm_m * load_force_n / (2.0 * params.piston_area_m2 * params.lever_arm_m);
  const cats::ReducedPlant plant(params, {0.0, 0.0, holding_pa}, cats::Signal::constant(load_force_n),
                                 load_lever_arm_m);

  using State = std::array<double, cats::ReducedPlant::kStates>;  // x1 (m), x2 (m/s), x3 = P1 (Pa)
  State x{};
  plant.initial_state(x);
  auto rhs = [&](const State& xs, State& dxdt, double t_s) { plant.derivative(t_s, xs, u_v, dxdt); };

  boost::numeric::odeint::runge_kutta4<State> stepper;
  const double dt_s = 1e-5;
  const int steps_per_second = 100000;
  const int seconds = 5;
  std::printf("%6s %14s %14s %14s\n", "t_s", "x_m", "v_mps", "p1_pa");
  std::printf("%6d %14.6e %14.6e %14.6e\n", 0, x[0], x[1], x[2]);
  for (int second = 1; second <= seconds; ++second) {
    for (int k = 0; k < steps_per_second; ++k) {
      stepper.do_step(rhs, x, (second - 1) + k * dt_s, dt_s);
    }
    std::printf("%6d %14.6e %14.6e %14.6e\n", second, x[0], x[1], x[2]);
  }

  const double v_mean = x[0] / seconds;
  const double v_expected = (params.valve_gain_m3_per_s_v_sqrt_pa * std::sqrt(params.supply_pressure_pa - holding_pa) *
                                 u_v / 2.0 - params.leakage_m3_per_s_pa * holding_pa) / params.piston_area_m2;
  std::printf("mean speed: simulated %.6e m/s, orifice law %.6e m/s\n", v_mean, v_expected);
  if (!std::isfinite(v_mean) || std::abs(v_mean - v_expected) > 0.01 * std::abs(v_expected)) {
    std::fprintf(stderr, "01_reduced_plant_open_loop: mean speed differs from the orifice law by more than 1%%\n");
    return 1;
  }
  return 0;
}
