#pragma once
// The virtual test rig: a high-fidelity CATS plant in place of the paper's AMESim model
// (section 4, Fig 2, Fig 4). One rotational degree of freedom (the drive box roll angle φ),
// four torque cylinders I–IV in two diagonal pairs, the circuit of Fig 2, a second-order servo
// valve, pressure-dependent oil and two load cylinders. See docs/rig.md for every equation.
//
//   J·ω̇ = Σᵢ ℓᵢ'(φ)·Fᵢ + Σₖ ℓₖ'(φ)·F_load,k − T_bearing(ω)          drive box, φ̇ = ω
//   Fᵢ  = p_cap·A − p_rod·A_r − F_seal(vᵢ) − F_stop(xᵢ, vᵢ),  xᵢ = ℓᵢ(φ) − ℓ_mid,  vᵢ = ℓᵢ'(φ)·ω
//   ṗₙ  = β(pₙ)/Vₙ · (Σ Q_in,n − V̇ₙ)                                    every hydraulic node n
//   ẍ_s = ωₙ²·(u − x_s) − 2ζωₙ·ẋ_s                                      servo spool (volts)
//
// Each component has an `ideal` switch. With all of them ideal the rig is eq. (7) exactly:
// xᵢ = ±Lφ, the passive pair held at P2, the valve static with Table 1's kq·kv, constant βe, no
// friction, no stops, no rod side. Values marked "ours" below are assumptions (docs/rig.md says
// where each came from); everything else is the paper's.
#include <array>
#include <string_view>
#include <vector>

#include "cats/plant/plant.hpp"
#include "cats/plant/reduced.hpp"
#include "cats/signal.hpp"

