// The binary of cats' FMI 2.0 co-simulation units (docs/fmu.md, cats/fmu/fmu.hpp): one shared
// library that serves the controller or the plant unit of the scenario embedded in the FMU's
// resources/, as resources/cats-fmu.txt says. It rebuilds the unit with cats' own registry
// (make_controller, make_plant) and integrators, so that it runs what `cats run` runs.
//
// Every entry point catches everything (nothing unwinds into the importer), reports an error
// through the logger callback, and returns fmi2Error; a plant that diverges returns fmi2Discard.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <fmt/format.h>

#include "cats/fmu/fmu.hpp"
#include "cats/registry.hpp"
#include "cats/scenario/scenario.hpp"
#include "cats/sim/closed_loop.hpp"
#include "cats/sim/integrator.hpp"
#include "fmi2.hpp"

#define CATS_FMI_EXPORT extern "C" __attribute__((visibility("default")))

namespace {
using namespace cats;
using fmu::Role;
using fmu::Variable;

enum class Phase { instantiated, initialization, step, step_failed, terminated };
constexpr const char* phase_name(Phase p) {
  switch (p) {
    case Phase::instantiated: return "instantiated";
    case Phase::initialization: return "initialization mode";
    case Phase::step: return "step mode";
    case Phase::step_failed: return "step failed (after fmi2Discard)";
    case Phase::terminated: return "terminated";
  }
  return "?";
}

// An error to report: fmi2Error with this message (expected outcomes; the entry points catch).
struct FmiError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The plant under the command held over a step: a pure right-hand side for cats' integrators.
// The plant under the command and the extra load torque held over a step: a pure right-hand
// side for cats' integrators. Without an extra load it is the plant's own derivative(), the one
// cats' sampled loop integrates.
struct HeldPlant final : OdeSystem {
  const Plant* plant = nullptr;
  double u_v = 0.0;
  PlantCondition condition;  // only extra_load_torque_nm is ever set
  [[nodiscard]] std::size_t size() const noexcept override { return plant->state_size(); }
  void rhs(double t_s, std::span<const double> z, std::span<double> dz) const noexcept override {
    if (condition.extra_load_torque_nm != 0.0) {
      plant->conditioned_derivative(t_s, z, u_v, condition, dz);
    } else {
      plant->derivative(t_s, z, u_v, dz);
    }
  }
};

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FmiError(fmt::format("cannot read {} (is fmuResourceLocation the FMU's resources folder?)", file.string()));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// fmuResourceLocation: a file URI ("file:///dir", "file://localhost/dir", "file:/dir"), percent-decoded.
std::filesystem::path resource_dir(const char* uri) {
  if (uri == nullptr) throw FmiError("fmuResourceLocation is null");
  std::string_view u(uri);
  if (!u.starts_with("file:")) throw FmiError(fmt::format("fmuResourceLocation '{}' is not a file: URI", u));
  u.remove_prefix(5);
  if (u.starts_with("//")) {
    u.remove_prefix(2);
    const std::size_t slash = u.find('/');
    if (slash == std::string_view::npos) throw FmiError(fmt::format("fmuResourceLocation '{}' has no path", uri));
    u.remove_prefix(slash);  // the host ("" or "localhost")
  }
  std::string path;
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (u[i] == '%' && i + 2 < u.size()) {
      path += static_cast<char>(std::stoi(std::string(u.substr(i + 1, 2)), nullptr, 16));
      i += 2;
    } else {
      path += u[i];
    }
  }
  return path;
}

// The logger's message is a printf format string: every '%' of ours is written "%%".
std::string as_format(const std::string& message) {
  std::string text;
  for (const char c : message) {
    text += c;
    if (c == '%') text += '%';
  }
  return text;
}

