#include "cats/sim/simulate.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "cats/sim/integrator.hpp"

#include "output_row.hpp"

namespace cats {
using State = std::vector<double>;

namespace {
std::atomic<int> g_stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "request_stop() must be async-signal-safe");
}  // namespace

void request_stop(int signal) noexcept { g_stop_signal.store(signal, std::memory_order_relaxed); }
int stop_requested() noexcept { return g_stop_signal.load(std::memory_order_relaxed); }
void clear_stop() noexcept { g_stop_signal.store(0, std::memory_order_relaxed); }

namespace {

// What the integrators advance: the continuous loop, or (sampled control) the plant under the
// command held in the sampled loop's explicit state, read at every evaluation.
struct LoopSystem final : OdeSystem {
  LoopSystem(const ClosedLoop& l, const SampledLoopState* s) : loop(l), sampled(s) {}
  const ClosedLoop& loop;
  const SampledLoopState* sampled = nullptr;  // null: continuous control
  mutable std::size_t calls = 0;

  [[nodiscard]] std::size_t size() const noexcept override { return loop.size(); }
  void rhs(double t_s, std::span<const double> z, std::span<double> dz) const noexcept override {
    ++calls;
    if (sampled != nullptr) {
      loop.rhs_held(t_s, z, sampled->held_u_v, dz);
    } else {
      loop.rhs(t_s, z, dz);
    }
  }
};

// Every instant at which something happens, in one place: output instants (no effect on the
// right-hand side: interpolated inside steps), and the instants that end a step because the
// right-hand side changes there: samples, the plant's breakpoints and delayed commands landing.
class Scheduler {
 public:
  Scheduler(const OutputGrid& outputs, double sample_period_s, std::vector<double> breaks, double eps)
      : outputs_(outputs), ts_(sample_period_s), breaks_(std::move(breaks)), eps_(eps) {
    std::sort(breaks_.begin(), breaks_.end());
    while (next_break_ < breaks_.size() && breaks_[next_break_] <= 0.0) ++next_break_;
  }

  [[nodiscard]] bool output_due(double t) const { return next_output_ < outputs_.size() && outputs_[next_output_] <= t + eps_; }
  [[nodiscard]] bool sample_due(double t) const { return ts_ > 0.0 && static_cast<double>(next_sample_) * ts_ <= t + eps_; }
  [[nodiscard]] bool outputs_done() const { return next_output_ == outputs_.size(); }
  void output_done() { ++next_output_; }
  void sample_done() { ++next_sample_; }
  // Consumes the breakpoints reached at t; true if there was one.
  bool take_breakpoints(double t) {
    const std::size_t first = next_break_;
    while (next_break_ < breaks_.size() && breaks_[next_break_] <= t + eps_) ++next_break_;
    return next_break_ != first;
  }
  // The next instant where the right-hand side changes (or the run ends), given the next
  // delayed command's landing time. A delayed command that lands on a sample is applied there.
  [[nodiscard]] double next_stop(double due_s) const {
    double t_next = outputs_[outputs_.size() - 1];
    if (ts_ > 0.0) t_next = std::min(t_next, static_cast<double>(next_sample_) * ts_);
    if (due_s < t_next - eps_) t_next = due_s;
    if (next_break_ < breaks_.size() && breaks_[next_break_] < t_next - eps_) t_next = breaks_[next_break_];
    return t_next;
  }
  // The next output instant strictly inside a step that ended at t_end on its way to t_stop
  // (one within eps of t_stop is emitted there, with the events of that instant); or NaN.
  [[nodiscard]] double output_inside(double t_end, double t_stop) const {
    if (next_output_ == outputs_.size()) return std::numeric_limits<double>::quiet_NaN();
    const double t_out = outputs_[next_output_];
    return t_out <= t_end && t_out < t_stop - eps_ ? t_out : std::numeric_limits<double>::quiet_NaN();
  }
  [[nodiscard]] std::size_t output_count() const { return outputs_.size(); }

