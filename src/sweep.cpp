#include "cats/sweep.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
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

namespace {

// The rows of `plans` with what the sweep's definition fixes: values, controller, draw and drawn.
std::vector<SweepRow> planned_rows(const SweepSpec& spec, const std::vector<Plan>& plans) {
  const MonteCarloSpec& mc = spec.monte_carlo;
  const std::vector<std::vector<double>> draws =
      mc.active() ? draw_samples(mc) : std::vector<std::vector<double>>{};  // up front: --jobs changes none
  std::vector<SweepRow> rows(plans.size());
  for (std::size_t i = 0; i < plans.size(); ++i) {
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
  return rows;
}

}  // namespace

std::vector<SweepRow> plan_sweep(const SweepSpec& spec) { return planned_rows(spec, plan_runs(spec)); }

SweepShard parse_shard(std::string_view text) {
  const auto slash = text.find('/');
  auto integer = [&](std::string_view t, std::uint64_t& v) {
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    return !t.empty() && ec == std::errc() && end == t.data() + t.size();
  };
  SweepShard s;
  if (slash == std::string_view::npos || !integer(text.substr(0, slash), s.index) ||
      !integer(text.substr(slash + 1), s.count) || s.index < 1 || s.index > s.count || s.count > kMaxShards) {
    throw ScenarioError(fmt::format("--shard {}: expected K/N with integers 1 <= K <= N <= {}", text, kMaxShards));
  }
  return s;
}

std::vector<std::size_t> shard_rows(std::size_t total, SweepShard shard) {
  std::vector<std::size_t> rows;
  if (shard.index < 1 || shard.index > shard.count) return rows;
  const std::uint64_t n = shard.count;
  rows.reserve(static_cast<std::size_t>(total / n + 1));
  for (std::uint64_t i = shard.index - 1; i < total; i += n) rows.push_back(static_cast<std::size_t>(i));
  return rows;
}

std::vector<SweepRow> run_sweep(const SweepSpec& spec, unsigned jobs, const SweepProgressFn& progress) {
  std::vector<std::size_t> all(static_cast<std::size_t>(sweep_runs(spec)));
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  return run_sweep_rows(spec, all, jobs, progress);
}

std::vector<SweepRow> run_sweep_rows(const SweepSpec& spec, const std::vector<std::size_t>& which, unsigned jobs,
                                     const SweepProgressFn& progress) {
  const std::vector<Plan> all_plans = plan_runs(spec);  // throws for a sweep above max_runs
  std::vector<Plan> plans;
  plans.reserve(which.size());
  for (const std::size_t i : which) {
    if (i >= all_plans.size()) {
      throw ScenarioError(fmt::format("row {} of a sweep of {} rows: no such row", i, all_plans.size()));
    }
    plans.push_back(all_plans[i]);
  }
  const std::size_t total = plans.size();
  std::vector<SweepRow> rows = planned_rows(spec, plans);

  // The scenario of each run is loaded by the worker that runs it (memory stays bounded by the
  // number of threads, not the size of the grid). A rejected point fills its row with the error,
  // and the row still gets the seed it would have had.
  const std::uint64_t base_seed = load_scenario(spec.scenario, {}, spec.overlays).seed;
  const MonteCarloSpec& mc = spec.monte_carlo;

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

SweepCsv::SweepCsv(const SweepSpec& spec) : spec_(&spec) {
  // The metric columns: the union over the controllers, in first-seen order.
  const Scenario base = load_scenario(spec.scenario, {}, spec.overlays);
  for (const auto& c : spec.controllers) {
    std::vector<std::size_t> own;
    for (auto& name : metric_names(base, c)) {
      auto it = std::find(metrics_.begin(), metrics_.end(), name);
      if (it == metrics_.end()) it = metrics_.insert(metrics_.end(), std::move(name));
      own.push_back(static_cast<std::size_t>(it - metrics_.begin()));
    }
    own_.push_back(std::move(own));
  }
}

std::string SweepCsv::header() const {
  const SweepSpec& spec = *spec_;
  std::string text;
  for (const auto& axis : spec.axes) text += axis.key + ",";
  if (spec.monte_carlo.active()) text += "draw,";
  for (const auto& s : spec.monte_carlo.keys) text += s.key + ",";
  text += "seed,controller,complete,error,end_time_s,integrator_steps";
  for (const auto& m : metrics_) text += "," + m;
  text += ",spec_pass,spec_violation,spec_violations,wall_time_s\n";
  return text;
}

std::string SweepCsv::row(const SweepRow& row) const {
  std::string text;
  for (const auto& v : row.values) text += (v.empty() ? std::string() : csv_quote(v)) + ",";
  if (spec_->monte_carlo.active()) text += fmt::format("{},", row.draw);
  for (const double v : row.drawn) text += std::isnan(v) ? std::string(",") : fmt::format("{},", v);
  text += fmt::format("{},{},{},{},", row.seed, row.controller, row.complete ? "true" : "false", csv_quote(row.error));
  if (row.ran) {
    text += fmt::format("{},{}", row.end_time_s, row.steps);
  } else {
    text += ",";
  }
  for (const auto& m : metrics_) {
    text += ',';
    const auto it = std::find_if(row.metrics.begin(), row.metrics.end(), [&](const auto& kv) { return kv.first == m; });
    if (it != row.metrics.end()) text += fmt::format("{}", it->second);
  }
  if (row.ran) {
    text += fmt::format(",{},{},{}", row.spec.pass ? "true" : "false", row.spec.violation,
                        csv_quote(violated_keys(row.spec, ";")));
  } else {
    text += ",,,";
  }
  text += row.ran ? fmt::format(",{}\n", row.wall_time_s) : ",\n";
  return text;
}

namespace {

// The fields of one CSV line: a field in double quotes may hold commas and doubled quotes.
// Nothing on a malformed line (a quote inside a bare field, text after a closing quote).
std::optional<std::vector<std::string>> csv_fields(std::string_view line) {
  std::vector<std::string> fields;
  std::size_t i = 0;
  while (true) {
    std::string f;
    if (i < line.size() && line[i] == '"') {
      ++i;
      while (true) {
        if (i >= line.size()) return std::nullopt;
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            f += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        f += line[i++];
      }
      if (i < line.size() && line[i] != ',') return std::nullopt;
    } else {
      const std::size_t comma = std::min(line.find(',', i), line.size());
      f.assign(line.substr(i, comma - i));
      if (f.find('"') != std::string::npos) return std::nullopt;
      i = comma;
    }
    fields.push_back(std::move(f));
    if (i >= line.size()) return fields;
    ++i;  // the comma
  }
}

template <class T>
bool parse_number(const std::string& text, T& value) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return !text.empty() && ec == std::errc() && end == text.data() + text.size();
}

}  // namespace

std::string SweepCsv::parse_row(std::string_view line, SweepRow& row) const {
  const SweepSpec& spec = *spec_;
  const auto parsed = csv_fields(line);
  if (!parsed) return "not a line of CSV fields (a stray or unclosed double quote)";
  const std::vector<std::string>& f = *parsed;
  const std::size_t first = spec.axes.size() + (spec.monte_carlo.active() ? 1 : 0) + spec.monte_carlo.keys.size();
  const std::size_t expected = first + 6 + metrics_.size() + 4;
  if (f.size() != expected) return fmt::format("{} fields, expected {}", f.size(), expected);
  const auto c = std::find(spec.controllers.begin(), spec.controllers.end(), row.controller);
  if (c == spec.controllers.end()) return fmt::format("controller '{}' is not one of the sweep's", row.controller);
  const std::vector<std::size_t>& own = own_[static_cast<std::size_t>(c - spec.controllers.begin())];
  std::size_t k = first;
  if (!parse_number(f[k++], row.seed)) return fmt::format("seed '{}': not an integer", f[k - 1]);
  ++k;  // the controller: planned, and checked by the round trip below
  row.complete = f[k++] == "true";
  row.error = f[k++];
  row.ran = !f[k].empty();
  row.end_time_s = 0.0;
  row.steps = 0;
  if (row.ran && !parse_number(f[k], row.end_time_s)) return fmt::format("end_time_s '{}': not a number", f[k]);
  ++k;
  if (row.ran && !parse_number(f[k], row.steps)) return fmt::format("integrator_steps '{}': not an integer", f[k]);
  ++k;
  row.metrics.clear();
  for (const std::size_t m : own) {  // the controller's own order, as its run produced them
    const std::string& text = f[k + m];
    if (text.empty()) continue;
    double v = 0.0;
    if (!parse_number(text, v)) return fmt::format("{} '{}': not a number", metrics_[m], text);
    row.metrics.emplace_back(metrics_[m], v);
  }
  k += metrics_.size();
  row.spec = SpecResult{};
  row.wall_time_s = 0.0;
  if (row.ran) {
    row.spec.pass = f[k] == "true";
    if (!parse_number(f[k + 1], row.spec.violation)) return fmt::format("spec_violation '{}': not a number", f[k + 1]);
    for (std::size_t b = 0; b < f[k + 2].size();) {
      const std::size_t e = std::min(f[k + 2].find(';', b), f[k + 2].size());
      row.spec.violations.push_back({f[k + 2].substr(b, e - b), std::numeric_limits<double>::quiet_NaN(),
                                     std::numeric_limits<double>::quiet_NaN()});
      b = e + 1;
    }
    if (!parse_number(f[k + 3], row.wall_time_s)) return fmt::format("wall_time_s '{}': not a number", f[k + 3]);
  }
  std::string again = this->row(row);
  again.pop_back();
  if (again != line) {
    std::size_t at = 0;
    while (at < again.size() && at < line.size() && again[at] == line[at]) ++at;
    return fmt::format("it is not this sweep's row (from character {}: '{}', expected '{}')", at + 1,
                       line.substr(at, 40), std::string_view(again).substr(at, 40));
  }
  return "";
}

std::string sweep_csv(const SweepSpec& spec, const std::vector<SweepRow>& rows) {
  const SweepCsv csv(spec);
  std::string text = csv.header();
  for (const SweepRow& row : rows) text += csv.row(row);
  return text;
}

std::vector<TableColumn> sweep_table(const SweepSpec& spec, const std::vector<SweepRow>& rows) {
  // The columns of sweep.csv (SweepCsv), as typed columns for sweep.mat and sweep.h5.
  const std::vector<std::string> metrics = SweepCsv(spec).metrics();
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

}  // namespace cats
