#include "cats/plant/rig.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cats {
namespace {

// Cylinders I..IV: which pair (0: I+IV, 1: II+III) and the sign of dxᵢ/dφ in eq. (1).
constexpr std::array<std::size_t, 4> kPair{0, 1, 1, 0};
constexpr std::array<double, 4> kSide{+1.0, -1.0, -1.0, +1.0};

// Turbulent orifice root sgn(Δp)·√|Δp|, laminar below dp_tr: Δp/(Δp² + dp_tr²)^¼ is smooth,
// tends to the turbulent law for |Δp| ≫ dp_tr and has the finite slope 1/√dp_tr at zero.
double root_reg(double dp, double dp_tr) noexcept { return dp / std::sqrt(std::sqrt(dp * dp + dp_tr * dp_tr)); }


}  // namespace

RigParams default_rig_params(const ReducedParams& t1, double load_lever_arm_m) {
  RigParams r;
  const double L = t1.lever_arm_m;
  const double l0 = r.geometry.mid_stroke_length_m;
  // I right/below (pushes up), II right/above, III left/below, IV left/above: I and IV extend
  // when φ grows, II and III retract; the set is point-symmetric (I↔IV, II↔III under 180°) and
  // mirror-symmetric (I↔III, II↔IV under x → −x).
  r.geometry.cylinders = {Strut{L, 0.0, L, -l0}, Strut{L, 0.0, L, l0}, Strut{-L, 0.0, -L, -l0},
                          Strut{-L, 0.0, -L, l0}};
  const double Ll = load_lever_arm_m;
  const double m0 = r.load_cylinders.mid_stroke_length_m;
  // Both load cylinders push the box towards −φ (the clockwise torque of counterclockwise cutting).
  r.load_cylinders.cylinders = {Strut{Ll, 0.0, Ll, m0}, Strut{-Ll, 0.0, -Ll, -m0}};
  r.cylinders.internal_leakage_m3_per_s_pa = t1.leakage_m3_per_s_pa;
  r.servo_valve.flow_gain_m3_per_s_v_sqrt_pa = t1.valve_gain_m3_per_s_v_sqrt_pa;
  return r;
}

void make_ideal(RigParams& p) noexcept {
  p.geometry.ideal = p.bearing.ideal = p.cylinders.ideal = p.seals.ideal = p.end_stops.ideal = true;
  p.circuit.ideal = p.servo_valve.ideal = p.oil.ideal = p.load_cylinders.ideal = p.sensors.ideal = true;
}

RigPlant::RigPlant(ReducedParams table1, RigParams rig, ReducedInitialState initial, Signal load_force_n,
                   double load_lever_arm_m)
    : p_(table1), r_(rig), x0_(initial), load_force_n_(std::move(load_force_n)), load_lever_arm_m_(load_lever_arm_m) {
  throw_if_invalid("rig plant ([plant] parameters)", p_.validate());
  throw_if_invalid("rig plant ([rig] parameters)", r_.validate(p_));
  const RigCylinders& c = r_.cylinders;
  const double pi = std::numbers::pi;
  cap_area_ = c.ideal ? p_.piston_area_m2 : pi / 4.0 * c.bore_m * c.bore_m;
  rod_area_ = c.ideal ? 0.0 : pi / 4.0 * (c.bore_m * c.bore_m - c.rod_m * c.rod_m);
  const RigOil& o = r_.oil;
  leak_factor_ = o.ideal ? 1.0 : std::exp(o.viscosity_temperature_coefficient_per_k * (o.temperature_c - o.reference_temperature_c));
  const RigCircuit& k = r_.circuit;
  k_dir_ = k.directional_rated_flow_m3_per_s / std::sqrt(k.directional_rated_pressure_drop_pa);
  k_relief_ = k.relief_rated_flow_m3_per_s / std::sqrt(k.relief_full_open_pressure_pa - p_.tank_pressure_pa);
  k_orifice_ = k.orifice_rated_flow_m3_per_s / std::sqrt(k.orifice_rated_pressure_drop_pa);
  k_drain_ = c.drain_rated_flow_m3_per_s / std::sqrt(c.drain_rated_pressure_drop_pa);
  // Mid-stroke is each cylinder's length at φ = 0, whatever pins a scenario gives.
  for (std::size_t i = 0; i < 4; ++i) mid_length_m_[i] = strut_length_m(r_.geometry.cylinders[i], 0.0);
}

