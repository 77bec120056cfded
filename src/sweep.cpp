#include "cats/sweep.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace cats {
namespace {

constexpr std::size_t kNotApplied = static_cast<std::size_t>(-1);

// One run before it is run: the value index on every axis (kNotApplied where the key does not
// apply to the controller), the seed index and the controller index.
struct Plan {
  std::vector<std::size_t> index;
  std::size_t seed = 0;
  std::size_t controller = 0;
  std::size_t draw = 0;  // the Monte Carlo draw
};

std::size_t draws_per_point(const SweepSpec& spec) {
  return spec.monte_carlo.active() ? static_cast<std::size_t>(spec.monte_carlo.runs) : 1;
}

// Grid order: first axis slowest (a key that does not apply sorts as its first value), then seed,
// then draw, seed and controller, so that a sweep without controller keys keeps the plain product's order.
bool before(const Plan& a, const Plan& b) {
  for (std::size_t k = 0; k < a.index.size(); ++k) {
    const std::size_t ia = a.index[k] == kNotApplied ? 0 : a.index[k];
    const std::size_t ib = b.index[k] == kNotApplied ? 0 : b.index[k];
    if (ia != ib) return ia < ib;
  }
  if (a.draw != b.draw) return a.draw < b.draw;
  if (a.seed != b.seed) return a.seed < b.seed;
  return a.controller < b.controller;
}

std::vector<Plan> plan_runs(const SweepSpec& spec) {
  std::vector<Plan> plans;
  plans.reserve(static_cast<std::size_t>(sweep_runs(spec)));
  for (std::size_t c = 0; c < spec.controllers.size(); ++c) {
    std::vector<std::size_t> index(spec.axes.size(), kNotApplied);
    std::vector<std::size_t> applied;
    for (std::size_t a = 0; a < spec.axes.size(); ++a) {
      if (key_applies(spec.axes[a].key, spec.controllers[c])) {
        applied.push_back(a);
        index[a] = 0;
      }
    }
    while (true) {
      for (std::size_t d = 0; d < draws_per_point(spec); ++d) {
        for (std::size_t seed = 0; seed < spec.seeds; ++seed) plans.push_back({index, seed, c, d});
      }
      // The next point of this controller's grid (mixed radix, last applied axis fastest).
      std::size_t k = applied.size();
      while (k > 0) {
        const std::size_t a = applied[k - 1];
        if (++index[a] < spec.axes[a].values.size()) break;
        index[a] = 0;
        --k;
      }
      if (k == 0) break;
    }
  }
  std::stable_sort(plans.begin(), plans.end(), before);
  return plans;
}

}  // namespace

std::string csv_quote(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out + "\"";
}