namespace cats {

// Pin positions of a strut: box pin (rotates with φ about the drive box centre) and shield pin
// (fixed), in the plane of Fig 2, x to the right, y up, m. φ > 0 is counterclockwise.
struct Strut {
  double box_x_m = 0.0, box_y_m = 0.0;
  double shield_x_m = 0.0, shield_y_m = 0.0;
};

struct RigGeometry {
  bool ideal = false;  // ideal: xᵢ = sᵢ·L·φ with s = +1 for I, IV and −1 for II, III (eq. 1)
  // I right/below, II right/above, III left/below, IV left/above the box pins at (±L, 0).
  // Set by default_rig_params from Table 1's L and mid_stroke_length_m.
  std::array<Strut, 4> cylinders{};
  double mid_stroke_length_m = 1.2;  // pin-to-pin length at mid-stroke (ours: 1.2 m for a 400 mm stroke)
};

struct RigBearing {
  bool ideal = false;              // ideal: T = B·ω with Table 1's B ([plant] damping_n_m_s)
  double viscous_n_m_s = 1e5;      // ours
  double coulomb_nm = 5e4;         // ours: 1 % of the eq. (28) peak load torque 5 MN·m
  double regularization_rad_s = 1e-5;  // tanh width of the Coulomb term (ours)
};

struct RigCylinders {
  bool ideal = false;  // ideal: Table 1 A and V0 + A·x, leakage Ct·p to tank, no rod side
  double bore_m = 0.6;             // section 4
  double rod_m = 0.52;             // section 4
  double stroke_m = 0.4;           // section 4; x = 0 is mid-stroke
  double cap_dead_volume_m3 = 1e-3;    // ours, per cylinder
  double cap_hose_volume_m3 = 3e-3;    // ours, per cylinder (≈ 6 m of DN25 hose)
  double rod_dead_volume_m3 = 1e-3;    // ours
  double rod_hose_volume_m3 = 1e-3;    // ours
  double internal_leakage_m3_per_s_pa = 1e-14;  // cap → rod, Table 1's Ct
  double external_leakage_m3_per_s_pa = 1e-15;  // rod → outside (ours)
  double drain_rated_flow_m3_per_s = 3.33e-3;   // rod side to tank: 200 l/min ...
  double drain_rated_pressure_drop_pa = 2e5;    // ... at 2 bar (ours)
};

struct RigSeals {
  bool ideal = false;  // ideal: no seal friction
  double static_n = 15e3;            // ours (≈ 0.2 % of the 7 MN a cylinder can push)
  double coulomb_n = 10e3;           // ours
  double viscous_n_s_per_m = 1e5;    // ours
  double stribeck_velocity_mps = 5e-3;     // ours
  double regularization_velocity_mps = 1e-4;  // tanh width (ours)
};

struct RigEndStops {
  bool ideal = false;  // ideal: no stops (eq. 7 has none)
  double stiffness_n_per_m = 1e9;    // ours (steel on steel, cushioned)
  double damping_n_s_per_m = 1e6;    // ours
};

enum class Rotation { counterclockwise, clockwise };

struct RigCircuit {
  bool ideal = false;  // ideal: servo flow straight into the active pair, passive pair exactly P2
  Rotation rotation = Rotation::counterclockwise;  // cutterhead sense of rotation at t = 0
  double reversal_time_s = -1.0;   // cutterhead reverses here (< 0: never)
  double directional_transition_s = 0.05;  // ours: a solenoid directional valve, 30–80 ms
  double directional_rated_flow_m3_per_s = 1e-2;  // 600 l/min ...
  double directional_rated_pressure_drop_pa = 5e5; // ... at 5 bar (ours, NG25 class)
  double relief_cracking_pressure_pa = 4.8e5;      // ours, around the paper's 5 bar
  double relief_full_open_pressure_pa = 5.5e5;     // ours
  double relief_rated_flow_m3_per_s = 1.667e-3;    // 100 l/min at full opening (ours)
  double orifice_rated_flow_m3_per_s = 5e-4;       // fixed orifice, supply → passive line: 30 l/min ...
  double orifice_rated_pressure_drop_pa = 2.45e7;  // ... from Ps to 5 bar (ours)
  double valve_line_volume_m3 = 2e-3;              // servo port B to directional valve (ours)
  double low_pressure_line_volume_m3 = 1e-3;       // orifice/relief line (ours)
  double laminar_transition_pa = 5e4;  // below it the orifices of the circuit turn laminar (ours)
};

struct RigServoValve {
  bool ideal = false;  // ideal: x_s = u, zero lap, no leakage: eq. (3)–(6) with Table 1's kq·kv
  // Per metering edge: Q = K·opening_v·√Δp. Default Table 1's kq·kv; catalog 4WRPH6C4B40L:
  // 40 l/min at 35 bar per edge and 10 V, K = 3.563e-8.
  double flow_gain_m3_per_s_v_sqrt_pa = 1.43e-7;
  double natural_frequency_hz = 100.0;  // ours (the assumed default)
  double damping_ratio = 0.7;           // ours
  double overlap_v = 0.0;               // ours: zero lap
  double null_leakage_v = 0.02;         // ours: equivalent opening of each edge at null
  double spool_limit_v = 10.0;          // spool travel in command volts (±10 V input, section 4)
  double laminar_transition_pa = 5e4;   // ours
};

struct RigOil {
  bool ideal = false;  // ideal: Table 1's βe, leakage as given
  double bulk_modulus_pa = 1.5e9;       // air-free mineral oil (ours, ISO VG 46 handbooks)
  double air_fraction = 0.002;          // entrained air by volume at atmospheric pressure (ours)
  double polytropic_exponent = 1.4;     // air, adiabatic (ours)
  double atmospheric_pressure_pa = 101325.0;
  double temperature_c = 50.0;          // running temperature (ours)
  double reference_temperature_c = 40.0;  // where the leakage coefficients hold (ours)
  double viscosity_temperature_coefficient_per_k = 0.035;  // ν = ν_ref·e^(−c·(T − T_ref)) (ours)
};

struct RigLoadCylinders {
  bool ideal = false;  // ideal: T = L_load·F exactly
  // Each pushes with F/2 along its axis (a couple). Set by default_rig_params from L_load.
  std::array<Strut, 2> cylinders{};
  double mid_stroke_length_m = 1.5;  // ours
};

struct RigSensors {
  bool ideal = false;  // ideal: exact
  double displacement_resolution_m = 1e-6;   // ours (magnetostrictive sensor)
  double displacement_offset_i_m = 0.0;
  double displacement_offset_ii_m = 0.0;
  // 0: an analog transmitter (ours). A resolution here quantizes a continuous signal; with dobapc
  // in continuous mode that makes u chatter (docs/rig.md, measured).
  double pressure_resolution_pa = 0.0;
  double pressure_offset_a_pa = 0.0;          // sensor on the I+IV line
  double pressure_offset_b_pa = 0.0;          // sensor on the II+III line
};

struct RigParams {
  // Every problem (key as in [rig], e.g. "cylinders.rod_m"; expected; got): each value within
  // its [rig] range (docs/rig.md), rod < bore, a chamber volume on each side, pins apart, the
  // relief valve opening above its cracking pressure and table1's tank pressure, air fraction
  // < 1. Empty when valid. RigPlant's constructor throws for any.
  [[nodiscard]] std::vector<ParamProblem> validate(const ReducedParams& table1) const;

