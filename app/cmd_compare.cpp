// cats compare SCENARIO [--controllers A,B] [--out DIR] [--no-figures] [--format csv|mat|h5]
#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
#include <variant>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/io/results.hpp"
#include "cats/run.hpp"
#include "commands.hpp"
#include "plots.hpp"
#include "progress.hpp"

namespace cats::cli {
namespace {

struct Options : ScenarioOptions {
  std::string controllers;  // set to the registry's default_compare_controllers() in register_compare
  bool no_figures = false;
  OutputFormat format = OutputFormat::csv;
};

// One row of the comparison: a metric (shown in its display unit, plots.hpp), and what section 4
// reports in that unit.
struct Row {
  std::string label;
  std::string metric;
  std::string paper;  // the paper's figure for its controller (AMESim rig), if it quotes one
};

const std::vector<Row>& rows() {
  static const std::vector<Row> r = {
      {"max |e|", "max_abs_error_m", "0.13 (PID > 2x)"},
      {"max |e| after 0.3 s", "max_abs_error_after_0p3s_m", "0.05"},
      {"RMS e", "rms_error_m", ""},
      {"max |u|", "max_abs_u_v", ""},
      {"max |s|", "max_abs_s_mps", "0.04"},
      {"max |s| after 0.3 s", "max_abs_s_mps_after_0p3s", "0.01"},
      {"max |x3 - y3|", "max_abs_z3_pa", "10"},
      {"max |x3 - y3| after 0.3 s", "max_abs_z3_pa_after_0p3s", "5"},
      {"max |v - v_hat|", "max_abs_v_tilde_mps", "3"},
  };
  return r;
}

bool is_paper_test(const Scenario& sc) {
  const auto* ref = std::get_if<Signal::Constant>(&sc.reference_m.kind());
  return std::holds_alternative<Signal::PaperLoad>(sc.load_force_n.kind()) && ref && ref->value == 0.0;
}

std::optional<double> find_metric(const Metrics& m, const std::string& name) {
  for (const auto& [k, v] : m) {
    if (k == name) return v;
  }
  return std::nullopt;
}

std::string table(const Scenario& sc, const std::vector<RunOutput>& runs, bool markdown) {
  const bool paper = is_paper_test(sc);
  std::vector<std::string> head = {"metric"};
  for (const RunOutput& r : runs) head.push_back(r.controller);
  if (paper) head.emplace_back("paper, dobapc (AMESim)");
  std::vector<std::vector<std::string>> body;
  for (const Row& row : rows()) {
    const DisplayUnit unit = display_unit(row.metric);
    std::vector<std::string> line = {fmt::format("{} ({})", row.label, unit.name)};
    bool any = false;
    for (const RunOutput& r : runs) {
      const auto v = find_metric(r.metrics, row.metric);
      line.push_back(v ? fmt::format("{:.4g}", *v * unit.scale) : "-");
      any = any || v.has_value();
    }
    if (!any) continue;
    if (paper) line.push_back(row.paper.empty() ? "-" : row.paper);
    body.push_back(std::move(line));
  }
  std::vector<std::string> wall = {"wall time (s)"};
  std::vector<std::string> done = {"complete"};
  std::vector<std::string> spec = {"spec (docs/spec.md)"};
  for (const RunOutput& r : runs) {
    wall.push_back(fmt::format("{:.3f}", r.result.wall_time_s));
    done.push_back(r.result.complete ? "yes" : fmt::format("NO (t = {:.4g} s)", r.result.end_time_s));
    spec.push_back(r.spec.pass ? "pass" : fmt::format("FAIL ({})", r.spec.violations.size()));
  }
  if (paper) {
    wall.emplace_back("-");
    done.emplace_back("-");
    spec.emplace_back("-");
  }
  body.push_back(wall);
  body.push_back(done);
  body.push_back(spec);

  std::vector<std::size_t> width(head.size());
  for (std::size_t c = 0; c < head.size(); ++c) {
    width[c] = head[c].size();
    for (const auto& line : body) width[c] = std::max(width[c], line[c].size());
  }
  std::string out;
  auto emit = [&](const std::vector<std::string>& line) {
    for (std::size_t c = 0; c < line.size(); ++c) {
      if (markdown) {
        std::string cell;
        for (char ch : line[c]) cell += ch == '|' ? std::string("\\|") : std::string(1, ch);
        out += fmt::format("| {} ", cell);
      } else {
        out += c == 0 ? fmt::format("{:<{}}", line[c], width[c]) : fmt::format("  {:>{}}", line[c], width[c]);
      }
    }
    out += markdown ? "|\n" : "\n";
  };
  emit(head);
  if (markdown) {
    out += "|---|";
    for (std::size_t c = 1; c < head.size(); ++c) out += "---:|";
    out += "\n";
  }
  for (const auto& line : body) emit(line);
  // Under the table, the keys each failing run violates, with value and limit.
  for (const RunOutput& r : runs) {
    if (r.spec.pass) continue;
    std::string keys;
    for (const SpecViolation& v : r.spec.violations) {
      keys += keys.empty() ? "" : ", ";
      keys += std::isnan(v.limit) ? fmt::format("{} (t = {:.4g} s)", v.key, v.value)
                                  : fmt::format("{} {:.4g} > {:.4g}", v.key, v.value, v.limit);
    }
    out += fmt::format("\n{} fails the spec: {}\n", r.controller, keys);
  }
  return out;
}

// column × scale against t, for a figure.
Series series(const RunOutput& run, const std::string& column, double scale, std::string title, std::string colour,
              std::string style = "lines lw 1.5") {
  const Trajectory& tr = run.result.trajectory;
  Series s{tr.column_values("t_s"), tr.column_values(column), std::move(title), std::move(colour), std::move(style)};
  for (double& y : s.y) y *= scale;
  return s;
}

double max_abs(const std::vector<const RunOutput*>& runs, const std::string& column) {
  double m = 0.0;
  for (const RunOutput* r : runs) {
    for (double v : r->result.trajectory.column_values(column)) {
      if (std::isfinite(v)) m = std::max(m, std::abs(v));
    }
  }
  return m;
}

Panel panel(std::string ylabel, std::string yunit, std::vector<Series> series) {
  Panel p;
  p.ylabel = std::move(ylabel);
  p.yunit = std::move(yunit);
  p.series = std::move(series);
  return p;
}

Figure figure(std::string name, std::string title, std::vector<Panel> panels) {
  Figure f;
  f.name = std::move(name);
  f.title = std::move(title);
  f.xlabel = "t (s)";
  f.panels = std::move(panels);
  return f;
}

// The paper's Figs 5-7, each controller in its own colour (plots.hpp) in every figure, true values
// in black; the errors the paper discusses (e, x3 - y3, v - v_hat) in panels of their own.
std::vector<Figure> paper_figures(const Scenario& sc, const std::vector<RunOutput>& runs) {
  const std::string black = "#000000";
  const std::string truth = "lines lw 2.5";
  const std::string dashed = "lines lw 1.5 dt (6,3)";
  std::vector<const RunOutput*> all;
  for (const RunOutput& r : runs) all.push_back(&r);
  auto title = [&sc](std::string_view what) { return fmt::format("{}: {}", sc.name, what); };

  const DisplayUnit mm = display_unit("x_m");
  const DisplayUnit e_unit = engineering_unit("m", max_abs(all, "error_m"));
  Figure f5a = figure("fig5a_tracking", title("Fig 5a, tracking of the torque cylinder displacement"),
                      {panel("x", mm.name, {series(runs.front(), "xd_m", mm.scale, "x_d", black, truth)}),
                       panel("e = x - x_d", e_unit.name, {})});
  Figure f5b = figure("fig5b_control_voltage", title("Fig 5b, control input voltage"),
                      {panel("u", display_unit("u_v").name, {})});
  for (const RunOutput& r : runs) {
    const std::string c = controller_colour(r.controller);
    f5a.panels[0].series.push_back(series(r, "x_m", mm.scale, r.controller, c));
    f5a.panels[1].series.push_back(series(r, "error_m", e_unit.scale, r.controller, c));
    f5b.panels[0].series.push_back(series(r, "u_v", display_unit("u_v").scale, r.controller, c));
  }
  std::vector<Figure> figs = {f5a, f5b};
  // Figs 6-7 show the paper's controller's internals: the first run that logs them.
  const auto dob = std::find_if(runs.begin(), runs.end(), [](const RunOutput& r) {
    const auto& cols = r.result.trajectory.columns;
    return std::find(cols.begin(), cols.end(), "y3_pa") != cols.end() && std::find(cols.begin(), cols.end(), "t_hat_nm") != cols.end();
  });
  if (dob == runs.end()) return figs;
  const RunOutput& d = *dob;
  const std::string c = controller_colour(d.controller);

  figs.push_back(figure("fig6a_sliding_surface", title("Fig 6a, sliding surface s (dobapc)"),
                        {panel("s", display_unit("s_mps").name, {series(d, "s_mps", display_unit("s_mps").scale, "s", c)})}));

  // Pressures: the axis never goes beyond [Pt, Ps] plus 5 % (a spike is marked, not autoscaled).
  const DisplayUnit bar = display_unit("p1_pa");
  const double pt = sc.reduced.tank_pressure_pa * bar.scale, ps = sc.reduced.supply_pressure_pa * bar.scale;
  const double margin = 0.05 * (ps - pt);
  Panel pressure = panel("pressure", bar.name,
                         {series(d, "p1_pa", bar.scale, "x3 = P1", black, truth),
                          series(d, "y3_pa", bar.scale, "y3", c, dashed)});
  pressure.ylimits = std::array{pt - margin, ps + margin};
  Panel z3 = panel("x3 - y3", bar.name, {series(d, "z3_pa", bar.scale, "x3 - y3", c)});
  z3.ylimits = std::array{-(ps - pt) - margin, (ps - pt) + margin};
  figs.push_back(figure("fig6b_pressure", title("Fig 6b, active chamber pressure x3 and virtual command y3 (dobapc)"),
                        {pressure, z3}));

  const DisplayUnit mms = display_unit("v_mps");
  figs.push_back(figure("fig7a_velocity", title("Fig 7a, velocity and its observer estimate (dobapc)"),
                        {panel("v", mms.name,
                               {series(d, "v_mps", mms.scale, "v", black, truth),
                                series(d, "v_hat_mps", mms.scale, "v_hat (observer)", c, dashed)}),
                         panel("v - v_hat", mms.name, {series(d, "v_tilde_mps", mms.scale, "v - v_hat", c)})}));

  const DisplayUnit torque = engineering_unit("N·m", max_abs({&d}, "load_torque_nm"));
  const DisplayUnit b = engineering_unit("N·m·s", max_abs({&d}, "b_hat_n_m_s"));
  figs.push_back(figure("fig7b_estimates", title("Fig 7b, torque estimate T_hat beside the true load torque, and B_hat (dobapc)"),
                        {panel("torque", torque.name,
                               {series(d, "load_torque_nm", torque.scale, "T (true)", black, truth),
                                series(d, "t_hat_nm", torque.scale, "T_hat", c, dashed)}),
                         panel("B_hat", b.name, {series(d, "b_hat_n_m_s", b.scale, "B_hat", c)})}));
  return figs;
}

void cmd_compare(const Options& o) {
  install_stop_handlers();
  const Scenario sc = load_scenario(o.scenario, o.overrides, o.overlay_paths());
  print_warnings(sc);
  const std::vector<std::string> controllers = controller_list(o.controllers);
  for (const std::string& c : controllers) (void)make_controller(sc, c);  // reject unknown names first
  const std::filesystem::path dir = o.out.empty() ? std::filesystem::path("results") / sc.name : std::filesystem::path(o.out);
  OutputTransaction tx = prepare_out_dir(dir, "compare");
  std::vector<RunOutput> runs;
  bool all_ok = true;
  bool drawn = false;
  std::string text;
  tx.write([&] {
    for (const std::string& c : controllers) {
      if (stop_requested() != 0) break;  // interrupted: start no other run
      runs.push_back(run_and_write(sc, c, tx.dir() / c, true, o.format));
      all_ok = all_ok && runs.back().result.complete;
    }
    text = table(sc, runs, false);
    write_file(tx.dir() / "comparison.txt", text);
    write_file(tx.dir() / "comparison.md", table(sc, runs, true));
    if (stop_requested() != 0) {
      std::cerr << "cats: figures not drawn: interrupted\n";
      return;
    }
    if (o.no_figures) return;
    const FigureReport fig = draw_figures(tx.dir() / "figures", paper_figures(sc, runs));
    drawn = fig.status == FigureStatus::drawn;
    if (fig.status == FigureStatus::failed && stop_requested() != 0) {  // the signal reached gnuplot too
      std::error_code ec;
      std::filesystem::remove_all(tx.dir() / "figures", ec);
      std::cerr << "cats: figures not drawn: interrupted\n";
    } else if (fig.status == FigureStatus::failed) {  // a failing gnuplot is a failed write, not a warning
      throw std::runtime_error(fmt::format("figures not drawn, {} is left as it was: {} (--no-figures writes the "
                                           "data without them)", dir.string(), fig.message));
    } else if (fig.status == FigureStatus::no_gnuplot) {
      std::cerr << "cats: warning: figures not drawn: " << fig.message << '\n';
    }
  });
  tx.commit();  // the table is printed only once the folder that holds it is in place
  std::cout << fmt::format("{}: {} plant, {} control, {} s\n\n{}", sc.name, sc.plant_model,
                           sc.sim.mode == ControlMode::sampled ? "sampled" : "continuous", sc.sim.duration_s, text);
  for (const RunOutput& r : runs) say_if_partial(r, dir / r.controller);
  if (drawn) std::cout << fmt::format("\nfigures (PNG, SVG) in {}\n", (dir / "figures").string());
  std::cout << fmt::format("results in {}\n", dir.string());
  if (!all_ok && stop_requested() == 0) exit_status() = kExitDiverged;
}

}  // namespace

void register_compare(CLI::App& app) {
  static Options o;
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Run several controllers on one scenario; write each run's files (DIR/<controller>/), a side-by-side table "
      "(DIR/comparison.txt, .md) and the paper's Figs 5-7 as PNG and SVG (DIR/figures/, needs gnuplot).");
  add_scenario_options(cmd, o);
  o.controllers = fmt::format("{}", fmt::join(default_compare_controllers(), ","));
  cmd->add_option("--controllers", o.controllers,
                  fmt::format("Comma-separated controllers, of {} (default {})", fmt::join(controller_names(), ", "),
                              fmt::join(default_compare_controllers(), ",")));
  cmd->add_option("--out", o.out,
                  "Output folder (default results/<scenario name>); replaced as a whole, and only if it is empty "
                  "or a cats result");
  cmd->add_flag("--no-figures", o.no_figures, "Write the runs and the table only: no gnuplot figures");
  add_format_option(cmd, o.format);
  add_progress_options(cmd);
  cmd->callback([] { guarded([] { cmd_compare(o); }); });
}

}  // namespace cats::cli
