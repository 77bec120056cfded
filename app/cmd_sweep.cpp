// cats sweep SCENARIO --set KEY=V1,V2,… [--set …] [--sample KEY=DIST --runs N [--seed S] [--lhs]] [--overlay FILE]
//            [--controllers A,B] [--seeds N] [--jobs N]
//            [--metric NAME] [--threshold VALUE] [--out DIR] [--max-runs N] [--allow-failures] [--no-figures]
//            [--shard K/N] [--format csv|mat|h5]
#include <cmath>
#include <csignal>
#include <fstream>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/io/csv_writer.hpp"
#include "cats/io/results.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sweep.hpp"
#include "commands.hpp"
#include "montecarlo_report.hpp"
#include "plots.hpp"
#include "progress.hpp"
#include "sweep_cli.hpp"

namespace cats::cli {
namespace {

using Options = SweepOptions;

// summary.md (also printed) and the plot (sweep.png, .svg, with sweep.gp and sweep.dat): the
// metric, in its display unit (plots.hpp), against the first key with several values; one curve
// per controller × other swept values, the worst value over the seeds. A point where any seed
// failed is "failed" in the table and a cross at the bottom of the plot. A controller the x key
// does not apply to is one value whatever x: a flat dotted line. Log axes when all values are
// positive and span a decade or more. Returns the plot's status.
FigureReport write_plot(const std::filesystem::path& dir, const SweepSpec& spec, const std::vector<SweepRow>& rows,
                        const Options& o) {
  // The first swept key with more than one value (a single-valued --set is a plain override).
  std::size_t x_index = 0;
  while (x_index + 1 < spec.axes.size() && spec.axes[x_index].values.size() < 2) ++x_index;
  const SweepAxis& xaxis = spec.axes[x_index];
  std::vector<double> xs;
  bool numeric = true;
  for (const auto& v : xaxis.values) {
    const auto x = finite_number(v);
    numeric = numeric && x.has_value();
    xs.push_back(x.value_or(0.0));
  }
  if (!numeric) {
    for (std::size_t i = 0; i < xs.size(); ++i) xs[i] = static_cast<double>(i);
  }
  const DisplayUnit unit = display_unit(o.metric);

  struct Curve {
    std::string label;
    std::string controller;
    std::string others;  // the other swept values, "key=value …"
    bool flat = false;   // the x key does not apply to this controller
    std::map<std::size_t, double> worst;  // x index → worst value (display unit)
    std::set<std::size_t> failed;         // x index with a failed seed
    std::map<std::size_t, std::pair<std::size_t, std::size_t>> spec;  // x index → (runs failing the spec, runs)
    std::map<std::size_t, std::set<std::string>> violated;            // x index → the keys they violate
  };
  std::vector<Curve> curves;
  for (const SweepRow& row : rows) {
    std::string others;
    for (std::size_t a = 0; a < spec.axes.size(); ++a) {
      if (a != x_index && spec.axes[a].values.size() > 1 && !row.values[a].empty()) {
        // dobapc.discretisation on a dobapc curve reads "dobapc discretisation=zoh"
        std::string_view key = spec.axes[a].key;
        if (key.starts_with(row.controller + ".")) key.remove_prefix(row.controller.size() + 1);
        others += fmt::format("{}{}={}", others.empty() ? "" : " ", key, row.values[a]);
      }
    }
    const bool flat = row.values[x_index].empty();
    std::string label = row.controller + (others.empty() ? "" : " " + others);
    if (flat) label += fmt::format(" (any {})", xaxis.key);
    auto c = std::find_if(curves.begin(), curves.end(), [&](const Curve& k) { return k.label == label; });
    if (c == curves.end()) {
      curves.push_back({label, row.controller, others, flat, {}, {}, {}, {}});
      c = curves.end() - 1;
    }
    const auto it = std::find_if(row.metrics.begin(), row.metrics.end(), [&](const auto& kv) { return kv.first == o.metric; });
    const std::size_t first = flat ? 0 : static_cast<std::size_t>(std::find(xaxis.values.begin(), xaxis.values.end(),
                                                                            row.values[x_index]) - xaxis.values.begin());
    const std::size_t last = flat ? xaxis.values.size() : first + 1;
    for (std::size_t xi = first; xi < last; ++xi) {
      auto& [spec_failed, spec_runs] = c->spec[xi];
      ++spec_runs;
      if (!row.ran || !row.spec.pass) ++spec_failed;
      std::set<std::string>& keys = c->violated[xi];
      if (!row.ran) keys.insert("not run");
      for (const SpecViolation& v : row.spec.violations) keys.insert(v.key);
      if (!row.complete || it == row.metrics.end()) {
        c->failed.insert(xi);
        continue;
      }
      const double v = it->second * unit.scale;
      c->worst[xi] = c->worst.count(xi) ? std::max(c->worst[xi], v) : v;
    }
  }
  for (Curve& c : curves) {
    for (std::size_t xi : c.failed) c.worst.erase(xi);
  }
  const std::string ylabel = unit.name.empty() ? o.metric : fmt::format("{} ({})", o.metric, unit.name);

  // summary.md: the plotted values as a table, "failed" where a run did not complete; each cell
  // then says whether its runs pass the spec: "pass", or "**fail** (n of m: violated keys)".
  std::string md = fmt::format("{}, worst over {} seed(s), against {}\n\n| {} |", ylabel, spec.seeds, xaxis.key, xaxis.key);
  for (const Curve& c : curves) md += fmt::format(" {} |", c.label);
  md += "\n|---|";
  for (std::size_t i = 0; i < curves.size(); ++i) md += "---|";
  md += "\n";
  for (std::size_t xi = 0; xi < xaxis.values.size(); ++xi) {
    md += fmt::format("| {} |", xaxis.values[xi]);
    for (const Curve& c : curves) {
      std::string verdict;
      if (const auto s = c.spec.find(xi); s != c.spec.end()) {
        const auto& [spec_failed, spec_runs] = s->second;
        verdict = spec_failed == 0 ? " pass"
                                   : fmt::format(" **fail** ({} of {}: {})", spec_failed, spec_runs,
                                                 fmt::join(c.violated.at(xi), ", "));
      }
      md += c.worst.count(xi) ? fmt::format(" {:.4g}{} |", c.worst.at(xi), verdict)
                              : std::string(c.failed.count(xi) ? " failed" + verdict + " |" : " |");
    }
    md += "\n";
  }
  write_file_atomic(dir / "summary.md", md);
  std::cout << md;
  if (o.no_figures) return {FigureStatus::drawn, ""};

  // The y range: every finite value and the threshold; failed points sit on its lower border.
  double ymin = std::numeric_limits<double>::infinity(), ymax = -ymin;
  for (const Curve& c : curves) {
    for (const auto& [xi, y] : c.worst) {
      if (!std::isfinite(y)) continue;
      ymin = std::min(ymin, y);
      ymax = std::max(ymax, y);
    }
  }
  const bool any_finite = ymax >= ymin;
  const bool has_threshold = o.threshold.has_value();
  const double threshold = o.threshold.value_or(0.0) * unit.scale;
  if (has_threshold && std::isfinite(threshold)) {
    ymin = std::min(ymin, threshold);
    ymax = std::max(ymax, threshold);
  }
  const double xmin = *std::min_element(xs.begin(), xs.end());
  const double xmax = *std::max_element(xs.begin(), xs.end());
  Figure fig;
  fig.name = "sweep";
  fig.title = fmt::format("{}: {}{}", spec.scenario.filename().string(), o.metric,
                          any_finite ? "" : (curves.empty() ? " (no run)" : " (no finite value)"));
  fig.xlabel = xaxis.key;
  fig.logx = numeric && xmin > 0.0 && xmax >= 10.0 * xmin;
  if (!numeric) {
    for (std::size_t i = 0; i < xaxis.values.size(); ++i) fig.xtics.emplace_back(xaxis.values[i], xs[i]);
  }
  Panel panel;
  panel.ylabel = o.metric;
  panel.yunit = unit.name;
  panel.logy = any_finite && ymin > 0.0 && ymax >= 10.0 * ymin;
  std::array<double, 2> range = {0.0, 1.0};
  if (ymax >= ymin) {
    if (panel.logy) {
      range = {ymin / 1.6, ymax * 1.6};
    } else {
      const double pad = ymax > ymin ? 0.06 * (ymax - ymin) : std::max(std::abs(ymax) * 0.1, 1e-12);
      range = {ymin - 2.0 * pad, ymax + pad};
    }
  }
  panel.yrange = range;
  // Colours: the controller's own colour when each controller has one curve, else colour i of
  // the palette for curve i; past the palette's size a dash pattern per round, and a point type per
  // controller, so that no two curves of a plot look alike.
  std::set<std::string> controllers_seen;
  bool one_per_controller = true;
  for (const Curve& c : curves) one_per_controller = controllers_seen.insert(c.controller).second && one_per_controller;
  static constexpr std::array<int, 6> kPointTypes = {7, 5, 9, 13, 11, 15};
  const auto names = controller_names();
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const Curve& c = curves[k];
    const std::size_t ci =
        static_cast<std::size_t>(std::find(names.begin(), names.end(), c.controller) - names.begin());
    const std::string colour = one_per_controller ? controller_colour(c.controller) : palette_colour(k);
    const std::size_t dash = one_per_controller ? 1 : 1 + k / kPaletteSize;
    Series s;
    s.title = c.label;
    s.colour = colour;
    s.style = c.flat ? fmt::format("lines lw 2 dt (3,3)")
                     : fmt::format("linespoints lw 2 pt {} ps 1.3 dt {}", kPointTypes[ci % kPointTypes.size()], dash);
    for (std::size_t xi = 0; xi < xs.size(); ++xi) {
      s.x.push_back(xs[xi]);
      s.y.push_back(c.worst.count(xi) ? c.worst.at(xi) : std::numeric_limits<double>::quiet_NaN());
    }
    panel.series.push_back(std::move(s));
    if (!c.failed.empty()) {
      Series f;
      f.title = c.label + ": failed";
      f.colour = colour;
      f.style = "points pt 2 ps 2.2 lw 2.5";
      for (std::size_t xi : c.failed) {
        f.x.push_back(xs[xi]);
        f.y.push_back(range[0]);
      }
      panel.series.push_back(std::move(f));
    }
  }
  if (has_threshold) {
    Series t;
    t.title = fmt::format("threshold {:.4g}{}", threshold, unit.name.empty() ? "" : " " + unit.name);
    t.style = "lines lw 1.5 dt 2";
    t.x = {xmin, xmax};
    t.y = {threshold, threshold};
    panel.series.push_back(std::move(t));
  }
  fig.panels.push_back(std::move(panel));
  return draw_figures(dir, {fig});
}

std::string signal_name(int signal) {
  return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : fmt::format("signal {}", signal);
}

// The command line of this process as run (Linux: /proc/self/cmdline), for shard.json.
std::vector<std::string> own_command_line() {
  std::vector<std::string> words;
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string word;
  while (std::getline(in, word, '\0')) words.push_back(word);
  return words;
}

// cats sweep --shard K/N: the shard's rows into sweep.csv (the lines the whole sweep's sweep.csv
// has for them) and shard.json; summary and plot are the merge's.
void write_shard(OutputTransaction& tx, const std::filesystem::path& dir, const SweepSpec& spec, const Options& o,
                 SweepShard shard, std::uint64_t total, const std::vector<SweepRow>& rows, const std::string& csv,
                 int stop) {
  nlohmann::json errors = nlohmann::json::object();
  const std::vector<std::size_t> which = shard_rows(static_cast<std::size_t>(total), shard);
  for (std::size_t j = 0; j < rows.size(); ++j) {
    if (!rows[j].error.empty()) errors[std::to_string(which[j])] = rows[j].error;  // sweep.csv's lose line breaks
  }
  nlohmann::json record = {
      {"cats_version", CATS_VERSION_TEXT},
      {"command", own_command_line()},
      {"working_directory", std::filesystem::current_path().string()},
      {"sweep", sweep_identity(o, spec)},
      {"rows_total", total},
      {"shard", {{"index", shard.index}, {"count", shard.count}}},
      {"rows", {{"first", shard.index - 1}, {"step", shard.count}, {"count", rows.size()}}},
      {"interrupted", stop == 0 ? nlohmann::json(nullptr) : nlohmann::json(signal_name(stop))},
      {"errors", errors}};
  tx.write([&] {
    write_file(tx.dir() / "sweep.csv", csv);
    write_file(tx.dir() / kShardRecord, record.dump(2) + "\n");
  });
  tx.commit();
  std::size_t failed = 0;
  for (const auto& r : rows) failed += r.complete ? 0 : 1;
  std::cout << fmt::format("shard {}/{}: {} of {} runs, {} complete, {} failed; results in {}{}\n", shard.index,
                           shard.count, rows.size(), total, rows.size() - failed, failed, dir.string(),
                           stop != 0 ? " (interrupted: marked incomplete, rerun this shard)" : "");
  if (failed > 0 && !o.allow_failures) {
    std::cerr << fmt::format("cats: {} of {} runs failed (their errors are in sweep.csv); exit status {} "
                             "(--allow-failures: 0)\n", failed, rows.size(), kExitDiverged);
    exit_status() = kExitDiverged;
  }
}

void cmd_sweep(const Options& o) {
  install_stop_handlers();
  if (!o.shard.empty()) (void)parse_shard(o.shard);  // before the sweep is checked: refused at once
  if (!o.shard.empty() && o.format != OutputFormat::csv) {
    throw ScenarioError("--format with --shard: a shard writes sweep.csv, which cats merge reads; give --format to "
                        "cats merge instead");
  }
  const SweepSpec spec = make_sweep_spec(o);
  const std::optional<SweepShard> shard = o.shard.empty() ? std::nullopt : std::optional(parse_shard(o.shard));
  const Scenario base = load_scenario(spec.scenario, {}, spec.overlays);
  print_warnings(base);
  // A shard's default folder is its own: shards run side by side must not replace each other.
  const std::string leaf = shard ? fmt::format("sweep-shard-{}-of-{}", shard->index, shard->count) : "sweep";
  const std::filesystem::path dir = o.out.empty() ? default_out(base, leaf) : std::filesystem::path(o.out);
  OutputTransaction tx = prepare_out_dir(dir, shard ? "sweep shard" : "sweep");

  const std::uint64_t total = sweep_runs(spec);
  std::vector<SweepRow> rows;
  {
    Progress bar(shard ? fmt::format("sweep {} shard {}/{}", base.name, shard->index, shard->count)
                       : fmt::format("sweep {}", base.name), 0.0, "runs");
    const auto progress = [&bar](std::size_t done, std::size_t n) {
      bar.set_total(static_cast<double>(n));
      bar(static_cast<double>(done) / static_cast<double>(n));
    };
    rows = shard ? run_sweep_rows(spec, shard_rows(static_cast<std::size_t>(total), *shard), o.jobs, progress)
                 : run_sweep(spec, o.jobs, progress);
  }
  std::size_t failed = 0;
  for (const auto& r : rows) failed += r.complete ? 0 : 1;
  std::string csv = sweep_csv(spec, rows);
  const int stop = stop_requested();
  if (stop != 0) {  // a signal: the runs still going stopped, and those not started ran no further than t = 0
    csv += fmt::format("# incomplete: interrupted by {}; {} of {} runs complete\n", signal_name(stop),
                       rows.size() - failed, rows.size());
  }
  if (shard) {
    write_shard(tx, dir, spec, o, *shard, total, rows, csv, stop);
  } else {
    write_sweep_result(tx, dir, spec, rows, o, csv, stop);
  }
}

}  // namespace

