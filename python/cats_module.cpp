// The Python module's C++ half, cats._cats (python/cats/__init__.py is the other): the library
// calls the command makes (run_scenario, linearize_scenario, run_sweep, …), with the GIL released
// while they run, SIGINT turned into request_stop() meanwhile, and a controller written in Python
// (PyController) for sampled mode. Results cross as NumPy arrays and dicts; the Python half shapes
// them (columns, pandas). Errors: ScenarioError → cats.ScenarioError (a ValueError), with the
// command's message; std::invalid_argument → ValueError (pybind11's default).
#include <csignal>
#include <cstring>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/complex.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "cats/control/controller.hpp"
#include "cats/fit.hpp"
#include "cats/montecarlo.hpp"
#include "cats/names.hpp"
#include "cats/registry.hpp"
#include "cats/run.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/linearize.hpp"
#include "cats/sweep.hpp"
#include "cats/tune.hpp"

namespace py = pybind11;

namespace cats::python {
namespace {

// Where a scenario comes from: a file, or TOML text with the name its messages give it.
struct Source {
  std::optional<std::filesystem::path> path;
  std::string text;
  std::filesystem::path label;  // the text's "file" (load_scenario_text)
};

Scenario load_source(const Source& src, const std::vector<std::string>& overrides,
                     const std::vector<std::filesystem::path>& overlays) {
  if (src.path) return load_scenario(*src.path, overrides, overlays);
  return load_scenario_text(src.text, src.label, overrides, overlays);
}

Scenario load_source(const Source& src, const std::vector<std::string>& overrides,
                     const std::vector<std::string>& perturbations, const std::vector<std::filesystem::path>& overlays) {
  return load_perturbed_scenario(
      [&](const std::vector<std::string>& o) { return load_source(src, o, overlays); }, overrides, perturbations);
}

// --- Ctrl-C ---------------------------------------------------------------------------------------
// While any run of this module goes (with the GIL released, so Python's own handler could not
// raise until it returned), SIGINT calls request_stop(), as the command's handler does: the runs
// stop at their next step and return marked interrupted; the call then raises KeyboardInterrupt.
// Runs in several threads share one installation (the first installs, the last restores Python's
// handler and clears the request).
class StopScope {
 public:
  StopScope() {
    const std::lock_guard lock(mutex());
    if (active()++ == 0) {
      installed() = false;
      struct sigaction old {};
      if (sigaction(SIGINT, nullptr, &old) == 0 && old.sa_handler != SIG_IGN) {
        struct sigaction sa {};
        sa.sa_handler = on_sigint;
        sigemptyset(&sa.sa_mask);
        sa.sa_flags = SA_RESTART;
        if (sigaction(SIGINT, &sa, &previous()) == 0) installed() = true;
      }
    }
  }
  ~StopScope() { (void)leave(); }
  StopScope(const StopScope&) = delete;
  StopScope& operator=(const StopScope&) = delete;

  // Leaves the scope; the signal that stopped the runs (0: none).
  int leave() {
    if (left_) return signal_;
    left_ = true;
    const std::lock_guard lock(mutex());
    signal_ = stop_requested();
    if (--active() == 0) {
      if (installed()) sigaction(SIGINT, &previous(), nullptr);
      installed() = false;
      clear_stop();
    }
    return signal_;
  }