// value in TOML syntax, reading back to the same double.
std::string toml_number(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

class Unit {
 public:
  Unit(const char* instance_name, const char* guid, const char* resources, const fmi2CallbackFunctions* callbacks,
       bool logging_on)
      : name_(instance_name != nullptr ? instance_name : ""), logging_(logging_on) {
    if (callbacks != nullptr) callbacks_ = *callbacks;
    const std::filesystem::path dir = resource_dir(resources);
    scenario_file_ = dir / fmu::kScenarioResource;
    const fmu::Manifest m = fmu::parse_manifest(read_text(dir / fmu::kManifestResource));
    desc_ = fmu::describe(scenario_file_, read_text(scenario_file_), m.unit, m.controller, m.model_name);
    if (guid == nullptr || desc_.guid != guid) {
      throw FmiError(fmt::format("fmuGUID '{}' is not this FMU's {} (modelDescription.xml and binary disagree)",
                                 guid != nullptr ? guid : "(null)", desc_.guid));
    }
    for (const Variable& v : desc_.variables) {
      if (v.role == Role::extra_load) extra_load_vr_ = v.value_reference;
    }
    reset_values();
  }

  void log(fmi2Status status, const char* category, const std::string& message) const noexcept {
    if (callbacks_.logger == nullptr) return;
    if (!logging_ && status == fmi2OK) return;
    try {
      callbacks_.logger(callbacks_.componentEnvironment, name_.c_str(), status, category, as_format(message).c_str());
    } catch (...) {
    }
  }
  void set_logging(bool on) noexcept { logging_ = on; }

  void reset_values() {
    values_.assign(desc_.variables.size(), 0.0);
    for (const Variable& v : desc_.variables) values_[v.value_reference] = v.has_start ? v.start : 0.0;
    phase_ = Phase::instantiated;
    start_s_ = 0.0;
    params_dirty_ = true;
    controller_.reset();
    plant_.reset();
    integrator_.reset();
  }

  void setup_experiment(double start_s) {
    require({Phase::instantiated}, "fmi2SetupExperiment");
    if (!std::isfinite(start_s)) throw FmiError(fmt::format("fmi2SetupExperiment: startTime {} is not finite", start_s));
    start_s_ = start_s;
  }

  void enter_initialization() {
    require({Phase::instantiated}, "fmi2EnterInitializationMode");
    rebuild(true);
    phase_ = Phase::initialization;
  }

  void exit_initialization() {
    require({Phase::initialization}, "fmi2ExitInitializationMode");
    if (params_dirty_) rebuild(true);
    phase_ = Phase::step;
  }

  void terminate() {
    require({Phase::initialization, Phase::step, Phase::step_failed}, "fmi2Terminate");
    phase_ = Phase::terminated;
  }

  void get_real(const fmi2ValueReference vr[], std::size_t n, fmi2Real out[]) {
    for (std::size_t i = 0; i < n; ++i) {
      const Variable& v = variable(vr[i], "fmi2GetReal");
      if (v.boolean) throw FmiError(fmt::format("fmi2GetReal: {} (value reference {}) is a Boolean", v.name, vr[i]));
      out[i] = real_value(v);
    }
  }

  void set_real(const fmi2ValueReference vr[], std::size_t n, const fmi2Real in[]) {
    for (std::size_t i = 0; i < n; ++i) {
      const Variable& v = variable(vr[i], "fmi2SetReal");
      if (v.boolean) throw FmiError(fmt::format("fmi2SetReal: {} (value reference {}) is a Boolean", v.name, vr[i]));
      set_value(v, in[i]);
    }
  }

  void get_boolean(const fmi2ValueReference vr[], std::size_t n, fmi2Boolean out[]) {
    for (std::size_t i = 0; i < n; ++i) {
      const Variable& v = variable(vr[i], "fmi2GetBoolean");
      if (!v.boolean) throw FmiError(fmt::format("fmi2GetBoolean: {} (value reference {}) is a Real", v.name, vr[i]));
      out[i] = values_[v.value_reference] != 0.0 ? fmi2True : fmi2False;
    }
  }

  void set_boolean(const fmi2ValueReference vr[], std::size_t n, const fmi2Boolean in[]) {
    for (std::size_t i = 0; i < n; ++i) {
      const Variable& v = variable(vr[i], "fmi2SetBoolean");
      if (!v.boolean) throw FmiError(fmt::format("fmi2SetBoolean: {} (value reference {}) is a Real", v.name, vr[i]));
      set_value(v, in[i] != fmi2False ? 1.0 : 0.0);
    }
  }

  // One communication step; fmi2Discard when the plant diverges or the command is not finite.
  fmi2Status do_step(double t_s, double h_s) {
    require({Phase::step}, "fmi2DoStep");
    if (!(h_s > 0.0) || !std::isfinite(h_s)) throw FmiError(fmt::format("fmi2DoStep: communicationStepSize {} is not > 0", h_s));
    // No rollback (canGetAndSetFMUstate is false): a step starts where the last one ended.
    if (!(std::abs(t_s - t_s_) <= 1e-6 * h_s)) {
      throw FmiError(fmt::format("fmi2DoStep: currentCommunicationPoint {} s is not the unit's time {} s (it cannot go back "
                                 "or skip ahead)",
                                 t_s, t_s_));
    }
    if (desc_.unit == fmu::UnitKind::controller) return controller_step(h_s);
    // A run of equal steps h from t0 ends its n-th step at t0 + n·h, as cats' scheduler places
    // its samples (k·Ts), not at a sum of steps that drifts by rounding.
    if (h_s != grid_step_s_) {
      grid_step_s_ = h_s;
      grid_start_s_ = t_s_;
      grid_steps_ = 0;
    }
    ++grid_steps_;
    return plant_step(grid_start_s_ + static_cast<double>(grid_steps_) * h_s);
  }

  [[nodiscard]] double last_successful_time() const noexcept { return t_s_; }
  [[nodiscard]] bool wants_termination() const noexcept { return phase_ == Phase::step_failed; }

 private:
  void require(std::initializer_list<Phase> allowed, const char* what) const {
    if (std::find(allowed.begin(), allowed.end(), phase_) != allowed.end()) return;
    throw FmiError(fmt::format("{}: not allowed in phase '{}' (call sequence of FMI 2.0 co-simulation)", what, phase_name(phase_)));
  }

  const Variable& variable(fmi2ValueReference vr, const char* what) const {
    if (vr >= desc_.variables.size()) {
      throw FmiError(fmt::format("{}: unknown value reference {} (this FMU has 0..{})", what, vr, desc_.variables.size() - 1));
    }
    return desc_.variables[vr];
  }

  [[nodiscard]] bool built() const noexcept { return controller_ != nullptr || plant_ != nullptr; }

  double real_value(const Variable& v) {
    switch (v.role) {
      case Role::measurement:
      case Role::reference:
      case Role::scenario_number:
      case Role::scenario_reference: return values_[v.value_reference];
      case Role::command:
        if (desc_.unit == fmu::UnitKind::plant) return values_[v.value_reference];
        outputs_ready("u");
        compute_command();
        return u_v_;
      case Role::memory: outputs_ready(v.name); return xc_[v.index];
      case Role::sensor: {
        outputs_ready(v.name);
        const Measurement y = plant_->measure(t_s_, x_);
        const double m[4] = {y.x_m, y.v_mps, y.p1_pa, y.p2_pa};
        return m[v.index];
      }
      case Role::plant_state: outputs_ready(v.name); return x_[v.index];
      case Role::extra_load: return values_[v.value_reference];
      case Role::load_torque: {
        outputs_ready(v.name);
        PlantCondition c;
        c.extra_load_torque_nm = values_[extra_load_vr_];
        return plant_->conditioned_load_torque_nm(t_s_, c);
      }
    }
    return 0.0;
  }

  void outputs_ready(const std::string& name) {
    if (phase_ == Phase::instantiated) {
      throw FmiError(fmt::format("fmi2GetReal: output {} is calculated from fmi2EnterInitializationMode on", name));
    }
    if (phase_ == Phase::initialization && params_dirty_) rebuild(true);
  }

  void set_value(const Variable& v, double value) {
    if (v.causality == fmu::Causality::output) throw FmiError(fmt::format("{} is an output: it cannot be set", v.name));
    if (phase_ == Phase::terminated || phase_ == Phase::step_failed) {
      throw FmiError(fmt::format("setting {}: not allowed in phase '{}'", v.name, phase_name(phase_)));
    }
    if (v.causality == fmu::Causality::input) {
      values_[v.value_reference] = value;
      inputs_changed_ = true;
      return;
    }
    // A parameter: fixed ones before the end of initialisation, tunable ones between steps too.
    if (phase_ == Phase::step && v.variability != fmu::Variability::tunable) {
      throw FmiError(fmt::format("parameter {} is fixed: set it before fmi2ExitInitializationMode", v.name));
    }
    if (v.role == Role::scenario_number && !v.range.contains(value)) {
      throw FmiError(fmt::format("parameter {} = {}: expected {}", v.name, value, v.range.text()));
    }
    const double old = values_[v.value_reference];
    values_[v.value_reference] = value;
    if (phase_ != Phase::step) {
      params_dirty_ = true;
      return;
    }
    try {
      rebuild(false);  // a tunable gain: the controller continues from its memory
    } catch (...) {
      values_[v.value_reference] = old;
      throw;
    }
  }

  // Builds the unit from the scenario and the parameters set; fresh: and its state at t = start.
  // Throws (the unit is left as it was) when the parameters do not make a valid unit.
  void rebuild(bool fresh) {
    std::vector<std::string> overrides;
    for (const Variable& v : desc_.variables) {
      const double value = values_[v.value_reference];
      if (v.role == Role::scenario_number && std::memcmp(&value, &v.start, sizeof value) != 0) {
        overrides.push_back(fmt::format("{}={}", v.key, toml_number(value)));
      }
    }
    Scenario sc;
    try {
      sc = load_scenario(scenario_file_, overrides);
    } catch (const ScenarioError& e) {
      throw FmiError(fmt::format("invalid parameters: {}", e.what()));
    }
    if (desc_.unit == fmu::UnitKind::controller) {
      std::unique_ptr<Controller> c;
      try {
        c = make_controller(sc, desc_.controller);
      } catch (const std::invalid_argument& e) {
        throw FmiError(fmt::format("invalid parameters: {}", e.what()));
      }
      controller_ = std::move(c);
      period_s_ = sc.sim.sample_period_s;
      limit_v_ = sc.sim.command_limit_v;
      reference_m_ = sc.reference_m;
      if (fresh) {
        xc_.assign(controller_->state_size(), 0.0);
        xc_next_.assign(controller_->state_size(), 0.0);
        controller_->initial_state(xc_);
        samples_ = 0;
        t_s_ = start_s_;
      }
      inputs_changed_ = true;
    } else {
      std::unique_ptr<Plant> p;
      try {
        p = make_plant(sc);
      } catch (const std::invalid_argument& e) {
        throw FmiError(fmt::format("invalid parameters: {}", e.what()));
      }
      plant_ = std::move(p);
      system_.plant = plant_.get();
      x_.assign(plant_->state_size(), 0.0);
      plant_->initial_state(x_);
      std::vector<double> scale(plant_->state_size());
      plant_->state_scale(scale);
      integrator_ = make_integrator(system_, resolve_integrator(sc.sim.integrator, plant_->stiff()), scale);
      breaks_ = plant_->breakpoints_s();
      std::sort(breaks_.begin(), breaks_.end());
      t_s_ = start_s_;
      grid_step_s_ = 0.0;
      grid_steps_ = 0;
    }
    params_dirty_ = false;
  }

  // u of the sample at the inputs set, and the memory the step would leave (cats' sampled loop).
  void compute_command() noexcept {
    if (!inputs_changed_) return;
    const auto in = [this](std::size_t i) { return values_[i]; };
    const Measurement y{t_s_, in(0), in(1), in(2), in(3)};
    const bool scenario_reference = values_[reference_flag_vr()] != 0.0;
    const Reference r = scenario_reference ? reference_at(reference_m_, t_s_) : Reference{in(4), in(5), in(6), in(7)};
    u_v_ = controller_->sampled_command_and_advance(xc_, y, r, limit_v_, period_s_, xc_next_);
    inputs_changed_ = false;
  }

  [[nodiscard]] std::size_t reference_flag_vr() const {
    for (const Variable& v : desc_.variables) {
      if (v.role == Role::scenario_reference) return v.value_reference;
    }
    return 0;
  }

  fmi2Status controller_step(double h_s) {
    if (!(std::abs(h_s - period_s_) <= 1e-9 * period_s_)) {
      throw FmiError(fmt::format("fmi2DoStep: communicationStepSize {} s is not the sample period {} s "
                                 "(control.sample_period_s): the sampled controller steps one sample at a time",
                                 h_s, period_s_));
    }
    compute_command();
    if (!std::isfinite(u_v_)) {
      phase_ = Phase::step_failed;
      log(fmi2Discard, "logStatusDiscard", fmt::format("the controller's command is not finite at t = {} s", t_s_));
      return fmi2Discard;
    }
    xc_.swap(xc_next_);
    ++samples_;
    // The sample instants as cats' scheduler has them: k·Ts, not a sum of steps.
    t_s_ = start_s_ + static_cast<double>(samples_) * period_s_;
    inputs_changed_ = true;
    return fmi2OK;
  }

  fmi2Status plant_step(double t_end_s) {
    const double u = values_[0];
    const double extra = values_[extra_load_vr_];
    if (!std::isfinite(u)) throw FmiError(fmt::format("fmi2DoStep: input u = {} is not finite", u));
    if (!std::isfinite(extra)) throw FmiError(fmt::format("fmi2DoStep: input extra_load_torque = {} is not finite", extra));
    system_.u_v = u;
    system_.condition.extra_load_torque_nm = extra;
    const double eps = 1e-9 * (t_end_s - t_s_);
    // From t to t_end, stopping and restarting at every breakpoint inside (cats' scheduler).
    while (t_s_ < t_end_s) {
      double stop = t_end_s;
      for (const double b : breaks_) {
        if (b > t_s_ + eps && b < t_end_s - eps) {
          stop = b;
          break;
        }
      }
      if (integrator_->restart(t_s_, x_) != RunStatus::ok) return discard(integrator_->message());
      while (integrator_->t() < stop) {
        if (integrator_->step(stop) != RunStatus::ok) return discard(integrator_->message());
        const auto z = integrator_->state();
        std::string_view why;
        const bool finite = std::all_of(z.begin(), z.end(), [](double v) { return std::isfinite(v); });
        if (!finite) return discard("non-finite state");
        if (plant_->diverged(z, why)) return discard(why);
        std::copy(z.begin(), z.end(), x_.begin());
        t_s_ = integrator_->t();
      }
      t_s_ = stop;
    }
    return fmi2OK;
  }

  fmi2Status discard(std::string_view why) {
    phase_ = Phase::step_failed;
    log(fmi2Discard, "logStatusDiscard",
        fmt::format("the plant diverged after t = {} s ({}); outputs hold the last valid state", t_s_, why));
    return fmi2Discard;
  }

  std::string name_;
  fmi2CallbackFunctions callbacks_{};
  bool logging_ = false;
  std::filesystem::path scenario_file_;
  fmu::Description desc_;
  std::vector<double> values_;  // by value reference: inputs and parameters as set
  Phase phase_ = Phase::instantiated;
  double start_s_ = 0.0;
  double t_s_ = 0.0;
  bool params_dirty_ = true;
  // controller
  std::unique_ptr<Controller> controller_;
  double period_s_ = 0.0, limit_v_ = 0.0;
  Signal reference_m_ = Signal::constant(0.0);
  std::vector<double> xc_, xc_next_;
  std::uint64_t samples_ = 0;
  double u_v_ = 0.0;
  bool inputs_changed_ = true;
  // plant
  std::unique_ptr<Plant> plant_;
  HeldPlant system_;
  std::unique_ptr<Integrator> integrator_;
  std::vector<double> x_;
  std::vector<double> breaks_;
  std::size_t extra_load_vr_ = 0;
  double grid_step_s_ = 0.0, grid_start_s_ = 0.0;  // the current run of equal steps
  std::uint64_t grid_steps_ = 0;
};

Unit* unit(fmi2Component c) { return static_cast<Unit*>(c); }

// Runs f on the instance c, turning every exception into fmi2Error with a logged message.
template <class F>
fmi2Status guarded(fmi2Component c, const char* what, F&& f) noexcept {
  if (c == nullptr) return fmi2Error;
  try {
    if constexpr (std::is_same_v<std::invoke_result_t<F>, fmi2Status>) {
      return f();
    } else {
      f();
      return fmi2OK;
    }
  } catch (const std::exception& e) {
    unit(c)->log(fmi2Error, "logStatusError", fmt::format("{}: {}", what, e.what()));
  } catch (...) {
    unit(c)->log(fmi2Error, "logStatusError", fmt::format("{}: unknown error", what));
  }
  return fmi2Error;
}

fmi2Status unsupported(fmi2Component c, const char* what) noexcept {
  if (c == nullptr) return fmi2Error;
  unit(c)->log(fmi2Error, "logStatusError", fmt::format("{}: not supported by this FMU (see its capability flags)", what));
  return fmi2Error;
}

}  // namespace

