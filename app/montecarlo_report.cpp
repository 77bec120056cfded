#include "montecarlo_report.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/io/results.hpp"

namespace cats::cli {
namespace {

// One controller at one grid point: its N draws (× seeds).
struct Group {
  std::string label;
  std::string controller;
  std::vector<const SweepRow*> rows;
};

std::vector<Group> group_rows(const SweepSpec& spec, const std::vector<SweepRow>& rows) {
  std::vector<Group> groups;
  for (const SweepRow& row : rows) {
    std::string label = row.controller;
    for (std::size_t a = 0; a < spec.axes.size(); ++a) {
      if (spec.axes[a].values.size() > 1 && !row.values[a].empty()) label += fmt::format(" {}={}", spec.axes[a].key, row.values[a]);
    }
    auto g = std::find_if(groups.begin(), groups.end(), [&](const Group& k) { return k.label == label; });
    if (g == groups.end()) {
      groups.push_back({label, row.controller, {}});
      g = groups.end() - 1;
    }
    g->rows.push_back(&row);
  }
  return groups;
}

std::optional<double> metric_of(const SweepRow& row, const std::string& name) {
  const auto it = std::find_if(row.metrics.begin(), row.metrics.end(), [&](const auto& kv) { return kv.first == name; });
  if (!row.complete || it == row.metrics.end() || !std::isfinite(it->second)) return std::nullopt;
  return it->second;
}

// The worst row of a group: the first that did not complete, else the largest metric.
const SweepRow* worst_row(const Group& g, const std::string& metric) {
  const SweepRow* worst = nullptr;
  double worst_value = -std::numeric_limits<double>::infinity();
  for (const SweepRow* r : g.rows) {
    const auto v = metric_of(*r, metric);
    if (!v) return r;
    if (!worst || *v > worst_value) {
      worst = r;
      worst_value = *v;
    }
  }
  return worst;
}

}  // namespace

std::string shell_word(const std::string& word) {
  const bool plain = !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::string_view("_./=:+,@%-").find(c) != std::string_view::npos;
  });
  if (plain) return word;
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string rerun_command(const SweepSpec& spec, const SweepRow& row) {
  std::vector<std::string> words = {"cats", "run", spec.scenario.string(), "--controller", row.controller};
  for (const auto& overlay : spec.overlays) words.insert(words.end(), {"--overlay", overlay.string()});
  for (std::size_t a = 0; a < spec.axes.size(); ++a) {
    if (!row.values[a].empty()) words.insert(words.end(), {"--set", spec.axes[a].key + "=" + row.values[a]});
  }
  words.insert(words.end(), {"--set", fmt::format("scenario.seed={}", row.seed)});
  for (std::size_t k = 0; k < spec.monte_carlo.keys.size(); ++k) {
    if (std::isnan(row.drawn[k])) continue;
    const std::string& key = spec.monte_carlo.keys[k].key;
    words.insert(words.end(), {is_controller_key(key) ? "--set" : "--perturb", fmt::format("{}={}", key, row.drawn[k])});
  }
  std::string out;
  for (const auto& w : words) {
    if (!out.empty()) out += ' ';
    out += shell_word(w);
  }
  return out;
}