 private:
  OutputGrid outputs_;
  double ts_;  // 0: continuous control
  std::vector<double> breaks_;
  double eps_;
  std::size_t next_output_ = 0;
  std::size_t next_sample_ = 0;
  std::size_t next_break_ = 0;
};

// Why a run stopped, with the time and the whole state.
class Outcome {
 public:
  explicit Outcome(std::vector<std::string> names) : names_(std::move(names)) {}

  // Checks z after an accepted step.
  RunStatus check(const ClosedLoop& loop, double t, std::span<const double> z) {
    if (stop_requested() != 0) return interrupt(t);
    std::string_view why;
    const bool finite = std::all_of(z.begin(), z.end(), [](double v) { return std::isfinite(v); });
    if (!finite) why = "non-finite state";
    if (finite && !loop.plant().diverged(loop.plant_part(z), why)) return RunStatus::ok;
    return fail(RunStatus::diverged, t, z, why);
  }

  RunStatus fail(RunStatus status, double t, std::span<const double> z, std::string_view why) {
    const char* what = status == RunStatus::diverged ? "diverged" : status == RunStatus::step_too_small ? "step too small" : "solver failed";
    status_ = status;
    error_ = fmt::format("{} at t = {:.6g} s ({}):", what, t, why);
    for (std::size_t i = 0; i < z.size(); ++i) error_ += fmt::format(" {} = {:.6g}", names_[i], z[i]);
    return status;
  }

  RunStatus interrupt(double t) {
    const int sig = stop_requested();
    const std::string name = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : fmt::format("signal {}", sig);
    error_ = fmt::format("interrupted by {} at t = {:.6g} s", name, t);
    status_ = RunStatus::interrupted;
    return status_;
  }

  [[nodiscard]] RunStatus status() const { return status_; }
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  std::vector<std::string> names_;
  RunStatus status_ = RunStatus::ok;
  std::string error_;
};

void validate(const SimulationSettings& s) {
  auto positive = [](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v)) throw std::invalid_argument(fmt::format("{} must be positive, got {}", what, v));
  };
  positive(s.duration_s, "duration_s");
  positive(s.output_period_s, "output_period_s");
  positive(s.command_limit_v, "command_limit_v");
  positive(s.integrator.step_s, "integrator step_s");
  positive(s.integrator.max_step_s, "integrator max_step_s");
  positive(s.integrator.rel_tol, "integrator rel_tol");
  positive(s.integrator.abs_tol, "integrator abs_tol");
  if (s.mode == ControlMode::sampled) positive(s.sample_period_s, "sample_period_s");
  if (s.safety.enabled && s.mode != ControlMode::sampled) {
    throw std::invalid_argument("the safety net ([safety] enabled = true) needs control.mode = \"sampled\": it checks the PLC's samples");
  }
  if (!(s.sampling.delay_samples >= 0.0) || !std::isfinite(s.sampling.delay_samples)) {
    throw std::invalid_argument(fmt::format("delay_samples must be >= 0, got {}", s.sampling.delay_samples));
  }
  auto within = [](double work, double limit, const char* what) {
    if (!(work <= limit)) throw std::invalid_argument(fmt::format("{} {:.3g} exceeds the limit {:g}", what, work, limit));
  };
  within(s.duration_s / s.output_period_s, s.limits.max_output_rows, "output rows");
  if (s.mode == ControlMode::sampled) within(s.duration_s / s.sample_period_s, s.limits.max_samples, "samples");
  const bool rk4 = s.integrator.method == IntegratorMethod::rk4;
  within(s.duration_s / (rk4 ? s.integrator.step_s : s.integrator.max_step_s), s.limits.max_steps, "steps");
}

}  // namespace

