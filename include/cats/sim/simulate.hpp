#pragma once
// Runs a closed loop over a scenario's duration and records its trajectory.
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "cats/sim/closed_loop.hpp"
#include "cats/sim/faults.hpp"
#include "cats/sim/safety.hpp"
#include "cats/sim/sampling.hpp"
#include "cats/sim/sink.hpp"

namespace cats {

enum class IntegratorMethod {
  rk4,     // classical fixed-step Runge–Kutta (Boost.Odeint runge_kutta4)
  dopri5,  // adaptive Dormand–Prince 5(4) with error control (Boost.Odeint)
  cvode,   // SUNDIALS CVODE: variable-order BDF, Newton with a dense direct solver (stiff plants)
  automatic,  // "auto": cvode for a stiff loop (Plant::stiff(), Controller::stiff_loop()), dopri5 otherwise
};

// How a run, or one integrator call, ended.
enum class RunStatus {
  ok,              // completed (or, for one integrator call, the step was taken)
  diverged,        // non-finite state or command, or the plant left its model's region
  step_too_small,  // the adaptive step shrank to round-off (a singularity, a discontinuity not declared)
  interrupted,     // request_stop() (SIGINT, SIGTERM)
  solver_failed,   // the solver gave up for another reason (CVODE's flags: too much work, setup failed…)
};
[[nodiscard]] const char* run_status_name(RunStatus status) noexcept;

struct IntegratorSettings {
  IntegratorMethod method = IntegratorMethod::dopri5;
  double step_s = 1e-5;      // rk4: the step; dopri5, cvode: the first trial step
  double rel_tol = 1e-8;     // dopri5, cvode: relative tolerance
  double abs_tol = 1e-8;     // dopri5, cvode: absolute tolerance, in units of each state's typical scale
  double max_step_s = 1e-3;  // dopri5, cvode: largest step
};

// The method "auto" stands for in a loop that is stiff or not (docs/integrators.md): cvode or
// dopri5, with the other settings as given (max_step_s caps either method's step); any other
// method is returned as it is.
[[nodiscard]] inline IntegratorSettings resolve_integrator(IntegratorSettings s, bool stiff) noexcept {
  if (s.method == IntegratorMethod::automatic) s.method = stiff ? IntegratorMethod::cvode : IntegratorMethod::dopri5;
  return s;
}

// Bounds on the work one run may ask for, so that a typo (output_period_s = 1e-300) is an error
// before anything runs, not a hang. A scenario's [limits] section raises or lowers them;
// simulate() rejects settings beyond them with std::invalid_argument.
struct WorkLimits {
  double max_output_rows = 1e7;  // duration_s / output_period_s
  double max_samples = 1e8;      // duration_s / sample_period_s, sampled mode
  double max_steps = 1e9;        // duration_s / step_s (rk4) or duration_s / max_step_s (dopri5, cvode)
};

struct SimulationSettings {
  double duration_s = 10.0;
  double output_period_s = 1e-3;
  ControlMode mode = ControlMode::continuous;
  double sample_period_s = 1e-3;  // sampled mode only
  double command_limit_v = 10.0;  // valve input range ±limit
  SamplingEffects sampling;       // sampled mode only: sensors, DAC, delay (all off by default)
  IntegratorSettings integrator;
  WorkLimits limits;
  std::vector<Fault> faults;      // [[fault]] tables, in file order (faults.hpp)
  SafetySettings safety;          // [safety]: sampled mode only, off by default (safety.hpp)
};

struct SimulationResult {
  RunStatus status = RunStatus::ok;
  bool complete = false;      // status == ok
  bool interrupted = false;   // status == interrupted: stopped by request_stop() (then complete is false)
  std::string error;          // why the run stopped early (empty when complete)
  double end_time_s = 0.0;    // the last time reached
  Trajectory trajectory;      // every row; empty when the rows went to a RowSink instead
  std::vector<std::string> state_names;
  std::vector<double> final_state;  // closed-loop state z at end_time_s
  double wall_time_s = 0.0;
  IntegratorMethod integrator = IntegratorMethod::dopri5;  // the method that ran ("auto" resolved)
  std::size_t steps = 0;      // accepted integrator steps
  std::size_t rhs_calls = 0;  // evaluations of the closed loop's right-hand side (Jacobians included)
  // [safety] enabled: the sample at which the net tripped (NaN: never) and its safety_trip_code.
  double safety_trip_s = std::numeric_limits<double>::quiet_NaN();
  int safety_trip_code = 0;
};

// The loop that settings run a controller in, for the controller's validate(loop).
[[nodiscard]] inline ValidationContext validation_context(const SimulationSettings& s) noexcept {
  return s.mode == ControlMode::sampled ? ValidationContext::sampled_every(s.sample_period_s) : ValidationContext::continuous();
}

// Called at output instants with the fraction of the run done (0..1).
using ProgressFn = std::function<void(double)>;

// Stopping runs from outside, e.g. from a SIGINT or SIGTERM handler: request_stop() is
// async-signal-safe (a lock-free atomic store). simulate() checks the request after every
// accepted step and at every output or sample instant, and returns with interrupted = true. The
// request stays until clear_stop(), so that every run still going (a sweep's) stops too.
void request_stop(int signal) noexcept;
[[nodiscard]] int stop_requested() noexcept;  // 0, or the signal given to request_stop()
void clear_stop() noexcept;

// Runs plant and controller in closed loop. Never throws for a diverging run: the result then
// has complete = false and an error that names the time and the state. Throws
// std::invalid_argument for settings that break the contract (non-positive periods) and for a
// controller whose validate(validation_context(settings)) lists a problem.
// The rows (columns.hpp) go to sink as they are computed: begin(), row() at every output instant,
// end() with how the run ended (which may throw, e.g. OutputError from a file sink); the result's
// trajectory stays empty, and memory does not grow with the run's duration.
[[nodiscard]] SimulationResult simulate(const Plant& plant, const Controller& controller,
                                        const Signal& reference_m, const SimulationSettings& settings,
                                        RowSink& sink, const ProgressFn& progress = {});
// The same, every row kept in the result's trajectory.
[[nodiscard]] SimulationResult simulate(const Plant& plant, const Controller& controller,
                                        const Signal& reference_m, const SimulationSettings& settings,
                                        const ProgressFn& progress = {});

}  // namespace cats