  RigGeometry geometry;
  RigBearing bearing;
  RigCylinders cylinders;
  RigSeals seals;
  RigEndStops end_stops;
  RigCircuit circuit;
  RigServoValve servo_valve;
  RigOil oil;
  RigLoadCylinders load_cylinders;
  RigSensors sensors;
};

// The rig's defaults for a Table 1 plant (pin positions from L and L_load).
[[nodiscard]] RigParams default_rig_params(const ReducedParams& table1, double load_lever_arm_m);
// Every component switched to its ideal form.
void make_ideal(RigParams& p) noexcept;

// Hydraulic nodes of the rig.
enum RigNode : std::size_t { cap_a, cap_b, rod_a, rod_b, valve_line, low_line, kRigNodes };

// Everything the right-hand side computes at one (t, x, u), for logging and tests.
struct RigTerms {
  std::array<double, 4> x_m{};      // piston displacement from mid-stroke, I..IV
  std::array<double, 4> v_mps{};
  std::array<double, 4> lever_m{};  // dℓᵢ/dφ
  std::array<double, 4> force_n{};  // net extending force on each piston rod
  std::array<double, kRigNodes> volume_m3{};
  std::array<double, kRigNodes> volume_rate_m3_per_s{};
  std::array<double, kRigNodes> inflow_m3_per_s{};  // net oil flow into the node
  std::array<double, kRigNodes> bulk_modulus_pa{};
  std::array<bool, kRigNodes> frozen{};  // node held at its initial pressure (ideal forms)
  double servo_flow_m3_per_s = 0.0;      // out of port B
  // Net flow into the circuit across its boundary (from supply, to tank, leaking out), summed
  // apart from the node balances: Σ inflow_m3_per_s must equal it (internal flows cancel).
  double boundary_inflow_m3_per_s = 0.0;
  double relief_flow_m3_per_s = 0.0;
  double load_torque_nm = 0.0;           // applied by the load cylinders (and a load fault) to the box, + counterclockwise
  double bearing_torque_nm = 0.0;
  double directional_position = 0.0;     // 0: left way (I+IV active), 1: right way
};

class RigPlant final : public Plant {
 public:
  static constexpr std::size_t kStates = 10;
  static constexpr std::array<std::string_view, kStates> kStateNames{
      "phi_rad", "omega_rad_s", "p_cap_a_pa", "p_cap_b_pa", "p_rod_a_pa",
      "p_rod_b_pa", "p_valve_line_pa", "p_low_line_pa", "spool_v", "spool_rate_v_s"};

  RigPlant(ReducedParams table1, RigParams rig, ReducedInitialState initial, Signal load_force_n,
           double load_lever_arm_m);