double RigPlant::strut_length_m(const Strut& s, double phi) noexcept {
  const double c = std::cos(phi), sn = std::sin(phi);
  const double dx = s.box_x_m * c - s.box_y_m * sn - s.shield_x_m;
  const double dy = s.box_x_m * sn + s.box_y_m * c - s.shield_y_m;
  return std::hypot(dx, dy);
}

double RigPlant::strut_lever_m(const Strut& s, double phi) noexcept {
  const double c = std::cos(phi), sn = std::sin(phi);
  const double dx = s.box_x_m * c - s.box_y_m * sn - s.shield_x_m;
  const double dy = s.box_x_m * sn + s.box_y_m * c - s.shield_y_m;
  // dℓ/dφ = d·(R'b)/ℓ, R' the derivative of the rotation matrix.
  const double rx = -s.box_x_m * sn - s.box_y_m * c;
  const double ry = s.box_x_m * c - s.box_y_m * sn;
  return (dx * rx + dy * ry) / std::hypot(dx, dy);
}

double RigPlant::cylinder_displacement_m(std::size_t i, double phi) const noexcept {
  if (r_.geometry.ideal) return kSide[i] * p_.lever_arm_m * phi;  // eq. (1): x = Lφ
  return strut_length_m(r_.geometry.cylinders[i], phi) - mid_length_m_[i];
}

double RigPlant::bulk_modulus_pa(double p_pa) const noexcept { return bulk_modulus_pa(p_pa, r_.oil.air_fraction); }

double RigPlant::bulk_modulus_pa(double p_pa, double air_fraction) const noexcept {
  const RigOil& o = r_.oil;
  if (o.ideal) return p_.bulk_modulus_pa;
  // Oil with entrained air whose volume follows p·V^κ = const; below a tenth of an atmosphere
  // (cavitation, outside this model) the absolute pressure is clamped in this temporary.
  const double p_abs = std::max(p_pa + o.atmospheric_pressure_pa, 0.1 * o.atmospheric_pressure_pa);
  const double air = air_fraction * std::pow(o.atmospheric_pressure_pa / p_abs, 1.0 / o.polytropic_exponent);
  return o.bulk_modulus_pa / (1.0 + air * o.bulk_modulus_pa / (o.polytropic_exponent * p_abs));
}

bool RigPlant::pair_a_active(double t_s) const noexcept {
  const bool ccw = r_.circuit.rotation == Rotation::counterclockwise;
  const bool reversed = r_.circuit.reversal_time_s >= 0.0 && t_s >= r_.circuit.reversal_time_s;
  return ccw != reversed;
}

std::vector<double> RigPlant::breakpoints_s() const {
  const auto& k = r_.circuit;
  if (k.reversal_time_s < 0.0) return {};
  if (k.ideal || k.directional_transition_s <= 0.0) return {k.reversal_time_s};
  return {k.reversal_time_s, k.reversal_time_s + k.directional_transition_s};
}

double RigPlant::direction_sign(double t_s) const noexcept { return pair_a_active(t_s) ? 1.0 : -1.0; }

double RigPlant::directional_position(double t_s) const noexcept {
  const RigCircuit& k = r_.circuit;
  const double d0 = k.rotation == Rotation::counterclockwise ? 0.0 : 1.0;
  if (k.reversal_time_s < 0.0 || t_s < k.reversal_time_s) return d0;
  if (k.ideal || k.directional_transition_s <= 0.0) return 1.0 - d0;
  const double f = std::min((t_s - k.reversal_time_s) / k.directional_transition_s, 1.0);
  return d0 + (1.0 - 2.0 * d0) * f;
}