CATS_FMI_EXPORT const char* fmi2GetTypesPlatform() { return "default"; }
CATS_FMI_EXPORT const char* fmi2GetVersion() { return "2.0"; }

CATS_FMI_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, std::size_t, const fmi2String[]) {
  return guarded(c, "fmi2SetDebugLogging", [&] { unit(c)->set_logging(on != fmi2False); });
}

CATS_FMI_EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                              const fmi2CallbackFunctions* callbacks, fmi2Boolean, fmi2Boolean logging_on) {
  // Before an instance exists errors go straight to the logger.
  auto fail = [&](const std::string& message) -> fmi2Component {
    if (callbacks != nullptr && callbacks->logger != nullptr) {
      callbacks->logger(callbacks->componentEnvironment, name != nullptr ? name : "", fmi2Error, "logStatusError",
                        as_format(message).c_str());
    }
    return nullptr;
  };
  try {
    if (type != fmi2CoSimulation) return fail("fmi2Instantiate: this FMU supports co-simulation only (fmuType fmi2CoSimulation)");
    return new Unit(name, guid, resources, callbacks, logging_on != fmi2False);
  } catch (const std::exception& e) {
    return fail(fmt::format("fmi2Instantiate: {}", e.what()));
  } catch (...) {
    return fail("fmi2Instantiate: unknown error");
  }
}

