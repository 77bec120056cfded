#include "cats/sim/simulate.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <boost/numeric/odeint.hpp>
#include <cvode/cvode.h>
#include <fmt/format.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "output_row.hpp"

namespace cats {
namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;

namespace {
std::atomic<int> g_stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "request_stop() must be async-signal-safe");
}  // namespace

void request_stop(int signal) noexcept { g_stop_signal.store(signal, std::memory_order_relaxed); }
int stop_requested() noexcept { return g_stop_signal.load(std::memory_order_relaxed); }
void clear_stop() noexcept { g_stop_signal.store(0, std::memory_order_relaxed); }

namespace {

// Error norm of the adaptive method: each component against abs_tol·scale_i + rel_tol·|z_i|,
// so that metres, pascals and newton-metres are weighed by their own typical size.
struct ScaledErrorChecker {
  using value_type = double;
  using algebra_type = odeint::range_algebra;
  using operations_type = odeint::default_operations;

  State scale;
  double abs_tol = 1e-8;
  double rel_tol = 1e-8;

  template <class St, class Deriv, class Err, class Time>
  double error(algebra_type& /*algebra*/, const St& x_old, const Deriv& /*dxdt*/, Err& x_err, Time /*dt*/) const {
    double worst = 0.0;
    for (std::size_t i = 0; i < x_err.size(); ++i) {
      worst = std::max(worst, std::abs(x_err[i]) / (abs_tol * scale[i] + rel_tol * std::abs(x_old[i])));
    }
    return worst;
  }
};

// What the integrators advance: the continuous loop, or (sampled control) the plant under the
// command held in the sampled loop's explicit state, read at every evaluation.
struct LoopSystem {
  const ClosedLoop& loop;
  const SampledLoopState* sampled = nullptr;  // null: continuous control

  [[nodiscard]] std::size_t size() const noexcept { return loop.size(); }
  void rhs(double t_s, std::span<const double> z, std::span<double> dz) const noexcept {
    if (sampled != nullptr) {
      loop.rhs_held(t_s, z, sampled->held_u_v, dz);
    } else {
      loop.rhs(t_s, z, dz);
    }
  }
  // Boost.Odeint system signature.
  void operator()(const State& z, State& dz, double t_s) const noexcept { rhs(t_s, z, dz); }
};

using Dopri5 = odeint::runge_kutta_dopri5<State>;
using ControlledDopri5 =
    odeint::controlled_runge_kutta<Dopri5, ScaledErrorChecker, odeint::default_step_adjuster<double, double>,
                                   odeint::initially_resizer, odeint::explicit_error_stepper_fsal_tag>;

// SUNDIALS CVODE (BDF, dense Newton). Everything is allocated in init(); the right-hand side
// callback only wraps the N_Vector data in spans.
class Cvode {
 public:
  Cvode() = default;
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;
  ~Cvode() {
    if (mem_) CVodeFree(&mem_);
    if (ls_) SUNLinSolFree(ls_);
    if (a_) SUNMatDestroy(a_);
    if (y_) N_VDestroy(y_);
    if (abs_) N_VDestroy(abs_);
    if (ctx_) SUNContext_Free(&ctx_);
  }