 private:
  bool left_ = false;
  int signal_ = 0;
  static void on_sigint(int signal) { request_stop(signal); }
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static int& active() {
    static int n = 0;
    return n;
  }
  static bool& installed() {
    static bool b = false;
    return b;
  }
  static struct sigaction& previous() {
    static struct sigaction sa {};
    return sa;
  }
};

[[noreturn]] void raise_interrupt() {
  PyErr_SetNone(PyExc_KeyboardInterrupt);
  throw py::error_already_set();
}

// --- A controller written in Python ---------------------------------------------------------------
// Sampled mode only (validate() says so for a continuous loop): each sample calls the object's
// sampled_command(xc, y, r, period_s) and advance(xc, y, r, u_applied_v, period_s) with the GIL
// held. This is for prototyping: every call builds Python objects (the C++ controllers' hot path
// allocates nothing; this one cannot). A Python exception cannot cross the simulator (its calls are
// noexcept): it is kept, the command becomes NaN (the run stops as diverged), and the call that ran
// it raises the exception afterwards.
class PyController final : public Controller {
 public:
  explicit PyController(py::object obj) : obj_(std::move(obj)) {
    name_ = py::hasattr(obj_, "name") ? py::str(obj_.attr("name")).cast<std::string>() : std::string("python");
    if (py::hasattr(obj_, "state_names")) state_names_ = obj_.attr("state_names").cast<std::vector<std::string>>();
    if (py::hasattr(obj_, "signal_names")) signal_names_ = obj_.attr("signal_names").cast<std::vector<std::string>>();
    if (state_names_.size() > kMaxControllerStates) {
      throw py::value_error("a Python controller may have at most " + std::to_string(kMaxControllerStates) +
                            " states, got " + std::to_string(state_names_.size()));
    }
    for (const auto& s : state_names_) state_views_.emplace_back(s);
    for (const auto& s : signal_names_) signal_views_.emplace_back(s);
    if (!py::hasattr(obj_, "sampled_command")) throw py::value_error("a Python controller needs a method sampled_command(xc, y, r, period_s)");
    sampled_command_ = obj_.attr("sampled_command");
    if (!state_names_.empty()) {
      if (!py::hasattr(obj_, "advance")) {
        throw py::value_error("a Python controller with state_names needs a method advance(xc, y, r, u_applied_v, period_s)");
      }
      advance_ = obj_.attr("advance");
    }
    if (!signal_names_.empty()) {
      if (!py::hasattr(obj_, "signals")) throw py::value_error("a Python controller with signal_names needs a method signals(xc, y, r)");
      signals_ = obj_.attr("signals");
    }
    initial_.assign(state_names_.size(), 0.0);
    if (py::hasattr(obj_, "initial_state")) initial_ = sized(obj_.attr("initial_state")(), "initial_state()", state_names_.size());
    scale_.assign(state_names_.size(), 1.0);
    if (py::hasattr(obj_, "state_scale")) scale_ = sized(obj_.attr("state_scale")(), "state_scale()", state_names_.size());
    if (py::hasattr(obj_, "reference_derivatives")) reference_derivatives_ = obj_.attr("reference_derivatives").cast<int>();
  }
  ~PyController() override {
    const py::gil_scoped_acquire gil;
    obj_ = py::object();
    sampled_command_ = advance_ = signals_ = py::object();
  }
  PyController(const PyController&) = delete;
  PyController& operator=(const PyController&) = delete;

  // The exception a Python method raised during the run, if any.
  [[nodiscard]] std::exception_ptr error() const { return error_; }

  [[nodiscard]] std::string_view name() const noexcept override { return name_; }
  [[nodiscard]] std::size_t state_size() const noexcept override { return state_names_.size(); }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override { return state_views_; }
  [[nodiscard]] std::span<const std::string_view> signal_names() const noexcept override { return signal_views_; }
  [[nodiscard]] int reference_derivatives() const noexcept override { return reference_derivatives_; }
  void initial_state(std::span<double> xc) const noexcept override { std::copy(initial_.begin(), initial_.end(), xc.begin()); }
  void state_scale(std::span<double> scale) const noexcept override { std::copy(scale_.begin(), scale_.end(), scale.begin()); }

  [[nodiscard]] std::vector<ParamProblem> validate(const ValidationContext& loop) const override {
    if (loop.sampled) return {};
    return {{"control.mode", "\"sampled\" (a controller written in Python runs in sampled mode only)", "\"continuous\""}};
  }

  // Continuous mode is refused by validate(); these are never called in a run.
  [[nodiscard]] double command(std::span<const double> /*xc*/, const Measurement& /*y*/,
                               const Reference& /*r*/) const noexcept override {
    return std::numeric_limits<double>::quiet_NaN();
  }
  void derivative(std::span<const double> /*xc*/, const Measurement& /*y*/, const Reference& /*r*/, double /*u*/,
                  std::span<double> dxc) const noexcept override {
    for (double& d : dxc) d = std::numeric_limits<double>::quiet_NaN();
  }