double RigPlant::load_torque_nm(double t_s) const noexcept {
  return direction_sign(t_s) * load_lever_arm_m_ * load_force_n_.value(t_s);
}

unsigned RigPlant::supported_conditions() const noexcept {
  unsigned bits = kConditionSupply | kConditionLeakage | kConditionLoad;
  if (!r_.oil.ideal) bits |= kConditionAir;
  if (!r_.circuit.ideal) bits |= kConditionRelief;
  if (!r_.servo_valve.ideal) bits |= kConditionSpoolBandwidth;
  return bits;
}

double RigPlant::conditioned_load_torque_nm(double t_s, const PlantCondition& c) const noexcept {
  return c.extra_load_torque_nm != 0.0 ? load_torque_nm(t_s) + direction_sign(t_s) * c.extra_load_torque_nm : load_torque_nm(t_s);
}

std::array<bool, kRigNodes> RigPlant::frozen_nodes(double t_s) const noexcept {
  std::array<bool, kRigNodes> frozen{};
  const bool ideal_circuit = r_.circuit.ideal;
  frozen[pair_a_active(t_s) ? cap_b : cap_a] = ideal_circuit;  // the passive pair
  frozen[valve_line] = frozen[low_line] = ideal_circuit;
  frozen[rod_a] = frozen[rod_b] = r_.cylinders.ideal;
  return frozen;
}

std::array<double, kRigNodes> RigPlant::chamber_volumes_m3(const std::array<double, 4>& displacement_m) const noexcept {
  std::array<double, kRigNodes> volume{};
  const RigCylinders& cyl = r_.cylinders;
  const double half = cyl.stroke_m / 2.0;
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t cap = kPair[i] == 0 ? cap_a : cap_b;
    const std::size_t rod = kPair[i] == 0 ? rod_a : rod_b;
    const double xi = displacement_m[i];
    if (cyl.ideal) {
      volume[cap] += p_.initial_volume_m3 + cap_area_ * xi;  // eq. (2): V0 + A·x
    } else {
      volume[cap] += cyl.cap_dead_volume_m3 + cyl.cap_hose_volume_m3 + cap_area_ * (half + xi);
      volume[rod] += cyl.rod_dead_volume_m3 + cyl.rod_hose_volume_m3 + rod_area_ * (half - xi);
    }
  }
  if (!r_.circuit.ideal) {
    volume[valve_line] = r_.circuit.valve_line_volume_m3;
    volume[low_line] = r_.circuit.low_pressure_line_volume_m3;
  }
  return volume;
}

