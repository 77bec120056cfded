#include "cats/sweep.hpp"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace cats {
namespace {

// The overrides of grid point `index` (mixed radix, last axis fastest).
std::vector<std::string> grid_overrides(const SweepSpec& spec, std::size_t index, std::vector<std::string>& values) {
  std::vector<std::string> out(spec.axes.size());
  values.assign(spec.axes.size(), {});
  for (std::size_t a = spec.axes.size(); a-- > 0;) {
    const auto& axis = spec.axes[a];
    const std::size_t i = index % axis.values.size();
    index /= axis.values.size();
    values[a] = axis.values[i];
    out[a] = axis.key + "=" + axis.values[i];
  }
  return out;
}

std::size_t grid_size(const SweepSpec& spec) {
  std::size_t n = 1;
  for (const auto& axis : spec.axes) n *= axis.values.size();
  return n;
}

std::string csv_quote(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out + "\"";
}

}  // namespace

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
  const Scenario base = load_scenario(spec.scenario);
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
    // Every value of every key alone on the base scenario: an unknown key or a malformed value
    // is refused here; a value out of range is left for its row.
    for (const auto& v : axis.values) {
      try {
        (void)load_scenario(spec.scenario, {axis.key + "=" + v});
      } catch (const UnknownKeyError&) {
        throw;
      } catch (const ScenarioError& e) {
        if (std::string_view(e.what()).starts_with("--set")) throw;  // syntax of the override itself
      }
    }
  }
}

std::vector<std::string> metric_names(const Scenario& scenario, const std::string& controller) {
  const auto ctrl = make_controller(scenario, controller);
  Trajectory empty;
  empty.columns = {"t_s", "xd_m", "x_m", "v_mps", "p1_pa", "p2_pa", "u_v", "load_torque_nm", "error_m"};
  for (auto name : ctrl->signal_names()) empty.columns.emplace_back(name);
  std::vector<std::string> names;
  for (const auto& [name, value] : compute_metrics(empty, kBaseColumns, scenario.sim)) names.push_back(name);
  return names;
}

std::vector<SweepRow> run_sweep(const SweepSpec& spec, unsigned jobs, const SweepProgressFn& progress) {
  const std::size_t points = grid_size(spec);
  const std::size_t per_point = spec.seeds * spec.controllers.size();
  const std::size_t total = points * per_point;
  std::vector<SweepRow> rows(total);

  // Load each grid point once, in this thread: a rejected point fills its rows with the error.
  // A grid point the loader rejects still gets the seeds its rows would have had.
  const std::uint64_t base_seed = load_scenario(spec.scenario).seed;
  std::vector<Scenario> scenarios(points);
  std::vector<std::string> load_errors(points);
  for (std::size_t g = 0; g < points; ++g) {
    std::vector<std::string> values;
    const auto overrides = grid_overrides(spec, g, values);
    try {
      scenarios[g] = load_scenario(spec.scenario, overrides);
    } catch (const ScenarioError& e) {
      load_errors[g] = e.what();
    }
    for (std::size_t k = 0; k < per_point; ++k) {
      SweepRow& row = rows[g * per_point + k];
      row.values = values;
      row.controller = spec.controllers[k % spec.controllers.size()];
      const std::size_t seed_index = k / spec.controllers.size();
      row.seed = (load_errors[g].empty() ? scenarios[g].seed : base_seed) + seed_index;
      row.error = load_errors[g];
    }
  }

  std::atomic<std::size_t> next{0};
  std::mutex progress_mutex;
  std::size_t done = 0;
  auto worker = [&] {
    for (std::size_t i = next++; i < total; i = next++) {
      SweepRow& row = rows[i];
      const std::size_t g = i / per_point;
      if (load_errors[g].empty()) {
        try {
          Scenario sc = scenarios[g];
          sc.seed = row.seed;
          sc.sim.sampling.seed = row.seed;
          RunOutput out = run_scenario(sc, row.controller);
          row.ran = true;
          row.complete = out.result.complete;
          row.error = out.result.error;
          row.end_time_s = out.result.end_time_s;
          row.steps = out.result.steps;
          row.metrics = std::move(out.metrics);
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

std::string sweep_csv(const SweepSpec& spec, const std::vector<SweepRow>& rows) {
  // The metric columns: the union over the controllers, in first-seen order.
  std::vector<std::string> metrics;
  const Scenario base = load_scenario(spec.scenario);
  for (const auto& c : spec.controllers) {
    for (auto& name : metric_names(base, c)) {
      if (std::find(metrics.begin(), metrics.end(), name) == metrics.end()) metrics.push_back(std::move(name));
    }
  }
  std::string text;
  for (const auto& axis : spec.axes) text += axis.key + ",";
  text += "seed,controller,complete,error,end_time_s,integrator_steps";
  for (const auto& m : metrics) text += "," + m;
  text += ",wall_time_s\n";
  for (const SweepRow& row : rows) {
    for (const auto& v : row.values) text += csv_quote(v) + ",";
    text += fmt::format("{},{},{},{},", row.seed, row.controller, row.complete ? "true" : "false", csv_quote(row.error));
    if (row.ran) {
      text += fmt::format("{},{}", row.end_time_s, row.steps);
    } else {
      text += ",";
    }
    for (const auto& m : metrics) {
      text += ',';
      const auto it = std::find_if(row.metrics.begin(), row.metrics.end(), [&](const auto& kv) { return kv.first == m; });
      if (it != row.metrics.end()) text += fmt::format("{}", it->second);
    }
    text += row.ran ? fmt::format(",{}\n", row.wall_time_s) : ",\n";
  }
  return text;
}

}  // namespace cats