std::optional<double> finite_number(const std::string& text) {
  try {
    std::size_t used = 0;
    const double x = std::stod(text, &used);
    if (used == text.size() && std::isfinite(x)) return x;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

bool key_applies(std::string_view key, std::string_view controller) {
  const std::string_view section = key.substr(0, key.find('.'));
  if (section == controller) return true;
  const auto names = controller_names();
  return std::find(names.begin(), names.end(), section) == names.end();
}

std::uint64_t sweep_runs(const SweepSpec& spec) {
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  bool overflow = false;
  auto mul = [&overflow](std::uint64_t a, std::uint64_t b) {
    std::uint64_t r = 0;
    overflow = overflow || __builtin_mul_overflow(a, b, &r);
    return r;
  };
  std::uint64_t points = 0;  // Σ over controllers of that controller's grid points
  std::vector<std::string> terms;
  for (const auto& c : spec.controllers) {
    std::uint64_t n = 1;
    std::vector<std::string> factors;
    for (const auto& axis : spec.axes) {
      if (axis.values.empty()) throw ScenarioError(fmt::format("--set {}: no value", axis.key));
      if (!key_applies(axis.key, c)) continue;
      n = mul(n, axis.values.size());
      if (axis.values.size() > 1) factors.push_back(std::to_string(axis.values.size()));
    }
    overflow = overflow || __builtin_add_overflow(points, n, &points);
    terms.push_back(fmt::format("{} {}", factors.empty() ? "1" : fmt::format("{}", fmt::join(factors, "×")), c));
  }
  const std::uint64_t draws = spec.monte_carlo.active() ? spec.monte_carlo.runs : 1;
  const std::uint64_t runs = mul(mul(points, spec.seeds), draws);
  if (overflow || runs > spec.max_runs) {
    throw ScenarioError(fmt::format(
        "the sweep has {} runs ({}{} seed(s) × grid points ({})), more than the limit of {} runs; "
        "sweep fewer values, or raise the limit with --max-runs N",
        overflow ? fmt::format("more than {} (2^64 - 1)", kMax) : std::to_string(runs),
        spec.monte_carlo.active() ? fmt::format("{} draw(s) × ", draws) : "", spec.seeds, fmt::join(terms, " + "),
        spec.max_runs));
  }
  return runs;
}

SweepAxis parse_sweep_axis(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ScenarioError(fmt::format("--set {}: expected section.key=V1,V2,…", text));
  }
  SweepAxis axis;
  axis.key = text.substr(0, eq);
  const std::string rest = text.substr(eq + 1);
  std::size_t start = 0;
  while (true) {
    const auto comma = rest.find(',', start);
    std::string v = rest.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto b = v.find_first_not_of(" \t");
    const auto e = v.find_last_not_of(" \t");
    v = b == std::string::npos ? std::string() : v.substr(b, e - b + 1);
    if (v.empty()) throw ScenarioError(fmt::format("--set {}: empty value in the list '{}'", axis.key, rest));
    axis.values.push_back(std::move(v));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return axis;
}

void validate_sweep(const SweepSpec& spec) {
  const Scenario base = load_scenario(spec.scenario, {}, spec.overlays);
  if (spec.seeds < 1) throw ScenarioError("--seeds: expected an integer >= 1");
  if (spec.controllers.empty()) throw ScenarioError("--controllers: expected at least one controller");
  std::set<std::string> seen;
  for (const auto& c : spec.controllers) {
    (void)make_controller(base, c);  // throws for an unknown name, listing the known ones
    if (!seen.insert(c).second) throw ScenarioError(fmt::format("--controllers: '{}' given twice", c));
  }
  seen.clear();
  for (const auto& axis : spec.axes) {
    if (!seen.insert(axis.key).second) throw ScenarioError(fmt::format("--set {}: key swept twice", axis.key));
  }
  const MonteCarloSpec& mc = spec.monte_carlo;
  for (const SampledKey& s : mc.keys) {
    if (!seen.insert(s.key).second) throw ScenarioError(fmt::format("--sample {}: key sampled twice, or also --set", s.key));
  }
  if (mc.active() && mc.runs == 0) throw ScenarioError("--runs: expected an integer >= 1 with --sample");
  (void)sweep_runs(spec);  // before any value is loaded: a grid too large is refused at once
  if (mc.active()) {
    const std::vector<std::vector<double>> draws = draw_samples(mc);
    check_draws(mc, draws);
    // A key of a [[fault]] table: its smallest and largest draw, each alone on the base scenario.
    for (std::size_t k = 0; k < mc.keys.size(); ++k) {
      if (!is_array_table_key(mc.keys[k].key)) continue;
      const auto [lo, hi] = std::minmax_element(draws.begin(), draws.end(),
                                                [&](const auto& a, const auto& b) { return a[k] < b[k]; });
      for (const double v : {(*lo)[k], (*hi)[k]}) {
        try {
          (void)load_scenario(spec.scenario, {fmt::format("{}={}", mc.keys[k].key, v)}, spec.overlays);
        } catch (const ScenarioError& e) {
          throw ScenarioError(fmt::format("--sample {}: {}: the draw {} is refused: {}", mc.keys[k].key,
                                          mc.keys[k].dist.text(), v, e.what()));
        }
      }
    }
  }
  for (const auto& axis : spec.axes) {
    // Every value of every key alone on the base scenario: an unknown key or a malformed value
    // is refused here; a value out of range is left for its row.
    for (const auto& v : axis.values) {
      try {
        (void)load_scenario(spec.scenario, {axis.key + "=" + v}, spec.overlays);
      } catch (const UnknownKeyError&) {
        throw;
      } catch (const ScenarioError& e) {
        if (std::string_view(e.what()).starts_with("--set")) throw;  // syntax of the override itself
      }
    }
  }
}

std::vector<std::string> metric_names(const Scenario& scenario, const std::string& controller) {
  return cats::metric_names(trajectory_columns(*make_controller(scenario, controller)), kBaseColumns);
}

std::vector<SweepRow> run_sweep(const SweepSpec& spec, unsigned jobs, const SweepProgressFn& progress) {
  const std::vector<Plan> plans = plan_runs(spec);  // throws for a sweep above max_runs
  const std::size_t total = plans.size();
  std::vector<SweepRow> rows(total);

  // The scenario of each run is loaded by the worker that runs it (memory stays bounded by the
  // number of threads, not the size of the grid). A rejected point fills its row with the error,
  // and the row still gets the seed it would have had.
  const std::uint64_t base_seed = load_scenario(spec.scenario, {}, spec.overlays).seed;
  const MonteCarloSpec& mc = spec.monte_carlo;
  const std::vector<std::vector<double>> draws =
      mc.active() ? draw_samples(mc) : std::vector<std::vector<double>>{};  // up front: --jobs changes none
  for (std::size_t i = 0; i < total; ++i) {
    SweepRow& row = rows[i];
    row.values.assign(spec.axes.size(), {});
    for (std::size_t a = 0; a < spec.axes.size(); ++a) {
      if (plans[i].index[a] != kNotApplied) row.values[a] = spec.axes[a].values[plans[i].index[a]];
    }
    row.controller = spec.controllers[plans[i].controller];
    row.draw = plans[i].draw;
    for (std::size_t k = 0; k < mc.keys.size(); ++k) {
      row.drawn.push_back(key_applies(mc.keys[k].key, row.controller) ? draws[row.draw][k]
                                                                       : std::numeric_limits<double>::quiet_NaN());
    }
  }

  std::atomic<std::size_t> next{0};
  std::mutex progress_mutex;
  std::size_t done = 0;
  auto worker = [&] {
    for (std::size_t i = next++; i < total; i = next++) {
      SweepRow& row = rows[i];
      std::vector<std::string> overrides;
      for (std::size_t a = 0; a < spec.axes.size(); ++a) {
        if (plans[i].index[a] != kNotApplied) overrides.push_back(spec.axes[a].key + "=" + row.values[a]);
      }
      std::vector<std::string> perturbations;  // round-trip exact: fmt's shortest representation
      for (std::size_t k = 0; k < mc.keys.size(); ++k) {
        if (!std::isnan(row.drawn[k])) perturbations.push_back(fmt::format("{}={}", mc.keys[k].key, row.drawn[k]));
      }
      std::optional<Scenario> loaded;
      try {
        loaded = load_perturbed_scenario(spec.scenario, overrides, perturbations, spec.overlays);
        row.seed = loaded->seed + plans[i].seed;
      } catch (const std::exception& e) {  // ScenarioError, or a CSV that cannot be read
        row.seed = base_seed + plans[i].seed;
        row.error = e.what();
      }
      if (loaded) {
        try {
          Scenario& sc = *loaded;
          sc.seed = row.seed;
          sc.sim.sampling.seed = row.seed;
          RunOutput out = run_scenario(sc, row.controller, RunOptions{false, nullptr, {}});  // metrics only
          row.ran = true;
          row.complete = out.result.complete;
          row.error = out.result.error;
          row.end_time_s = out.result.end_time_s;
          row.steps = out.result.steps;
          row.metrics = std::move(out.metrics);
          row.spec = std::move(out.spec);
          row.wall_time_s = out.result.wall_time_s;
        } catch (const std::exception& e) {
          row.error = e.what();
        }
      }
      if (progress) {
        const std::lock_guard lock(progress_mutex);
        progress(++done, total);
      }
    }
  };
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const unsigned n = static_cast<unsigned>(std::min<std::size_t>(jobs == 0 ? hw : jobs, std::max<std::size_t>(total, 1)));
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < n; ++k) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  return rows;
}

std::vector<TableColumn> sweep_table(const SweepSpec& spec, const std::vector<SweepRow>& rows) {
  // The metric columns: the union over the controllers, in first-seen order.
  std::vector<std::string> metrics;
  const Scenario base = load_scenario(spec.scenario, {}, spec.overlays);
  for (const auto& c : spec.controllers) {
    for (auto& name : metric_names(base, c)) {
      if (std::find(metrics.begin(), metrics.end(), name) == metrics.end()) metrics.push_back(std::move(name));
    }
  }
  std::vector<TableColumn> cols;
  // A metric's or a time's unit is its name's suffix (columns.hpp); a swept or drawn key's is left
  // empty (kp_v_per_m ends in _m but is V/m: `cats list` has each key's unit).
  const auto column = [&cols](std::string name, bool numeric, bool unit_from_name = false) {
    std::string unit = unit_from_name ? column_unit(name) : std::string();
    cols.push_back({std::move(name), numeric, std::move(unit), {}, {}, {}});
    return cols.size() - 1;
  };
  const std::size_t first_axis = cols.size();
  for (const auto& axis : spec.axes) (void)column(axis.key, false);
  const std::size_t draw = spec.monte_carlo.active() ? column("draw", true) : 0;
  const std::size_t first_drawn = cols.size();
  for (const auto& s : spec.monte_carlo.keys) (void)column(s.key, true);
  const std::size_t seed = column("seed", true), controller = column("controller", false),
                    complete = column("complete", true), error = column("error", false),
                    end_time = column("end_time_s", true, true), steps = column("integrator_steps", true);
  const std::size_t first_metric = cols.size();
  for (const auto& m : metrics) (void)column(m, true, true);
  const std::size_t spec_pass = column("spec_pass", true), spec_violation = column("spec_violation", true),
                    spec_violations = column("spec_violations", false), wall_time = column("wall_time_s", true, true);
  constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  const auto boolean = [](bool b) { return std::string(b ? "true" : "false"); };
  for (const SweepRow& row : rows) {
    for (std::size_t a = 0; a < row.values.size(); ++a) {
      const std::string& v = row.values[a];
      add_text(cols[first_axis + a], v, v.empty() ? std::string() : csv_quote(v));
    }
    if (spec.monte_carlo.active()) add_number(cols[draw], static_cast<double>(row.draw), fmt::format("{}", row.draw));
    for (std::size_t k = 0; k < row.drawn.size(); ++k) {
      const double v = row.drawn[k];
      add_number(cols[first_drawn + k], v, std::isnan(v) ? std::string() : fmt::format("{}", v));
    }
    add_number(cols[seed], static_cast<double>(row.seed), fmt::format("{}", row.seed));
    add_text(cols[controller], row.controller, row.controller);
    add_number(cols[complete], row.complete ? 1.0 : 0.0, boolean(row.complete));
    add_text(cols[error], row.error, csv_quote(row.error));
    add_number(cols[end_time], row.ran ? row.end_time_s : kNone, row.ran ? fmt::format("{}", row.end_time_s) : "");
    add_number(cols[steps], row.ran ? static_cast<double>(row.steps) : kNone, row.ran ? fmt::format("{}", row.steps) : "");
    for (std::size_t m = 0; m < metrics.size(); ++m) {
      const auto it = std::find_if(row.metrics.begin(), row.metrics.end(),
                                   [&](const auto& kv) { return kv.first == metrics[m]; });
      if (it != row.metrics.end()) {
        add_number(cols[first_metric + m], it->second, fmt::format("{}", it->second));
      } else {
        add_number(cols[first_metric + m], kNone, "");
      }
    }
    const std::string violated = row.ran ? violated_keys(row.spec, ";") : std::string();
    add_number(cols[spec_pass], row.ran ? (row.spec.pass ? 1.0 : 0.0) : kNone, row.ran ? boolean(row.spec.pass) : "");
    add_number(cols[spec_violation], row.ran ? row.spec.violation : kNone,
               row.ran ? fmt::format("{}", row.spec.violation) : "");
    add_text(cols[spec_violations], violated, row.ran ? csv_quote(violated) : "");
    add_number(cols[wall_time], row.ran ? row.wall_time_s : kNone, row.ran ? fmt::format("{}", row.wall_time_s) : "");
  }
  return cols;
}

std::string sweep_csv(const SweepSpec& spec, const std::vector<SweepRow>& rows) {
  return table_csv(sweep_table(spec, rows));
}

}  // namespace cats