  [[nodiscard]] double sampled_command(std::span<const double> xc, const Measurement& y, const Reference& r,
                                       double period_s) const noexcept override {
    double u = std::numeric_limits<double>::quiet_NaN();
    guard([&] { u = sampled_command_(tuple(xc), y, r, period_s).cast<double>(); });
    return u;
  }

  void advance(std::span<double> xc, const Measurement& y, const Reference& r, double u_applied_v,
               double period_s) const noexcept override {
    if (xc.empty()) return;
    guard([&] {
      py::list state(xc.size());
      for (std::size_t i = 0; i < xc.size(); ++i) state[i] = py::float_(xc[i]);
      py::object next = advance_(state, y, r, u_applied_v, period_s);
      // advance() returns the new memory, or changes the list it was given and returns None.
      const std::vector<double> v = sized(next.is_none() ? py::object(state) : next, "advance()", xc.size());
      std::copy(v.begin(), v.end(), xc.begin());
    });
    if (error_) {
      for (double& x : xc) x = std::numeric_limits<double>::quiet_NaN();
    }
  }

  void signals(std::span<const double> xc, const Measurement& y, const Reference& r,
               std::span<double> out) const noexcept override {
    if (out.empty()) return;
    for (double& o : out) o = std::numeric_limits<double>::quiet_NaN();
    guard([&] {
      const std::vector<double> v = sized(signals_(tuple(xc), y, r), "signals()", out.size());
      std::copy(v.begin(), v.end(), out.begin());
    });
  }

 private:
  py::object obj_, sampled_command_, advance_, signals_;
  std::string name_;
  std::vector<std::string> state_names_, signal_names_;
  std::vector<std::string_view> state_views_, signal_views_;
  std::vector<double> initial_, scale_;
  int reference_derivatives_ = 3;
  mutable std::exception_ptr error_;

