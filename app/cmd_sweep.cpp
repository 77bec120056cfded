// cats sweep SCENARIO --set KEY=V1,V2,… [--set …] [--controllers pid,dobapc] [--seeds N] [--jobs N]
//            [--metric NAME] [--threshold VALUE] [--out DIR]
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/io/results.hpp"
#include "cats/sweep.hpp"
#include "commands.hpp"
#include "plots.hpp"
#include "progress.hpp"

namespace cats::cli {
namespace {

struct Options {
  std::string scenario;
  std::vector<std::string> sets;
  std::string controllers = "pid,dobapc";
  std::size_t seeds = 1;
  unsigned jobs = 0;
  std::string metric = "max_abs_error_after_0p3s_m";
  std::optional<double> threshold;
  std::string out;
};


std::optional<double> as_number(const std::string& v) {
  try {
    std::size_t used = 0;
    const double x = std::stod(v, &used);
    if (used == v.size() && std::isfinite(x)) return x;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

// sweep_plot.dat and sweep.gp: the metric against the first swept key, one curve per controller
// (and per combination of the other swept keys), the worst (largest) value over the seeds;
// incomplete runs are left out. Log axes when all values are positive and span a decade or more.
void write_plot(const std::filesystem::path& dir, const SweepSpec& spec, const std::vector<SweepRow>& rows,
                const Options& o) {
  // The first swept key with more than one value (a single-valued --set is a plain override).
  std::size_t x_index = 0;
  while (x_index + 1 < spec.axes.size() && spec.axes[x_index].values.size() < 2) ++x_index;
  const SweepAxis& xaxis = spec.axes[x_index];
  std::vector<double> xs;
  bool numeric = true;
  for (const auto& v : xaxis.values) {
    const auto x = as_number(v);
    numeric = numeric && x.has_value();
    xs.push_back(x.value_or(0.0));
  }
  if (!numeric) {
    for (std::size_t i = 0; i < xs.size(); ++i) xs[i] = static_cast<double>(i);
  }
  // curve label → (x index → worst value)
  std::map<std::string, std::map<std::size_t, double>> curves;
  std::map<std::string, std::set<std::size_t>> failed;  // a point with any failed seed
  std::vector<std::string> order;
  for (const SweepRow& row : rows) {
    std::string label = row.controller;
    for (std::size_t a = 0; a < spec.axes.size(); ++a) {
      if (a != x_index && spec.axes[a].values.size() > 1) label += fmt::format(" {}={}", spec.axes[a].key, row.values[a]);
    }
    const std::size_t xi = static_cast<std::size_t>(
        std::find(xaxis.values.begin(), xaxis.values.end(), row.values[x_index]) - xaxis.values.begin());
    if (std::find(order.begin(), order.end(), label) == order.end()) order.push_back(label);
    const auto it = std::find_if(row.metrics.begin(), row.metrics.end(), [&](const auto& kv) { return kv.first == o.metric; });
    if (!row.complete || it == row.metrics.end()) {
      failed[label].insert(xi);
      continue;
    }
    auto& c = curves[label];
    c[xi] = c.count(xi) ? std::max(c[xi], it->second) : it->second;
  }
  for (const auto& [label, points] : failed) {
    for (std::size_t xi : points) curves[label].erase(xi);
  }
  // summary.md: the plotted values as a table, "failed" where a run did not complete.
  std::string md = fmt::format("{} (worst over {} seed(s)) against {}\n\n| {} |", o.metric, spec.seeds, xaxis.key, xaxis.key);
  for (const auto& label : order) md += fmt::format(" {} |", label);
  md += "\n|---|";
  for (std::size_t i = 0; i < order.size(); ++i) md += "---|";
  md += "\n";
  for (std::size_t xi = 0; xi < xaxis.values.size(); ++xi) {
    md += fmt::format("| {} |", xaxis.values[xi]);
    for (const auto& label : order) {
      const auto& c = curves[label];
      md += c.count(xi) ? fmt::format(" {:.4g} |", c.at(xi)) : std::string(failed[label].count(xi) ? " failed |" : " |");
    }
    md += "\n";
  }
  write_file_atomic(dir / "summary.md", md);
  std::cout << md;
  std::string dat;
  double ymin = std::numeric_limits<double>::infinity(), ymax = 0.0;
  bool ypos = true;
  bool any_finite = false;
  for (const auto& label : order) {
    if (curves[label].empty()) curves[label][0] = std::numeric_limits<double>::quiet_NaN();  // keep indices aligned
    dat += fmt::format("# {}\n", label);
    for (const auto& [xi, y] : curves[label]) {
      dat += fmt::format("{} {}\n", xs[xi], y);
      if (std::isnan(y)) continue;
      any_finite = true;
      ypos = ypos && y > 0.0;
      ymin = std::min(ymin, y);
      ymax = std::max(ymax, y);
    }
    dat += "\n\n";
  }
  write_file_atomic(dir / "sweep_plot.dat", dat);
  const double xmin = *std::min_element(xs.begin(), xs.end());
  const double xmax = *std::max_element(xs.begin(), xs.end());
  const bool logx = numeric && xmin > 0.0 && xmax >= 10.0 * xmin;
  const bool logy = ypos && !order.empty() && ymax >= 10.0 * ymin;
  std::string gp = "set datafile commentschars '#'\nset datafile missing 'nan'\nset grid\nset key below\n";
  gp += fmt::format("set xlabel {}\nset ylabel {}\n", gnuplot_quote(xaxis.key), gnuplot_quote(o.metric));
  gp += fmt::format("set title {}\n", gnuplot_quote(fmt::format("{}: {}", spec.scenario.filename().string(), o.metric)));
  if (logx) gp += "set logscale x\n";
  if (logy) gp += "set logscale y\nset format y '%.0e'\n";
  if (!numeric) {
    gp += "set xtics (";
    for (std::size_t i = 0; i < xaxis.values.size(); ++i) gp += fmt::format("{}{} {}", i ? ", " : "", gnuplot_quote(xaxis.values[i]), i);
    gp += ")\n";
  }
  std::string plot = "plot ";
  for (std::size_t i = 0; i < order.size(); ++i) {
    plot += fmt::format("{}'sweep_plot.dat' index {} using 1:2 with linespoints lw 2 title {}", i ? ", " : "", i,
                        gnuplot_quote(order[i]));
  }
  if (o.threshold) {
    plot += fmt::format("{}{} with lines dt 2 lc rgb 'black' title {}", order.empty() ? "" : ", ", *o.threshold,
                        gnuplot_quote(fmt::format("threshold {}", *o.threshold)));
  }
  if (!any_finite) {
    plot = fmt::format("set label {} at graph 0.3, 0.5\nplot [0:1] NaN notitle",
                       gnuplot_quote(order.empty() ? "no complete run" : "no finite value of " + o.metric));
    gp += "unset logscale y\n";
  }
  gp += "set terminal pngcairo size 1000,650 noenhanced\nset output 'sweep.png'\n" + plot + "\n";
  gp += "set terminal svg size 1000,650 noenhanced\nset output 'sweep.svg'\n" + plot + "\nunset output\n";
  write_file_atomic(dir / "sweep.gp", gp);
  std::string why;
  if (!run_gnuplot(dir, "sweep.gp", why)) {
    // A failing gnuplot is a failed write (the folder is not committed), a missing one a warning.
    if (gnuplot_available()) throw std::runtime_error("gnuplot failed" + gnuplot_messages(dir / "gnuplot.log"));
    std::cerr << fmt::format("cats: warning: plot not drawn: {}; sweep.csv is complete\n", why);
  }
}

void cmd_sweep(const Options& o) {
  install_stop_handlers();
  SweepSpec spec;
  spec.scenario = o.scenario;
  if (o.sets.empty()) throw ScenarioError("--set KEY=V1,V2,… is required (at least one swept key)");
  for (const auto& s : o.sets) spec.axes.push_back(parse_sweep_axis(s));
  spec.controllers = controller_list(o.controllers);
  spec.seeds = o.seeds;
  validate_sweep(spec);
  {
    const Scenario base = load_scenario(spec.scenario);
    bool known = false;
    std::vector<std::string> names;
    for (const auto& c : spec.controllers) {
      for (const auto& n : metric_names(base, c)) {
        known = known || n == o.metric;
        if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
      }
    }
    if (!known) {
      throw ScenarioError(fmt::format("--metric {}: no such metric (known: {})", o.metric, fmt::join(names, ", ")));
    }
  }
  const Scenario base = load_scenario(spec.scenario);
  const std::filesystem::path dir = o.out.empty() ? default_out(base, "sweep") : std::filesystem::path(o.out);
  OutputTransaction tx = prepare_out_dir(dir, "sweep");

  std::vector<SweepRow> rows;
  {
    Progress bar(fmt::format("sweep {}", base.name), 0.0, "runs");
    rows = run_sweep(spec, o.jobs, [&bar](std::size_t done, std::size_t total) {
      bar.set_total(static_cast<double>(total));
      bar(static_cast<double>(done) / static_cast<double>(total));
    });
  }
  std::size_t failed = 0;
  for (const auto& r : rows) failed += r.complete ? 0 : 1;
  std::string csv = sweep_csv(spec, rows);
  const int stop = stop_requested();
  if (stop != 0) {  // a signal: the runs still going stopped, and those not started ran no further than t = 0
    csv += fmt::format("# incomplete: interrupted by {}; {} of {} runs complete\n",
                       stop == SIGINT ? "SIGINT" : stop == SIGTERM ? "SIGTERM" : fmt::format("signal {}", stop),
                       rows.size() - failed, rows.size());
  }
  tx.write([&] {
    write_file(tx.dir() / "sweep.csv", csv);
    if (stop == 0) {
      try {
        write_plot(tx.dir(), spec, rows, o);
      } catch (const OutputError&) {
        throw;
      } catch (const std::runtime_error& e) {
        throw std::runtime_error(fmt::format("plot not drawn, {} is left as it was: {}", dir.string(), e.what()));
      }
    } else {
      std::cerr << "cats: plot not drawn: interrupted; sweep.csv is marked incomplete\n";
    }
  });
  tx.commit();
  std::cout << fmt::format("{} runs, {} complete, {} failed; results in {}\n", rows.size(), rows.size() - failed,
                           failed, dir.string());
}

}  // namespace

void register_sweep(CLI::App& app) {
  static Options o;
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Run a scenario over a grid of values × seeds × controllers in parallel; write DIR/sweep.csv "
               "and a plot of one metric against the first swept key (sweep.png, sweep.svg).");
  cmd->add_option("scenario", o.scenario, "Scenario file (TOML)")->required();
  cmd->add_option("--set", o.sets,
                  "Swept key and its values, KEY=V1,V2,… (repeatable; the grid is the product; the first "
                  "key with several values is the plot's x axis; a single value is a plain override)")
      ->allow_extra_args(false);
  cmd->add_option("--controllers", o.controllers, "Comma-separated controllers (default: pid,dobapc)");
  cmd->add_option("--seeds", o.seeds, "Seeds per grid point: scenario.seed + 0 … N−1 (default 1)")
      ->check(positive_integer());
  cmd->add_option("--jobs", o.jobs, "Worker threads (default: one per hardware thread)")->check(positive_integer());
  cmd->add_option("--metric", o.metric, "Metric to plot (default max_abs_error_after_0p3s_m)");
  cmd->add_option("--threshold", o.threshold, "Draw this value of the metric as a dashed line (e.g. 5e-5)");
  cmd->add_option("--out", o.out,
                  "Output folder (default: results/<scenario name>/sweep); replaced as a whole, and only if it is "
                  "empty or a cats result");
  add_progress_options(cmd);
  cmd->callback([] { guarded([] { cmd_sweep(o); }); });
}

}  // namespace cats::cli