RigTerms RigPlant::terms(double t_s, std::span<const double> x, double u_v, const PlantCondition& c) const noexcept {
  RigTerms k{};
  const RigCylinders& cyl = r_.cylinders;
  const RigCircuit& cir = r_.circuit;
  const double phi = x[0], omega = x[1];
  const bool a_active = pair_a_active(t_s);
  const std::size_t active = a_active ? cap_a : cap_b;
  const std::size_t passive = a_active ? cap_b : cap_a;
  const double pt = p_.tank_pressure_pa, ps = conditioned_supply_pa(p_.supply_pressure_pa, c);

  // Node pressures as the physics sees them. Ideal circuit: the passive pair is exactly P2.
  std::array<double, kRigNodes> p{x[2], x[3], x[4], x[5], x[6], x[7]};
  if (cir.ideal) p[passive] = p_.passive_pressure_pa;
  k.frozen = frozen_nodes(t_s);
  const double air = c.air_fraction >= 0.0 ? c.air_fraction : r_.oil.air_fraction;
  for (std::size_t n = 0; n < kRigNodes; ++n) k.bulk_modulus_pa[n] = bulk_modulus_pa(p[n], air);

  // Cylinders: kinematics, chamber volumes, leakage, forces.
  const double half = cyl.stroke_m / 2.0;
  const double leak_in = (cyl.ideal ? p_.leakage_m3_per_s_pa : cyl.internal_leakage_m3_per_s_pa) * leak_factor_ * c.leakage_factor;
  const double leak_out = cyl.external_leakage_m3_per_s_pa * leak_factor_;
  const double A = cap_area_, Ar = rod_area_;
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t cap = kPair[i] == 0 ? cap_a : cap_b;
    const std::size_t rod = kPair[i] == 0 ? rod_a : rod_b;
    const double xi = cylinder_displacement_m(i, phi);
    const double lever = r_.geometry.ideal ? kSide[i] * p_.lever_arm_m : strut_lever_m(r_.geometry.cylinders[i], phi);
    const double vi = lever * omega;
    k.x_m[i] = xi;
    k.v_mps[i] = vi;
    k.lever_m[i] = lever;
    double f = 0.0;
    if (cyl.ideal) {
      // eq. (2): leakage Ct·P to tank (the volume V0 + A·x: chamber_volumes_m3).
      k.volume_rate_m3_per_s[cap] += A * vi;
      k.inflow_m3_per_s[cap] -= leak_in * p[cap];
      k.boundary_inflow_m3_per_s -= leak_in * p[cap];
      f = p[cap] * A;
    } else {
      k.volume_rate_m3_per_s[cap] += A * vi;
      k.volume_rate_m3_per_s[rod] -= Ar * vi;
      const double q_int = leak_in * (p[cap] - p[rod]);
      k.inflow_m3_per_s[cap] -= q_int;
      const double q_out = leak_out * (p[rod] - pt) + k_drain_ * root_reg(p[rod] - pt, cir.laminar_transition_pa);
      k.inflow_m3_per_s[rod] += q_int - q_out;
      k.boundary_inflow_m3_per_s -= q_out;
      f = p[cap] * A - p[rod] * Ar;
    }
    if (!r_.seals.ideal) {
      const RigSeals& s = r_.seals;
      const double vs = vi / s.stribeck_velocity_mps;
      f -= (s.coulomb_n + (s.static_n - s.coulomb_n) * std::exp(-vs * vs)) * std::tanh(vi / s.regularization_velocity_mps) +
           s.viscous_n_s_per_m * vi;
    }
    if (!r_.end_stops.ideal) {
      const RigEndStops& e = r_.end_stops;
      // Contact only pushes, never pulls: clamp the spring-damper force at zero.
      if (xi > half) f -= std::max(e.stiffness_n_per_m * (xi - half) + e.damping_n_s_per_m * vi, 0.0);
      if (xi < -half) f += std::max(e.stiffness_n_per_m * (-half - xi) - e.damping_n_s_per_m * vi, 0.0);
    }
    k.force_n[i] = f;
  }
  k.volume_m3 = chamber_volumes_m3(k.x_m);

  // Servo valve, port B (eq. 3; port A is plugged, as eq. 5 uses port B only).
  const double p_port = cir.ideal ? p[active] : p[valve_line];
  const RigServoValve& sv = r_.servo_valve;
  if (sv.ideal) {
    k.servo_flow_m3_per_s = valve_flow_m3_per_s(p_, u_v, p_port, ps);
  } else {
    const double xs = std::clamp(x[8], -sv.spool_limit_v, sv.spool_limit_v);
    const double open_pb = std::max(xs - sv.overlap_v, 0.0) + sv.null_leakage_v;
    const double open_bt = std::max(-xs - sv.overlap_v, 0.0) + sv.null_leakage_v;
    k.servo_flow_m3_per_s = sv.flow_gain_m3_per_s_v_sqrt_pa * (open_pb * root_reg(ps - p_port, sv.laminar_transition_pa) -
                                                               open_bt * root_reg(p_port - pt, sv.laminar_transition_pa));
  }

  // Circuit of Fig 2.
  k.boundary_inflow_m3_per_s += k.servo_flow_m3_per_s;
  if (cir.ideal) {
    k.inflow_m3_per_s[active] += k.servo_flow_m3_per_s;
    k.directional_position = a_active ? 0.0 : 1.0;
  } else {
    const double d = directional_position(t_s);
    k.directional_position = d;
    const double dp_tr = cir.laminar_transition_pa;
    const double q_av = k_dir_ * (1.0 - d) * root_reg(p[valve_line] - p[cap_a], dp_tr);
    const double q_bv = k_dir_ * d * root_reg(p[valve_line] - p[cap_b], dp_tr);
    const double q_al = k_dir_ * d * root_reg(p[low_line] - p[cap_a], dp_tr);
    const double q_bl = k_dir_ * (1.0 - d) * root_reg(p[low_line] - p[cap_b], dp_tr);
    const double q_orifice = k_orifice_ * root_reg(ps - p[low_line], dp_tr);
    const double span = cir.relief_full_open_pressure_pa - cir.relief_cracking_pressure_pa;
    const double opening = c.relief == ReliefState::stuck_open     ? 1.0
                           : c.relief == ReliefState::stuck_closed ? 0.0
                                                                   : std::clamp((p[low_line] - cir.relief_cracking_pressure_pa) / span, 0.0, 1.0);
    k.relief_flow_m3_per_s = k_relief_ * opening * root_reg(p[low_line] - pt, dp_tr);
    k.boundary_inflow_m3_per_s += q_orifice - k.relief_flow_m3_per_s;
    k.inflow_m3_per_s[valve_line] += k.servo_flow_m3_per_s - q_av - q_bv;
    k.inflow_m3_per_s[low_line] += q_orifice - k.relief_flow_m3_per_s - q_al - q_bl;
    k.inflow_m3_per_s[cap_a] += q_av + q_al;
    k.inflow_m3_per_s[cap_b] += q_bv + q_bl;
  }

  // Load cylinders and bearing.
  const double force = direction_sign(t_s) * load_force_n_.value(t_s);
  if (r_.load_cylinders.ideal) {
    k.load_torque_nm = -load_lever_arm_m_ * force;
  } else {
    for (const Strut& s : r_.load_cylinders.cylinders) k.load_torque_nm += 0.5 * force * strut_lever_m(s, phi);
  }
  // A load fault's torque acts on the box directly, in the sense of the design load.
  if (c.extra_load_torque_nm != 0.0) k.load_torque_nm -= direction_sign(t_s) * c.extra_load_torque_nm;
  const RigBearing& b = r_.bearing;
  k.bearing_torque_nm = b.ideal ? p_.damping_n_m_s * omega
                                : b.viscous_n_m_s * omega + b.coulomb_nm * std::tanh(omega / b.regularization_rad_s);
  return k;
}

