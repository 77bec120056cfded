// cats export c SCENARIO [--controller NAME] [--overlay tuned.toml] [--set KEY=V …] [--out DIR]:
// a compile-ready C folder with cats_embedded's sources, the scenario's controller parameters as
// C (every number printed with %.17g, so it reads back to the same double) and an example main
// that shows the call sequence at the scenario's sample period (docs/embedded.md).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <regex>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "cats/control/adrc.hpp"
#include "cats/control/dobapc.hpp"
#include "cats/control/pid.hpp"
#include "cats/io/output.hpp"
#include "cats/names.hpp"
#include "cats/registry.hpp"
#include "commands.hpp"
#include "embedded_sources.hpp"

namespace cats::cli {
namespace {

struct Options : ScenarioOptions {
  std::string controller;
  std::string precision = "double";
};

// A double as C source that reads back to the same value (%.17g), ±inf through a helper.
std::string c_number(double v) {
  if (std::isinf(v)) return v > 0 ? "cats_export_inf()" : "-cats_export_inf()";
  std::string s = fmt::format("{:.17g}", v);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

// The lines "  p->key = value;" of one parameter struct.
class Fields {
 public:
  // single: the literals cast to float, which rounds them as cats' precision = "float" does.
  explicit Fields(bool single) : single_(single) {}
  void number(const std::string& key, double v) {
    lines_ += fmt::format("  p->{} = {}{};\n", key, single_ ? "(float)" : "", c_number(v));
  }
  void integer(const std::string& key, int v) { lines_ += fmt::format("  p->{} = {};\n", key, v); }
  void symbol(const std::string& key, const char* name) { lines_ += fmt::format("  p->{} = {};\n", key, name); }
  void range(const cats_measurement_range_d& g) {
    number("range.x_min_m", g.x_min_m);
    number("range.x_max_m", g.x_max_m);
    number("range.v_max_mps", g.v_max_mps);
    number("range.p_min_pa", g.p_min_pa);
    number("range.p_max_pa", g.p_max_pa);
  }
  [[nodiscard]] const std::string& text() const noexcept { return lines_; }

 private:
  bool single_;
  std::string lines_;
};

// What the generated cats_export.c says for one controller.
struct Law {
  std::string name;         // pid, dobapc, adrc
  std::string fields;       // the body of cats_export_params()
  std::string memory_code;  // the body of cats_export_memory()
  int memory_size = 0;
  std::vector<std::string> memory_names;
};

Law pid_law(const Scenario& sc, bool single) {
  const PidParams& pp = sc.params<PidParams>("pid");
  cats_pid_params_d p = embedded_params(pp, sc.sim.sample_period_s, sc.sim.command_limit_v);
  cats_pid_params_d defaults{};
  cats_pid_default_params_d(&defaults);
  p.range = defaults.range;
  Fields f(single);
  f.number("kp_v_per_m", p.kp_v_per_m);
  f.number("ki_v_per_m_s", p.ki_v_per_m_s);
  f.number("kd_v_s_per_m", p.kd_v_s_per_m);
  f.integer("anti_windup", p.anti_windup);
  f.symbol("discretisation", p.discretisation == CATS_PID_TUSTIN           ? "CATS_PID_TUSTIN"
                             : p.discretisation == CATS_PID_BACKWARD_EULER ? "CATS_PID_BACKWARD_EULER"
                                                                           : "CATS_PID_EULER");
  const bool filtered = p.derivative_source == CATS_DERIVATIVE_FILTERED_DIFFERENCE;
  f.symbol("derivative_source", filtered ? "CATS_DERIVATIVE_FILTERED_DIFFERENCE" : "CATS_DERIVATIVE_MEASURED");
  f.number("derivative_filter_time_constant_s", p.derivative_filter_time_constant_s);
  f.number("initial_position_m", p.initial_position_m);
  f.number("sample_period_s", p.sample_period_s);
  f.number("command_limit_v", p.command_limit_v);
  f.range(p.range);
  Law law{"pid", f.text(), "  out[0] = c->m.integral_m_s;\n", 1, {"integral_error_m_s"}};
  if (filtered) {
    law.memory_code += "  out[1] = c->m.position_filter_m;\n";
    law.memory_size = 2;
    law.memory_names.emplace_back("position_filter_m");
  }
  return law;
}

Law dobapc_law(const Scenario& sc, bool single) {
  const DobapcParams& dp = sc.params<DobapcParams>("dobapc");
  cats_dobapc_params_d p = embedded_params(dp, sc.sim.sample_period_s, sc.sim.command_limit_v);
  cats_dobapc_params_d defaults{};
  cats_dobapc_default_params_d(&defaults);
  p.range = defaults.range;
  Fields f(single);
  const std::pair<const char*, double> numbers[] = {
      {"beta1", p.beta1}, {"beta2", p.beta2}, {"beta3", p.beta3}, {"beta4", p.beta4}, {"eta1", p.eta1},
      {"eta2", p.eta2}, {"alpha", p.alpha}, {"lambda", p.lambda}, {"t_hat0_nm", p.t_hat0_nm},
      {"b_hat0_n_m_s", p.b_hat0_n_m_s}, {"t_min_nm", p.t_min_nm}, {"t_max_nm", p.t_max_nm}};
  for (const auto& [key, v] : numbers) f.number(key, v);
  f.integer("b_bounded", p.b_bounded);
  if (p.b_bounded != 0) {
    f.number("b_min_n_m_s", p.b_min_n_m_s);
    f.number("b_max_n_m_s", p.b_max_n_m_s);
  }
  f.number("t_hat_rate_limit_nm_per_s", p.t_hat_rate_limit_nm_per_s);
  f.number("b_hat_rate_limit_n_m_s_per_s", p.b_hat_rate_limit_n_m_s_per_s);
  f.number("min_valve_pressure_drop_pa", p.min_valve_pressure_drop_pa);
  f.symbol("acceleration", p.acceleration == CATS_ACCELERATION_NONE ? "CATS_ACCELERATION_NONE" : "CATS_ACCELERATION_OBSERVER");
  f.symbol("discretisation", p.discretisation == CATS_DOBAPC_ZOH ? "CATS_DOBAPC_ZOH" : "CATS_DOBAPC_EULER");
  const cats_reduced_model_d& m = p.model;
  const std::pair<const char*, double> model[] = {{"inertia_kg_m2", m.inertia_kg_m2},
                                                  {"piston_area_m2", m.piston_area_m2},
                                                  {"initial_volume_m3", m.initial_volume_m3},
                                                  {"lever_arm_m", m.lever_arm_m},
                                                  {"supply_pressure_pa", m.supply_pressure_pa},
                                                  {"tank_pressure_pa", m.tank_pressure_pa},
                                                  {"passive_pressure_pa", m.passive_pressure_pa},
                                                  {"valve_gain_m3_per_s_v_sqrt_pa", m.valve_gain_m3_per_s_v_sqrt_pa},
                                                  {"bulk_modulus_pa", m.bulk_modulus_pa},
                                                  {"leakage_m3_per_s_pa", m.leakage_m3_per_s_pa}};
  for (const auto& [key, v] : model) f.number(std::string("model.") + key, v);
  f.number("sample_period_s", p.sample_period_s);
  f.number("command_limit_v", p.command_limit_v);
  f.range(p.range);
  return {"dobapc", f.text(),
          "  out[0] = c->m.v_hat_mps;\n  out[1] = c->m.t_hat_nm;\n  out[2] = c->m.b_hat_n_m_s;\n", 3,
          {"v_hat_mps", "t_hat_nm", "b_hat_n_m_s"}};
}

Law adrc_law(const Scenario& sc, bool single) {
  const AdrcParams& ap = sc.params<AdrcParams>("adrc");
  cats_adrc_params_d p = embedded_params(ap, sc.sim.sample_period_s, sc.sim.command_limit_v);
  cats_adrc_params_d defaults{};
  cats_adrc_default_params_d(&defaults);
  p.range = defaults.range;
  Fields f(single);
  f.number("omega_c_rad_per_s", p.omega_c_rad_per_s);
  f.number("omega_o_rad_per_s", p.omega_o_rad_per_s);
  f.number("b0_mps3_per_v", p.b0_mps3_per_v);
  f.number("model_spring_rad_per_s", p.model_spring_rad_per_s);
  f.number("initial_position_m", p.initial_position_m);
  f.symbol("discretisation", p.discretisation == CATS_ADRC_EULER ? "CATS_ADRC_EULER" : "CATS_ADRC_ZOH");
  f.number("sample_period_s", p.sample_period_s);
  f.number("command_limit_v", p.command_limit_v);
  f.range(p.range);
  return {"adrc", f.text(), "  int i;\n  for (i = 0; i < 4; ++i) out[i] = c->m.z[i];\n", 4,
          {"x_hat_m", "v_hat_mps", "a_hat_mps2", "f_hat_mps3"}};
}

std::string export_header(const Scenario& sc, const Law& law) {
  return fmt::format(R"(/* Generated by `cats export c` from {scenario} (scenario "{name}"), controller {law}.
 * Re-export rather than edit: the parameters are in cats_export.c. docs/embedded.md in cats. */
#ifndef CATS_EXPORT_H
#define CATS_EXPORT_H

#include "cats_embedded/cats_embedded.h"

#ifdef __cplusplus
extern "C" {{
#endif

#define CATS_EXPORT_CONTROLLER "{law}"
#define CATS_EXPORT_SAMPLE_PERIOD_S {ts}  /* call cats_export_step every this many seconds */
#define CATS_EXPORT_COMMAND_LIMIT_V {limit}
#define CATS_EXPORT_MEMORY_SIZE {size}     /* {names} */

typedef cats_{law}_d cats_export_controller;

/* The scenario's parameters (measurement ranges: cats_embedded's defaults; set your sensors'). */
void cats_export_params(cats_{law}_params_d* p);
/* cats_{law}_init_d with those parameters. */
cats_status cats_export_init(cats_export_controller* c, const char** bad_param);
/* One sample: the limited command (V); a rejected sample holds the last one and sets c->faults. */
double cats_export_step(cats_export_controller* c, const cats_measurement_d* y, const cats_reference_d* r);
/* Bumpless start from the command u_v the valve has now, at the sample (y, r). */
void cats_export_start(cats_export_controller* c, double u_v, const cats_measurement_d* y, const cats_reference_d* r);
void cats_export_reset(cats_export_controller* c);
/* The law's memory in cats' state order (for logging, or a PLC's retain variables). */
void cats_export_memory(const cats_export_controller* c, double out[CATS_EXPORT_MEMORY_SIZE]);

#ifdef __cplusplus
}}
#endif

#endif /* CATS_EXPORT_H */
)",
                     fmt::arg("scenario", sc.file.filename().string()), fmt::arg("name", sc.name),
                     fmt::arg("law", law.name), fmt::arg("ts", c_number(sc.sim.sample_period_s)),
                     fmt::arg("limit", c_number(sc.sim.command_limit_v)), fmt::arg("size", law.memory_size),
                     fmt::arg("names", fmt::join(law.memory_names, ", ")));
}

std::string export_source(const Law& law) {
  return fmt::format(R"(

void cats_export_params(cats_{law}_params_d* p) {{
  cats_{law}_default_params_d(p);
{fields}  (void)cats_export_inf;
}}

cats_status cats_export_init(cats_export_controller* c, const char** bad_param) {{
  cats_{law}_params_d p;
  cats_export_params(&p);
  return cats_{law}_init_d(c, &p, bad_param);
}}

double cats_export_step(cats_export_controller* c, const cats_measurement_d* y, const cats_reference_d* r) {{
  return cats_{law}_step_d(c, y, r);
}}

void cats_export_start(cats_export_controller* c, double u_v, const cats_measurement_d* y, const cats_reference_d* r) {{
  cats_{law}_start_d(c, u_v, y, r);
}}

void cats_export_reset(cats_export_controller* c) {{ cats_{law}_reset_d(c); }}

void cats_export_memory(const cats_export_controller* c, double out[CATS_EXPORT_MEMORY_SIZE]) {{
{memory}}}
)",
                     fmt::arg("law", law.name), fmt::arg("fields", law.fields), fmt::arg("memory", law.memory_code));
}

// The head of cats_export.c, the same in both precisions.
const std::string kInfHelper = R"(/* Generated by `cats export c`: the scenario's parameters, and the calls. */
#include "cats_export.h"

/* +inf without <math.h> (a one-sided bound) */
static double cats_export_inf(void) {
  volatile double big = 1e308;
  return big * 10.0;
}
)";