FigureReport write_montecarlo_report(const std::filesystem::path& dir, const SweepSpec& spec,
                                     const std::vector<SweepRow>& rows, const std::string& metric,
                                     std::optional<double> threshold, bool no_figures) {
  const MonteCarloSpec& mc = spec.monte_carlo;
  const std::vector<Group> groups = group_rows(spec, rows);
  std::string md = fmt::format("# Monte Carlo: {}, {} draw(s){} with seed {}{}\n\n", spec.scenario.filename().string(),
                               mc.runs, mc.lhs ? " (Latin hypercube)" : "", mc.seed,
                               spec.seeds > 1 ? fmt::format(", × {} noise seeds", spec.seeds) : "");
  for (const SampledKey& s : mc.keys) md += fmt::format("- `{}` ~ {}\n", s.key, s.dist.text());
  md += "\nA drawn key that is not a controller's changes the plant only: the controllers keep the scenario's "
        "nominal model.\n\n## Pass rate against the spec\n\n"
        "| runs of | runs | complete | pass | pass rate | 95 % Wilson interval |\n|---|---|---|---|---|---|\n";
  for (const Group& g : groups) {
    std::size_t complete = 0, pass = 0;
    for (const SweepRow* r : g.rows) {
      complete += r->complete ? 1 : 0;
      pass += r->ran && r->spec.pass ? 1 : 0;
    }
    const Interval ci = wilson_interval(pass, g.rows.size());
    md += fmt::format("| {} | {} | {} | {} | {:.1f} % | [{:.1f} %, {:.1f} %] |\n", g.label, g.rows.size(), complete, pass,
                      100.0 * static_cast<double>(pass) / static_cast<double>(g.rows.size()), 100.0 * ci.lo, 100.0 * ci.hi);
  }
  md += "\n## Quantiles over the complete runs\n\nType 7 (linear between order statistics), SI units.\n";
  for (const Group& g : groups) {
    md += fmt::format("\n### {}\n\n| metric | p5 | p50 | p95 | max |\n|---|---|---|---|---|\n", g.label);
    std::vector<std::string> names;
    for (const SweepRow* r : g.rows) {
      for (const auto& [name, v] : r->metrics) {
        if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
      }
    }
    for (const std::string& name : names) {
      std::vector<double> xs;
      for (const SweepRow* r : g.rows) {
        if (const auto v = metric_of(*r, name)) xs.push_back(*v);
      }
      std::sort(xs.begin(), xs.end());
      if (xs.empty()) continue;
      md += fmt::format("| {} | {:.4g} | {:.4g} | {:.4g} | {:.4g} |\n", name, sample_quantile(xs, 0.05),
                        sample_quantile(xs, 0.5), sample_quantile(xs, 0.95), xs.back());
    }
  }
  md += fmt::format("\n## Worst run of each by {}\n\n", metric);
  for (const Group& g : groups) {
    const SweepRow* w = worst_row(g, metric);
    if (!w) continue;
    const auto v = metric_of(*w, metric);
    md += fmt::format("- {}: draw {}, {}:\n\n      {}\n\n", g.label, w->draw,
                      v ? fmt::format("{} = {:.6g}", metric, *v) : fmt::format("did not complete ({})", w->error),
                      rerun_command(spec, *w));
  }
  write_file_atomic(dir / "summary.md", md);
  std::cout << md;
  if (no_figures) return {FigureStatus::drawn, ""};

  // The ECDF: F(x) = (i + 1)/n at the i-th smallest value, as steps; log x when every value is
  // positive and they span a decade.
  const DisplayUnit unit = display_unit(metric);
  Panel panel;
  panel.ylabel = "fraction of runs ≤ x";
  panel.yrange = std::array<double, 2>{0.0, 1.0};
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const Group& g = groups[k];
    std::vector<double> xs;
    for (const SweepRow* r : g.rows) {
      if (const auto v = metric_of(*r, metric)) xs.push_back(*v * unit.scale);
    }
    std::sort(xs.begin(), xs.end());
    Series s;
    s.title = fmt::format("{} ({} of {} runs complete)", g.label, xs.size(), g.rows.size());
    s.colour = groups.size() == spec.controllers.size() ? controller_colour(g.controller) : palette_colour(k);
    s.style = "steps lw 2";
    for (std::size_t i = 0; i < xs.size(); ++i) {
      s.x.push_back(xs[i]);
      s.y.push_back(static_cast<double>(i + 1) / static_cast<double>(g.rows.size()));
    }
    if (!xs.empty()) {
      lo = std::min(lo, xs.front());
      hi = std::max(hi, xs.back());
    }
    panel.series.push_back(std::move(s));
  }
  if (threshold && std::isfinite(*threshold)) {
    Series t;
    t.title = fmt::format("threshold {:.4g}{}", *threshold * unit.scale, unit.name.empty() ? "" : " " + unit.name);
    t.style = "lines lw 1.5 dt 2";
    t.x = {*threshold * unit.scale, *threshold * unit.scale};
    t.y = {0.0, 1.0};
    lo = std::min(lo, t.x[0]);
    hi = std::max(hi, t.x[0]);
    panel.series.push_back(std::move(t));
  }
  Figure fig;
  fig.name = "ecdf";
  fig.title = fmt::format("{}: {} over {} draws", spec.scenario.filename().string(), metric, mc.runs);
  fig.xlabel = unit.name.empty() ? metric : fmt::format("{} ({})", metric, unit.name);
  fig.logx = lo > 0.0 && hi >= 10.0 * lo;
  fig.panels.push_back(std::move(panel));
  return draw_figures(dir, {fig});
}

}  // namespace cats::cli
