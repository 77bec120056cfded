#include "serve/server.hpp"

#include <fmt/format.h>
#include <httplib.h>
#include <pthread.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>

#include "cats/io/results.hpp"
#include "cats/montecarlo.hpp"
#include "cats/names.hpp"
#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sweep.hpp"
#include "key_units.hpp"
#include "serve/pool.hpp"
#include "serve/web_assets.hpp"

namespace cats::serve {
namespace {

using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

// Input the server refuses: 400 with this message (the loader's own text for a scenario).
class BadRequest : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Thrown from a run's progress callback to stop it: the client is gone, or the budget is spent.
class Stopped : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

constexpr std::uintmax_t kMaxScenarioFileBytes = std::uintmax_t{1} << 20;  // as the loader's limit
constexpr auto kTick = std::chrono::milliseconds(200);                     // status lines to a waiting client
constexpr auto kProgressEvery = std::chrono::milliseconds(100);

void send_json(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump() + "\n", "application/json");
}

void send_error(httplib::Response& res, int status, const std::string& message, const json& extra = json::object()) {
  json body = {{"error", message}};
  for (const auto& [k, v] : extra.items()) body[k] = v;
  send_json(res, status, body);
}

// A finite double as JSON's shortest round-trip text, anything else as null.
void append_number(std::string& out, double v) {
  if (std::isfinite(v)) {
    fmt::format_to(std::back_inserter(out), "{}", v);
  } else {
    out += "null";
  }
}

// The scenario a request names: TOML text and the name messages give it.
struct Source {
  std::string text;
  std::filesystem::path file;  // "paper.toml" (relative to the scenarios folder) or the upload's name
};

class Server {
 public:
  explicit Server(const ServeConfig& config) : config_(config), pool_(config.workers, config.queue_limit) {
    std::error_code ec;
    scenarios_dir_ = std::filesystem::canonical(config.scenarios_dir, ec);
    if (ec) {
      throw BadRequest(fmt::format("--scenarios {}: {}", config.scenarios_dir.string(), ec.message()));
    }
    if (!std::filesystem::is_directory(scenarios_dir_)) {
      throw BadRequest(fmt::format("--scenarios {}: not a folder", config.scenarios_dir.string()));
    }
    schema_ = make_schema().dump() + "\n";
  }

  void routes(httplib::Server& http);
  [[nodiscard]] const std::filesystem::path& scenarios_dir() const { return scenarios_dir_; }

 private:
  [[nodiscard]] json make_schema() const;
  [[nodiscard]] std::vector<std::string> scenario_files() const;
  [[nodiscard]] std::string read_scenario_file(const std::string& name) const;
  [[nodiscard]] Source source_of(const json& body) const;
  [[nodiscard]] static std::vector<std::string> overrides_of(const json& body);
  void check_work(const Scenario& sc) const;
  void stream(httplib::Response& res, const std::shared_ptr<Job>& job, const std::function<void(Job&)>& work);

  void scenario_state(const httplib::Request& req, httplib::Response& res) const;
  void run(const httplib::Request& req, httplib::Response& res);
  void sweep(const httplib::Request& req, httplib::Response& res);