constexpr const char* kExample = R"(/* The call sequence at the scenario's sample period (cats export c). A PLC task or a timer
 * interrupt every CATS_EXPORT_SAMPLE_PERIOD_S runs the loop body: read the sensors, step, write
 * the valve. Here the samples come from stdin, one per line,
 *   x_m v_mps p1_pa p2_pa [x_d_m v_d_mps a_d_mps2 j_d_mps3]
 * and each command goes to stdout as "u_v faults". Only this file uses the C library (stdio). */
#include <stdio.h>

#include "cats_export.h"

int main(void) {
  cats_export_controller c;
  const char* bad = 0;
  char line[512];
  if (cats_export_init(&c, &bad) != CATS_OK) { /* once, at start-up */
    fprintf(stderr, "cats_export_init: bad parameter %s\n", bad ? bad : "?");
    return 1;
  }
  while (fgets(line, sizeof line, stdin)) { /* every CATS_EXPORT_SAMPLE_PERIOD_S */
    cats_measurement_d y = {0.0, 0.0, 0.0, 0.0};
    cats_reference_d r = {0.0, 0.0, 0.0, 0.0};
    double u;
    if (sscanf(line, "%lf %lf %lf %lf %lf %lf %lf %lf", &y.x_m, &y.v_mps, &y.p1_pa, &y.p2_pa, &r.x_m, &r.v_mps,
               &r.a_mps2, &r.j_mps3) < 4) {
      continue;
    }
    u = cats_export_step(&c, &y, &r); /* c.faults != 0: a sample was rejected, u is the last command */
    printf("%.17g %u\n", u, c.faults);
  }
  return 0;
}
)";