CATS_FMI_EXPORT void fmi2FreeInstance(fmi2Component c) { delete unit(c); }

CATS_FMI_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean, fmi2Real, fmi2Real start, fmi2Boolean, fmi2Real) {
  // The tolerance is the scenario's [integrator]'s (a parameter of the plant unit); the stop time
  // needs nothing.
  return guarded(c, "fmi2SetupExperiment", [&] { unit(c)->setup_experiment(start); });
}
CATS_FMI_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  return guarded(c, "fmi2EnterInitializationMode", [&] { unit(c)->enter_initialization(); });
}
CATS_FMI_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  return guarded(c, "fmi2ExitInitializationMode", [&] { unit(c)->exit_initialization(); });
}
CATS_FMI_EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return guarded(c, "fmi2Terminate", [&] { unit(c)->terminate(); }); }
CATS_FMI_EXPORT fmi2Status fmi2Reset(fmi2Component c) { return guarded(c, "fmi2Reset", [&] { unit(c)->reset_values(); }); }

CATS_FMI_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, fmi2Real v[]) {
  return guarded(c, "fmi2GetReal", [&] { unit(c)->get_real(vr, n, v); });
}
CATS_FMI_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, const fmi2Real v[]) {
  return guarded(c, "fmi2SetReal", [&] { unit(c)->set_real(vr, n, v); });
}
CATS_FMI_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, fmi2Boolean v[]) {
  return guarded(c, "fmi2GetBoolean", [&] { unit(c)->get_boolean(vr, n, v); });
}
CATS_FMI_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, const fmi2Boolean v[]) {
  return guarded(c, "fmi2SetBoolean", [&] { unit(c)->set_boolean(vr, n, v); });
}
CATS_FMI_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference[], std::size_t n, fmi2Integer[]) {
  return n == 0 && c != nullptr ? fmi2OK : unsupported(c, "fmi2GetInteger (this FMU has no Integer variables)");
}
CATS_FMI_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference[], std::size_t n, const fmi2Integer[]) {
  return n == 0 && c != nullptr ? fmi2OK : unsupported(c, "fmi2SetInteger (this FMU has no Integer variables)");
}
CATS_FMI_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference[], std::size_t n, fmi2String[]) {
  return n == 0 && c != nullptr ? fmi2OK : unsupported(c, "fmi2GetString (this FMU has no String variables)");
}
CATS_FMI_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference[], std::size_t n, const fmi2String[]) {
  return n == 0 && c != nullptr ? fmi2OK : unsupported(c, "fmi2SetString (this FMU has no String variables)");
}