  ServeConfig config_;
  RunPool pool_;
  // How jobs ended, for GET /api/status (and the tests: a cancelled run is counted once it stopped).
  struct Counters {
    std::atomic<std::uint64_t> accepted{0}, refused{0}, completed{0}, failed{0}, stopped{0};
  };
  std::shared_ptr<Counters> counters_ = std::make_shared<Counters>();
  std::filesystem::path scenarios_dir_;
  std::string schema_;
};

json Server::make_schema() const {
  json controllers = json::array();
  for (const std::string& name : controller_names()) {
    const ControllerEntry& e = controller_entry_for(name);
    controllers.push_back({{"name", name}, {"summary", e.summary}, {"default_compare", e.default_compare}});
  }
  json plants = json::array();
  for (const PlantEntry& p : plant_entries()) {
    plants.push_back({{"name", p.name}, {"summary", p.summary}, {"section", p.section}});
  }
  json keys = json::array();
  for (const KeyDescription& k : describe_scenario_keys()) {
    // "load (type = \"step\")": the keys of one type of a section; the path is load.KEY.
    const std::size_t paren = k.section.find(" (");
    const std::string section = k.section.substr(0, paren);
    json key = {{"section", section},
                {"when", paren == std::string::npos ? std::string()
                                                    : k.section.substr(paren + 2, k.section.size() - paren - 3)},
                {"key", k.key},
                {"path", section + "." + k.key},
                {"unit", k.unit.empty() ? cli::unit_of(k.key) : k.unit},
                {"default", k.default_value},
                {"allowed", k.allowed},
                {"doc", k.doc}};
    if (k.range) {
      key["range"] = {{"lo", k.range->lo}, {"hi", k.range->hi}, {"lo_open", k.range->lo_open}};
    } else {
      key["range"] = nullptr;
    }
    keys.push_back(std::move(key));
  }
  return {{"controllers", controllers},
          {"plants", plants},
          {"keys", keys},
          {"limits",
           {{"workers", config_.workers},
            {"queue_limit", config_.queue_limit},
            {"run_timeout_s", config_.run_timeout_s},
            {"max_body_bytes", config_.max_body_bytes},
            {"max_output_rows", config_.max_output_rows},
            {"max_plot_rows", config_.max_plot_rows},
            {"max_sweep_runs", config_.max_sweep_runs}}}};
}

std::vector<std::string> Server::scenario_files() const {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(scenarios_dir_, ec)) {
    const std::string name = entry.path().filename().string();
    if (scenario_file_name_problem(name).empty() && entry.is_regular_file(ec)) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

// The only file the server reads on a client's behalf: a regular file directly in the scenarios
// folder, named as scenario_file_name_problem allows, whose real path (links resolved) is there too.
std::string Server::read_scenario_file(const std::string& name) const {
  if (const std::string why = scenario_file_name_problem(name); !why.empty()) {
    throw BadRequest(fmt::format("scenario '{}': {}", name, why));
  }
  std::error_code ec;
  const std::filesystem::path real = std::filesystem::canonical(scenarios_dir_ / name, ec);
  if (ec || real.parent_path() != scenarios_dir_ || !std::filesystem::is_regular_file(real, ec)) {
    throw BadRequest(fmt::format("scenario '{}': no such scenario in the scenarios folder", name));
  }
  const std::uintmax_t size = std::filesystem::file_size(real, ec);
  if (ec || size > kMaxScenarioFileBytes) throw BadRequest(fmt::format("scenario '{}': cannot be read", name));
  std::ifstream in(real, std::ios::binary);
  std::string text(static_cast<std::size_t>(size), '\0');
  if (!in.read(text.data(), static_cast<std::streamsize>(size))) {
    throw BadRequest(fmt::format("scenario '{}': cannot be read", name));
  }
  return text;
}

Source Server::source_of(const json& body) const {
  if (body.contains("toml")) {
    if (!body["toml"].is_string()) throw BadRequest("\"toml\": expected the scenario's TOML text as a string");
    std::string name = body.value("filename", std::string("upload.toml"));
    // Only a name in messages (and the scenario's default name): never a path that is opened.
    if (!scenario_file_name_problem(name).empty()) name = "upload.toml";
    return {body["toml"].get<std::string>(), name};
  }
  if (!body.contains("scenario") || !body["scenario"].is_string()) {
    throw BadRequest("expected \"scenario\" (a file of the scenarios folder) or \"toml\" (a scenario's text)");
  }
  const std::string name = body["scenario"].get<std::string>();
  return {read_scenario_file(name), name};
}

std::vector<std::string> Server::overrides_of(const json& body) {
  std::vector<std::string> out;
  if (!body.contains("overrides")) return out;
  const json& o = body["overrides"];
  if (!o.is_array() || o.size() > 10000)
    throw BadRequest("\"overrides\": expected an array of \"section.key=value\" strings");
  for (const json& item : o) {
    if (!item.is_string()) throw BadRequest("\"overrides\": expected an array of \"section.key=value\" strings");
    out.push_back(item.get<std::string>());
  }
  return out;
}

// The size budget of one run: output rows within the server's limit (the run's memory is bounded
// anyway: rows are not kept, but the page's copy is thinned to max_plot_rows).
void Server::check_work(const Scenario& sc) const {
  const double rows = sc.sim.duration_s / sc.sim.output_period_s;
  if (!(rows <= config_.max_output_rows)) {
    throw BadRequest(
        fmt::format("{}: scenario.duration_s / scenario.output_period_s = {:.6g} output rows, more than the "
                    "{:.6g} this server runs (cats serve --max-output-rows)",
                    sc.file.string(), rows, config_.max_output_rows));
  }
}

json parse_body(const httplib::Request& req) {
  const std::string type = req.get_header_value("Content-Type");
  // A cross-site form cannot send application/json without a CORS preflight, which this server
  // never answers: no other site's page can start runs here.
  if (type.rfind("application/json", 0) != 0) throw BadRequest("expected Content-Type: application/json");
  json body = json::parse(req.body, nullptr, false);
  if (body.is_discarded() || !body.is_object()) throw BadRequest("the request body is not a JSON object");
  return body;
}

// A Source's scenario with overrides, as load_scenario_text reads it, its merged TOML refusing a
// CSV signal first (so that no file it names is opened).
Scenario load_source(const Source& s, const std::vector<std::string>& overrides) {
  (void)merged_scenario_toml_text(s.text, s.file, overrides);
  return load_scenario_text(s.text, s.file, overrides);
}

// POST /api/scenario: the scenario with the form's overrides: its values, or the loader's message,
// and each override's own message (the same text `cats run FILE --set KEY=VALUE` prints) so that the
// page can show it beside its field.
void Server::scenario_state(const httplib::Request& req, httplib::Response& res) const {
  const json body = parse_body(req);
  const Source src = source_of(body);
  const std::vector<std::string> overrides = overrides_of(body);
  try {
    const std::string merged = merged_scenario_toml_text(src.text, src.file, overrides);
    const Scenario sc = load_scenario_text(src.text, src.file, overrides);
    json values = json::object();
    for (const NumericKeyValue& v : scenario_numbers_text(merged, src.file)) {
      values[v.section + "." + v.key] = std::isfinite(v.value) ? json(v.value) : json(nullptr);
    }
    values["scenario.name"] = sc.name;
    values["control.controller"] = sc.controller;
    values["plant.model"] = sc.plant_model;
    values["control.mode"] = std::string(enum_name(control_mode_names(), sc.sim.mode));
    send_json(res, 200,
              {{"name", sc.name},
               {"description", sc.description},
               {"controller", sc.controller},
               {"plant", sc.plant_model},
               {"warnings", sc.warnings},
               {"values", values},
               {"toml", merged}});
  } catch (const ScenarioError& e) {
    json fields = json::object();
    // Which override is wrong: each alone on the scenario (the scenario alone loads, or the error
    // is the scenario's own and no field is marked).
    bool base_ok = true;
    try {
      (void)merged_scenario_toml_text(src.text, src.file, {});
    } catch (const ScenarioError&) {
      base_ok = false;
    }
    if (base_ok) {
      for (const std::string& o : overrides) {
        try {
          (void)merged_scenario_toml_text(src.text, src.file, {o});
        } catch (const ScenarioError& f) {
          fields[o.substr(0, o.find('='))] = f.what();
        }
      }
    }
    send_error(res, 400, e.what(), {{"fields", fields}});
  }
}

// Streams a job's lines (NDJSON): its latest status every tick, then its final line. A write that
// fails (the client is gone: closed the page, pressed Cancel) cancels the job.
void Server::stream(httplib::Response& res, const std::shared_ptr<Job>& job, const std::function<void(Job&)>& work) {
  job->status(R"({"type":"queued"})");
  const bool accepted = pool_.try_submit([job, work, counters = counters_] {
    if (job->cancel) {
      ++counters->stopped;
      job->finish(R"({"type":"error","message":"cancelled before it started","stopped":true})");
      return;
    }
    try {
      work(*job);
      ++counters->completed;
    } catch (const Stopped& e) {
      ++counters->stopped;
      job->finish(json{{"type", "error"}, {"message", e.what()}, {"stopped", true}}.dump());
    } catch (const std::exception& e) {
      ++counters->failed;
      job->finish(json{{"type", "error"}, {"message", e.what()}}.dump());
    }
  });
  ++(accepted ? counters_->accepted : counters_->refused);
  if (!accepted) {
    const RunPool::Load load = pool_.load();
    res.set_header("Retry-After", "2");
    send_error(res, 503,
               fmt::format("the server is busy: {} runs running and {} waiting (cats serve --workers {} --queue {})",
                           load.running, load.queued, config_.workers, config_.queue_limit));
    return;
  }
  res.set_header("Cache-Control", "no-store");
  res.set_chunked_content_provider(
      "application/x-ndjson",
      [job](std::size_t /*offset*/, httplib::DataSink& sink) {
        bool finished = false;
        std::string line = job->next(kTick, finished) + "\n";
        if (!sink.write(line.data(), line.size())) {
          job->cancel = true;
          return false;
        }
        if (finished) sink.done();
        return true;
      },
      [job](bool /*success*/) { job->cancel = true; });  // also when the stream ended early
}

// Rows for the page: every stride-th row, at most max_rows, the stride chosen from the run's
// expected rows. row() allocates nothing (begin() reserved all it keeps).
class PlotRows final : public RowSink {
 public:
  explicit PlotRows(std::size_t max_rows) : max_rows_(std::max<std::size_t>(max_rows, 2)) {}
  void begin(std::span<const std::string> columns, std::size_t expected_rows) override {
    columns_.assign(columns.begin(), columns.end());
    stride_ = std::max<std::size_t>(1, (expected_rows + max_rows_ - 1) / max_rows_);
    values_.clear();
    values_.reserve(max_rows_ * columns_.size());
  }
  void row(std::span<const double> values) noexcept override {
    if (seen_++ % stride_ != 0 || values_.size() + values.size() > values_.capacity()) return;
    values_.insert(values_.end(), values.begin(), values.end());
  }
  void end(const RunEnd& /*how*/) override {}

  // {"columns": [...], "stride": k, "total_rows": n, "data": [[column 0], [column 1], ...]}
  void append_json(std::string& out) const {
    out += R"("columns":)" + json(columns_).dump();
    fmt::format_to(std::back_inserter(out), R"(,"stride":{},"total_rows":{},"data":[)", stride_, seen_);
    const std::size_t n = columns_.size(), rows = n == 0 ? 0 : values_.size() / n;
    for (std::size_t c = 0; c < n; ++c) {
      out += c == 0 ? "[" : ",[";
      for (std::size_t r = 0; r < rows; ++r) {
        if (r != 0) out += ',';
        append_number(out, values_[r * n + c]);
      }
      out += ']';
    }
    out += ']';
  }

 private:
  std::size_t max_rows_;
  std::size_t stride_ = 1;
  std::size_t seen_ = 0;
  std::vector<std::string> columns_;
  std::vector<double> values_;
};

// The progress callback of a run: status lines at most every kProgressEvery, and the stop checks
// (the job cancelled, the wall-clock budget spent) at every output instant.
ProgressFn progress_of(Job& job, Clock::time_point deadline, double timeout_s,
                       std::function<std::string(double)> line) {
  auto last = std::make_shared<Clock::time_point>(Clock::now());
  return [&job, deadline, timeout_s, last, line = std::move(line)](double fraction) {
    if (job.cancel) throw Stopped("cancelled: the client closed the connection");
    const Clock::time_point now = Clock::now();
    if (now > deadline)
      throw Stopped(
          fmt::format("stopped: the run took more than its {:g} s budget (cats serve --run-timeout-s)", timeout_s));
    if (now - *last >= kProgressEvery) {
      *last = now;
      job.status(line(fraction));
    }
  };
}

void Server::run(const httplib::Request& req, httplib::Response& res) {
  const json body = parse_body(req);
  const Source src = source_of(body);
  const std::vector<std::string> overrides = overrides_of(body);
  auto sc = std::make_shared<Scenario>(load_source(src, overrides));
  const std::string controller = body.contains("controller") && body["controller"].is_string()
                                     ? body["controller"].get<std::string>()
                                     : sc->controller;
  (void)make_controller(*sc, controller);  // an unknown name or invalid parameters: 400 now
  check_work(*sc);
  const double timeout_s = config_.run_timeout_s;
  const std::size_t max_rows = config_.max_plot_rows;
  stream(res, std::make_shared<Job>(), [sc, controller, timeout_s, max_rows](Job& job) {
    const Clock::time_point start = Clock::now();
    const auto deadline = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    job.status(R"({"type":"progress","fraction":0})");
    PlotRows rows(max_rows);
    const RunOutput out =
        run_scenario(*sc, controller, RunOptions{false, &rows, progress_of(job, deadline, timeout_s, [](double f) {
                                                   return fmt::format(R"({{"type":"progress","fraction":{:.4f}}})", f);
                                                 })});
    std::string line = R"({"type":"result","controller":)" + json(controller).dump();
    line += R"(,"metrics":)" + json::parse(metrics_json(*sc, out)).dump() + ",";
    rows.append_json(line);
    fmt::format_to(std::back_inserter(line), R"(,"server_time_s":{}}})",
                   std::chrono::duration<double>(Clock::now() - start).count());
    job.finish(std::move(line));
  });
}

// One run of a sweep: the swept values (one per axis, "" where the key is not crossed with this
// controller), the draw, the controller.
struct SweepPlan {
  std::vector<std::string> values;
  std::size_t draw = 0;
  std::string controller;
};

std::vector<std::string> string_list(const json& body, const char* key, std::size_t max) {
  std::vector<std::string> out;
  if (!body.contains(key)) return out;
  const json& a = body[key];
  if (!a.is_array() || a.size() > max)
    throw BadRequest(fmt::format("\"{}\": expected an array of at most {} strings", key, max));
  for (const json& item : a) {
    if (!item.is_string()) throw BadRequest(fmt::format("\"{}\": expected an array of strings", key));
    out.push_back(item.get<std::string>());
  }
  return out;
}

// POST /api/sweep: the scenario over the grid of every axis × Monte Carlo draws × controllers,
// as `cats sweep` (the same key_applies, the same draws and their checks), run one after another
// in one worker; rows stream back as they complete.
void Server::sweep(const httplib::Request& req, httplib::Response& res) {
  const json body = parse_body(req);
  auto src = std::make_shared<const Source>(source_of(body));
  const std::vector<std::string> overrides = overrides_of(body);
  const Scenario base = load_source(*src, overrides);
  check_work(base);
  std::vector<std::string> controllers = string_list(body, "controllers", 16);
  if (controllers.empty()) controllers = {base.controller};
  for (const std::string& c : controllers) (void)make_controller(base, c);

  std::vector<SweepAxis> axes;
  if (body.contains("axes")) {
    if (!body["axes"].is_array() || body["axes"].size() > 8)
      throw BadRequest("\"axes\": expected at most 8 {key, values}");
    for (const json& a : body["axes"]) {
      if (!a.is_object() || !a.contains("key") || !a["key"].is_string())
        throw BadRequest("\"axes\": expected {key, values}");
      SweepAxis axis{a["key"].get<std::string>(), string_list(a, "values", 1000)};
      if (axis.values.empty()) throw BadRequest(fmt::format("axis {}: expected at least one value", axis.key));
      for (const std::string& v : axis.values) (void)load_source(*src, {axis.key + "=" + v});  // the loader's message
      axes.push_back(std::move(axis));
    }
  }
  MonteCarloSpec mc;
  for (const std::string& s : string_list(body, "samples", 32)) mc.keys.push_back(parse_sampled_key(s));
  std::vector<std::vector<double>> draws;
  if (mc.active()) {
    const long long runs = body.value("runs", 0LL);
    if (runs < 1 || static_cast<unsigned long long>(runs) > config_.max_sweep_runs) {
      throw BadRequest(
          fmt::format("\"runs\": expected 1 to {} Monte Carlo draws, got {}", config_.max_sweep_runs, runs));
    }
    mc.runs = static_cast<std::uint64_t>(runs);
    mc.seed = body.value("seed", std::uint64_t{1});
    mc.lhs = body.value("lhs", false);
    draws = draw_samples(mc);
    check_draws(mc, draws);
  }
  // The plan, counted before it is built.
  auto plans = std::make_shared<std::vector<SweepPlan>>();
  const std::size_t n_draws = mc.active() ? draws.size() : 1;
  for (const std::string& c : controllers) {
    std::uint64_t points = n_draws;
    for (const SweepAxis& a : axes) {
      if (key_applies(a.key, c)) points *= a.values.size();
      if (points > config_.max_sweep_runs) break;
    }
    if (plans->size() + points > config_.max_sweep_runs) {
      throw BadRequest(fmt::format("the sweep has more than the {} runs this server runs (cats serve --max-sweep-runs)",
                                   config_.max_sweep_runs));
    }
    std::vector<std::size_t> applicable;  // the axes crossed with this controller; the last varies fastest
    for (std::size_t a = 0; a < axes.size(); ++a) {
      if (key_applies(axes[a].key, c)) applicable.push_back(a);
    }
    std::vector<std::size_t> index(axes.size(), 0);
    for (bool more = true; more;) {
      for (std::size_t d = 0; d < n_draws; ++d) {
        SweepPlan p{std::vector<std::string>(axes.size()), d, c};
        for (const std::size_t a : applicable) p.values[a] = axes[a].values[index[a]];
        plans->push_back(std::move(p));
      }
      more = false;
      for (std::size_t k = applicable.size(); k > 0 && !more; --k) {
        const std::size_t a = applicable[k - 1];
        more = ++index[a] < axes[a].values.size();
        if (!more) index[a] = 0;
      }
    }
  }
  const double timeout_s = config_.run_timeout_s;
  const double max_rows = config_.max_output_rows;
  stream(res, std::make_shared<Job>(), [src, overrides, axes, mc, draws, plans, timeout_s, max_rows](Job& job) {
    const Clock::time_point start = Clock::now();
    const auto deadline = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    const ScenarioLoader loader = [&src](const std::vector<std::string>& ov) {
      return load_scenario_text(src->text, src->file, ov);
    };
    std::vector<std::string> metric_names;
    std::string rows_json;
    const std::size_t total = plans->size();
    for (std::size_t i = 0; i < total; ++i) {
      const SweepPlan& p = (*plans)[i];
      std::vector<std::string> ov = overrides;
      for (std::size_t a = 0; a < axes.size(); ++a) {
        if (!p.values[a].empty()) ov.push_back(axes[a].key + "=" + p.values[a]);
      }
      std::vector<std::string> perturbations;
      json drawn = json::array();
      for (std::size_t k = 0; k < mc.keys.size(); ++k) {
        if (key_applies(mc.keys[k].key, p.controller)) {
          perturbations.push_back(fmt::format("{}={}", mc.keys[k].key, draws[p.draw][k]));
          drawn.push_back(draws[p.draw][k]);
        } else {
          drawn.push_back(nullptr);
        }
      }
      json row = {{"values", p.values}, {"draw", p.draw}, {"drawn", drawn}, {"controller", p.controller}};
      try {
        const Scenario sc = load_perturbed_scenario(loader, ov, perturbations);
        if (!(sc.sim.duration_s / sc.sim.output_period_s <= max_rows))
          throw ScenarioError("too many output rows for this server");
        const RunOutput out = run_scenario(
            sc, p.controller, RunOptions{false, nullptr, progress_of(job, deadline, timeout_s, [i, total](double f) {
                                           return fmt::format(
                                               R"({{"type":"progress","fraction":{:.4f},"done":{},"total":{}}})",
                                               (static_cast<double>(i) + f) / static_cast<double>(total), i, total);
                                         })});
        json metrics = json::object();
        for (const auto& [name, value] : out.metrics) {
          if (std::find(metric_names.begin(), metric_names.end(), name) == metric_names.end())
            metric_names.push_back(name);
          metrics[name] = std::isfinite(value) ? json(value) : json(nullptr);
        }
        row["complete"] = out.result.complete;
        row["error"] = out.result.error;
        row["metrics"] = metrics;
        row["spec_pass"] = out.spec.pass;
        json violated = json::array();
        for (const SpecViolation& v : out.spec.violations) violated.push_back(v.key);
        row["spec_violations"] = violated;
      } catch (const Stopped&) {
        throw;
      } catch (const std::exception& e) {  // a bad grid value or a draw the scenario refuses: its row says why
        row["complete"] = false;
        row["error"] = e.what();
        row["metrics"] = json::object();
        row["spec_pass"] = false;
        row["spec_violations"] = json::array();
      }
      if (!rows_json.empty()) rows_json += ',';
      rows_json += row.dump();
    }
    json keys = json::array();
    for (const SweepAxis& a : axes) keys.push_back(a.key);
    json sampled = json::array();
    for (const SampledKey& k : mc.keys) sampled.push_back(k.key + "=" + k.dist.text());
    std::string line = R"({"type":"result","axes":)" + keys.dump() + R"(,"samples":)" + sampled.dump() +
                       R"(,"metrics":)" + json(metric_names).dump() + R"(,"rows":[)" + rows_json + "]";
    fmt::format_to(std::back_inserter(line), R"(,"server_time_s":{}}})",
                   std::chrono::duration<double>(Clock::now() - start).count());
    job.finish(std::move(line));
  });
}

// Only loopback Host headers reach a loopback server: a page of another site that a DNS name of
// its own rebinds to 127.0.0.1 sends its own host name, and is refused.
bool host_header_allowed(const std::string& host_header, bool loopback_only) {
  if (!loopback_only) return true;
  std::string host = host_header;
  if (!host.empty() && host.front() == '[') {
    host = host.substr(1, host.find(']') - 1);
  } else if (const auto colon = host.rfind(':'); colon != std::string::npos) {
    host = host.substr(0, colon);
  }
  return is_loopback(host);
}

void Server::routes(httplib::Server& http) {
  const bool loopback_only = !config_.allow_remote;
  http.set_pre_routing_handler([loopback_only](const httplib::Request& req, httplib::Response& res) {
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header(
        "Content-Security-Policy",
        "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:");
    if (!host_header_allowed(req.get_header_value("Host"), loopback_only)) {
      send_error(res, 403, "this server answers requests for localhost only");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  for (const WebAsset& a : web_assets()) {
    http.Get(std::string(a.path), [a](const httplib::Request&, httplib::Response& res) {
      res.set_content(a.text.data(), a.text.size(), std::string(a.content_type).c_str());
    });
  }
  http.Get("/favicon.ico", [](const httplib::Request&, httplib::Response& res) { res.status = 204; });
  http.Get("/api/schema",
           [this](const httplib::Request&, httplib::Response& res) { res.set_content(schema_, "application/json"); });
  http.Get("/api/scenarios", [this](const httplib::Request&, httplib::Response& res) {
    json list = json::array();
    for (const std::string& name : scenario_files()) {
      json item = {{"file", name}};
      try {
        const Scenario sc = load_scenario_text(read_scenario_file(name), name);
        item["name"] = sc.name;
        item["description"] = sc.description;
        item["controller"] = sc.controller;
        item["plant"] = sc.plant_model;
      } catch (const std::exception& e) {
        item["error"] = e.what();
      }
      list.push_back(std::move(item));
    }
    send_json(res, 200, {{"scenarios", list}});
  });
  // The file's own text, for "download" and for a form that starts from it.
  http.Get(R"(/api/scenarios/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string text = read_scenario_file(req.matches[1].str());
    res.set_content(text, "application/toml; charset=utf-8");
  });
  http.Get("/api/status", [this](const httplib::Request&, httplib::Response& res) {
    const RunPool::Load load = pool_.load();
    const Counters& c = *counters_;
    send_json(res, 200,
              {{"running", load.running},
               {"queued", load.queued},
               {"accepted", c.accepted.load()},
               {"refused", c.refused.load()},
               {"completed", c.completed.load()},
               {"failed", c.failed.load()},
               {"stopped", c.stopped.load()}});
  });
  http.Post("/api/scenario", [this](const httplib::Request& req, httplib::Response& res) { scenario_state(req, res); });
  http.Post("/api/run", [this](const httplib::Request& req, httplib::Response& res) { run(req, res); });
  http.Post("/api/sweep", [this](const httplib::Request& req, httplib::Response& res) { sweep(req, res); });
  http.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    try {
      std::rethrow_exception(ep);
    } catch (const BadRequest& e) {
      send_error(res, 400, e.what());
    } catch (const ScenarioError& e) {
      send_error(res, 400, e.what());
    } catch (const std::invalid_argument& e) {  // parameters a controller or plant refuses
      send_error(res, 400, e.what());
    } catch (const std::exception& e) {
      send_error(res, 500, e.what());
    } catch (...) {
      send_error(res, 500, "unknown failure");
    }
  });
}

}  // namespace

bool is_loopback(const std::string& host) { return host == "127.0.0.1" || host == "::1" || host == "localhost"; }

std::string scenario_file_name_problem(const std::string& name) {
  if (name.empty() || name.size() > 100) return "expected 1 to 100 characters";
  if (name.front() == '.') return "it starts with '.'";
  if (!name.ends_with(".toml") || name.size() == 5) return "expected a name ending in .toml";
  for (const char ch : name) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
                    ch == '_' || ch == '-';
    if (!ok) return "expected letters, digits, '.', '_' and '-' only";
  }
  return {};
}