void RigPlant::derivative(double t_s, std::span<const double> x, double u_v, std::span<double> dxdt) const noexcept {
  conditioned_derivative(t_s, x, u_v, PlantCondition{}, dxdt);
}

void RigPlant::conditioned_derivative(double t_s, std::span<const double> x, double u_v, const PlantCondition& c,
                                      std::span<double> dxdt) const noexcept {
  const RigTerms k = terms(t_s, x, u_v, c);
  double torque = k.load_torque_nm - k.bearing_torque_nm;
  for (std::size_t i = 0; i < 4; ++i) torque += k.lever_m[i] * k.force_n[i];
  dxdt[0] = x[1];
  dxdt[1] = torque / p_.inertia_kg_m2;
  for (std::size_t n = 0; n < kRigNodes; ++n) {
    dxdt[2 + n] = k.frozen[n] ? 0.0
                              : k.bulk_modulus_pa[n] / k.volume_m3[n] * (k.inflow_m3_per_s[n] - k.volume_rate_m3_per_s[n]);
  }
  const RigServoValve& sv = r_.servo_valve;
  if (sv.ideal) {
    dxdt[8] = dxdt[9] = 0.0;
  } else {
    const double wn = 2.0 * std::numbers::pi * sv.natural_frequency_hz * c.spool_bandwidth_factor;
    dxdt[8] = x[9];
    dxdt[9] = wn * wn * (u_v - x[8]) - 2.0 * sv.damping_ratio * wn * x[9];
  }
}