  // Returns an empty string or what failed.
  std::string init(const LoopSystem& loop, const State& z, const State& scale, const IntegratorSettings& s) {
    loop_ = &loop;
    const auto n = static_cast<sunindextype>(z.size());
    if (SUNContext_Create(nullptr, &ctx_) != 0) return "SUNContext_Create failed";
    y_ = N_VNew_Serial(n, ctx_);
    abs_ = N_VNew_Serial(n, ctx_);
    a_ = SUNDenseMatrix(n, n, ctx_);
    if (!y_ || !abs_ || !a_) return "CVODE vector or matrix allocation failed";
    ls_ = SUNLinSol_Dense(y_, a_, ctx_);
    mem_ = CVodeCreate(CV_BDF, ctx_);
    if (!ls_ || !mem_) return "CVODE solver allocation failed";
    copy_in(z);
    for (std::size_t i = 0; i < z.size(); ++i) N_VGetArrayPointer(abs_)[i] = s.abs_tol * scale[i];
    if (CVodeInit(mem_, &Cvode::rhs, 0.0, y_) != CV_SUCCESS) return "CVodeInit failed";
    const bool set = CVodeSetUserData(mem_, this) == CV_SUCCESS && CVodeSVtolerances(mem_, s.rel_tol, abs_) == CV_SUCCESS &&
                     CVodeSetLinearSolver(mem_, ls_, a_) == CVLS_SUCCESS && CVodeSetMaxStep(mem_, s.max_step_s) == CV_SUCCESS &&
                     CVodeSetInitStep(mem_, std::min(s.step_s, s.max_step_s)) == CV_SUCCESS &&
                     CVodeSetMaxNumSteps(mem_, 1000000) == CV_SUCCESS &&
                     CVodeSetErrHandlerFn(mem_, &Cvode::on_error, this) == CV_SUCCESS;
    if (!set) return "CVODE rejected its settings (tolerances, step limits or linear solver)";
    return {};
  }

  // Integrates from t to exactly t_end, one internal step at a time. step(t, z) is called after
  // each accepted step and returns false to stop. Returns false with message() on failure.
  template <class StepFn>
  bool advance(State& z, double& t, double t_end, StepFn&& step) {
    if (reinit_) {
      copy_in(z);
      if (CVodeReInit(mem_, t, y_) != CV_SUCCESS) {
        message_ = fmt::format("CVodeReInit failed at t = {:.6g} s", t);
        return false;
      }
      reinit_ = false;
    }
    CVodeSetStopTime(mem_, t_end);
    while (t < t_end) {
      double t_ret = t;
      const int flag = CVode(mem_, t_end, y_, &t_ret, CV_ONE_STEP);
      if (flag < 0) {
        message_ = fmt::format("CVODE failed at t = {:.6g} s (flag {}): {}", t, flag, last_error_);
        return false;
      }
      copy_out(z);
      t = flag == CV_TSTOP_RETURN ? t_end : t_ret;
      if (!step(t, z)) return false;
    }
    return true;
  }

  // The right-hand side jumped or z was changed outside the solver: restart from z.
  void discontinuity() { reinit_ = true; }
  [[nodiscard]] const std::string& message() const { return message_; }

 private:
  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    const auto* self = static_cast<const Cvode*>(user);
    const std::size_t n = self->loop_->size();
    self->loop_->rhs(t, std::span<const double>(N_VGetArrayPointer(y), n), std::span<double>(N_VGetArrayPointer(ydot), n));
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(N_VGetArrayPointer(ydot)[i])) return 1;  // recoverable: CVODE retries smaller
    }
    return 0;
  }
  static void on_error(int /*code*/, const char* /*module*/, const char* /*function*/, char* msg, void* user) {
    static_cast<Cvode*>(user)->last_error_ = msg ? msg : "";
  }
  void copy_in(const State& z) { std::copy(z.begin(), z.end(), N_VGetArrayPointer(y_)); }
  void copy_out(State& z) const { std::copy_n(N_VGetArrayPointer(y_), z.size(), z.begin()); }

  const LoopSystem* loop_ = nullptr;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  N_Vector abs_ = nullptr;
  SUNMatrix a_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  void* mem_ = nullptr;
  bool reinit_ = false;
  std::string message_;
  std::string last_error_;
};

class Run {
 public:
  Run(const LoopSystem& system, const SimulationSettings& s) : system_(system), loop_(system.loop), s_(s) {}

  // Checks z after an accepted step; fills error_ when the run must stop.
  bool healthy(double t, const State& z) {
    if (stop_requested() != 0) return interrupt(t);
    std::string_view why;
    const bool finite = std::all_of(z.begin(), z.end(), [](double v) { return std::isfinite(v); });
    if (!finite) why = "non-finite state";
    if (finite && !loop_.plant().diverged(loop_.plant_part(z), why)) return true;
    return fail(t, z, why);
  }