  static std::vector<double> sized(const py::object& seq, const char* what, std::size_t n) {
    auto v = seq.cast<std::vector<double>>();
    if (v.size() != n) {
      throw py::value_error(std::string("a Python controller's ") + what + " gave " + std::to_string(v.size()) +
                            " values, its state_names/signal_names " + std::to_string(n));
    }
    return v;
  }
  static py::tuple tuple(std::span<const double> xc) {
    py::tuple t(xc.size());
    for (std::size_t i = 0; i < xc.size(); ++i) t[i] = py::float_(xc[i]);
    return t;
  }
  // Runs f with the GIL; keeps the first exception and skips Python from then on.
  template <class F>
  void guard(F&& f) const noexcept {
    if (error_) return;
    try {
      const py::gil_scoped_acquire gil;
      try {
        f();
      } catch (...) {
        error_ = std::current_exception();
      }
    } catch (...) {
      error_ = std::current_exception();
    }
  }
};

// --- Results --------------------------------------------------------------------------------------

// A copy of v as a 1-D NumPy array.
template <class T>
py::array_t<T> array_of(const std::vector<T>& v) {
  return py::array_t<T>(static_cast<py::ssize_t>(v.size()), v.data());
}

py::dict metrics_dict(const Metrics& m) {
  py::dict d;
  for (const auto& [k, v] : m) d[py::str(k)] = v;
  return d;
}

py::dict spec_dict(const SpecResult& s) {
  py::list violations;
  for (const SpecViolation& v : s.violations) {
    py::dict d;
    d["key"] = v.key;
    d["limit"] = v.limit;
    d["value"] = v.value;
    violations.append(d);
  }
  py::dict d;
  d["pass"] = s.pass;
  d["violation"] = s.violation;
  d["violations"] = violations;
  return d;
}

// A copy of an Eigen matrix (column-major) as a 2-D NumPy array.
py::array_t<double> matrix_of(const Eigen::MatrixXd& m) {
  return py::array_t<double>({m.rows(), m.cols()}, {sizeof(double), sizeof(double) * static_cast<std::size_t>(m.rows())},
                             m.data());
}

// The trajectory as a (columns × rows) array: each column contiguous.
py::array_t<double> columns_array(const Trajectory& tr) {
  const std::size_t nc = tr.columns.size(), nr = tr.rows();
  py::array_t<double> a({nc, nr});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t r = 0; r < nr; ++r) {
    for (std::size_t c = 0; c < nc; ++c) m(static_cast<py::ssize_t>(c), static_cast<py::ssize_t>(r)) = tr.at(r, c);
  }
  return a;
}

py::dict run_dict(RunOutput&& out, const std::string& scenario_name) {
  const SimulationResult& res = out.result;
  py::dict d;
  d["scenario"] = scenario_name;
  d["controller"] = out.controller;
  d["column_names"] = res.trajectory.columns;
  d["data"] = columns_array(res.trajectory);
  d["metrics"] = metrics_dict(out.metrics);
  d["spec"] = spec_dict(out.spec);
  d["status"] = std::string(run_status_name(res.status));
  d["complete"] = res.complete;
  d["interrupted"] = res.interrupted;
  d["error"] = res.error;
  d["end_time_s"] = res.end_time_s;
  d["wall_time_s"] = res.wall_time_s;
  d["integrator"] = enum_name(integrator_names(), res.integrator);
  d["steps"] = res.steps;
  d["rhs_calls"] = res.rhs_calls;
  d["state_names"] = res.state_names;
  d["final_state"] = array_of(res.final_state);
  d["safety_trip_s"] = res.safety_trip_s;
  d["safety_trip_code"] = res.safety_trip_code;
  return d;
}

py::dict scenario_dict(const Scenario& sc) {
  py::dict d;
  d["name"] = sc.name;
  d["file"] = sc.file.string();
  d["description"] = sc.description;
  d["plant_model"] = sc.plant_model;
  d["controller"] = sc.controller;
  d["mode"] = enum_name(control_mode_names(), sc.sim.mode);
  d["duration_s"] = sc.sim.duration_s;
  d["output_period_s"] = sc.sim.output_period_s;
  d["sample_period_s"] = sc.sim.sample_period_s;
  d["seed"] = sc.seed;
  d["warnings"] = sc.warnings;
  return d;
}

Source make_source(const py::object& path, const std::string& text, const std::string& label) {
  Source s;
  if (!path.is_none()) {
    s.path = path.cast<std::filesystem::path>();
  } else {
    s.text = text;
    s.label = label;
  }
  return s;
}

std::vector<std::filesystem::path> paths(const std::vector<std::string>& v) { return {v.begin(), v.end()}; }

// One run: the scenario loaded as `cats run` loads it (--set, --perturb, --overlay), a registered
// controller by name (None: the scenario's) or a Python object.
py::dict py_run(const Source& src, const py::object& controller, const std::vector<std::string>& set,
             const std::vector<std::string>& perturb, const std::vector<std::string>& overlay) {
  const Scenario sc = load_source(src, set, perturb, paths(overlay));
  RunOutput out;
  if (controller.is_none() || py::isinstance<py::str>(controller)) {
    const std::string name = controller.is_none() ? sc.controller : controller.cast<std::string>();
    (void)make_controller(sc, name);  // an unknown name: ScenarioError before anything runs
    StopScope stop;
    {
      const py::gil_scoped_release nogil;
      out = run_scenario(sc, name, RunOptions{true, nullptr, {}});
    }
    if (stop.leave() != 0) raise_interrupt();
  } else {
    PyController ctrl(controller);
    StopScope stop;
    {
      const py::gil_scoped_release nogil;
      out = run_scenario(sc, ctrl, RunOptions{true, nullptr, {}});
    }
    if (ctrl.error()) std::rethrow_exception(ctrl.error());
    if (stop.leave() != 0) raise_interrupt();
  }
  return run_dict(std::move(out), sc.name);
}

// `cats compare`: every controller on the scenario, in order (names checked first).
py::list py_compare(const Source& src, const std::vector<std::string>& controllers, const std::vector<std::string>& set,
                 const std::vector<std::string>& overlay) {
  const Scenario sc = load_source(src, set, paths(overlay));
  for (const std::string& c : controllers) (void)make_controller(sc, c);
  std::vector<RunOutput> runs;
  StopScope stop;
  {
    const py::gil_scoped_release nogil;
    for (const std::string& c : controllers) {
      if (stop_requested() != 0) break;
      runs.push_back(run_scenario(sc, c, RunOptions{true, nullptr, {}}));
    }
  }
  if (stop.leave() != 0) raise_interrupt();
  py::list out;
  for (RunOutput& r : runs) out.append(run_dict(std::move(r), sc.name));
  return out;
}

py::dict py_linearize(const Source& src, const py::object& controller, double at_s, bool sampled,
                   const std::vector<std::string>& set, const std::vector<std::string>& overlay) {
  const Scenario sc = load_source(src, set, paths(overlay));
  const std::string name = controller.is_none() ? sc.controller : controller.cast<std::string>();
  ScenarioLinearization lin;
  StopScope stop;
  {
    const py::gil_scoped_release nogil;
    lin = linearize_scenario(sc, name, at_s, sampled);
  }
  if (stop.leave() != 0) raise_interrupt();
  py::dict d;
  d["scenario"] = sc.name;
  d["controller"] = name;
  d["sampled"] = sampled;
  d["state_names"] = lin.state_names;
  d["quantisers_removed"] = lin.quantisers_removed;
  d["at_s"] = at_s;
  if (sampled) {
    const SampledLinearization& s = lin.sampled;
    std::vector<std::complex<double>> mu;
    std::vector<double> mag, freq, growth;
    for (const SampledEigenmode& m : s.modes) {
      mu.push_back(m.multiplier);
      mag.push_back(m.magnitude);
      freq.push_back(m.frequency_hz);
      growth.push_back(m.growth_rate_per_s);
    }
    d["period_s"] = s.period_s;
    d["delay_samples"] = s.delay_samples;
    d["state"] = array_of(s.state);
    d["jacobian"] = matrix_of(s.jacobian);
    d["multipliers"] = array_of(mu);
    d["magnitude"] = array_of(mag);
    d["frequency_hz"] = array_of(freq);
    d["growth_rate_per_s"] = array_of(growth);
    d["unstable"] = s.unstable();
    d["marginal"] = s.marginal();
    d["tolerance"] = SampledLinearization::kUnitCircleTolerance;
  } else {
    const Linearization& c = lin.continuous;
    std::vector<std::complex<double>> lambda;
    std::vector<double> freq, zeta;
    for (const Eigenmode& m : c.modes) {
      lambda.push_back(m.eigenvalue);
      freq.push_back(m.natural_frequency_hz);
      zeta.push_back(m.damping_ratio);
    }
    d["state"] = array_of(c.state);
    d["jacobian"] = matrix_of(c.jacobian);
    d["eigenvalues"] = array_of(lambda);
    d["natural_frequency_hz"] = array_of(freq);
    d["damping_ratio"] = array_of(zeta);
    d["unstable"] = c.unstable();
    d["marginal"] = c.marginal();
    d["tolerance"] = c.zero_tolerance();
  }
  return d;
}

// `cats sweep` (and its Monte Carlo, --sample) on a scenario file: sweep.csv's text, as the command
// writes it (the Python half turns it into columns), and whether a signal stopped it.
std::string py_sweep(const std::filesystem::path& scenario, const std::vector<std::string>& set,
                  const std::vector<std::string>& sample, std::size_t runs, std::uint64_t seed, bool lhs,
                  const std::vector<std::string>& controllers, std::size_t seeds, unsigned jobs, std::uint64_t max_runs,
                  const std::vector<std::string>& overlay) {
  SweepSpec spec;
  spec.scenario = scenario;
  spec.overlays = paths(overlay);
  for (const auto& s : set) spec.axes.push_back(parse_sweep_axis(s));
  for (const auto& s : sample) spec.monte_carlo.keys.push_back(parse_sampled_key(s));
  spec.monte_carlo.runs = runs;
  spec.monte_carlo.seed = seed;
  spec.monte_carlo.lhs = lhs;
  spec.controllers = controllers;
  spec.seeds = seeds;
  spec.max_runs = max_runs;
  validate_sweep(spec);
  std::vector<SweepRow> rows;
  StopScope stop;
  {
    const py::gil_scoped_release nogil;
    rows = run_sweep(spec, jobs);
  }
  if (stop.leave() != 0) raise_interrupt();
  return sweep_csv(spec, rows);
}

py::list case_runs(const std::vector<TuneCase>& cases, const std::vector<CaseRun>& runs) {
  py::list out;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const CaseRun& r = runs[i];
    py::dict d;
    d["case"] = cases[i].label;
    d["ran"] = r.ran;
    d["complete"] = r.complete;
    d["error"] = r.error;
    d["spec"] = spec_dict(r.spec);
    d["max_abs_error_after_0p3s_m"] = r.max_abs_error_after_0p3s_m;
    d["rms_error_m"] = r.rms_error_m;
    d["rms_u_v"] = r.rms_u_v;
    d["violation"] = r.score.violation;
    d["cost"] = r.score.cost;
    d["objective"] = case_objective(r.score);
    out.append(d);
  }
  return out;
}