int run_server(const ServeConfig& config) {
  if (!is_loopback(config.host) && !config.allow_remote) {
    std::cerr << fmt::format(
        "cats serve: error: --host {} is not loopback: binding it lets other machines run "
        "simulations here; add --allow-remote to do it anyway\n",
        config.host);
    return 2;
  }
  if (config.workers < 1 || config.workers > 64 || config.queue_limit > 1024) {
    std::cerr << "cats serve: error: expected --workers 1 to 64 and --queue 0 to 1024\n";
    return 2;
  }
  if (!(config.run_timeout_s > 0.0) || !(config.max_output_rows >= 1.0) || config.max_plot_rows < 2) {
    std::cerr << "cats serve: error: expected --run-timeout-s > 0, --max-output-rows >= 1, --max-plot-rows >= 2\n";
    return 2;
  }
  if (config.allow_remote && !is_loopback(config.host)) {
    std::cerr << fmt::format(
        "cats serve: warning: listening on {}, not loopback: any machine that reaches it can run "
        "simulations and read the scenarios folder; there is no authentication\n",
        config.host);
  }
  // SIGINT and SIGTERM are taken by one thread (sigwait), which stops the server; SIGPIPE from a
  // client gone is ignored (the failed write cancels its run).
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  std::unique_ptr<Server> server;
  try {
    server = std::make_unique<Server>(config);
  } catch (const std::exception& e) {
    std::cerr << "cats serve: error: " << e.what() << '\n';
    return 2;
  }
  httplib::Server http;
  const std::size_t threads = config.workers + config.queue_limit + 8;  // past runs: the page's other requests
  http.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  http.set_payload_max_length(config.max_body_bytes);
  http.set_keep_alive_timeout(2);
  http.set_read_timeout(10);
  http.set_write_timeout(10);
  server->routes(http);
  // cpp-httplib 0.11 listens with a backlog of 5 (CPPHTTPLIB_LISTEN_BACKLOG, compiled into Debian's
  // library): 50 clients connecting at once overflow it and some connections are dropped unanswered.
  // The listening socket is kept here and listen() is called again with a deeper backlog, which
  // Linux applies to a socket already listening.
  int listen_fd = -1;
  http.set_socket_options([&listen_fd](socket_t sock) {
    httplib::default_socket_options(sock);
    listen_fd = sock;
  });

  int port = config.port;
  if (port == 0) {
    port = http.bind_to_any_port(config.host);
    if (port <= 0) {
      std::cerr << fmt::format("cats serve: failure: cannot bind {} to a free port\n", config.host);
      return 4;
    }
  } else if (!http.bind_to_port(config.host, port)) {
    std::cerr << fmt::format("cats serve: failure: cannot bind {}:{} ({})\n", config.host, port, std::strerror(errno));
    return 4;
  }
  constexpr int kListenBacklog = 1024;
  if (listen_fd < 0 || ::listen(listen_fd, kListenBacklog) != 0) {
    std::cerr << fmt::format("cats serve: failure: cannot deepen the listen backlog ({})\n", std::strerror(errno));
    return 4;
  }
  const std::string shown = config.host.find(':') != std::string::npos ? "[" + config.host + "]" : config.host;
  std::cout << fmt::format("cats serve: listening on http://{}:{}/ (scenarios from {}; {} workers, queue {})\n", shown,
                           port, server->scenarios_dir().string(), config.workers, config.queue_limit)
            << std::flush;

  std::atomic<bool> signalled{false};
  std::thread stopper([&http, &signalled, stop_signals] {
    int sig = 0;
    sigwait(&stop_signals, &sig);
    signalled = true;
    request_stop(sig);  // every run still going stops at its next step
    http.stop();
  });
  const bool ok = http.listen_after_bind();
  if (!ok && http.is_running()) std::cerr << "cats serve: failure: the server stopped\n";
  if (!signalled) pthread_kill(stopper.native_handle(), SIGTERM);  // listen ended without a signal: end the waiter
  stopper.join();
  server.reset();  // joins the workers
  return 0;
}

}  // namespace cats::serve