SweepSpec make_sweep_spec(const SweepOptions& o) {
  SweepSpec spec;
  spec.scenario = o.scenario;
  spec.overlays.assign(o.overlays.begin(), o.overlays.end());
  if (o.sets.empty() && o.samples.empty()) {
    throw ScenarioError("--set KEY=V1,V2,… or --sample KEY=DIST is required (at least one swept or sampled key)");
  }
  for (const auto& s : o.sets) spec.axes.push_back(parse_sweep_axis(s));
  for (const auto& s : o.samples) spec.monte_carlo.keys.push_back(parse_sampled_key(s));
  if (o.samples.empty() && (o.runs != 0 || o.lhs)) throw ScenarioError("--runs and --lhs need --sample KEY=DIST");
  spec.monte_carlo.runs = o.runs;
  spec.monte_carlo.seed = o.sample_seed;
  spec.monte_carlo.lhs = o.lhs;
  spec.controllers = controller_list(o.controllers);
  spec.seeds = o.seeds;
  spec.max_runs = o.max_runs;
  validate_sweep(spec);
  const Scenario base = load_scenario(spec.scenario, {}, spec.overlays);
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
  return spec;
}

void write_sweep_result(OutputTransaction& tx, const std::filesystem::path& dir, const SweepSpec& spec,
                        const std::vector<SweepRow>& rows, const SweepOptions& o, const std::string& csv, int stop) {
  std::size_t failed = 0, spec_failed = 0;
  for (const auto& r : rows) {
    failed += r.complete ? 0 : 1;
    spec_failed += r.ran && r.spec.pass ? 0 : 1;
  }
  const std::string table_file = output_file_name("sweep", o.format);
  tx.write([&] {
    if (o.format == OutputFormat::csv) {
      write_file(tx.dir() / table_file, csv);
    } else {  // the same table, its incomplete mark the CSV's last line's text
      std::string incomplete;
      if (const auto at = csv.rfind(kIncompleteMarker); stop != 0 && at != std::string::npos) {
        incomplete = csv.substr(at + kIncompleteMarker.size() + 1);
        if (!incomplete.empty() && incomplete.back() == '\n') incomplete.pop_back();
      }
      write_table(o.format, tx.dir() / table_file, sweep_table(spec, rows), incomplete);
    }
    if (stop != 0) {
      std::cerr << fmt::format("cats: plot not drawn: interrupted; {} is marked incomplete\n", table_file);
      return;
    }
    const FigureReport plot = spec.monte_carlo.active()
                                  ? write_montecarlo_report(tx.dir(), spec, rows, o.metric, o.threshold, o.no_figures)
                                  : write_plot(tx.dir(), spec, rows, o);
    if (plot.status == FigureStatus::failed && stop_requested() != 0) {
      std::cerr << "cats: plot not drawn: interrupted\n";  // the signal reached gnuplot too
    } else if (plot.status == FigureStatus::failed) {
      // A failing gnuplot is a failed write (the folder is not committed), a missing one a warning.
      throw std::runtime_error(fmt::format("plot not drawn, {} is left as it was: {} (--no-figures writes the data "
                                           "without it)", dir.string(), plot.message));
    } else if (plot.status == FigureStatus::no_gnuplot) {
      std::cerr << fmt::format("cats: warning: plot not drawn: {}; {} is complete\n", plot.message, table_file);
    }
  });
  tx.commit();
  std::cout << fmt::format("{} runs, {} complete, {} failed; {} pass the spec, {} fail it; results in {}\n",
                           rows.size(), rows.size() - failed, failed, rows.size() - spec_failed, spec_failed,
                           dir.string());
  if (failed > 0 && !o.allow_failures) {
    std::cerr << fmt::format("cats: {} of {} runs failed (their errors are in {}); exit status {} "
                             "(--allow-failures: 0)\n", failed, rows.size(), table_file, kExitDiverged);
    exit_status() = kExitDiverged;
  } else if (spec_failed > 0 && o.require_pass && stop == 0) {
    std::cerr << fmt::format("cats: {} of {} runs fail the spec ({}: spec_violations); exit status {} "
                             "(--require-pass)\n", spec_failed, rows.size(), table_file, kExitSpecFailed);
    exit_status() = kExitSpecFailed;
  }
}