CATS_FMI_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate*) { return unsupported(c, "fmi2GetFMUstate"); }
CATS_FMI_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate) { return unsupported(c, "fmi2SetFMUstate"); }
CATS_FMI_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate*) { return unsupported(c, "fmi2FreeFMUstate"); }
CATS_FMI_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate, std::size_t*) {
  return unsupported(c, "fmi2SerializedFMUstateSize");
}
CATS_FMI_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate, fmi2Byte[], std::size_t) {
  return unsupported(c, "fmi2SerializeFMUstate");
}
CATS_FMI_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte[], std::size_t, fmi2FMUstate*) {
  return unsupported(c, "fmi2DeSerializeFMUstate");
}
CATS_FMI_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference[], std::size_t,
                                                        const fmi2ValueReference[], std::size_t, const fmi2Real[], fmi2Real[]) {
  return unsupported(c, "fmi2GetDirectionalDerivative");
}
CATS_FMI_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference[], std::size_t,
                                                       const fmi2Integer[], const fmi2Real[]) {
  return unsupported(c, "fmi2SetRealInputDerivatives (canInterpolateInputs is false)");
}
CATS_FMI_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference[], std::size_t,
                                                        const fmi2Integer[], fmi2Real[]) {
  return unsupported(c, "fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder is 0)");
}

