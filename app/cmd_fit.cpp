// cats fit LOG.csv --scenario SCENARIO --param KEY=LO:HI … [--outputs …] [--scale COL=S …] [--out DIR]
// Plant parameters from a logged run (include/cats/fit.hpp, docs/fit.md).
#include <cmath>
#include <iostream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/fit.hpp"
#include "cats/io/output.hpp"
#include "commands.hpp"
#include "plots.hpp"

namespace cats::cli {
namespace {

struct Options {
  std::string log;
  std::string scenario;
  std::vector<std::string> overrides;
  std::vector<std::string> params;
  std::vector<std::string> outputs;
  std::vector<std::string> scales;
  std::string load = "log";
  std::string initial = "log";
  std::size_t max_simulations = 2000;
  std::string out;
  bool no_figures = false;
};

std::string number(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : (v > 0 ? "inf" : "nan"); }

std::string fit_toml(const Options& o, const FitResult& r) {
  std::string s = fmt::format(
      "# cats fit {} --scenario {}: the estimates (docs/fit.md). As overrides:\n#   cats run {}", o.log, o.scenario, o.scenario);
  for (const std::string& ov : r.overrides()) s += " --set " + ov;
  s += "\n";
  std::string section;
  for (const FitEstimate& e : r.parameters) {
    const auto dot = e.key.rfind('.');
    const std::string sec = e.key.substr(0, dot);
    if (sec != section) {
      s += fmt::format("\n[{}]\n", sec);
      section = sec;
    }
    s += fmt::format("{} = {:.17e}  # sigma {}, {}\n", e.key.substr(dot + 1), e.estimate, number(e.sigma),
                     e.identifiable ? "identifiable" : e.at_bound ? "at a bound: not identified" : "not identifiable");
  }
  return s;
}

std::string fit_csv(const FitResult& r) {
  std::string s = "parameter,lo,hi,initial,estimate,sigma,relative_sigma,at_bound,identifiable\n";
  for (const FitEstimate& e : r.parameters) {
    s += fmt::format("{},{},{},{},{},{},{},{},{}\n", e.key, e.lo, e.hi, e.initial, e.estimate, e.sigma, e.relative_sigma(),
                     e.at_bound ? "yes" : "no", e.identifiable ? "yes" : "no");
  }
  return s;
}

// Pairs the data cannot separate (ours: |ρ| ≥ 0.95).
std::vector<std::string> correlated_pairs(const FitResult& r) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < r.parameters.size(); ++i) {
    for (std::size_t j = i + 1; j < r.parameters.size(); ++j) {
      if (std::abs(r.correlation[i][j]) >= 0.95) {
        out.push_back(fmt::format("{} and {} (correlation {:+.4f})", r.parameters[i].key, r.parameters[j].key,
                                  r.correlation[i][j]));
      }
    }
  }
  return out;
}

std::string fit_table(const Options& o, const FitResult& r, bool markdown) {
  std::string s;
  if (markdown) s += fmt::format("# cats fit {}\n\nscenario {}\n\n", o.log, o.scenario);
  s += fmt::format("{}: {} ({} iterations, {} simulations)\n", fit_status_name(r.status), r.message, r.iterations,
                   r.simulations);
  s += fmt::format("weighted sum of squares {} -> {} over {} residuals; residual RMS {}\n", number(r.initial_cost),
                   number(r.cost), r.residuals, number(r.residual_sigma));
  std::vector<std::string> scales;
  for (std::size_t c = 0; c < r.outputs.size(); ++c) scales.push_back(fmt::format("{} / {}", r.outputs[c], number(r.scales[c])));
  s += fmt::format("outputs (scale): {}\n", fmt::join(scales, ", "));
  std::vector<std::string> sv;
  for (double v : r.singular_values) sv.push_back(number(v));
  s += fmt::format("singular values of J·diag(|p|): {}\n\n", fmt::join(sv, ", "));
  if (markdown) {
    s += "| parameter | initial | estimate | σ | relative σ | identifiable |\n|---|---|---|---|---|---|\n";
  } else {
    s += fmt::format("{:<44} {:>13} {:>13} {:>11} {:>10}  {}\n", "parameter", "initial", "estimate", "sigma", "rel sigma",
                     "identifiable");
  }
  for (const FitEstimate& e : r.parameters) {
    const std::string id = e.identifiable               ? "yes"
                           : e.at_bound                 ? "no (at a bound)"
                           : !e.inseparable_from.empty() ? "no (inseparable from " + e.inseparable_from + ")"
                                                        : "no";
    if (markdown) {
      s += fmt::format("| {} | {} | {} | {} | {} | {} |\n", e.key, number(e.initial), number(e.estimate), number(e.sigma),
                       number(e.relative_sigma()), id);
    } else {
      s += fmt::format("{:<44} {:>13} {:>13} {:>11} {:>10}  {}\n", e.key, number(e.initial), number(e.estimate),
                       number(e.sigma), number(e.relative_sigma()), id);
    }
  }
  const std::vector<std::string> pairs = correlated_pairs(r);
  if (!pairs.empty()) s += fmt::format("\ncorrelated by |ρ| >= 0.95 (the data hardly separates them): {}\n", fmt::join(pairs, "; "));
  return s;
}