void RigPlant::initial_state(std::span<double> x) const noexcept {
  const bool a = pair_a_active(0.0);
  const double s = a ? 1.0 : -1.0;
  x[0] = s * x0_.x_m / p_.lever_arm_m;
  x[1] = s * x0_.v_mps / p_.lever_arm_m;
  x[2] = a ? x0_.p1_pa : p_.passive_pressure_pa;
  x[3] = a ? p_.passive_pressure_pa : x0_.p1_pa;
  x[4] = x[5] = p_.tank_pressure_pa;
  x[6] = x0_.p1_pa;
  x[7] = p_.passive_pressure_pa;
  x[8] = x[9] = 0.0;
}

void RigPlant::state_scale(std::span<double> scale) const noexcept {
  // As the reduced plant's: 1 mm and 10 mm/s at the cylinder, the supply pressure; the spool
  // at full travel and full travel per natural period.
  const double L = p_.lever_arm_m;
  scale[0] = 1e-3 / L;
  scale[1] = 1e-2 / L;
  for (std::size_t n = 2; n < 8; ++n) scale[n] = p_.supply_pressure_pa;
  scale[8] = r_.servo_valve.spool_limit_v;
  scale[9] = r_.servo_valve.spool_limit_v * 2.0 * std::numbers::pi * r_.servo_valve.natural_frequency_hz;
}

Measurement RigPlant::measure(double t_s, std::span<const double> x) const noexcept {
  const RigSensors& s = r_.sensors;
  const bool a = pair_a_active(t_s);
  const double phi = x[0], omega = x[1];
  auto quantize = [](double v, double q) { return q > 0.0 ? q * std::round(v / q) : v; };
  double x1 = cylinder_displacement_m(0, phi), x2 = cylinder_displacement_m(1, phi);
  const double l1 = r_.geometry.ideal ? p_.lever_arm_m : strut_lever_m(r_.geometry.cylinders[0], phi);
  const double l2 = r_.geometry.ideal ? -p_.lever_arm_m : strut_lever_m(r_.geometry.cylinders[1], phi);
  double pa = x[2], pb = x[3];
  if (r_.circuit.ideal) (a ? pb : pa) = p_.passive_pressure_pa;
  if (!s.ideal) {
    x1 = quantize(x1 + s.displacement_offset_i_m, s.displacement_resolution_m);
    x2 = quantize(x2 + s.displacement_offset_ii_m, s.displacement_resolution_m);
    pa = quantize(pa + s.pressure_offset_a_pa, s.pressure_resolution_pa);
    pb = quantize(pb + s.pressure_offset_b_pa, s.pressure_resolution_pa);
  }
  // The controlled displacement: half the difference of the two sensors, active minus passive.
  const double sign = a ? 1.0 : -1.0;
  const double xm = sign * 0.5 * (x1 - x2);
  const double vm = sign * 0.5 * (l1 - l2) * omega;
  return {t_s, xm, vm, a ? pa : pb, a ? pb : pa};
}

bool RigPlant::diverged(std::span<const double> x, std::string_view& why) const noexcept {
  const double span = p_.supply_pressure_pa - p_.tank_pressure_pa;
  for (std::size_t n = 2; n < 8; ++n) {
    if (x[n] > p_.supply_pressure_pa + span || x[n] < p_.tank_pressure_pa - span) {
      why = "a node pressure far outside [Pt, Ps]";
      return true;
    }
  }
  // Only the volumes of terms(0, x, 0): the whole terms() per step was a tenth of a rig run.
  const std::array<bool, kRigNodes> frozen = frozen_nodes(0.0);
  std::array<double, 4> displacement_m{};
  for (std::size_t i = 0; i < 4; ++i) displacement_m[i] = cylinder_displacement_m(i, x[0]);
  const std::array<double, kRigNodes> volume_m3 = chamber_volumes_m3(displacement_m);
  for (std::size_t n = 0; n < kRigNodes; ++n) {
    if (!frozen[n] && !(volume_m3[n] > 0.0)) {
      why = "a chamber volume not positive";
      return true;
    }
  }
  return false;
}

}  // namespace cats