CATS_FMI_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean) {
  return guarded(c, "fmi2DoStep", [&] { return unit(c)->do_step(t, h); });
}
CATS_FMI_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep (doStep is synchronous)"); }

// Status queries: the last successful time, and whether the unit wants to be terminated (after a
// fmi2Discard); nothing is ever pending.
CATS_FMI_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind, fmi2Status*) {
  return c == nullptr ? fmi2Error : fmi2Discard;
}
CATS_FMI_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real* value) {
  if (c == nullptr || value == nullptr) return fmi2Error;
  if (kind != fmi2LastSuccessfulTime) return fmi2Discard;
  *value = unit(c)->last_successful_time();
  return fmi2OK;
}
CATS_FMI_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind, fmi2Integer*) {
  return c == nullptr ? fmi2Error : fmi2Discard;
}
CATS_FMI_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Boolean* value) {
  if (c == nullptr || value == nullptr) return fmi2Error;
  if (kind != fmi2Terminated) return fmi2Discard;
  *value = unit(c)->wants_termination() ? fmi2True : fmi2False;
  return fmi2OK;
}
CATS_FMI_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind, fmi2String*) {
  return c == nullptr ? fmi2Error : fmi2Discard;
}

// Our definitions have the standard's types.
static_assert(std::is_same_v<decltype(&fmi2Instantiate), fmi2InstantiateTYPE>);
static_assert(std::is_same_v<decltype(&fmi2DoStep), fmi2DoStepTYPE>);
static_assert(std::is_same_v<decltype(&fmi2GetReal), fmi2GetRealTYPE>);
static_assert(std::is_same_v<decltype(&fmi2SetReal), fmi2SetRealTYPE>);
static_assert(std::is_same_v<decltype(&fmi2SetupExperiment), fmi2SetupExperimentTYPE>);
static_assert(std::is_same_v<decltype(&fmi2GetRealStatus), fmi2GetRealStatusTYPE>);
static_assert(std::is_same_v<decltype(&fmi2SetDebugLogging), fmi2SetDebugLoggingTYPE>);
static_assert(std::is_same_v<decltype(&fmi2GetDirectionalDerivative), fmi2GetDirectionalDerivativeTYPE>);
