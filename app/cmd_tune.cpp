// cats tune SCENARIO... --controller NAME --gain KEY=LO:HI[:log] … [--set KEY=V1,V2,…]
//           [--sample KEY=DIST --runs N [--sample-seed S] [--lhs]] [--budget N] [--seed S] [--jobs J]
//           [--quantile Q] [--local sbplx|bobyqa] [--out DIR] [--no-figures]
#include <chrono>
#include <csignal>
#include <iostream>
#include <limits>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/io/results.hpp"
#include "cats/names.hpp"
#include "cats/tune.hpp"
#include "commands.hpp"
#include "plots.hpp"
#include "progress.hpp"

namespace cats::cli {
namespace {

struct Options {
  std::vector<std::string> scenarios;
  std::string controller;
  std::vector<std::string> gains;  // --gain KEY=LO:HI[:log]
  std::vector<std::string> sets;   // --set KEY=V1,V2,…: grid axes, crossed with every scenario
  std::vector<std::string> samples;
  std::uint64_t runs = 0;
  std::uint64_t sample_seed = 1;
  bool lhs = false;
  std::size_t budget = 200;
  double global_fraction = 0.6;
  std::uint64_t seed = 1;
  unsigned jobs = 0;
  double quantile = 1.0;
  std::string local = "sbplx";
  double weight_error = CostWeights{}.error;
  double weight_effort = CostWeights{}.effort;
  std::string out;
  bool no_figures = false;
};

// The command line that reproduces the result (for tuned.toml's header).
std::string command_line(const Options& o) {
  std::string c = "cats tune";
  for (const auto& s : o.scenarios) c += " " + s;
  c += " --controller " + o.controller;
  for (const auto& g : o.gains) c += " --gain " + g;
  for (const auto& s : o.sets) c += " --set " + s;
  for (const auto& s : o.samples) c += " --sample '" + s + "'";
  if (!o.samples.empty()) c += fmt::format(" --runs {} --sample-seed {}{}", o.runs, o.sample_seed, o.lhs ? " --lhs" : "");
  c += fmt::format(" --budget {} --global-fraction {} --seed {} --quantile {} --local {} --weight-error {} "
                   "--weight-effort {}", o.budget, o.global_fraction, o.seed, o.quantile, o.local, o.weight_error,
                   o.weight_effort);
  return c;
}

std::string history_csv(const std::vector<TuneGain>& gains, const TuneResult& r) {
  std::string text = "evaluation,stage,objective,best_objective,worst_violation,worst_cost,cases_passing";
  for (const auto& g : gains) text += "," + g.key;
  text += "\n";
  for (const TuneEvaluation& e : r.history) {
    text += fmt::format("{},{},{},{},{},{},{}", e.index, e.stage, e.objective, e.best_objective, e.worst_violation,
                        e.worst_cost, e.passing);
    for (const double v : e.values) text += fmt::format(",{}", v);
    text += "\n";
  }
  return text;
}

std::string verdict(const CaseRun& r) {
  if (!r.ran) return "rejected";
  return r.spec.pass ? "pass" : fmt::format("fail ({})", violated_keys(r.spec, "; "));
}

std::string before_after_csv(const std::vector<TuneCase>& cases, const std::vector<CaseRun>& before,
                             const std::vector<CaseRun>& after) {
  std::string text = "case,phase,ran,complete,spec_pass,spec_violation,spec_violations,max_abs_error_after_0p3s_m,"
                     "rms_error_m,rms_u_v,cost,case_objective,error\n";
  for (std::size_t i = 0; i < cases.size(); ++i) {
    for (const auto& [phase, r] : {std::pair<const char*, const CaseRun&>{"before", before[i]}, {"after", after[i]}}) {
      text += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", csv_quote(cases[i].label), phase, r.ran,
                          r.complete, r.spec.pass, r.spec.violation, csv_quote(violated_keys(r.spec, ";")),
                          r.max_abs_error_after_0p3s_m, r.rms_error_m, r.rms_u_v, r.score.cost,
                          case_objective(r.score), csv_quote(r.error));
    }
  }
  return text;
}

std::string before_after_md(const std::vector<TuneCase>& cases, const std::vector<CaseRun>& before,
                            const std::vector<CaseRun>& after, const TuneEvaluation& obj_before,
                            const TuneEvaluation& obj_after, const std::vector<TuneGain>& gains,
                            const TuneResult& r, double wall_s, const Options& o) {
  auto mm = [](double v) { return fmt::format("{:.4g}", v * 1e3); };
  std::string md = fmt::format("# cats tune {}: before (the scenarios' own gains) and after\n\n", o.controller);
  md += "| case | before: spec | max \\|e\\| after 0.3 s (mm) | RMS e (mm) | RMS u (V) | after: spec | "
        "max \\|e\\| after 0.3 s (mm) | RMS e (mm) | RMS u (V) |\n|---|---|---:|---:|---:|---|---:|---:|---:|\n";
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const CaseRun &b = before[i], &a = after[i];
    md += fmt::format("| {} | {} | {} | {} | {:.4g} | {} | {} | {} | {:.4g} |\n", cases[i].label, verdict(b),
                      mm(b.max_abs_error_after_0p3s_m), mm(b.rms_error_m), b.rms_u_v, verdict(a),
                      mm(a.max_abs_error_after_0p3s_m), mm(a.rms_error_m), a.rms_u_v);
  }
  const std::string q = o.quantile == 1.0 ? "worst case" : fmt::format("{}-quantile", o.quantile);
  md += fmt::format("\nObjective ({} over {} case(s)): before {:.6g} ({} pass), after {:.6g} ({} pass).\n", q,
                    cases.size(), obj_before.objective, obj_before.passing, obj_after.objective, obj_after.passing);
  md += fmt::format("Tuned gains:");
  for (std::size_t k = 0; k < gains.size(); ++k) md += fmt::format(" {} = {:.6g};", gains[k].key, r.best[k]);
  md += fmt::format("\n{} evaluations of the objective ({} runs), {:.1f} s wall with --jobs {}.\n", r.history.size(),
                    r.history.size() * cases.size(), wall_s, o.jobs == 0 ? std::thread::hardware_concurrency() : o.jobs);
  return md;
}