  // Checks a sampled command; a controller whose memory has run away gives NaN here first.
  bool command_finite(double t, double u_v, const State& z) {
    return std::isfinite(u_v) || fail(t, z, "the controller's command is not finite");
  }

  bool fail(double t, const State& z, std::string_view why) {
    error_ = fmt::format("diverged at t = {:.6g} s ({}):", t, why);
    for (std::size_t i = 0; i < z.size(); ++i) error_ += fmt::format(" {} = {:.6g}", names_[i], z[i]);
    return false;
  }

  bool interrupt(double t) {
    const int sig = stop_requested();
    const std::string name = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : fmt::format("signal {}", sig);
    error_ = fmt::format("interrupted by {} at t = {:.6g} s", name, t);
    interrupted_ = true;
    return false;
  }
  [[nodiscard]] bool interrupted() const { return interrupted_; }

  void set_names(std::vector<std::string> names) { names_ = std::move(names); }
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] std::size_t steps() const { return steps_; }

  // Integrates z from t to exactly t_end. Returns false with error() set on failure.
  bool rk4(State& z, double& t, double t_end) {
    // Equal steps no longer than step_s that end exactly on t_end (an output or sample instant).
    const double t0 = t;
    const double span = t_end - t0;
    const auto n = static_cast<std::size_t>(std::max(1.0, std::ceil(span / s_.integrator.step_s * (1.0 - 1e-9))));
    const double dt = span / static_cast<double>(n);
    for (std::size_t i = 1; i <= n; ++i) {
      rk4_.do_step(system_, z, t, dt);
      t = i == n ? t_end : t0 + static_cast<double>(i) * dt;
      ++steps_;
      if (!healthy(t, z)) return false;
    }
    return true;
  }

  bool dopri5(State& z, double& t, double t_end) {
    const double max_step = s_.integrator.max_step_s;
    while (t < t_end) {
      const double remaining = t_end - t;
      const bool landing = dt_ >= remaining;
      double dt = landing ? remaining : dt_;
      double t_try = t;
      const auto result = dopri5_.try_step(system_, z, t_try, dt);
      if (result == odeint::success) {
        t = landing ? t_end : t_try;
        if (!landing) dt_ = std::min(dt, max_step);
        ++steps_;
        if (!healthy(t, z)) return false;
      } else {
        dt_ = dt;
        if (dt_ < 1e-14 * (1.0 + t)) {
          return fail(t, z, fmt::format("step size underflow, dt = {:.3g} s", dt_));
        }
      }
    }
    return true;
  }

  void init_dopri5(const State& scale) {
    ScaledErrorChecker checker{scale, s_.integrator.abs_tol, s_.integrator.rel_tol};
    dopri5_ = ControlledDopri5(checker, odeint::default_step_adjuster<double, double>(s_.integrator.max_step_s));
    dt_ = std::min(s_.integrator.step_s, s_.integrator.max_step_s);
  }

  bool init_cvode(const State& z, const State& scale) {
    error_ = cvode_.init(system_, z, scale, s_.integrator);
    return error_.empty();
  }

  bool cvode(State& z, double& t, double t_end) {
    const bool ok = cvode_.advance(z, t, t_end, [this](double ts, const State& zs) {
      ++steps_;
      return healthy(ts, zs);
    });
    if (!ok && error_.empty()) error_ = cvode_.message();
    return ok;
  }

  // The right-hand side jumped (a new sample): the stored first-same-as-last derivative is
  // stale, and CVODE's history no longer describes the state.
  void discontinuity() {
    dopri5_.reset();
    cvode_.discontinuity();
  }

 private:
  const LoopSystem& system_;
  const ClosedLoop& loop_;
  const SimulationSettings& s_;
  odeint::runge_kutta4<State> rk4_;
  ControlledDopri5 dopri5_;
  Cvode cvode_;
  double dt_ = 0.0;
  std::size_t steps_ = 0;
  bool interrupted_ = false;
  std::string error_;
  std::vector<std::string> names_;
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
  const auto wall_start = std::chrono::steady_clock::now();
  const bool sampled = settings.mode == ControlMode::sampled;
  const ClosedLoop loop(plant, controller, reference_m, settings.command_limit_v);
  // Sampled control's memory outside plant and controller (sampling.hpp); unused if continuous.
  const double ts = settings.sample_period_s;
  const SampledIo io(settings.sampling, ts, settings.command_limit_v);
  SampledLoopState sampled_state = io.initial_state();
  const LoopSystem system{loop, sampled ? &sampled_state : nullptr};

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
  RowEmitter emitter(loop, sampled ? &sampled_state : nullptr, sink);
  emitter.begin(outputs.size());

  Run run(system, settings);
  run.set_names(result.state_names);
  if (settings.integrator.method == IntegratorMethod::dopri5) run.init_dopri5(scale);
  bool ok = settings.integrator.method != IntegratorMethod::cvode || run.init_cvode(z, scale);

  const double eps = 1e-9 * std::min(settings.output_period_s, sampled ? ts : settings.output_period_s);
  double t = 0.0;
  std::size_t next_output = 0;
  std::size_t next_sample = 0;
  double u_sample_v = 0.0;  // the limited command of this sample, before DAC and delay
  std::vector<double> breaks = plant.breakpoints_s();
  std::sort(breaks.begin(), breaks.end());
  std::size_t next_break = 0;
  while (next_break < breaks.size() && breaks[next_break] <= 0.0) ++next_break;
  while (ok) {
    if (stop_requested() != 0) {
      ok = run.interrupt(t);
      break;
    }
    const auto xp = loop.plant_part(z);
    const auto xc_const = loop.controller_part(z);
    const bool at_sample = sampled && static_cast<double>(next_sample) * ts <= t + eps;
    const bool at_output = next_output < outputs.size() && outputs[next_output] <= t + eps;
    if (next_break < breaks.size() && breaks[next_break] <= t + eps) {
      while (next_break < breaks.size() && breaks[next_break] <= t + eps) ++next_break;
      run.discontinuity();
    }
    Measurement y{};
    Measurement y_sensed{};
    Reference r{};
    if (at_sample) {
      y = plant.measure(t, xp);
      r = reference_at(reference_m, t);
      y_sensed = io.sense(sampled_state, y);
      u_sample_v = limit_command(controller.sampled_command(xc_const, y_sensed, r, ts), settings.command_limit_v);
      if (!run.command_finite(t, u_sample_v, z)) {
        ok = false;
        break;
      }
      io.submit(sampled_state, t, u_sample_v);
    }
    if (sampled && io.apply_due(sampled_state, t + eps)) run.discontinuity();
    if (at_output) {
      emitter.emit(t, z);
      ++next_output;
      if (progress) progress(t / settings.duration_s);
    }
    if (at_sample) {
      std::span<double> xc(z.data() + n, m);
      controller.advance(xc, y_sensed, r, u_sample_v, ts);
      ++next_sample;
      run.discontinuity();
    }
    if (next_output == outputs.size()) break;
    double t_next = outputs[next_output];
    if (sampled) {
      t_next = std::min(t_next, static_cast<double>(next_sample) * ts);
      // A delayed command lands between samples; one that lands on a sample is applied there.
      const double due = SampledIo::next_due_s(sampled_state);
      if (due < t_next - eps) t_next = due;
    }
    if (next_break < breaks.size() && breaks[next_break] < t_next - eps) t_next = breaks[next_break];
    switch (settings.integrator.method) {
      case IntegratorMethod::rk4: ok = run.rk4(z, t, t_next); break;
      case IntegratorMethod::dopri5: ok = run.dopri5(z, t, t_next); break;
      case IntegratorMethod::cvode: ok = run.cvode(z, t, t_next); break;
    }
    if (!ok) break;
  }

  result.complete = ok;
  result.interrupted = run.interrupted();
  result.error = ok ? std::string() : run.error();
  result.end_time_s = t;
  result.final_state = z;
  result.steps = run.steps();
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