std::string correlations_csv(const FitResult& r) {
  std::string s = "parameter";
  for (const FitEstimate& e : r.parameters) s += "," + e.key;
  s += "\n";
  for (std::size_t i = 0; i < r.parameters.size(); ++i) {
    s += r.parameters[i].key;
    for (double c : r.correlation[i]) s += fmt::format(",{}", c);
    s += "\n";
  }
  return s;
}

std::string fitted_csv(const FitProblem& problem, const FitResult& r) {
  const FitLog& log = problem.log();
  std::string s = "t_s,u_v";
  for (const std::string& c : r.outputs) s += fmt::format(",{}_measured,{}_fitted", c, c);
  s += "\n";
  for (std::size_t k = 0; k < log.t_s.size(); ++k) {
    s += fmt::format("{},{}", log.t_s[k], log.u_v[k]);
    for (std::size_t c = 0; c < r.outputs.size(); ++c) {
      const auto i = static_cast<std::size_t>(std::find(log.outputs.begin(), log.outputs.end(), r.outputs[c]) - log.outputs.begin());
      s += fmt::format(",{},{}", log.measured[i][k], r.fitted.empty() ? std::nan("") : r.fitted[c][k]);
    }
    s += "\n";
  }
  return s;
}

// Measured (black) and fitted outputs, one panel each, and the weighted residual of each.
Figure fit_figure(const FitProblem& problem, const FitResult& r) {
  const FitLog& log = problem.log();
  Figure f;
  f.name = "fit";
  f.title = fmt::format("cats fit {}: measured and fitted", log.file.filename().string());
  f.xlabel = "t (s)";
  for (std::size_t c = 0; c < r.outputs.size(); ++c) {
    const auto i = static_cast<std::size_t>(std::find(log.outputs.begin(), log.outputs.end(), r.outputs[c]) - log.outputs.begin());
    const DisplayUnit u = display_unit(r.outputs[c]);
    Panel p;
    p.ylabel = r.outputs[c];
    p.yunit = u.name;
    Series measured{{}, {}, "measured", "#000000", "lines lw 2.5"};
    Series fitted{{}, {}, "fitted", palette_colour(0), "lines lw 1.5 dt (6,3)"};
    for (std::size_t k = 0; k < log.t_s.size(); ++k) {
      measured.x.push_back(log.t_s[k]);
      measured.y.push_back(log.measured[i][k] * u.scale);
      if (!r.fitted.empty()) {
        fitted.x.push_back(log.t_s[k]);
        fitted.y.push_back(r.fitted[c][k] * u.scale);
      }
    }
    p.series = {decimate(measured, 2000), decimate(fitted, 2000)};
    f.panels.push_back(std::move(p));
  }
  return f;
}