// `cats tune` without its files: prepare_tune (the command's checks), the cases before, tune(),
// the cases at the best point; the history as columns and tuned.toml's text.
py::dict py_tune(const TuneRequest& request, std::size_t budget, double global_fraction, std::uint64_t seed,
                 unsigned jobs, double quantile, const std::string& local, double weight_error, double weight_effort) {
  TuneSettings settings;
  settings.budget = budget;
  settings.global_fraction = global_fraction;
  settings.seed = seed;
  settings.jobs = jobs;
  settings.quantile = quantile;
  const auto method = enum_value(local_method_names(), local);
  if (!method) throw ScenarioError("--local " + local + ": expected sbplx or bobyqa");
  settings.local = *method;
  const CostWeights weights{weight_error, weight_effort};
  const TuneProblem problem = prepare_tune(request);
  settings.validate();
  const std::string& controller = request.controller;
  std::vector<CaseRun> before, after;
  TuneResult result;
  StopScope stop;
  {
    const py::gil_scoped_release nogil;
    before = run_cases(problem.cases, controller, problem.gains, {}, weights, jobs);
    result = tune(
        problem.gains, problem.cases.size(),
        [&](std::size_t i, std::span<const double> values) {
          return run_case(problem.cases[i], controller, problem.gains, values, weights).score;
        },
        settings);
    if (stop_requested() == 0) after = run_cases(problem.cases, controller, problem.gains, result.best, weights, jobs);
  }
  if (stop.leave() != 0) raise_interrupt();
  py::dict d;
  py::list keys;
  py::dict best;
  for (std::size_t i = 0; i < problem.gains.size(); ++i) {
    keys.append(problem.gains[i].key);
    best[py::str(problem.gains[i].key)] = result.best[i];
  }
  d["controller"] = controller;
  d["gains"] = keys;
  d["best"] = best;
  d["best_objective"] = result.best_objective;
  // history.csv's columns, in its order.
  const std::size_t n = result.history.size();
  py::array_t<std::int64_t> index(static_cast<py::ssize_t>(n)), passing(static_cast<py::ssize_t>(n));
  std::vector<double> objective, worst_violation, worst_cost, best_objective;
  std::vector<std::string> stage;
  std::vector<std::vector<double>> values(problem.gains.size());
  for (std::size_t k = 0; k < n; ++k) {
    const TuneEvaluation& e = result.history[k];
    index.mutable_at(static_cast<py::ssize_t>(k)) = static_cast<std::int64_t>(e.index);
    passing.mutable_at(static_cast<py::ssize_t>(k)) = static_cast<std::int64_t>(e.passing);
    stage.push_back(e.stage);
    objective.push_back(e.objective);
    worst_violation.push_back(e.worst_violation);
    worst_cost.push_back(e.worst_cost);
    best_objective.push_back(e.best_objective);
    for (std::size_t i = 0; i < values.size(); ++i) values[i].push_back(e.values[i]);
  }
  py::dict history;
  history["evaluation"] = index;
  history["stage"] = stage;
  history["objective"] = array_of(objective);
  history["best_objective"] = array_of(best_objective);
  history["worst_violation"] = array_of(worst_violation);
  history["worst_cost"] = array_of(worst_cost);
  history["cases_passing"] = passing;
  for (std::size_t i = 0; i < values.size(); ++i) history[py::str(problem.gains[i].key)] = array_of(values[i]);
  d["history"] = history;
  d["before"] = case_runs(problem.cases, before);
  d["after"] = case_runs(problem.cases, after);
  d["overlay"] = overlay_toml(problem.gains, result.best,
                              {"cats tune: the tuned gains, an overlay: cats run SCENARIO --overlay tuned.toml",
                               "tuned from Python (cats.tune)"});
  return d;
}