std::string scenario_hash(const SweepSpec& spec) {
  std::string text;
  try {
    text = merged_scenario_toml(spec.scenario, {}, spec.overlays);
  } catch (const ScenarioError&) {  // a csv signal: the files' bytes
    for (const auto& file : [&] {
           std::vector<std::filesystem::path> files = {spec.scenario};
           files.insert(files.end(), spec.overlays.begin(), spec.overlays.end());
           return files;
         }()) {
      std::ifstream in(file, std::ios::binary);
      text += std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      text += '\0';
    }
  }
  std::uint64_t h = 0xcbf29ce484222325ULL;  // 64-bit FNV-1a: a fingerprint, not a defence against forgery
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return fmt::format("fnv1a64:{:016x}", h);
}

nlohmann::json sweep_identity(const SweepOptions& o, const SweepSpec& spec) {
  return {{"scenario", o.scenario},
          {"scenario_hash", scenario_hash(spec)},
          {"overlay", o.overlays},
          {"set", o.sets},
          {"sample", o.samples},
          {"runs", o.runs},
          {"seed", o.sample_seed},
          {"lhs", o.lhs},
          {"controllers", spec.controllers},
          {"seeds", o.seeds},
          {"max_runs", o.max_runs},
          {"metric", o.metric},
          {"threshold", o.threshold ? nlohmann::json(*o.threshold) : nlohmann::json(nullptr)},
          {"allow_failures", o.allow_failures},
          {"require_pass", o.require_pass},
          {"no_figures", o.no_figures}};
}