void cmd_fit(const Options& o) {
  install_stop_handlers();
  FitSettings settings;
  settings.outputs = o.outputs;
  settings.scales = parse_fit_scales(o.scales);
  settings.load_from_log = o.load == "log";
  settings.initial_from_log = o.initial == "log";
  settings.max_simulations = o.max_simulations;
  std::vector<FitParameter> params;
  for (const std::string& p : o.params) params.push_back(parse_fit_parameter(p));
  const FitProblem problem(o.scenario, o.overrides, read_fit_log(o.log), std::move(params), std::move(settings));
  const Scenario sc = load_scenario(o.scenario, o.overrides);
  print_warnings(sc);
  const std::filesystem::path dir = o.out.empty() ? default_out(sc, "fit") : std::filesystem::path(o.out);
  OutputTransaction tx = prepare_out_dir(dir, "fit");
  std::cerr << fmt::format("cats: fitting {} parameters to {} residuals of {}\n", problem.parameter_count(),
                           problem.residual_count(), o.log);
  const FitResult r = problem.solve();
  if (r.status == FitStatus::failed) throw ScenarioError(fmt::format("{}: {}", o.log, r.message));
  const std::string text = fit_table(o, r, false);
  tx.write([&] {
    write_file(tx.dir() / "fit.toml", fit_toml(o, r));
    write_file(tx.dir() / "fit.csv", fit_csv(r));
    write_file(tx.dir() / "fit.md", fit_table(o, r, true));
    write_file(tx.dir() / "correlations.csv", correlations_csv(r));
    write_file(tx.dir() / "fitted.csv", fitted_csv(problem, r));
    if (o.no_figures || r.fitted.empty()) return;
    const FigureReport fig = draw_figures(tx.dir() / "figures", {fit_figure(problem, r)});
    if (fig.status == FigureStatus::failed) throw std::runtime_error(fmt::format("figure not drawn: {}", fig.message));
    if (fig.status == FigureStatus::no_gnuplot) std::cerr << "cats: warning: figure not drawn: " << fig.message << '\n';
  });
  tx.commit();
  std::cout << text << fmt::format("results in {}\n", dir.string());
  if (r.status == FitStatus::budget_exhausted) exit_status() = kExitDiverged;
}

}  // namespace

void register_fit(CLI::App& app) {
  static Options o;
  CLI::App* cmd = app.add_subcommand(
      "fit",
      "Estimate plant parameters from a logged run: replay its valve command open loop (held between rows) and "
      "minimise the weighted output error; write DIR/fit.toml, fit.csv, fit.md, correlations.csv, fitted.csv and a "
      "figure (docs/fit.md).");
  cmd->add_option("log", o.log, "The log (CSV): t_s, u_v, x_m, p1_pa; v_mps, p2_pa, load_torque_nm when known "
                                "(a cats trajectory.csv is one)")
      ->required();
  cmd->add_option("--scenario", o.scenario, "Scenario file (TOML) whose plant is fitted; its values are the start")
      ->required();
  cmd->add_option("--set", o.overrides, "Override a scenario key before validation (repeatable), as for cats run")
      ->allow_extra_args(false);
  cmd->add_option("--param", o.params,
                  "A plant key to estimate within bounds, e.g. plant.bulk_modulus_pa=5e8:2e9 (repeatable; a key of "
                  "[plant] or, for the rig, of [rig.*])")
      ->required()
      ->allow_extra_args(false);
  cmd->add_option("--outputs", o.outputs,
                  "Logged outputs to fit, of x_m, p1_pa, v_mps, p2_pa (default: x_m, p1_pa and the others logged "
                  "and not constant)")
      ->delimiter(',');
  cmd->add_option("--scale", o.scales,
                  "Divide an output's error by this, e.g. --scale x_m=2e-7 (its noise level; default its measured "
                  "range max - min)")
      ->allow_extra_args(false);
  cmd->add_option("--load", o.load, "The load torque: the log's load_torque_nm when present (log) or the scenario's")
      ->check(CLI::IsMember({"log", "scenario"}));
  cmd->add_option("--initial", o.initial, "The initial state: the log's first row (log) or the scenario's [initial]")
      ->check(CLI::IsMember({"log", "scenario"}));
  cmd->add_option("--max-simulations", o.max_simulations, "Budget of open-loop replays (default 2000)")
      ->check(positive_integer());
  cmd->add_option("--out", o.out,
                  "Output folder (default: results/<scenario name>/fit); replaced as a whole, and only if it is empty "
                  "or a cats result");
  cmd->add_flag("--no-figures", o.no_figures, "Write the data without drawing the figure");
  cmd->callback([] { guarded([] { cmd_fit(o); }); });
}

}  // namespace cats::cli
