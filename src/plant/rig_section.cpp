// The rig's registry entry: its [rig] section's parser (docs/rig.md lists every key) and
// RigParams::validate(), which share one table of keys and ranges per component.
#include <cmath>
#include <string_view>

#include <fmt/format.h>

#include "cats/plant/rig.hpp"
#include "cats/registry.hpp"
#include "cats/scenario/scenario.hpp"
#include "entries.hpp"
#include "../scenario/plausible.hpp"

namespace cats {
namespace {

using detail::kMaxPressure_pa;
using detail::kOneBar_pa;

// Ranges shared by several keys (docs/rig.md): volumes up to 10 m³, flows up to 10 m³/s (600 000
// l/min), pressures up to 10 kbar, temperatures of a running oil, -60 to 200 °C.
constexpr Range kVolume = Range::non_negative(10.0);
constexpr Range kFlow = Range::positive(10.0);
constexpr Range kPressure = Range::positive(kMaxPressure_pa);
constexpr Range kTemperature = Range::closed(-60.0, 200.0);
constexpr Range kPin = Range::symmetric(100.0);

// Rexroth 4WRPH6C4B40L (section 4): 40 l/min at 35 bar per control edge at the full 10 V.
constexpr double kCatalogRatedFlow_m3_per_s = 40.0 / 60000.0;
constexpr double kCatalogRatedDrop_pa = 35e5;
constexpr double kCatalogRatedCommand_v = 10.0;

// One number of a component: its key in [rig.<component>], its field, its range and its doc.
template <class S>
struct Field {
  const char* key;
  double S::*field;
  Range range;
  KeyDoc doc;
};

constexpr Field<RigGeometry> kGeometry[] = {
    {"mid_stroke_length_m", &RigGeometry::mid_stroke_length_m, Range::closed(1e-2, 100.0), {"pin-to-pin length at mid-stroke (ours); sets the default shield pins"}},
};
constexpr Field<RigBearing> kBearing[] = {
    {"viscous_n_m_s", &RigBearing::viscous_n_m_s, Range::non_negative(1e12), {"viscous bearing friction (ours)"}},
    {"coulomb_nm", &RigBearing::coulomb_nm, Range::non_negative(1e10), {"Coulomb bearing friction (ours: 1 % of eq. 28's peak)"}},
    {"regularization_rad_s", &RigBearing::regularization_rad_s, Range::positive(1.0), {"tanh width of the Coulomb term (ours)"}},
};
constexpr Field<RigCylinders> kCylinders[] = {
    {"bore_m", &RigCylinders::bore_m, Range::positive(10.0), {"piston bore, section 4"}},
    {"rod_m", &RigCylinders::rod_m, Range::positive(10.0), {"rod diameter, section 4 (< bore_m)"}},
    {"stroke_m", &RigCylinders::stroke_m, Range::positive(100.0), {"stroke, section 4; x = 0 is mid-stroke"}},
    {"cap_dead_volume_m3", &RigCylinders::cap_dead_volume_m3, kVolume, {"cap side dead volume per cylinder (ours)"}},
    {"cap_hose_volume_m3", &RigCylinders::cap_hose_volume_m3, kVolume, {"cap side hose volume per cylinder (ours)"}},
    {"rod_dead_volume_m3", &RigCylinders::rod_dead_volume_m3, kVolume, {"rod side dead volume per cylinder (ours)"}},
    {"rod_hose_volume_m3", &RigCylinders::rod_hose_volume_m3, kVolume, {"rod side hose volume per cylinder (ours)"}},
    {"internal_leakage_m3_per_s_pa", &RigCylinders::internal_leakage_m3_per_s_pa, Range::non_negative(1e-6), {"cap → rod leakage; default Table 1's Ct"}},
    {"external_leakage_m3_per_s_pa", &RigCylinders::external_leakage_m3_per_s_pa, Range::non_negative(1e-6), {"rod → outside leakage (ours)"}},
    {"drain_rated_flow_m3_per_s", &RigCylinders::drain_rated_flow_m3_per_s, kFlow, {"rod side to tank: rated flow (ours)"}},
    {"drain_rated_pressure_drop_pa", &RigCylinders::drain_rated_pressure_drop_pa, kPressure, {"rod side to tank: at this drop (ours)"}},
};
constexpr Field<RigSeals> kSeals[] = {
    {"static_n", &RigSeals::static_n, Range::non_negative(1e9), {"static seal friction (ours)"}},
    {"coulomb_n", &RigSeals::coulomb_n, Range::non_negative(1e9), {"Coulomb seal friction (ours)"}},
    {"viscous_n_s_per_m", &RigSeals::viscous_n_s_per_m, Range::non_negative(1e12), {"viscous seal friction (ours)"}},
    {"stribeck_velocity_mps", &RigSeals::stribeck_velocity_mps, Range::positive(10.0), {"Stribeck velocity (ours)"}},
    {"regularization_velocity_mps", &RigSeals::regularization_velocity_mps, Range::positive(1.0), {"tanh width (ours)"}},
};
constexpr Field<RigEndStops> kEndStops[] = {
    {"stiffness_n_per_m", &RigEndStops::stiffness_n_per_m, Range::positive(1e13), {"end stop stiffness (ours)"}},
    {"damping_n_s_per_m", &RigEndStops::damping_n_s_per_m, Range::non_negative(1e12), {"end stop damping (ours)"}},
};
constexpr Field<RigCircuit> kCircuit[] = {
    {"directional_transition_s", &RigCircuit::directional_transition_s, Range::non_negative(10.0), {"directional valve switching time (ours)"}},
    {"directional_rated_flow_m3_per_s", &RigCircuit::directional_rated_flow_m3_per_s, kFlow, {"directional valve rated flow (ours)"}},
    {"directional_rated_pressure_drop_pa", &RigCircuit::directional_rated_pressure_drop_pa, kPressure, {"... at this drop (ours)"}},
    {"relief_cracking_pressure_pa", &RigCircuit::relief_cracking_pressure_pa, kPressure, {"relief valve cracking pressure (ours)"}},
    {"relief_full_open_pressure_pa", &RigCircuit::relief_full_open_pressure_pa, kPressure, {"relief valve fully open (ours; > cracking, > Pt)"}},
    {"relief_rated_flow_m3_per_s", &RigCircuit::relief_rated_flow_m3_per_s, kFlow, {"relief flow at full opening (ours)"}},
    {"orifice_rated_flow_m3_per_s", &RigCircuit::orifice_rated_flow_m3_per_s, Range::non_negative(10.0), {"supply → passive line orifice: rated flow (ours)"}},
    {"orifice_rated_pressure_drop_pa", &RigCircuit::orifice_rated_pressure_drop_pa, kPressure, {"... at this drop (ours)"}},
    {"valve_line_volume_m3", &RigCircuit::valve_line_volume_m3, Range::positive(10.0), {"servo port B to directional valve (ours)"}},
    {"low_pressure_line_volume_m3", &RigCircuit::low_pressure_line_volume_m3, Range::positive(10.0), {"orifice/relief line (ours)"}},
    {"laminar_transition_pa", &RigCircuit::laminar_transition_pa, Range::positive(1e8), {"orifices turn laminar below this drop (ours)"}},
};
constexpr Field<RigServoValve> kServoValve[] = {
    {"flow_gain_m3_per_s_v_sqrt_pa", &RigServoValve::flow_gain_m3_per_s_v_sqrt_pa, Range::positive(1e-3), {"K per metering edge; default Table 1's kq·kv (or the catalog's)"}},
    {"natural_frequency_hz", &RigServoValve::natural_frequency_hz, Range::positive(1e5), {"spool natural frequency (ours)"}},
    {"damping_ratio", &RigServoValve::damping_ratio, Range::positive(100.0), {"spool damping ratio (ours)", "-"}},
    {"overlap_v", &RigServoValve::overlap_v, Range::non_negative(100.0), {"spool overlap in command volts (ours: zero lap)"}},
    {"null_leakage_v", &RigServoValve::null_leakage_v, Range::non_negative(100.0), {"equivalent opening of each edge at null (ours)"}},
    {"spool_limit_v", &RigServoValve::spool_limit_v, Range::positive(1e3), {"spool travel in command volts (section 4: ±10 V)"}},
    {"laminar_transition_pa", &RigServoValve::laminar_transition_pa, Range::positive(1e8), {"metering edges turn laminar below this drop (ours)"}},
};
constexpr Field<RigOil> kOil[] = {
    {"bulk_modulus_pa", &RigOil::bulk_modulus_pa, Range::closed(1e6, 1e11), {"air-free oil bulk modulus (ours)"}},
    {"air_fraction", &RigOil::air_fraction, Range::non_negative(1.0), {"entrained air by volume at atmospheric pressure (ours; < 1)", "-"}},
    {"polytropic_exponent", &RigOil::polytropic_exponent, Range::closed(1.0, 2.0), {"air's polytropic exponent (ours: adiabatic)", "-"}},
    {"atmospheric_pressure_pa", &RigOil::atmospheric_pressure_pa, Range::closed(1e4, 2e5), {"atmospheric pressure"}},
    {"temperature_c", &RigOil::temperature_c, kTemperature, {"running oil temperature (ours)", "°C"}},
    {"reference_temperature_c", &RigOil::reference_temperature_c, kTemperature, {"where the leakage coefficients hold (ours)", "°C"}},
    {"viscosity_temperature_coefficient_per_k", &RigOil::viscosity_temperature_coefficient_per_k, Range::non_negative(1.0), {"c in ν = ν_ref·e^(−c·(T − T_ref)) (ours)"}},
};
constexpr Field<RigLoadCylinders> kLoadCylinders[] = {
    {"mid_stroke_length_m", &RigLoadCylinders::mid_stroke_length_m, Range::closed(1e-2, 100.0), {"pin-to-pin length at mid-stroke (ours); sets the default shield pins"}},
};
constexpr Field<RigSensors> kSensors[] = {
    {"displacement_resolution_m", &RigSensors::displacement_resolution_m, Range::non_negative(1.0), {"displacement sensor resolution (ours)"}},
    {"displacement_offset_i_m", &RigSensors::displacement_offset_i_m, Range::symmetric(1.0), {"offset of the sensor on cylinder I"}},
    {"displacement_offset_ii_m", &RigSensors::displacement_offset_ii_m, Range::symmetric(1.0), {"offset of the sensor on cylinder II"}},
    {"pressure_resolution_pa", &RigSensors::pressure_resolution_pa, Range::non_negative(1e8), {"pressure sensor resolution (0: analog)"}},
    {"pressure_offset_a_pa", &RigSensors::pressure_offset_a_pa, Range::symmetric(1e8), {"offset of the sensor on the I+IV line"}},
    {"pressure_offset_b_pa", &RigSensors::pressure_offset_b_pa, Range::symmetric(1e8), {"offset of the sensor on the II+III line"}},
};

constexpr std::pair<const char*, double Strut::*> kPinFields[] = {{"box_pin_x_m", &Strut::box_x_m},
                                                                  {"box_pin_y_m", &Strut::box_y_m},
                                                                  {"shield_pin_x_m", &Strut::shield_x_m},
                                                                  {"shield_pin_y_m", &Strut::shield_y_m}};

template <class S, std::size_t N>
void read_fields(SectionReader& sec, S& s, const Field<S> (&fields)[N]) {
  for (const Field<S>& f : fields) s.*f.field = sec.number(f.key, s.*f.field, f.range, f.doc);
}

template <class S, std::size_t N>
void check_fields(std::string_view component, const S& s, const Field<S> (&fields)[N], std::vector<ParamProblem>& out) {
  for (const Field<S>& f : fields) f.range.check(fmt::format("{}.{}", component, f.key), s.*f.field, out);
}

template <std::size_t N>
void read_struts(SectionReader& sec, std::array<Strut, N>& s) {
  constexpr KeyDoc doc = N == 4 ? KeyDoc{"4 numbers, cylinders I..IV; unset: from L and mid_stroke_length_m"}
                                : KeyDoc{"2 numbers, one per load cylinder; unset: from L_load and mid_stroke_length_m"};
  for (auto [key, field] : kPinFields) {
    const auto v = sec.optional_numbers(key, kPin, doc);
    if (!v) continue;
    if (v->size() != N) sec.fail(key, fmt::format("expected {} numbers (one per cylinder), got {}", N, v->size()));
    for (std::size_t i = 0; i < N; ++i) s[i].*field = (*v)[i];
  }
}

template <std::size_t N>
void check_struts(std::string_view component, const std::array<Strut, N>& s, std::vector<ParamProblem>& out) {
  for (std::size_t i = 0; i < N; ++i) {
    for (auto [key, field] : kPinFields) kPin.check(fmt::format("{}.{}", component, key), s[i].*field, out);
    const double d = std::hypot(s[i].box_x_m - s[i].shield_x_m, s[i].box_y_m - s[i].shield_y_m);
    if (!(d > 0.0)) {
      out.push_back({fmt::format("{}.shield_pin_y_m", component), fmt::format("cylinder {}: box and shield pins apart", i + 1),
                     fmt::format("both at ({}, {}) m", s[i].box_x_m, s[i].box_y_m)});
    }
  }
}

constexpr KeyDoc kIdealDoc{"this component in its ideal form (docs/rig.md)"};

void parse_rig(SectionReader& rig, Scenario& sc) {
  RigParams r = default_rig_params(sc.reduced, sc.load_lever_arm_m);
  if (rig.boolean("all_ideal", false, {"every component in its ideal form: eq. (7) exactly"})) make_ideal(r);
  // Each component's sub-table: its ideal switch, then its numbers.
  auto component = [&rig](const char* key, bool& ideal, auto&& read) {
    const auto s = rig.sub_table(key, "a table");
    ideal = s->boolean("ideal", ideal, kIdealDoc);
    read(*s);
    s->finish();
  };
  component("geometry", r.geometry.ideal, [&](SectionReader& s) {
    RigGeometry& g = r.geometry;
    read_fields(s, g, kGeometry);
    // Default pins follow the mid-stroke length: shield pins at ±ℓ_mid below/above the box pins.
    for (std::size_t i = 0; i < 4; ++i) {
      g.cylinders[i].shield_y_m = g.cylinders[i].box_y_m + (i % 2 == 0 ? -1.0 : 1.0) * g.mid_stroke_length_m;
    }
    read_struts(s, g.cylinders);
  });
  component("bearing", r.bearing.ideal, [&](SectionReader& s) { read_fields(s, r.bearing, kBearing); });
  component("cylinders", r.cylinders.ideal, [&](SectionReader& s) { read_fields(s, r.cylinders, kCylinders); });
  component("seals", r.seals.ideal, [&](SectionReader& s) { read_fields(s, r.seals, kSeals); });
  component("end_stops", r.end_stops.ideal, [&](SectionReader& s) { read_fields(s, r.end_stops, kEndStops); });
  component("circuit", r.circuit.ideal, [&](SectionReader& s) {
    RigCircuit& c = r.circuit;
    const std::string rot = s.choice("rotation", "counterclockwise", {"counterclockwise", "clockwise"},
                                     {"cutterhead sense of rotation at t = 0"});
    c.rotation = rot == "clockwise" ? Rotation::clockwise : Rotation::counterclockwise;
    c.reversal_time_s = s.optional_number("reversal_time_s", Range::non_negative(1e9), {"the cutterhead reverses here; unset: never"})
                            .value_or(-1.0);
    read_fields(s, c, kCircuit);
    for (const char* key : {"relief_cracking_pressure_pa", "relief_full_open_pressure_pa"}) {
      const double v = std::string_view(key) == "relief_cracking_pressure_pa" ? c.relief_cracking_pressure_pa
                                                                              : c.relief_full_open_pressure_pa;
      if (s.has(key) && v < kOneBar_pa) sc.warnings.push_back(s.note(key, detail::below_one_bar(v)));
    }
  });
  component("servo_valve", r.servo_valve.ideal, [&](SectionReader& s) {
    RigServoValve& v = r.servo_valve;
    const std::string catalog = s.choice("catalog", "table1", {"table1", "4WRPH6C4B40L"},
                                         {"the flow gain's source: Table 1's kq·kv, or the section 4 valve's catalog"});
    if (catalog == "4WRPH6C4B40L") {
      v.flow_gain_m3_per_s_v_sqrt_pa = kCatalogRatedFlow_m3_per_s / (kCatalogRatedCommand_v * std::sqrt(kCatalogRatedDrop_pa));
    }
    read_fields(s, v, kServoValve);
  });
  component("oil", r.oil.ideal, [&](SectionReader& s) { read_fields(s, r.oil, kOil); });
  component("load_cylinders", r.load_cylinders.ideal, [&](SectionReader& s) {
    RigLoadCylinders& l = r.load_cylinders;
    read_fields(s, l, kLoadCylinders);
    l.cylinders[0].shield_y_m = l.cylinders[0].box_y_m + l.mid_stroke_length_m;
    l.cylinders[1].shield_y_m = l.cylinders[1].box_y_m - l.mid_stroke_length_m;
    read_struts(s, l.cylinders);
  });
  component("sensors", r.sensors.ideal, [&](SectionReader& s) { read_fields(s, r.sensors, kSensors); });
  // Relations between keys, each in range by now: reported at the key's own file and line.
  if (const auto problems = r.validate(sc.reduced); !problems.empty()) rig.fail(problems);
  sc.rig = r;
}

}  // namespace

std::vector<ParamProblem> RigParams::validate(const ReducedParams& table1) const {
  std::vector<ParamProblem> out;
  check_fields("geometry", geometry, kGeometry, out);
  check_struts("geometry", geometry.cylinders, out);
  check_fields("bearing", bearing, kBearing, out);
  check_fields("cylinders", cylinders, kCylinders, out);
  const RigCylinders& c = cylinders;
  if (!(c.rod_m < c.bore_m)) {
    out.push_back({"cylinders.rod_m", fmt::format("rod_m < bore_m = {} m", c.bore_m), fmt::format("{} m", c.rod_m)});
  }
  constexpr const char* kChamber = "a positive dead + hose volume on each side (a chamber at end of stroke keeps some oil)";
  if (!(c.cap_dead_volume_m3 + c.cap_hose_volume_m3 > 0.0)) {
    out.push_back({"cylinders.cap_dead_volume_m3", kChamber, fmt::format("{} m³ on the cap side", c.cap_dead_volume_m3 + c.cap_hose_volume_m3)});
  }
  if (!(c.rod_dead_volume_m3 + c.rod_hose_volume_m3 > 0.0)) {
    out.push_back({"cylinders.rod_dead_volume_m3", kChamber, fmt::format("{} m³ on the rod side", c.rod_dead_volume_m3 + c.rod_hose_volume_m3)});
  }
  check_fields("seals", seals, kSeals, out);
  check_fields("end_stops", end_stops, kEndStops, out);
  check_fields("circuit", circuit, kCircuit, out);
  const RigCircuit& k = circuit;
  if (k.rotation != Rotation::counterclockwise && k.rotation != Rotation::clockwise) {
    out.push_back({"circuit.rotation", "counterclockwise or clockwise", fmt::format("{}", static_cast<int>(k.rotation))});
  }
  if (!(k.reversal_time_s < 0.0)) Range::non_negative(1e9).check("circuit.reversal_time_s", k.reversal_time_s, out);
  if (!(k.relief_full_open_pressure_pa > k.relief_cracking_pressure_pa)) {
    out.push_back({"circuit.relief_full_open_pressure_pa",
                   fmt::format("more than relief_cracking_pressure_pa = {} Pa", k.relief_cracking_pressure_pa),
                   fmt::format("{} Pa", k.relief_full_open_pressure_pa)});
  } else if (!(k.relief_full_open_pressure_pa > table1.tank_pressure_pa)) {
    out.push_back({"circuit.relief_full_open_pressure_pa", fmt::format("more than the tank pressure {} Pa", table1.tank_pressure_pa),
                   fmt::format("{} Pa", k.relief_full_open_pressure_pa)});
  }
  check_fields("servo_valve", servo_valve, kServoValve, out);
  check_fields("oil", oil, kOil, out);
  if (!(oil.air_fraction < 1.0)) out.push_back({"oil.air_fraction", "a volume fraction < 1", fmt::format("{}", oil.air_fraction)});
  check_fields("load_cylinders", load_cylinders, kLoadCylinders, out);
  check_struts("load_cylinders", load_cylinders.cylinders, out);
  check_fields("sensors", sensors, kSensors, out);
  return out;
}

PlantEntry rig_registry_entry() {
  return {"rig", "the test rig: 4 cylinders, lines, valve dynamics and sensors, [rig] parameters (docs/rig.md)", "rig",
          parse_rig, [](const Scenario& sc) -> std::unique_ptr<Plant> {
            return std::make_unique<RigPlant>(sc.reduced, sc.rig, sc.initial, sc.load_force_n, sc.load_lever_arm_m);
          }};
}

}  // namespace cats