FigureReport write_history_plot(const std::filesystem::path& dir, const std::vector<TuneGain>& gains, const TuneResult& r,
                                const std::string& controller) {
  Figure fig;
  fig.name = "history";
  fig.title = fmt::format("cats tune {}: convergence", controller);
  fig.xlabel = "evaluation";
  Panel obj;
  obj.ylabel = "objective (< 1: every case passes)";
  Series each, best;
  each.title = "objective";
  each.style = "points pt 7 ps 0.6";
  each.colour = palette_colour(0);
  best.title = "best so far";
  best.style = "steps lw 2";
  best.colour = "#000000";
  bool positive = true;
  for (const TuneEvaluation& e : r.history) {
    each.x.push_back(static_cast<double>(e.index));
    each.y.push_back(e.objective);
    best.x.push_back(static_cast<double>(e.index));
    best.y.push_back(e.best_objective);
    positive = positive && e.objective > 0.0;
  }
  obj.logy = positive;
  obj.series = {each, best};
  Panel z;
  z.ylabel = "gain, normalised to its bounds";
  z.yrange = std::array<double, 2>{-0.05, 1.05};
  for (std::size_t k = 0; k < gains.size(); ++k) {
    Series s;
    s.title = gains[k].key + (gains[k].log ? " (log)" : "");
    s.style = "points pt 7 ps 0.5";
    s.colour = palette_colour(k + 1);
    for (const TuneEvaluation& e : r.history) {
      s.x.push_back(static_cast<double>(e.index));
      s.y.push_back(gains[k].coordinate(e.values[k]));
    }
    z.series.push_back(std::move(s));
  }
  fig.panels = {obj, z};
  return draw_figures(dir, {fig});
}