// `cats fit` without its files: the log read and the problem checked as the command does, then
// FitProblem::solve() with the GIL released. A start that cannot be simulated is a ScenarioError
// ("LOG: why"), as the command's exit 2.
py::dict py_fit(const std::filesystem::path& log, const std::filesystem::path& scenario, const std::vector<std::string>& set,
                const std::vector<std::string>& param, const std::vector<std::string>& outputs,
                const std::vector<std::string>& scale, const std::string& load, const std::string& initial,
                std::size_t max_simulations) {
  for (const auto& [what, v] : {std::pair{"--load", &load}, std::pair{"--initial", &initial}}) {
    if (*v != "log" && *v != "scenario") throw ScenarioError(std::string(what) + " " + *v + ": expected log or scenario");
  }
  if (max_simulations < 1) throw ScenarioError("--max-simulations: expected an integer >= 1, got 0");
  FitSettings settings;
  settings.outputs = outputs;
  settings.scales = parse_fit_scales(scale);
  settings.load_from_log = load == "log";
  settings.initial_from_log = initial == "log";
  settings.max_simulations = max_simulations;
  std::vector<FitParameter> params;
  for (const std::string& p : param) params.push_back(parse_fit_parameter(p));
  const FitProblem problem(scenario, set, read_fit_log(log), std::move(params), std::move(settings));
  FitResult r;
  StopScope stop;
  {
    const py::gil_scoped_release nogil;
    r = problem.solve();
  }
  if (stop.leave() != 0) raise_interrupt();
  if (r.status == FitStatus::failed) throw ScenarioError(log.string() + ": " + r.message);
  py::dict d;
  d["status"] = std::string(fit_status_name(r.status));
  d["message"] = r.message;
  py::list parameters;
  py::dict estimates;
  for (const FitEstimate& e : r.parameters) {
    py::dict p;
    p["key"] = e.key;
    p["lo"] = e.lo;
    p["hi"] = e.hi;
    p["initial"] = e.initial;
    p["estimate"] = e.estimate;
    p["sigma"] = e.sigma;
    p["relative_sigma"] = e.relative_sigma();
    p["at_bound"] = e.at_bound;
    p["identifiable"] = e.identifiable;
    p["inseparable_from"] = e.inseparable_from;
    parameters.append(p);
    estimates[py::str(e.key)] = e.estimate;
  }
  d["parameters"] = parameters;
  d["estimates"] = estimates;
  const std::size_t n = r.parameters.size();
  py::array_t<double> corr({n, n});
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) corr.mutable_at(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(j)) = r.correlation[i][j];
  }
  d["correlation"] = corr;
  d["singular_values"] = array_of(r.singular_values);
  d["outputs"] = r.outputs;
  d["scales"] = array_of(r.scales);
  d["initial_cost"] = r.initial_cost;
  d["cost"] = r.cost;
  d["residual_sigma"] = r.residual_sigma;
  d["residuals"] = r.residuals;
  d["simulations"] = r.simulations;
  d["iterations"] = r.iterations;
  const FitLog& lg = problem.log();
  d["t_s"] = array_of(lg.t_s);
  py::dict fitted, measured;
  for (std::size_t k = 0; k < r.fitted.size() && k < r.outputs.size(); ++k) {
    fitted[py::str(r.outputs[k])] = array_of(r.fitted[k]);
  }
  for (std::size_t k = 0; k < lg.outputs.size(); ++k) {
    measured[py::str(lg.outputs[k])] = array_of(lg.measured[k]);
  }
  d["fitted"] = fitted;
  d["measured"] = measured;
  d["overrides"] = r.overrides();
  return d;
}

}  // namespace
}  // namespace cats::python