SimulationResult simulate(const Plant& plant, const Controller& controller, const Signal& reference_m,
                          const SimulationSettings& settings, RowSink& sink, const ProgressFn& progress) {
  validate(settings);
  // A controller built without its loop (a library user's Pid(p) with τ = 0, run continuous).
  throw_if_invalid(controller.name(), controller.validate(validation_context(settings)));
  if (const std::string why = fault_problem(settings.faults, {settings.mode, "", plant.supported_conditions(), settings.duration_s});
      !why.empty()) {
    throw std::invalid_argument(why);
  }
  const auto wall_start = std::chrono::steady_clock::now();
  const bool sampled = settings.mode == ControlMode::sampled;
  ClosedLoop loop(plant, controller, reference_m, settings.command_limit_v);
  std::optional<FaultRuntime> faults;  // none: the loop is exactly the fault-free one
  if (!settings.faults.empty()) {
    faults.emplace(settings.faults, settings.sampling.seed, sampled ? settings.sample_period_s : 0.0, settings.duration_s);
    loop.attach_faults(&*faults);
  }
  FaultRuntime* const fault_state = faults ? &*faults : nullptr;
  // Sampled control's memory outside plant and controller (sampling.hpp); unused if continuous.
  const double ts = settings.sample_period_s;
  const SampledIo io(settings.sampling, ts, settings.command_limit_v);
  SampledLoopState sampled_state = io.initial_state();
  const LoopSystem system(loop, sampled ? &sampled_state : nullptr);
  // The safety net (safety.hpp), between the sensed sample and the controller; none: off.
  std::optional<SafetyNet> net;
  if (settings.safety.enabled) net.emplace(settings.safety, ts);

  const std::size_t n = plant.state_size();
  const std::size_t m = controller.state_size();
  State z(n + m);
  State scale(n + m);
  loop.initial_state(z);
  loop.state_scale(scale);

  SimulationResult result;
  for (auto name : plant.state_names()) result.state_names.emplace_back(name);
  for (auto name : controller.state_names()) result.state_names.emplace_back(name);

  const OutputGrid outputs(settings.duration_s, settings.output_period_s);
  RowEmitter emitter(loop, sampled ? &sampled_state : nullptr, sink, net.has_value());
  emitter.begin(outputs.size());

  // Sampled, the controller's memory is not integrated: only the plant's stiffness counts.
  const IntegratorSettings method =
      resolve_integrator(settings.integrator, plant.stiff() || (!sampled && controller.stiff_loop()));
  result.integrator = method.method;
  const auto integrator = make_integrator(system, method, scale);
  Outcome outcome(result.state_names);
  const double eps = 1e-9 * std::min(settings.output_period_s, sampled ? ts : settings.output_period_s);
  std::vector<double> breaks = plant.breakpoints_s();
  if (faults) {
    const std::vector<double> fault_breaks = faults->breakpoints_s();  // every onset and end
    breaks.insert(breaks.end(), fault_breaks.begin(), fault_breaks.end());
  }
  Scheduler schedule(outputs, sampled ? ts : 0.0, std::move(breaks), eps);

  State z_out(n + m);
  State xc_next(m);  // the controller's memory after the sample being processed
  double t = 0.0;
  bool restart = true;
  RunStatus status = RunStatus::ok;
  while (status == RunStatus::ok) {
    // Everything due at t, in this order: breakpoints, the sample, a delayed command landing,
    // the output row, the controller's memory update.
    if (stop_requested() != 0) {
      status = outcome.interrupt(t);
      break;
    }
    const bool at_sample = schedule.sample_due(t);
    const bool at_output = schedule.output_due(t);
    const bool at_break = schedule.take_breakpoints(t);
    if (at_break) restart = true;
    if (fault_state != nullptr && (at_break || t == 0.0)) {
      fault_state->begin_instant(t, eps, loop, z, sampled ? &sampled_state.held_u_v : nullptr);
    }
    if (at_sample) {
      const Reference r = reference_at(reference_m, t);
      const Measurement y_sensed = io.sense(sampled_state, plant.measure(t, loop.plant_part(z)), fault_state);
      // The limited command of this sample (before DAC and delay) and the memory after it, in one
      // call; the memory is written after the row of this instant, which logs it as it was.
      const auto xc_now = loop.controller_part(z);
      double u_sample_v = 0.0;
      if (net && net->check(sampled_state.safety, t, y_sensed)) {
        // Tripped: the fail-safe command, and the controller's memory frozen as it is.
        u_sample_v = net->fail_safe_command(sampled_state.safety, y_sensed, r, settings.command_limit_v);
        std::copy(xc_now.begin(), xc_now.end(), xc_next.begin());
      } else {
        u_sample_v = controller.sampled_command_and_advance(xc_now, y_sensed, r, settings.command_limit_v, ts,
                                                            std::span<double>(xc_next.data(), m));
      }
      if (net) SafetyNet::record_command(sampled_state.safety, u_sample_v);
      if (!std::isfinite(u_sample_v)) {
        status = outcome.fail(RunStatus::diverged, t, z, "the controller's command is not finite");
        break;
      }
      io.submit(sampled_state, t, u_sample_v);
    }
    if (sampled && io.apply_due(sampled_state, t + eps)) restart = true;
    if (at_output) {
      emitter.emit(t, z);
      schedule.output_done();
      if (progress) progress(t / settings.duration_s);
    }
    if (at_sample) {
      std::copy(xc_next.begin(), xc_next.begin() + static_cast<std::ptrdiff_t>(m), z.begin() + static_cast<std::ptrdiff_t>(n));
      schedule.sample_done();
      restart = true;
    }
    if (schedule.outputs_done()) break;

    const double t_stop = schedule.next_stop(sampled ? SampledIo::next_due_s(sampled_state) : std::numeric_limits<double>::infinity());
    if (restart) {
      status = integrator->restart(t, z);
      if (status != RunStatus::ok) {
        outcome.fail(status, t, z, integrator->message());
        break;
      }
      restart = false;
    }
    while (integrator->t() < t_stop) {
      status = integrator->step(t_stop);
      if (status != RunStatus::ok) {
        outcome.fail(status, integrator->t(), integrator->state(), integrator->message());
        break;
      }
      status = outcome.check(loop, integrator->t(), integrator->state());
      if (status != RunStatus::ok) break;
      for (double t_out = schedule.output_inside(integrator->t(), t_stop); !std::isnan(t_out);
           t_out = schedule.output_inside(integrator->t(), t_stop)) {
        integrator->state_at(t_out, z_out);
        emitter.emit(t_out, z_out);
        schedule.output_done();
        if (progress) progress(t_out / settings.duration_s);
      }
    }
    t = integrator->t();
    const auto reached = integrator->state();
    std::copy(reached.begin(), reached.end(), z.begin());
  }

  const bool ok = status == RunStatus::ok;
  result.status = status;
  result.complete = ok;
  result.interrupted = status == RunStatus::interrupted;
  result.error = ok ? std::string() : outcome.error();
  result.end_time_s = t;
  result.final_state = z;
  result.steps = integrator->steps();
  result.rhs_calls = system.calls;
  if (net) {
    result.safety_trip_s = sampled_state.safety.trip_s;
    result.safety_trip_code = sampled_state.safety.code;
  }
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  emitter.end({result.complete, result.interrupted, result.error, result.end_time_s});
  return result;
}

SimulationResult simulate(const Plant& plant, const Controller& controller, const Signal& reference_m,
                          const SimulationSettings& settings, const ProgressFn& progress) {
  TrajectoryRecorder recorder;
  SimulationResult result = simulate(plant, controller, reference_m, settings, recorder, progress);
  result.trajectory = std::move(recorder.trajectory());
  return result;
}

}  // namespace cats