SweepOptions sweep_options_from_json(const nlohmann::json& sweep, const std::string& where) {
  SweepOptions o;
  auto get = [&]<class T>(const char* key, T& value) {
    try {
      value = sweep.at(key).get<T>();
    } catch (const nlohmann::json::exception&) {
      throw ScenarioError(fmt::format("{}: sweep.{}: missing, or not the expected type", where, key));
    }
  };
  get("scenario", o.scenario);
  get("overlay", o.overlays);
  get("set", o.sets);
  get("sample", o.samples);
  get("runs", o.runs);
  get("seed", o.sample_seed);
  get("lhs", o.lhs);
  std::vector<std::string> controllers;
  get("controllers", controllers);
  o.controllers = fmt::format("{}", fmt::join(controllers, ","));
  get("seeds", o.seeds);
  get("max_runs", o.max_runs);
  get("metric", o.metric);
  if (sweep.contains("threshold") && !sweep["threshold"].is_null()) {
    double t = 0.0;
    get("threshold", t);
    o.threshold = t;
  }
  get("allow_failures", o.allow_failures);
  get("require_pass", o.require_pass);
  get("no_figures", o.no_figures);
  return o;
}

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
  cmd->add_option("--overlay", o.overlays,
                  "A TOML file merged into every run's scenario before the swept and sampled values, e.g. the "
                  "tuned.toml of cats tune (repeatable, in order; docs/tune.md)")
      ->allow_extra_args(false);
  cmd->add_option("--sample", o.samples,
                  "Monte Carlo: draw a numeric key, KEY=uniform(a,b), normal(mu,sigma), truncnormal(mu,sigma,lo,hi) or "
                  "lognormal(mu_log,sigma_log) (repeatable; docs/montecarlo.md). A key that is not a controller's "
                  "changes the plant only. Writes summary.md's quantiles and pass rates and the plot ecdf.png")
      ->allow_extra_args(false);
  cmd->add_option("--runs", o.runs, "Draws per grid point with --sample (each grid point runs the same draws)")
      ->check(positive_integer());
  cmd->add_option("--seed", o.sample_seed, "Seed of the draws (default 1; the sensor noise's is [scenario] seed, --seeds)");
  cmd->add_flag("--lhs", o.lhs, "Latin-hypercube sampling: one draw in each of the N equiprobable strata of every key");
  o.controllers = fmt::format("{}", fmt::join(default_compare_controllers(), ","));
  cmd->add_option("--controllers", o.controllers,
                  fmt::format("Comma-separated controllers, of {} (default: {})", fmt::join(controller_names(), ", "),
                              o.controllers));
  cmd->add_option("--seeds", o.seeds, "Seeds per grid point: scenario.seed + 0 … N−1 (default 1)")
      ->check(positive_integer());
  cmd->add_option("--jobs", o.jobs, "Worker threads (default: one per hardware thread)")->check(positive_integer());
  cmd->add_option("--metric", o.metric, "Metric to plot (default max_abs_error_after_0p3s_m)");
  cmd->add_option("--threshold", o.threshold, "Draw this value of the metric as a dashed line (e.g. 5e-5)");
  cmd->add_option("--out", o.out,
                  "Output folder (default: results/<scenario name>/sweep); replaced as a whole, and only if it is "
                  "empty or a cats result");
  cmd->add_option("--max-runs", o.max_runs,
                  fmt::format("Refuse a sweep of more runs than this (default {}); a key of a controller's own "
                              "section (e.g. pid.*) counts for that controller only", kDefaultMaxRuns))
      ->check(positive_integer());
  cmd->add_flag("--allow-failures", o.allow_failures,
                "Exit 0 even when runs failed (default: exit 3 if any run did not complete)");
  cmd->add_flag("--require-pass", o.require_pass,
                fmt::format("Exit {} when any run fails the scenario's [spec] (docs/spec.md); a run that did not "
                            "complete exits 3 first, unless --allow-failures", kExitSpecFailed));
  cmd->add_flag("--no-figures", o.no_figures, "Write sweep.csv and summary.md only: no gnuplot plot");
  cmd->add_option("--shard", o.shard,
                  "Run only shard K of N: the rows i with i mod N = K-1; writes that share of sweep.csv and "
                  "shard.json, for cats merge (docs/slurm.md; default --out: "
                  "results/<scenario name>/sweep-shard-K-of-N)");
  add_format_option(cmd, o.format);
  add_progress_options(cmd);
  cmd->callback([] { guarded([] { cmd_sweep(o); }); });
}

}  // namespace cats::cli