PYBIND11_MODULE(_cats, m) {
  using namespace cats;
  using namespace cats::python;
  m.doc() = "cats: the cutterhead anti-torque system's simulator (the C++ half; import cats)";
  py::register_exception<ScenarioError>(m, "ScenarioError", PyExc_ValueError);

  py::class_<Measurement>(m, "Measurement", "What the sensors give a controller at a sample (SI units)")
      .def_readonly("t_s", &Measurement::t_s)
      .def_readonly("x_m", &Measurement::x_m)
      .def_readonly("v_mps", &Measurement::v_mps)
      .def_readonly("p1_pa", &Measurement::p1_pa)
      .def_readonly("p2_pa", &Measurement::p2_pa)
      .def("__repr__", [](const Measurement& y) {
        return py::str("Measurement(t_s={}, x_m={}, v_mps={}, p1_pa={}, p2_pa={})")
            .format(y.t_s, y.x_m, y.v_mps, y.p1_pa, y.p2_pa);
      });
  py::class_<Reference>(m, "Reference", "The reference x_d and its derivatives (SI units)")
      .def_readonly("x_m", &Reference::x_m)
      .def_readonly("v_mps", &Reference::v_mps)
      .def_readonly("a_mps2", &Reference::a_mps2)
      .def_readonly("j_mps3", &Reference::j_mps3)
      .def("__repr__", [](const Reference& r) {
        return py::str("Reference(x_m={}, v_mps={}, a_mps2={}, j_mps3={})").format(r.x_m, r.v_mps, r.a_mps2, r.j_mps3);
      });

  py::class_<Source>(m, "Source")
      .def(py::init(&make_source), py::arg("path"), py::arg("text"), py::arg("label"))
      .def_property_readonly("path", [](const Source& s) -> py::object {
        return s.path ? py::cast(s.path->string()) : py::none();
      });

  m.def("load", [](const Source& src, const std::vector<std::string>& set, const std::vector<std::string>& perturb,
                   const std::vector<std::string>& overlay) { return scenario_dict(load_source(src, set, perturb, paths(overlay))); },
        py::arg("source"), py::arg("set"), py::arg("perturb"), py::arg("overlay"));
  m.def("run", &py_run, py::arg("source"), py::arg("controller"), py::arg("set"), py::arg("perturb"), py::arg("overlay"));
  m.def("compare", &py_compare, py::arg("source"), py::arg("controllers"), py::arg("set"), py::arg("overlay"));
  m.def("linearize", &py_linearize, py::arg("source"), py::arg("controller"), py::arg("at"), py::arg("sampled"),
        py::arg("set"), py::arg("overlay"));
  m.def("sweep", &py_sweep, py::arg("scenario"), py::arg("set"), py::arg("sample"), py::arg("runs"), py::arg("seed"),
        py::arg("lhs"), py::arg("controllers"), py::arg("seeds"), py::arg("jobs"), py::arg("max_runs"), py::arg("overlay"));
  m.def("tune",
        [](const std::vector<std::filesystem::path>& scenarios, const std::string& controller,
           const std::vector<std::string>& gain, const std::vector<std::string>& set, const std::vector<std::string>& sample,
           std::uint64_t runs, std::uint64_t sample_seed, bool lhs, std::size_t budget, double global_fraction,
           std::uint64_t seed, unsigned jobs, double quantile, const std::string& local, double weight_error,
           double weight_effort) {
          TuneRequest r;
          r.scenarios = scenarios;
          r.controller = controller;
          r.gains = gain;
          r.sets = set;
          r.samples = sample;
          r.runs = runs;
          r.sample_seed = sample_seed;
          r.lhs = lhs;
          return py_tune(r, budget, global_fraction, seed, jobs, quantile, local, weight_error, weight_effort);
        },
        py::arg("scenarios"), py::arg("controller"), py::arg("gain"), py::arg("set"), py::arg("sample"), py::arg("runs"),
        py::arg("sample_seed"), py::arg("lhs"), py::arg("budget"), py::arg("global_fraction"), py::arg("seed"),
        py::arg("jobs"), py::arg("quantile"), py::arg("local"), py::arg("weight_error"), py::arg("weight_effort"));
  m.def("fit", &py_fit, py::arg("log"), py::arg("scenario"), py::arg("set"), py::arg("param"), py::arg("outputs"),
        py::arg("scale"), py::arg("load"), py::arg("initial"), py::arg("max_simulations"));
  m.def("controller_names", &controller_names);
  m.def("default_compare_controllers", &default_compare_controllers);
  m.def("plant_names", &plant_names);
  m.attr("default_max_runs") = kDefaultMaxRuns;
}