void cmd_tune(const Options& o) {
  install_stop_handlers();
  TuneRequest request;
  request.scenarios.assign(o.scenarios.begin(), o.scenarios.end());
  request.controller = o.controller;
  request.gains = o.gains;
  request.sets = o.sets;
  request.samples = o.samples;
  request.runs = o.runs;
  request.sample_seed = o.sample_seed;
  request.lhs = o.lhs;
  TuneSettings settings;
  settings.budget = o.budget;
  settings.global_fraction = o.global_fraction;
  settings.seed = o.seed;
  settings.jobs = o.jobs;
  settings.quantile = o.quantile;
  settings.local = *enum_value(local_method_names(), o.local);  // CLI11 checked the name
  const CostWeights weights{o.weight_error, o.weight_effort};
  const TuneProblem problem = prepare_tune(request);
  settings.validate();
  const std::vector<TuneGain>& gains = problem.gains;
  const std::vector<TuneCase>& cases = problem.cases;
  const std::vector<std::filesystem::path>& files = request.scenarios;
  const Scenario first = load_scenario(files.front());
  print_warnings(first);
  const std::filesystem::path dir = o.out.empty() ? default_out(first, "tune-" + o.controller) : std::filesystem::path(o.out);
  OutputTransaction tx = prepare_out_dir(dir, "tune");

  const auto start = std::chrono::steady_clock::now();
  std::cerr << fmt::format("cats: tune {}: {} gain(s), {} case(s), budget {} evaluations ({} runs)\n", o.controller,
                           gains.size(), cases.size(), o.budget, o.budget * cases.size());
  const std::vector<CaseRun> before = run_cases(cases, o.controller, gains, {}, weights, o.jobs);
  TuneResult result;
  {
    Progress bar(fmt::format("tune {}", o.controller), static_cast<double>(o.budget), "evaluations");
    result = tune(
        gains, cases.size(),
        [&](std::size_t i, std::span<const double> values) {
          return run_case(cases[i], o.controller, gains, values, weights).score;
        },
        settings, [&](const TuneEvaluation& e) {
          bar.set_note(fmt::format("{} stage, best objective {:.6g}", e.stage, e.best_objective));
          bar(static_cast<double>(e.index) / static_cast<double>(o.budget));
        });
  }
  const int stop = stop_requested();
  if (result.history.empty()) {
    // Interrupted before the first evaluation: nothing to write, and the previous result stays.
    std::cerr << fmt::format("cats: interrupted before the first evaluation; nothing tuned, {} is left as it was\n",
                             dir.string());
    return;
  }
  std::vector<std::string> header = {"cats tune: the tuned gains, an overlay: cats run SCENARIO --overlay tuned.toml",
                                     command_line(o),
                                     fmt::format("objective {:.6g} after {} evaluations", result.best_objective,
                                                 result.history.size())};
  std::string history = history_csv(gains, result);
  if (stop != 0) {
    const std::string why = fmt::format("# incomplete: interrupted by {} after {} of {} evaluations\n",
                                        stop == SIGINT ? "SIGINT" : stop == SIGTERM ? "SIGTERM" : fmt::format("signal {}", stop),
                                        result.history.size(), o.budget);
    header.insert(header.begin(), why.substr(2, why.size() - 3));
    history += why;
  }
  const std::string tuned = overlay_toml(gains, result.best, header);
  std::vector<CaseRun> after;
  if (stop == 0) after = run_cases(cases, o.controller, gains, result.best, weights, o.jobs);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string md;
  tx.write([&] {
    write_file(tx.dir() / "tuned.toml", tuned);
    write_file(tx.dir() / "history.csv", history);
    if (stop != 0) {
      std::cerr << "cats: before/after table and plot not made: interrupted; history.csv and tuned.toml are marked "
                   "incomplete\n";
      return;
    }
    std::vector<CaseScore> sb, sa;
    for (const auto& r : before) sb.push_back(r.score);
    for (const auto& r : after) sa.push_back(r.score);
    md = before_after_md(cases, before, after, aggregate(sb, o.quantile), aggregate(sa, o.quantile), gains, result,
                         wall_s, o);
    write_file(tx.dir() / "before_after.md", md);
    write_file(tx.dir() / "before_after.csv", before_after_csv(cases, before, after));
    if (o.no_figures) return;
    const FigureReport plot = write_history_plot(tx.dir(), gains, result, o.controller);
    if (plot.status == FigureStatus::failed) {
      throw std::runtime_error(fmt::format("plot not drawn, {} is left as it was: {} (--no-figures writes the data "
                                           "without it)", dir.string(), plot.message));
    }
    if (plot.status == FigureStatus::no_gnuplot) {
      std::cerr << fmt::format("cats: warning: plot not drawn: {}\n", plot.message);
    }
  });
  tx.commit();
  std::cout << md << fmt::format("results in {}\n", dir.string());
}

}  // namespace