  [[nodiscard]] std::size_t state_size() const noexcept override { return kStates; }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override { return kStateNames; }
  void initial_state(std::span<double> x) const noexcept override;
  void state_scale(std::span<double> scale) const noexcept override;
  void derivative(double t_s, std::span<const double> x, double u_v,
                  std::span<double> dxdt) const noexcept override;
  // Every condition of PlantCondition where the physics is in use: supply sag (servo valve and
  // the orifice to the passive line), internal leakage, extra load torque; entrained air unless
  // [rig.oil] is ideal, the passive side's relief valve unless [rig.circuit] is, spool bandwidth
  // unless [rig.servo_valve] is.
  void conditioned_derivative(double t_s, std::span<const double> x, double u_v, const PlantCondition& c,
                              std::span<double> dxdt) const noexcept override;
  [[nodiscard]] unsigned supported_conditions() const noexcept override;
  [[nodiscard]] Measurement measure(double t_s, std::span<const double> x) const noexcept override;
  // Nominal (φ = 0) load torque L_load·F(t), signed by the sense of rotation.
  [[nodiscard]] double load_torque_nm(double t_s) const noexcept override;
  // With a load fault's torque, signed like the design load's by the sense of rotation.
  [[nodiscard]] double conditioned_load_torque_nm(double t_s, const PlantCondition& c) const noexcept override;
  [[nodiscard]] bool diverged(std::span<const double> x, std::string_view& why) const noexcept override;

  [[nodiscard]] RigTerms terms(double t_s, std::span<const double> x, double u_v,
                               const PlantCondition& c = PlantCondition{}) const noexcept;

  // Pin-to-pin length ℓ(φ) and lever dℓ/dφ of a strut.
  [[nodiscard]] static double strut_length_m(const Strut& s, double phi_rad) noexcept;
  [[nodiscard]] static double strut_lever_m(const Strut& s, double phi_rad) noexcept;
  // Cylinder i's displacement from mid-stroke at φ (ideal or real geometry).
  [[nodiscard]] double cylinder_displacement_m(std::size_t i, double phi_rad) const noexcept;
  // β(p) of the oil model in use (gauge pressure); the second with air fraction air (at 1 atm)
  // in place of [rig.oil] air_fraction.
  [[nodiscard]] double bulk_modulus_pa(double p_pa) const noexcept;
  [[nodiscard]] double bulk_modulus_pa(double p_pa, double air_fraction) const noexcept;
  // Which nodes are held at their initial pressure at t (the ideal forms), and the chamber and
  // line volumes at the cylinders' displacements from mid-stroke, as terms() has them.
  [[nodiscard]] std::array<bool, kRigNodes> frozen_nodes(double t_s) const noexcept;
  [[nodiscard]] std::array<double, kRigNodes> chamber_volumes_m3(const std::array<double, 4>& displacement_m) const noexcept;
  // True when pair I+IV is the active one at t (the directional valve's command).
  [[nodiscard]] bool pair_a_active(double t_s) const noexcept;
  // The reversal and the end of the directional valve's transition.
  [[nodiscard]] std::vector<double> breakpoints_s() const override;
  // Hose volumes, relief valve and seals: stiff ("auto" runs it with cvode).
  [[nodiscard]] bool stiff() const noexcept override { return true; }
  // Cap-side piston area in use.
  [[nodiscard]] double cap_area_m2() const noexcept { return cap_area_; }

  [[nodiscard]] const RigParams& params() const noexcept { return r_; }
  [[nodiscard]] const ReducedParams& table1() const noexcept { return p_; }

 // The directional valve's spool at t: 0 left way (I+IV active), 1 right way.
  [[nodiscard]] double directional_position(double t_s) const noexcept;

 private:
  [[nodiscard]] double direction_sign(double t_s) const noexcept;

  ReducedParams p_;
  RigParams r_;
  ReducedInitialState x0_;
  Signal load_force_n_;
  double load_lever_arm_m_;
  // Derived once.
  double cap_area_ = 0.0, rod_area_ = 0.0, leak_factor_ = 1.0;
  std::array<double, 4> mid_length_m_{};  // ℓᵢ(0): the cylinders sit at mid-stroke when φ = 0
  double k_dir_ = 0.0, k_relief_ = 0.0, k_orifice_ = 0.0, k_drain_ = 0.0;
};

}  // namespace cats
