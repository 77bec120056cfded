// cats observe LOG.csv --scenario SCENARIO [--controller NAME] [--out DIR]: a machine's log through a
// controller in shadow and the virtual torque sensor (docs/observe.md).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cats/io/csv_writer.hpp"
#include "cats/observe.hpp"
#include "commands.hpp"
#include "plots.hpp"

namespace cats::cli {
namespace {

struct Options {
  std::string log, scenario, controller, out;
  std::vector<std::string> overrides;
  double max_gap_samples = 10.0;
  bool no_figures = false;
};

Figure observe_figure(const Trajectory& tr, const ObserveStats& st, const std::string& controller) {
  Figure f;
  f.name = "observe";
  f.title = fmt::format("shadow {} beside the machine's controller; virtual torque sensor", controller);
  f.xlabel = "t (s)";
  const std::vector<double> t = tr.column_values("t_s");
  auto line = [&](const std::vector<double>& y, std::string title, std::string colour, std::string style,
                  double scale) {
    Series s{{}, {}, std::move(title), std::move(colour), std::move(style)};
    for (std::size_t k = 0; k < t.size(); ++k) {
      s.x.push_back(t[k]);
      s.y.push_back(y[k] * scale);
    }
    return decimate(s, 2000);
  };
  auto series = [&](std::string_view col, std::string title, std::string colour, std::string style, double scale) {
    return line(tr.column_values(col), std::move(title), std::move(colour), std::move(style), scale);
  };
  Panel u;
  u.ylabel = "valve command";
  u.yunit = "V";
  u.series = {series("u_v", "applied (machine)", "#000000", "lines lw 2", 1.0),
              series("u_shadow_v", fmt::format("shadow {}", controller), palette_colour(0), "lines lw 1.2", 1.0)};
  f.panels.push_back(std::move(u));
  double peak = 0.0;
  for (double v : tr.column_values("observer_t_hat_nm")) peak = std::max(peak, std::abs(v));
  const DisplayUnit eu = engineering_unit("N·m", peak);
  Panel p;
  p.ylabel = "torque";
  p.yunit = eu.name;
  if (st.has_load)
    p.series.push_back(series("load_torque_nm", "load torque (log)", "#000000", "lines lw 2.5", eu.scale));
  p.series.push_back(series("observer_t_hat_nm", "T̂ virtual sensor", palette_colour(1), "lines lw 1.5", eu.scale));
  f.panels.push_back(std::move(p));
  if (st.has_load) {
    // The error with the a-priori bound of include/cats/observe.hpp (it needs the true torque).
    const std::vector<double> th = tr.column_values("observer_t_hat_nm"), load = tr.column_values("load_torque_nm");
    const double bound = std::isfinite(st.torque_error_bound_nm) ? st.torque_error_bound_nm : NAN;
    std::vector<double> e_nm(t.size()), hi(t.size(), bound), lo(t.size(), -bound);
    double peak_e = std::isfinite(bound) ? bound : 0.0;
    for (std::size_t k = 0; k < t.size(); ++k) {
      e_nm[k] = th[k] - load[k];
      if (t[k] - t.front() >= st.settle_s) peak_e = std::max(peak_e, std::abs(e_nm[k]));
    }
    const DisplayUnit ee = engineering_unit("N·m", peak_e);
    Panel e;
    e.ylabel = "T̂ − T";
    e.yunit = ee.name;
    e.ylimits = std::array<double, 2>{-1.5 * peak_e * ee.scale, 1.5 * peak_e * ee.scale};
    e.series = {
        line(e_nm, "virtual sensor's error", palette_colour(1), "lines lw 1.2", ee.scale),
        line(hi, fmt::format("± bound ({} s on)", st.settle_s), palette_colour(1), "lines lw 0.8 dt (4,3)", ee.scale),
        line(lo, "", palette_colour(1), "lines lw 0.8 dt (4,3)", ee.scale)};
    f.panels.push_back(std::move(e));
  }
  if (tr.has_column("shadow_t_hat_nm")) {
    double peak_s = 0.0;
    for (double v : tr.column_values("shadow_t_hat_nm")) peak_s = std::max(peak_s, std::abs(v));
    const DisplayUnit su = engineering_unit("N·m", std::max(peak, peak_s));
    Panel s;
    s.ylabel = fmt::format("T̂ of {}", controller);
    s.yunit = su.name;
    if (st.has_load)
      s.series.push_back(series("load_torque_nm", "load torque (log)", "#000000", "lines lw 2.5", su.scale));
    s.series.push_back(series("shadow_t_hat_nm", fmt::format("T̂ of shadow {} (eq. 11 with γ1)", controller),
                              palette_colour(2), "lines lw 1.2", su.scale));
    f.panels.push_back(std::move(s));
  }
  return f;
}

std::string observe_json(const Options& o, const std::string& controller, const ConditionedLog& log,
                         const ObserveStats& st) {
  nlohmann::ordered_json j;
  j["log"] = o.log;
  j["scenario"] = o.scenario;
  j["controller"] = controller;
  j["period_s"] = log.period_s;
  j["rows_read"] = log.rows_read;
  j["samples"] = st.samples;
  j["resampled"] = log.resampled_count;
  j["duplicates_dropped"] = log.duplicates_dropped;
  j["missing_dropped"] = log.missing_dropped;
  j["velocity_derived"] = log.velocity_derived;
  j["rms_u_v"] = st.rms_u_v;
  j["rms_u_shadow_v"] = st.rms_u_shadow_v;
  j["rms_u_difference_v"] = st.rms_u_difference_v;
  j["max_abs_u_difference_v"] = st.max_abs_u_difference_v;
  j["correlation_u"] = st.correlation_u;
  if (st.has_load) {
    j["settle_s"] = st.settle_s;
    j["rms_load_torque_nm"] = st.rms_load_torque_nm;
    j["rms_torque_error_nm"] = st.rms_torque_error_nm;
    j["max_abs_torque_error_nm"] = st.max_abs_torque_error_nm;
    j["torque_error_bound_nm"] = st.torque_error_bound_nm;
    j["rms_shadow_torque_error_nm"] = st.rms_shadow_torque_error_nm;
    j["max_abs_shadow_torque_error_nm"] = st.max_abs_shadow_torque_error_nm;
  }
  j["warnings"] = log.warnings;
  return j.dump(2) + "\n";
}

void cmd_observe(const Options& o) {
  const Scenario sc = load_scenario(o.scenario, o.overrides);
  print_warnings(sc);
  const std::string controller = o.controller.empty() ? "dobapc" : o.controller;
  (void)controller_entry_for(controller);
  if (!(o.max_gap_samples >= 1.0 && o.max_gap_samples <= 1e6)) {
    throw ScenarioError(fmt::format("--max-gap-samples: expected a number in [1, 1e6], got {}", o.max_gap_samples));
  }
  const ConditionedLog log = condition_log(read_machine_log(o.log), {o.max_gap_samples});
  constexpr std::size_t kMaxWarningsShown = 20;
  for (std::size_t i = 0; i < log.warnings.size() && i < kMaxWarningsShown; ++i) {
    std::cerr << "cats: warning: " << log.warnings[i] << '\n';
  }
  if (log.warnings.size() > kMaxWarningsShown) {
    std::cerr << fmt::format("cats: warning: … {} more in observe.json\n", log.warnings.size() - kMaxWarningsShown);
  }
  ShadowRunner runner(sc, controller, log.period_s, log.velocity_derived, !log.load_torque_nm.empty());
  const std::filesystem::path dir = o.out.empty() ? default_out(sc, "observe") : std::filesystem::path(o.out);
  OutputTransaction tx = prepare_out_dir(dir, "observe");
  ObserveStats st;
  tx.write([&] {
    CsvTrajectoryWriter csv(tx.dir() / "observe.csv");
    TrajectoryRecorder rec;
    FanOut fan({&csv, &rec});
    st = observe_log(log, runner, fan);
    write_file(tx.dir() / "observe.json", observe_json(o, controller, log, st));
    if (o.no_figures) return;
    const FigureReport fig = draw_figures(tx.dir() / "figures", {observe_figure(rec.trajectory(), st, controller)});
    if (fig.status == FigureStatus::failed) throw std::runtime_error(fmt::format("figure not drawn: {}", fig.message));
    if (fig.status == FigureStatus::no_gnuplot) std::cerr << "cats: warning: figure not drawn: " << fig.message << '\n';
  });
  tx.commit();
  std::cout << fmt::format(
      "{}: {} samples at {} s ({} resampled, {} duplicates and {} rows with missing values dropped{})\n", o.log,
      st.samples, log.period_s, log.resampled_count, log.duplicates_dropped, log.missing_dropped,
      log.velocity_derived ? ", v derived from x" : "");
  std::cout << fmt::format("  shadow {}: rms u {:.4g} V, rms u_shadow {:.4g} V, rms difference {:.4g} V, r = {:.4f}\n",
                           controller, st.rms_u_v, st.rms_u_shadow_v, st.rms_u_difference_v, st.correlation_u);
  if (st.has_load) {
    std::cout << fmt::format(
        "  virtual torque sensor after {} s: rms error {:.4g} N·m, max {:.4g} N·m (bound {:.4g}), "
        "rms load {:.4g} N·m\n",
        st.settle_s, st.rms_torque_error_nm, st.max_abs_torque_error_nm, st.torque_error_bound_nm,
        st.rms_load_torque_nm);
    if (std::isfinite(st.rms_shadow_torque_error_nm)) {
      std::cout << fmt::format("  T̂ of shadow {}: rms error {:.4g} N·m, max {:.4g} N·m\n", controller,
                               st.rms_shadow_torque_error_nm, st.max_abs_shadow_torque_error_nm);
    }
  }
  std::cout << fmt::format("results in {}\n", dir.string());
}

}  // namespace

void register_observe(CLI::App& app) {
  static Options o;
  CLI::App* cmd = app.add_subcommand(
      "observe",
      "Replay a machine's log through a controller in shadow (its command computed, never applied) and the paper's "
      "observer as a virtual torque sensor; write DIR/observe.csv, observe.json and a figure (docs/observe.md).");
  cmd->add_option("log", o.log,
                  "The log (CSV): t_s, x_m, p1_pa, p2_pa, u_v; v_mps (else derived from x), load_torque_nm when known")
      ->required();
  cmd->add_option("--scenario", o.scenario, "Scenario file (TOML): the controllers' parameters and the reference")
      ->required();
  cmd->add_option("--set", o.overrides, "Override a scenario key before validation (repeatable), as for cats run")
      ->allow_extra_args(false);
  cmd->add_option(
      "--controller", o.controller,
      fmt::format("Controller in shadow, one of {} (default: dobapc)", fmt::join(controller_names(), ", ")));
  cmd->add_option("--max-gap-samples", o.max_gap_samples,
                  "The longest gap between usable rows that is interpolated, in periods (default 10)");
  cmd->add_option("--out", o.out,
                  "Output folder (default: results/<scenario name>/observe); replaced as a whole, and only if it is "
                  "empty or a cats result");
  cmd->add_flag("--no-figures", o.no_figures, "Write the data without drawing the figure");
  cmd->callback([] { guarded([] { cmd_observe(o); }); });
}

}  // namespace cats::cli
