#include "cats/plant/reduced.hpp"

#include <fmt/format.h>

#include <cmath>
#include <utility>

namespace cats {

double valve_root_sqrt_pa(const ReducedParams& p, double u_v, double p1_pa, double supply_pa) noexcept {
  // eq. (4): σ(x_v) with x_v = kv·u and kv > 0, so the sign of u picks the edge.
  const double dp = u_v >= 0.0 ? supply_pa - p1_pa : p1_pa - p.tank_pressure_pa;
  return std::copysign(std::sqrt(std::abs(dp)), dp);
}

double valve_root_sqrt_pa(const ReducedParams& p, double u_v, double p1_pa) noexcept {
  return valve_root_sqrt_pa(p, u_v, p1_pa, p.supply_pressure_pa);
}

double valve_flow_m3_per_s(const ReducedParams& p, double u_v, double p1_pa, double supply_pa) noexcept {
  return p.valve_gain_m3_per_s_v_sqrt_pa * valve_root_sqrt_pa(p, u_v, p1_pa, supply_pa) * u_v;
}

double valve_flow_m3_per_s(const ReducedParams& p, double u_v, double p1_pa) noexcept {
  return valve_flow_m3_per_s(p, u_v, p1_pa, p.supply_pressure_pa);
}

ReducedPlant::ReducedPlant(ReducedParams params, ReducedInitialState initial, Signal load_force_n,
                           double load_lever_arm_m)
    : p_(params), x0_(initial), load_force_n_(std::move(load_force_n)), load_lever_arm_m_(load_lever_arm_m) {
  throw_if_invalid("reduced plant", p_.validate());
}

std::vector<ParamProblem> ReducedParams::validate() const {
  // What eq. (1)-(8) need: finite values, positive where they divide or scale, none negative.
  // (A scenario file's [plant] has narrower, plausible ranges: docs/scenario.md.)
  constexpr double inf = 1.7976931348623157e308;
  std::vector<ParamProblem> out;
  for (auto [key, v] : {std::pair{"inertia_kg_m2", inertia_kg_m2}, {"piston_area_m2", piston_area_m2},
                        {"initial_volume_m3", initial_volume_m3}, {"lever_arm_m", lever_arm_m},
                        {"supply_pressure_pa", supply_pressure_pa},
                        {"valve_gain_m3_per_s_v_sqrt_pa", valve_gain_m3_per_s_v_sqrt_pa},
                        {"bulk_modulus_pa", bulk_modulus_pa}}) {
    Range::positive(inf).check(key, v, out);
  }
  for (auto [key, v] : {std::pair{"tank_pressure_pa", tank_pressure_pa}, {"passive_pressure_pa", passive_pressure_pa},
                        {"leakage_m3_per_s_pa", leakage_m3_per_s_pa}, {"damping_n_m_s", damping_n_m_s}}) {
    Range::non_negative(inf).check(key, v, out);
  }
  if (!(supply_pressure_pa > tank_pressure_pa)) {
    out.push_back({"supply_pressure_pa", fmt::format("supply pressure > tank pressure ({} Pa)", tank_pressure_pa),
                   fmt::format("{} Pa", supply_pressure_pa)});
  }
  if (passive_pressure_pa < tank_pressure_pa || passive_pressure_pa > supply_pressure_pa) {
    out.push_back({"passive_pressure_pa",
                   fmt::format("a pressure within [Pt, Ps] = [{}, {}] Pa", tank_pressure_pa, supply_pressure_pa),
                   fmt::format("{} Pa", passive_pressure_pa)});
  }
  return out;
}

void ReducedPlant::initial_state(std::span<double> x) const noexcept {
  x[0] = x0_.x_m;
  x[1] = x0_.v_mps;
  x[2] = x0_.p1_pa;
}

void ReducedPlant::state_scale(std::span<double> scale) const noexcept {
  // Our choice: 1 mm, 10 mm/s (about the valve's full-flow speed) and the supply pressure.
  scale[0] = 1e-3;
  scale[1] = 1e-2;
  scale[2] = p_.supply_pressure_pa;
}

void ReducedPlant::derivative(double t_s, std::span<const double> x, double u_v,
                              std::span<double> dxdt) const noexcept {
  conditioned_derivative(t_s, x, u_v, PlantCondition{}, dxdt);
}

void ReducedPlant::conditioned_derivative(double t_s, std::span<const double> x, double u_v, const PlantCondition& c,
                                          std::span<double> dxdt) const noexcept {
  const double J = p_.inertia_kg_m2;
  const double A = p_.piston_area_m2;
  const double L = p_.lever_arm_m;
  double torque = load_torque_nm(t_s);
  // Nominal: every condition term below leaves the arithmetic exactly the fault-free one.
  if (c.extra_load_torque_nm != 0.0) torque += c.extra_load_torque_nm;
  // eq. (7), first two rows.
  dxdt[0] = x[1];
  dxdt[1] = 2.0 * A * L * L / J * (x[2] - p_.passive_pressure_pa) - L / J * torque -
            p_.damping_n_m_s / J * x[1];
  // eq. (2), (5), (8): each of the two active chambers takes half the valve flow.
  const double h = (p_.initial_volume_m3 + A * x[0]) / p_.bulk_modulus_pa;
  const double q = valve_flow_m3_per_s(p_, u_v, x[2], conditioned_supply_pa(p_.supply_pressure_pa, c));
  dxdt[2] = (-A * x[1] - p_.leakage_m3_per_s_pa * c.leakage_factor * x[2] + 0.5 * q) / h;
}

Measurement ReducedPlant::measure(double t_s, std::span<const double> x) const noexcept {
  return {t_s, x[0], x[1], x[2], p_.passive_pressure_pa};
}

double ReducedPlant::load_torque_nm(double t_s) const noexcept {
  return load_lever_arm_m_ * load_force_n_.value(t_s);
}

bool ReducedPlant::diverged(std::span<const double> x, std::string_view& why) const noexcept {
  const double span = p_.supply_pressure_pa - p_.tank_pressure_pa;
  // "Far outside [Pt, Ps]": one full pressure span beyond either end. The model stays defined
  // there (see valve_flow_m3_per_s) but no longer describes oil.
  if (x[2] > p_.supply_pressure_pa + span || x[2] < p_.tank_pressure_pa - span) {
    why = "P1 far outside [Pt, Ps]";
    return true;
  }
  if (p_.initial_volume_m3 + p_.piston_area_m2 * x[0] <= 0.0) {
    why = "chamber volume V0 + A·x1 not positive";
    return true;
  }
  return false;
}

double ReducedPlant::holding_pressure_difference_pa(double torque_nm) const noexcept {
  return torque_nm / (2.0 * p_.piston_area_m2 * p_.lever_arm_m);
}

}  // namespace cats
