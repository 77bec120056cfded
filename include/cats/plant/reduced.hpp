#pragma once
// The paper's reduced CATS model, eq. (1)–(8):
//   ẋ1 = x2
//   ẋ2 = 2AL²/J·(x3 − P2) − L/J·T(t) − B/J·x2
//   ẋ3 = [−A·x2 − Ct·x3 + kq·kv·R(x3,u)·u/2] / h(x1),   h(x1) = (V0 + A·x1)/βe
// with x1 the active cylinder displacement (m), x2 its velocity (m/s), x3 = P1 (Pa), the passive
// chamber held at P2, and the load torque T(t) = L_load·F(t).
#include <array>
#include <string_view>
#include <vector>

#include "cats/params.hpp"

#include "cats/plant/plant.hpp"
#include "cats/signal.hpp"

namespace cats {

// Table 1 of the paper, SI units. damping_n_m_s (B) is not given by the paper: 0 is our assumption.
struct ReducedParams {
  double inertia_kg_m2 = 2.45e6;                 // J
  double piston_area_m2 = 0.283;                 // A, rod-less side
  double initial_volume_m3 = 5.66e-2;            // V0
  double lever_arm_m = 5.0;                      // L, drive box centre to cylinder axis
  double supply_pressure_pa = 2.5e7;             // Ps
  double tank_pressure_pa = 0.0;                 // Pt
  double passive_pressure_pa = 5e5;              // P2, held by the relief valve
  double valve_gain_m3_per_s_v_sqrt_pa = 1.43e-7;  // kq·kv
  double bulk_modulus_pa = 1e9;                  // βe
  double leakage_m3_per_s_pa = 1e-14;            // Ct
  double damping_n_m_s = 0.0;                    // B, our assumption (paper gives no value)

  // Every problem (key as in [plant], expected, got): finite values, positive where the equations
  // divide by them, none negative, Ps > Pt and P2 within [Pt, Ps]. Empty when valid. (A scenario
  // file's [plant] also bounds each value to a plausible range: docs/scenario.md.)
  [[nodiscard]] std::vector<ParamProblem> validate() const;
};

struct ReducedInitialState {
  double x_m = 0.0;
  double v_mps = 0.0;
  double p1_pa = 5e5;
};

// eq. (3)–(6): total valve flow (m³/s, positive into the active chambers) for command u_v.
// σ picks the metering edge from the sign of u. Outside [Pt, Ps] the orifice law is applied to
// the reversed pressure drop, Q = kq·kv·u·sgn(Δp)·√|Δp|: flow runs back through the open
// edge instead of the square root of a negative number. This is what a real spool does (no
// check valves) and keeps the right-hand side finite and continuous for every P1.
[[nodiscard]] double valve_flow_m3_per_s(const ReducedParams& p, double u_v, double p1_pa) noexcept;

// eq. (8): R(x3, u), the signed-root extension above divided by nothing: Q = kq·kv·R·u.
[[nodiscard]] double valve_root_sqrt_pa(const ReducedParams& p, double u_v, double p1_pa) noexcept;
// The same with the supply pressure supply_pa in place of p's Ps (a supply sag, PlantCondition).
[[nodiscard]] double valve_root_sqrt_pa(const ReducedParams& p, double u_v, double p1_pa, double supply_pa) noexcept;
[[nodiscard]] double valve_flow_m3_per_s(const ReducedParams& p, double u_v, double p1_pa, double supply_pa) noexcept;
// The supply pressure under condition c: Ps + w·(target − Ps), exactly Ps when w = 0.
[[nodiscard]] inline double conditioned_supply_pa(double nominal_pa, const PlantCondition& c) noexcept {
  return c.supply_weight != 0.0 ? nominal_pa + c.supply_weight * (c.supply_target_pa - nominal_pa) : nominal_pa;
}

class ReducedPlant final : public Plant {
 public:
  static constexpr std::size_t kStates = 3;
  static constexpr std::array<std::string_view, kStates> kStateNames{"x_m", "v_mps", "p1_pa"};

  // Throws std::invalid_argument listing every problem of params.validate().
  ReducedPlant(ReducedParams params, ReducedInitialState initial, Signal load_force_n,
               double load_lever_arm_m);

  [[nodiscard]] std::size_t state_size() const noexcept override { return kStates; }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override { return kStateNames; }
  void initial_state(std::span<double> x) const noexcept override;
  void state_scale(std::span<double> scale) const noexcept override;
  void derivative(double t_s, std::span<const double> x, double u_v,
                  std::span<double> dxdt) const noexcept override;
  // Supply sag, leakage factor and extra load torque (no air, relief valve or spool dynamics here).
  void conditioned_derivative(double t_s, std::span<const double> x, double u_v, const PlantCondition& c,
                              std::span<double> dxdt) const noexcept override;
  [[nodiscard]] unsigned supported_conditions() const noexcept override {
    return kConditionSupply | kConditionLeakage | kConditionLoad;
  }
  [[nodiscard]] Measurement measure(double t_s, std::span<const double> x) const noexcept override;
  [[nodiscard]] double load_torque_nm(double t_s) const noexcept override;
  [[nodiscard]] bool diverged(std::span<const double> x, std::string_view& why) const noexcept override;

  [[nodiscard]] const ReducedParams& params() const noexcept { return p_; }
  // The pressure difference P1 − P2 that holds a constant torque T at rest: T/(2AL).
  [[nodiscard]] double holding_pressure_difference_pa(double torque_nm) const noexcept;

 private:
  ReducedParams p_;
  ReducedInitialState x0_;
  Signal load_force_n_;
  double load_lever_arm_m_;
};

}  // namespace cats
