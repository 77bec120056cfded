#include "rig_params.hpp"

#include <cmath>

#include "section.hpp"

namespace cats::detail {
namespace {

// Ranges shared by several keys (docs/rig.md): volumes up to 10 m³, flows up to 10 m³/s (600 000
// l/min), pressures up to 10 kbar, temperatures of a running oil, -60 to 200 °C.
constexpr Range kVolume = Range::non_negative(10.0);
constexpr Range kFlow = Range::positive(10.0);
constexpr Range kPressure = Range::positive(kMaxPressure_pa);
constexpr Range kTemperature = Range::closed(-60.0, 200.0);

// Rexroth 4WRPH6C4B40L (section 4): 40 l/min at 35 bar per control edge at the full 10 V.
constexpr double kCatalogRatedFlow_m3_per_s = 40.0 / 60000.0;
constexpr double kCatalogRatedDrop_pa = 35e5;
constexpr double kCatalogRatedCommand_v = 10.0;

Section sub_section(Section& parent, const char* key, const std::string& file) {
  parent.mark(key);
  const toml::node* n = parent.raw(key);
  if (n && !n->is_table()) parent.expected(key, "a table");
  return Section(n ? n->as_table() : nullptr, parent.name() + "." + key, file);
}

template <std::size_t N>
void read_struts(Section& sec, std::array<Strut, N>& s) {
  const std::pair<const char*, double Strut::*> fields[] = {{"box_pin_x_m", &Strut::box_x_m},
                                                            {"box_pin_y_m", &Strut::box_y_m},
                                                            {"shield_pin_x_m", &Strut::shield_x_m},
                                                            {"shield_pin_y_m", &Strut::shield_y_m}};
  for (auto [key, field] : fields) {
    if (!sec.has(key)) {
      sec.mark(key);
      continue;
    }
    const std::vector<double> v = sec.numbers(key, Range::symmetric(100.0));
    if (v.size() != N) sec.fail(key, fmt::format("expected {} numbers (one per cylinder), got {}", N, v.size()));
    for (std::size_t i = 0; i < N; ++i) s[i].*field = v[i];
  }
  for (std::size_t i = 0; i < N; ++i) {
    const double d = std::hypot(s[i].box_x_m - s[i].shield_x_m, s[i].box_y_m - s[i].shield_y_m);
    if (!(d > 0.0)) sec.fail("shield_pin_y_m", fmt::format("cylinder {}: box and shield pins coincide", i + 1));
  }
}

}  // namespace

RigParams parse_rig(const toml::table& root, const std::string& file, const ReducedParams& t1, double load_lever_arm_m,
                    std::vector<std::string>& warnings) {
  RigParams r = default_rig_params(t1, load_lever_arm_m);
  Section rig = section(root, "rig", file);
  if (rig.boolean("all_ideal", false)) make_ideal(r);

  {
    Section s = sub_section(rig, "geometry", file);
    RigGeometry& g = r.geometry;
    g.ideal = s.boolean("ideal", g.ideal);
    g.mid_stroke_length_m = s.number("mid_stroke_length_m", g.mid_stroke_length_m, Range::closed(1e-2, 100.0));
    // Default pins follow the mid-stroke length: shield pins at ±ℓ_mid below/above the box pins.
    for (std::size_t i = 0; i < 4; ++i) {
      g.cylinders[i].shield_y_m = g.cylinders[i].box_y_m + (i % 2 == 0 ? -1.0 : 1.0) * g.mid_stroke_length_m;
    }
    read_struts(s, g.cylinders);
    s.finish();
  }
  {
    Section s = sub_section(rig, "bearing", file);
    RigBearing& b = r.bearing;
    b.ideal = s.boolean("ideal", b.ideal);
    b.viscous_n_m_s = s.number("viscous_n_m_s", b.viscous_n_m_s, Range::non_negative(1e12));
    b.coulomb_nm = s.number("coulomb_nm", b.coulomb_nm, Range::non_negative(1e10));
    b.regularization_rad_s = s.number("regularization_rad_s", b.regularization_rad_s, Range::positive(1.0));
    s.finish();
  }
  {
    Section s = sub_section(rig, "cylinders", file);
    RigCylinders& c = r.cylinders;
    c.ideal = s.boolean("ideal", c.ideal);
    c.bore_m = s.number("bore_m", c.bore_m, Range::positive(10.0));
    c.rod_m = s.number("rod_m", c.rod_m, Range::positive(10.0));
    if (!(c.rod_m < c.bore_m)) s.fail("rod_m", fmt::format("expected rod_m < bore_m = {} m, got {} m", c.bore_m, c.rod_m));
    c.stroke_m = s.number("stroke_m", c.stroke_m, Range::positive(100.0));
    c.cap_dead_volume_m3 = s.number("cap_dead_volume_m3", c.cap_dead_volume_m3, kVolume);
    c.cap_hose_volume_m3 = s.number("cap_hose_volume_m3", c.cap_hose_volume_m3, kVolume);
    c.rod_dead_volume_m3 = s.number("rod_dead_volume_m3", c.rod_dead_volume_m3, kVolume);
    c.rod_hose_volume_m3 = s.number("rod_hose_volume_m3", c.rod_hose_volume_m3, kVolume);
    if (!(c.cap_dead_volume_m3 + c.cap_hose_volume_m3 > 0.0) || !(c.rod_dead_volume_m3 + c.rod_hose_volume_m3 > 0.0)) {
      s.fail("cap_dead_volume_m3", "expected a positive dead + hose volume on each side (a chamber at end of stroke "
                                   "keeps some oil)");
    }
    c.internal_leakage_m3_per_s_pa = s.number("internal_leakage_m3_per_s_pa", c.internal_leakage_m3_per_s_pa, Range::non_negative(1e-6));
    c.external_leakage_m3_per_s_pa = s.number("external_leakage_m3_per_s_pa", c.external_leakage_m3_per_s_pa, Range::non_negative(1e-6));
    c.drain_rated_flow_m3_per_s = s.number("drain_rated_flow_m3_per_s", c.drain_rated_flow_m3_per_s, kFlow);
    c.drain_rated_pressure_drop_pa = s.number("drain_rated_pressure_drop_pa", c.drain_rated_pressure_drop_pa, kPressure);
    s.finish();
  }
  {
    Section s = sub_section(rig, "seals", file);
    RigSeals& f = r.seals;
    f.ideal = s.boolean("ideal", f.ideal);
    f.static_n = s.number("static_n", f.static_n, Range::non_negative(1e9));
    f.coulomb_n = s.number("coulomb_n", f.coulomb_n, Range::non_negative(1e9));
    f.viscous_n_s_per_m = s.number("viscous_n_s_per_m", f.viscous_n_s_per_m, Range::non_negative(1e12));
    f.stribeck_velocity_mps = s.number("stribeck_velocity_mps", f.stribeck_velocity_mps, Range::positive(10.0));
    f.regularization_velocity_mps = s.number("regularization_velocity_mps", f.regularization_velocity_mps, Range::positive(1.0));
    s.finish();
  }
  {
    Section s = sub_section(rig, "end_stops", file);
    RigEndStops& e = r.end_stops;
    e.ideal = s.boolean("ideal", e.ideal);
    e.stiffness_n_per_m = s.number("stiffness_n_per_m", e.stiffness_n_per_m, Range::positive(1e13));
    e.damping_n_s_per_m = s.number("damping_n_s_per_m", e.damping_n_s_per_m, Range::non_negative(1e12));
    s.finish();
  }
  {
    Section s = sub_section(rig, "circuit", file);
    RigCircuit& c = r.circuit;
    c.ideal = s.boolean("ideal", c.ideal);
    const std::string rot = s.choice("rotation", "counterclockwise", {"counterclockwise", "clockwise"});
    c.rotation = rot == "clockwise" ? Rotation::clockwise : Rotation::counterclockwise;
    c.reversal_time_s = s.optional_number("reversal_time_s", Range::non_negative(1e9)).value_or(-1.0);
    c.directional_transition_s = s.number("directional_transition_s", c.directional_transition_s, Range::non_negative(10.0));
    c.directional_rated_flow_m3_per_s = s.number("directional_rated_flow_m3_per_s", c.directional_rated_flow_m3_per_s, kFlow);
    c.directional_rated_pressure_drop_pa = s.number("directional_rated_pressure_drop_pa", c.directional_rated_pressure_drop_pa, kPressure);
    c.relief_cracking_pressure_pa = s.number("relief_cracking_pressure_pa", c.relief_cracking_pressure_pa, kPressure);
    c.relief_full_open_pressure_pa = s.number("relief_full_open_pressure_pa", c.relief_full_open_pressure_pa, kPressure);
    if (!(c.relief_full_open_pressure_pa > c.relief_cracking_pressure_pa)) {
      s.fail("relief_full_open_pressure_pa", fmt::format("expected more than relief_cracking_pressure_pa = {} Pa, got {} Pa",
                                                         c.relief_cracking_pressure_pa, c.relief_full_open_pressure_pa));
    }
    if (!(c.relief_full_open_pressure_pa > t1.tank_pressure_pa)) {
      s.fail("relief_full_open_pressure_pa", fmt::format("expected more than the tank pressure {} Pa", t1.tank_pressure_pa));
    }
    for (const char* key : {"relief_cracking_pressure_pa", "relief_full_open_pressure_pa"}) {
      const double v = std::string_view(key) == "relief_cracking_pressure_pa" ? c.relief_cracking_pressure_pa
                                                                              : c.relief_full_open_pressure_pa;
      if (s.has(key) && v < kOneBar_pa) warnings.push_back(s.note(key, below_one_bar(v)));
    }
    c.relief_rated_flow_m3_per_s = s.number("relief_rated_flow_m3_per_s", c.relief_rated_flow_m3_per_s, kFlow);
    c.orifice_rated_flow_m3_per_s = s.number("orifice_rated_flow_m3_per_s", c.orifice_rated_flow_m3_per_s, Range::non_negative(10.0));
    c.orifice_rated_pressure_drop_pa = s.number("orifice_rated_pressure_drop_pa", c.orifice_rated_pressure_drop_pa, kPressure);
    c.valve_line_volume_m3 = s.number("valve_line_volume_m3", c.valve_line_volume_m3, Range::positive(10.0));
    c.low_pressure_line_volume_m3 = s.number("low_pressure_line_volume_m3", c.low_pressure_line_volume_m3, Range::positive(10.0));
    c.laminar_transition_pa = s.number("laminar_transition_pa", c.laminar_transition_pa, Range::positive(1e8));
    s.finish();
  }
  {
    Section s = sub_section(rig, "servo_valve", file);
    RigServoValve& v = r.servo_valve;
    v.ideal = s.boolean("ideal", v.ideal);
    const std::string catalog = s.choice("catalog", "table1", {"table1", "4WRPH6C4B40L"});
    if (catalog == "4WRPH6C4B40L") {
      v.flow_gain_m3_per_s_v_sqrt_pa = kCatalogRatedFlow_m3_per_s / (kCatalogRatedCommand_v * std::sqrt(kCatalogRatedDrop_pa));
    }
    v.flow_gain_m3_per_s_v_sqrt_pa = s.number("flow_gain_m3_per_s_v_sqrt_pa", v.flow_gain_m3_per_s_v_sqrt_pa, Range::positive(1e-3));
    v.natural_frequency_hz = s.number("natural_frequency_hz", v.natural_frequency_hz, Range::positive(1e5));
    v.damping_ratio = s.number("damping_ratio", v.damping_ratio, Range::positive(100.0));
    v.overlap_v = s.number("overlap_v", v.overlap_v, Range::non_negative(100.0));
    v.null_leakage_v = s.number("null_leakage_v", v.null_leakage_v, Range::non_negative(100.0));
    v.spool_limit_v = s.number("spool_limit_v", v.spool_limit_v, Range::positive(1e3));
    v.laminar_transition_pa = s.number("laminar_transition_pa", v.laminar_transition_pa, Range::positive(1e8));
    s.finish();
  }
  {
    Section s = sub_section(rig, "oil", file);
    RigOil& o = r.oil;
    o.ideal = s.boolean("ideal", o.ideal);
    o.bulk_modulus_pa = s.number("bulk_modulus_pa", o.bulk_modulus_pa, Range::closed(1e6, 1e11));
    o.air_fraction = s.number("air_fraction", o.air_fraction, Range::non_negative(1.0));
    if (!(o.air_fraction < 1.0)) s.fail("air_fraction", fmt::format("expected a volume fraction < 1, got {}", o.air_fraction));
    o.polytropic_exponent = s.number("polytropic_exponent", o.polytropic_exponent, Range::closed(1.0, 2.0));
    o.atmospheric_pressure_pa = s.number("atmospheric_pressure_pa", o.atmospheric_pressure_pa, Range::closed(1e4, 2e5));
    o.temperature_c = s.number("temperature_c", o.temperature_c, kTemperature);
    o.reference_temperature_c = s.number("reference_temperature_c", o.reference_temperature_c, kTemperature);
    o.viscosity_temperature_coefficient_per_k =
        s.number("viscosity_temperature_coefficient_per_k", o.viscosity_temperature_coefficient_per_k, Range::non_negative(1.0));
    s.finish();
  }
  {
    Section s = sub_section(rig, "load_cylinders", file);
    RigLoadCylinders& l = r.load_cylinders;
    l.ideal = s.boolean("ideal", l.ideal);
    l.mid_stroke_length_m = s.number("mid_stroke_length_m", l.mid_stroke_length_m, Range::closed(1e-2, 100.0));
    l.cylinders[0].shield_y_m = l.cylinders[0].box_y_m + l.mid_stroke_length_m;
    l.cylinders[1].shield_y_m = l.cylinders[1].box_y_m - l.mid_stroke_length_m;
    read_struts(s, l.cylinders);
    s.finish();
  }
  {
    Section s = sub_section(rig, "sensors", file);
    RigSensors& n = r.sensors;
    n.ideal = s.boolean("ideal", n.ideal);
    n.displacement_resolution_m = s.number("displacement_resolution_m", n.displacement_resolution_m, Range::non_negative(1.0));
    n.displacement_offset_i_m = s.number("displacement_offset_i_m", n.displacement_offset_i_m, Range::symmetric(1.0));
    n.displacement_offset_ii_m = s.number("displacement_offset_ii_m", n.displacement_offset_ii_m, Range::symmetric(1.0));
    n.pressure_resolution_pa = s.number("pressure_resolution_pa", n.pressure_resolution_pa, Range::non_negative(1e8));
    n.pressure_offset_a_pa = s.number("pressure_offset_a_pa", n.pressure_offset_a_pa, Range::symmetric(1e8));
    n.pressure_offset_b_pa = s.number("pressure_offset_b_pa", n.pressure_offset_b_pa, Range::symmetric(1e8));
    s.finish();
  }
  rig.finish();
  return r;
}

}  // namespace cats::detail