void register_tune(CLI::App& app) {
  static Options o;
  CLI::App* cmd = app.add_subcommand(
      "tune", "Tune a controller's numeric keys to the scenarios' [spec], robustly over scenarios × --set grid × "
              "Monte Carlo draws (NLopt: CRS2 then Sbplx or BOBYQA); write DIR/tuned.toml (an --overlay), "
              "history.csv, history.png/svg and before_after.md/csv (docs/tune.md).");
  cmd->add_option("scenario", o.scenarios, "Scenario files (TOML); every one is a case")->required();
  cmd->add_option("--controller", o.controller,
                  fmt::format("The controller to tune, one of {}", fmt::join(controller_names(), ", ")))
      ->required();
  cmd->add_option("--gain", o.gains,
                  "A tuned key of the controller's section and its bounds, KEY=LO:HI or KEY=LO:HI:log (log-scaled "
                  "search; LO > 0); KEY with or without the section, e.g. kp_v_per_m or pid.kp_v_per_m (repeatable)")
      ->required()
      ->allow_extra_args(false);
  cmd->add_option("--set", o.sets,
                  "KEY=V1,V2,…: each value is a case on every scenario (the grid is the product), e.g. "
                  "--set control.sample_period_s=1e-3,2e-3; a single value is a plain override (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--sample", o.samples,
                  "Monte Carlo: each of the --runs draws is a case on every grid point, KEY=uniform(a,b) etc. as in "
                  "cats sweep (docs/montecarlo.md); the plant changes, the controller's model does not")
      ->allow_extra_args(false);
  cmd->add_option("--runs", o.runs, "Draws with --sample")->check(positive_integer());
  cmd->add_option("--sample-seed", o.sample_seed, "Seed of the draws (default 1)");
  cmd->add_flag("--lhs", o.lhs, "Latin-hypercube draws");
  cmd->add_option("--budget", o.budget, "Evaluations of the objective in all, each runs every case (default 200)")
      ->check(CLI::Range(std::size_t{2}, std::size_t{1} << 30));
  cmd->add_option("--global-fraction", o.global_fraction,
                  "Share of the budget for the global stage, CRS2 (default 0.6); the local stage gets the rest")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--seed", o.seed, "Seed of the global stage's random points (default 1)");
  cmd->add_option("--jobs", o.jobs, "Worker threads over the cases (default: one per hardware thread); the result "
                                    "does not depend on it")
      ->check(positive_integer());
  cmd->add_option("--quantile", o.quantile,
                  "The objective is this quantile of the cases' scores (default 1: the worst case)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--local", o.local, "The local stage: sbplx (default) or bobyqa")
      ->check(CLI::IsMember(enum_names(local_method_names())));
  cmd->add_option("--weight-error", o.weight_error, "w_e of the cost, on (RMS e / spec rms_error_m)² (default 1)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--weight-effort", o.weight_effort, "w_u of the cost, on (RMS u / spec rms_u_v)² (default 0.01)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--out", o.out,
                  "Output folder (default: results/<first scenario's name>/tune-<controller>); replaced as a whole, "
                  "and only if it is empty or a cats result");
  cmd->add_flag("--no-figures", o.no_figures, "No gnuplot plot");
  add_progress_options(cmd);
  cmd->callback([] { guarded([] { cmd_tune(o); }); });
}

}  // namespace cats::cli
