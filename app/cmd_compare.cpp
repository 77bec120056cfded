// cats compare SCENARIO [--controllers pid,dobapc] [--out DIR]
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
  std::string controllers = "pid,dobapc";
};

// One row of the comparison: a metric shown in display units, and what section 4 reports.
struct Row {
  std::string label;
  std::string metric;
  double scale;
  std::string paper;  // the paper's figure for its controller (AMESim rig), if it quotes one
};

const std::vector<Row>& rows() {
  static const std::vector<Row> r = {
      {"max |e| (mm)", "max_abs_error_m", 1e3, "0.13 (PID > 2x)"},
      {"max |e| after 0.3 s (mm)", "max_abs_error_after_0p3s_m", 1e3, "0.05"},
      {"RMS e (mm)", "rms_error_m", 1e3, ""},
      {"max |u| (V)", "max_abs_u_v", 1.0, ""},
      {"max |s| (m/s)", "max_abs_s", 1.0, "0.04"},
      {"max |s| after 0.3 s (m/s)", "max_abs_s_after_0p3s", 1.0, "0.01"},
      {"max |x3 - y3| (bar)", "max_abs_z3_pa", 1e-5, "10"},
      {"max |x3 - y3| after 0.3 s (bar)", "max_abs_z3_pa_after_0p3s", 1e-5, "5"},
      {"max |v - v_hat| (mm/s)", "max_abs_v_tilde_mps", 1e3, "3"},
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
    std::vector<std::string> line = {row.label};
    bool any = false;
    for (const RunOutput& r : runs) {
      const auto v = find_metric(r.metrics, row.metric);
      line.push_back(v ? fmt::format("{:.4g}", *v * row.scale) : "-");
      any = any || v.has_value();
    }
    if (!any) continue;
    if (paper) line.push_back(row.paper.empty() ? "-" : row.paper);
    body.push_back(std::move(line));
  }
  std::vector<std::string> wall = {"wall time (s)"};
  std::vector<std::string> done = {"complete"};
  for (const RunOutput& r : runs) {
    wall.push_back(fmt::format("{:.3f}", r.result.wall_time_s));
    done.push_back(r.result.complete ? "yes" : fmt::format("NO (t = {:.4g} s)", r.result.end_time_s));
  }
  if (paper) {
    wall.emplace_back("-");
    done.emplace_back("-");
  }
  body.push_back(wall);
  body.push_back(done);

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
  return out;
}

std::vector<Figure> paper_figures(const std::filesystem::path& dir, const std::vector<RunOutput>& runs) {
  auto csv = [&dir](const std::string& c) { return dir / c / "trajectory.csv"; };
  const std::string t = col("t_s");
  Figure f5a{"fig5a_tracking", "Fig 5a: tracking of the torque cylinder displacement", "t (s)", "x (mm)", "", false,
             false, {}};
  Figure f5b{"fig5b_control_voltage", "Fig 5b: control input voltage", "t (s)", "u (V)", "", false, false, {}};
  f5a.series.push_back({csv(runs.front().controller), t, col("xd_m", 1e3), "x_d", "lines lw 2 lc rgb 'black'"});
  for (const RunOutput& r : runs) {
    f5a.series.push_back({csv(r.controller), t, col("x_m", 1e3), r.controller});
    f5b.series.push_back({csv(r.controller), t, col("u_v"), r.controller});
  }
  std::vector<Figure> figs = {f5a, f5b};
  const auto dob = std::find_if(runs.begin(), runs.end(), [](const RunOutput& r) { return r.controller == "dobapc"; });
  if (dob != runs.end()) {
    const auto d = csv("dobapc");
    figs.push_back({"fig6a_sliding_surface", "Fig 6a: sliding surface s (dobapc)", "t (s)", "s (m/s)", "", false,
                    false, {{d, t, col("s"), "s"}}});
    figs.push_back({"fig6b_pressure", "Fig 6b: active chamber pressure x3 and virtual command y3 (dobapc)", "t (s)",
                    "pressure (bar)", "", false, false,
                    {{d, t, col("p1_pa", 1e-5), "x3 = P1"}, {d, t, col("y3_pa", 1e-5), "y3", "lines dt 2 lw 1.5"}}});
    figs.push_back({"fig7a_velocity", "Fig 7a: velocity and its observer estimate (dobapc)", "t (s)", "v (mm/s)", "",
                    false, false,
                    {{d, t, col("v_mps", 1e3), "v"}, {d, t, col("v_hat_mps", 1e3), "v̂ (observer)", "lines dt 2 lw 1.5"}}});
    figs.push_back({"fig7b_estimates", "Fig 7b: torque estimate beside the true load torque, and B̂ (dobapc)",
                    "t (s)", "torque (N·m)", "B̂ (N·m·s)", false, false,
                    {{d, t, col("load_torque_nm"), "T (true)", "lines lw 2 lc rgb 'black'"},
                     {d, t, col("t_hat_nm"), "T̂"},
                     {d, t, col("b_hat"), "B̂ (right axis)", "lines dt 2 lw 1.5", true}}});
  }
  return figs;
}

void cmd_compare(const Options& o) {
  install_stop_handlers();
  const Scenario sc = load_scenario(o.scenario, o.overrides);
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
      runs.push_back(run_and_write(sc, c, tx.dir() / c));
      all_ok = all_ok && runs.back().result.complete;
    }
    text = table(sc, runs, false);
    write_file(tx.dir() / "comparison.txt", text);
    write_file(tx.dir() / "comparison.md", table(sc, runs, true));
    if (stop_requested() != 0) {
      std::cerr << "cats: figures not drawn: interrupted\n";
      return;
    }
    std::string why;
    drawn = draw_figures(tx.dir() / "figures", paper_figures(tx.dir(), runs), why);
    if (!drawn && stop_requested() != 0) {  // the signal reached gnuplot too: no half-drawn figures
      std::error_code ec;
      std::filesystem::remove_all(tx.dir() / "figures", ec);
      std::cerr << "cats: figures not drawn: interrupted\n";
      return;
    }
    if (!drawn && gnuplot_available()) {  // a failing gnuplot is a failed write, not a warning
      throw std::runtime_error(fmt::format("figures not drawn, {} is left as it was: gnuplot failed{}", dir.string(),
                                           gnuplot_messages(tx.dir() / "figures" / "gnuplot.log")));
    }
    if (!drawn) std::cerr << "cats: figures not drawn: " << why << '\n';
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
  cmd->add_option("--controllers", o.controllers, "Comma-separated controllers (default pid,dobapc)");
  cmd->add_option("--out", o.out,
                  "Output folder (default results/<scenario name>); replaced as a whole, and only if it is empty "
                  "or a cats result");
  add_progress_options(cmd);
  cmd->callback([] { guarded([] { cmd_compare(o); }); });
}

}  // namespace cats::cli