std::string readme(const Scenario& sc, const Law& law) {
  return fmt::format(R"(cats export c: {name} / {law}

Build the example (any C99 compiler; the library needs sqrt, exp, expm1, sin and cos from libm):
  cc -std=c99 -O2 -Iinclude -I. src/pid.c src/dobapc.c src/adrc.c cats_export.c example.c -o example -lm
Run it on samples "x_m v_mps p1_pa p2_pa [x_d v_d a_d j_d]", one per line:
  echo "0 0 5e5 5e5" | ./example
In a PLC project: add include/, src/*.c and cats_export.[ch]; call cats_export_init once, then
cats_export_step every {ts} s (CATS_EXPORT_SAMPLE_PERIOD_S). docs/embedded.md in cats has the
details (fault flag, bumpless start, float).
)",
                     fmt::arg("name", sc.name), fmt::arg("law", law.name), fmt::arg("ts", c_number(sc.sim.sample_period_s)));
}

// The double export's text for the float law: the _f functions and types, float values.
std::string as_float(std::string text) {
  static const std::regex suffix(R"(\b(cats_[a-z0-9_]+?)_d\b)");
  text = std::regex_replace(text, suffix, "$1_f");
  text = std::regex_replace(text, std::regex(R"(\bdouble\b)"), "float");
  text = std::regex_replace(text, std::regex("%lf"), "%f");
  return std::regex_replace(text, std::regex(R"re("%\.17g %u\\n", u,)re"), R"re("%.9g %u\n", (double)u,)re");
}

void cmd_export_c(const Options& o) {
  const Scenario sc = load_scenario(o.scenario, o.overrides, o.overlay_paths());
  print_warnings(sc);
  const std::string controller = o.controller.empty() ? sc.controller : o.controller;
  (void)make_controller(sc, controller);  // an unknown name, or parameters invalid for this loop
  if (sc.sim.mode != ControlMode::sampled) {
    throw ScenarioError(fmt::format(
        "{}: [control] mode is \"continuous\": cats export c writes the sampled law, at the scenario's sample period; "
        "add --set control.mode=\"sampled\" (and control.sample_period_s=...)",
        sc.file.string()));
  }
  const bool single = o.precision == "float";
  Law law;
  if (controller == "pid") {
    law = pid_law(sc, single);
  } else if (controller == "dobapc") {
    law = dobapc_law(sc, single);
  } else if (controller == "adrc") {
    law = adrc_law(sc, single);
  } else {
    throw ScenarioError(fmt::format("cats export c: controller {} has no embedded law (pid, dobapc and adrc have)", controller));
  }
  const std::filesystem::path dir = o.out.empty() ? default_out(sc, "export-c-" + controller) : std::filesystem::path(o.out);
  OutputTransaction tx = prepare_out_dir(dir, "export-c");
  tx.write([&] {
    const std::filesystem::path root = tx.dir();
    std::filesystem::create_directories(root / "include" / "cats_embedded");
    std::filesystem::create_directories(root / "src");
    for (const EmbeddedSource& f : embedded_sources()) write_file(root / std::filesystem::path(f.path), f.text);
    const auto text = [single](std::string t) { return single ? as_float(std::move(t)) : t; };
    write_file(root / "cats_export.h", text(export_header(sc, law)));
    write_file(root / "cats_export.c", kInfHelper + text(export_source(law)));
    write_file(root / "example.c", text(kExample));
    write_file(root / "README.txt", readme(sc, law));
  });
  tx.commit();
  std::cout << fmt::format("{} / {}: C export at Ts = {} s in {}\n", sc.name, controller, sc.sim.sample_period_s,
                           dir.string());
}

}  // namespace

void register_export_c(CLI::App& export_cmd) {
  static Options o;
  CLI::App* cmd = export_cmd.add_subcommand(
      "c", "Write DIR: cats_embedded's C sources, the scenario's controller parameters (cats_export.[ch]) and an "
           "example main at the scenario's sample period (sampled mode only)");
  add_scenario_options(cmd, o);
  cmd->add_option("--controller", o.controller, "pid, dobapc or adrc (default: [control] controller of the scenario)");
  cmd->add_option("--precision", o.precision,
                  "double (the _d law), or float (the _f law, for a single-precision FPU; as cats' precision = \"float\")")
      ->check(CLI::IsMember({"double", "float"}));
  cmd->add_option("--out", o.out,
                  "Output folder (default: results/<scenario name>/export-c-<controller>); replaced as a whole, and "
                  "only if it is empty or a cats result");
  cmd->callback([] { guarded([] { cmd_export_c(o); }); });
}

}  // namespace cats::cli
