#pragma once
// Shadow mode (docs/observe.md): a controller run beside a machine's own one, on the machine's
// measurements, its command computed and never applied; and the paper's observer, eq. (9)–(12),
// as a virtual torque sensor.
//
// The virtual torque sensor is eq. (9) and (11) with the adaptation's coupling to the sliding
// surface left out (γ1 = γ2 = 0: no loop of ours drives s to 0 in shadow, and with γ the estimate
// integrates the machine controller's tracking error instead), discretised as dobapc's zoh mode
// (dobapc.hpp), then projected, eq. (12):
//   x̃2_k = x2_k − x̂2_k,  f_k = a(x3_k − P2) − L·T̂_k/J − x2_k·B̂_k/J,  c = e^{−αTs},  φ = (1 − c)/α
//   x̂2_{k+1} = x̂2_k + Ts·f_k + (1 − c)·x̃2_k
//   T̂_{k+1} = clamp(T̂_k − β1·(L/J)·φ·x̃2_k),   B̂_{k+1} = B̂_k − β2·x2_k·φ·x̃2_k/J
// With e1 = x̃2, e2 = T − T̂ and w_k = x2_{k+1} − x2_k − Ts·(a(x3_k − P2) − L·T_k/J − x2_k·B̂_k/J)
// (what the held model misses over a sample) the error obeys, exactly while the clamp is idle,
//   e1_{k+1} = c·e1_k − Ts·(L/J)·e2_k + w_k,    e2_{k+1} = e2_k + β1·(L/J)·φ·e1_k + (T_{k+1} − T_k)
// so z² − (1 + c)z + c + g = 0, g = β1·(L/J)²·φ·Ts. The default β1 makes the double pole
// z0 = (1 + c)/2 (g = (1 − c)²/4, critically damped: no overshoot); both impulse responses to e2
// are then non-negative, and after the transient (∝ k·z0^k)
//   |T − T̂| ≤ 4/(1 − c)·max|T_{k+1} − T_k| + max|w_k|/(Ts·L/J)                      (the bound)
// torque_error_bound() evaluates it; tests/test_observe.cpp checks it on a PID-controlled run.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cats/control/controller.hpp"
#include "cats/control/dobapc.hpp"
#include "cats/sim/sampling.hpp"
#include "cats/sim/sink.hpp"

namespace cats {

struct Scenario;

// The virtual torque sensor's gains. Model and bounds are dobapc's (its [dobapc] section).
struct TorqueObserverParams {
  double alpha = 2000.0;                       // 1/s, eq. (9)
  double beta1 = 0.0;  // eq. (11); 0: critically damped for the period (critical_beta1): our assumption, not Table 2's
  double beta2 = 0.0;                          // eq. (11), B̂'s adaptation
  double t_min_nm = -1e300, t_max_nm = 1e300;  // eq. (12)
  ReducedParams model;
};

// The β1 that puts both poles at z0 = (1 + e^{−αTs})/2: α(1 − c)/(4·(L/J)²·Ts).
[[nodiscard]] double critical_beta1(const ReducedParams& model, double alpha, double period_s) noexcept;

class TorqueObserver {
 public:
  static constexpr std::array<std::string_view, 3> kStateNames{"observer_v_hat_mps", "observer_t_hat_nm",
                                                               "observer_b_hat_n_m_s"};
  // Throws std::invalid_argument for a non-positive period or α, or negative β.
  TorqueObserver(TorqueObserverParams p, double period_s);
  // x̂2 = v of the first sample (our choice: no start-up transient in x̃2), T̂ = B̂ = 0 clamped.
  void initial_state(std::span<double, 3> xo, const Measurement& first) const noexcept;
  void advance(std::span<double, 3> xo, const Measurement& y) const noexcept;
  [[nodiscard]] const TorqueObserverParams& params() const noexcept { return p_; }
  [[nodiscard]] double period_s() const noexcept { return ts_; }
  // c = e^{−αTs}
  [[nodiscard]] double decay() const noexcept { return c_; }

 private:
  TorqueObserverParams p_;
  double ts_, c_, phi_, a_, k_;
};

// The bound above for a recorded run: max over k of the terms, from the true torque T_k and
// w_k (which needs the observer's B̂_k). t_s, x2, x3, load and b_hat are samples at the period.
[[nodiscard]] double torque_error_bound(const TorqueObserver& observer, std::span<const double> v_mps,
                                        std::span<const double> p1_pa, std::span<const double> load_torque_nm,
                                        std::span<const double> b_hat_n_m_s, std::size_t first, std::size_t last);

// One sample of a machine: what its sensors read and what its own controller applied.
struct MachineSample {
  double t_s = 0.0;
  Measurement y;     // y.v_mps NaN: not measured (derived from x)
  double u_v = 0.0;  // the machine controller's command
};

// A controller and the virtual torque sensor in shadow: each step() takes a sample, writes one row
// (shadow_columns()) and advances both memories. Nothing is ever applied. step() allocates nothing.
class ShadowRunner {
 public:
  // controller: a registered name; scenario must outlive the runner (its reference). derive_velocity: v is the filtered
  // difference of x (sampling.hpp, the scenario's sensors.velocity_filter_time_constant_s), as a sampled loop with
  // velocity_source = "differentiated" does. Throws ScenarioError / std::invalid_argument.
  ShadowRunner(const Scenario& scenario, const std::string& controller, double period_s, bool derive_velocity,
               bool with_load);
  [[nodiscard]] std::span<const std::string> columns() const noexcept { return columns_; }
  // The row of this sample (before the memories advance), into out (columns().size()).
  // load_torque_nm is logged when with_load; resampled marks an interpolated sample.
  double step(const MachineSample& s, double load_torque_nm, bool resampled, std::span<double> out) noexcept;
  [[nodiscard]] const Controller& controller() const noexcept { return *controller_; }
  [[nodiscard]] const TorqueObserver& observer() const noexcept { return observer_; }
  [[nodiscard]] double period_s() const noexcept { return ts_; }
  // Column indices of what the live shadow writes back and the statistics read.
  std::size_t col_u_shadow = 0, col_t_hat = 0, col_b_hat = 0, col_v_hat = 0, col_v = 0;

 private:
  std::unique_ptr<Controller> controller_;
  const Signal* reference_;
  TorqueObserver observer_;
  double ts_, limit_v_;
  bool derive_velocity_, with_load_;
  FilteredDifference diff_;
  DifferentiatorMemory diff_memory_;
  std::vector<std::string> columns_;
  std::vector<double> xc_, xc_next_;
  std::array<double, 3> xo_{};
  std::vector<double> signals_;
  bool started_ = false;
};

// A log as read: rows in file order (lines from 1), before any conditioning.
struct MachineLog {
  std::filesystem::path file;
  std::vector<double> t_s, x_m, v_mps, p1_pa, p2_pa, u_v, load_torque_nm;  // v, load empty when absent
  std::vector<std::size_t> lines;
};

// Reads t_s, x_m, p1_pa, p2_pa, u_v (required) and v_mps, load_torque_nm (optional) of a CSV.
// A cell that is empty, "nan", "NaN" or "NA" is read as NaN (a missing value, see condition_log);
// any other non-number is an error naming file:line and column. Throws ScenarioError.
[[nodiscard]] MachineLog read_machine_log(const std::filesystem::path& file);

struct LogConditioning {
  double max_gap_samples = 10.0;  // a longer gap between usable rows is an error
};

// The log on a uniform grid (docs/observe.md): the period is the median step, rounded to 6
// significant digits when within 1e-9 of that; rows within 1% of a period of a grid instant are
// taken as they are; other instants are linearly interpolated (u: held from the row before) and
// marked resampled. A row repeating the previous time with the same values is dropped, with
// different values it is an error; a time going back is an error; a row with a missing value
// (NaN) is dropped. Every drop is a warning naming the line; an error names file:line.
struct ConditionedLog {
  double period_s = 0.0;
  std::vector<MachineSample> samples;
  std::vector<double> load_torque_nm;  // empty when the log has none
  std::vector<unsigned char> resampled;
  std::vector<std::string> warnings;
  std::size_t rows_read = 0, duplicates_dropped = 0, missing_dropped = 0, resampled_count = 0;
  bool velocity_derived = false;
};
[[nodiscard]] ConditionedLog condition_log(const MachineLog& log, const LogConditioning& settings = {});

// Statistics of a replay (observe.json).
struct ObserveStats {
  std::size_t samples = 0;
  double period_s = 0.0;
  double rms_u_v = 0.0, rms_u_shadow_v = 0.0, rms_u_difference_v = 0.0, max_abs_u_difference_v = 0.0;
  double correlation_u = 0.0;  // Pearson's r of u and u_shadow (NaN if either is constant)
  bool has_load = false;
  // From sample round(settle_s/Ts) on (0.3 s after the first): the sensor's and (dobapc) the shadow's T̂ − T.
  double settle_s = 0.3;
  double rms_torque_error_nm = 0.0, max_abs_torque_error_nm = 0.0, rms_load_torque_nm = 0.0;
  double torque_error_bound_nm = 0.0;  // the bound above over the same samples
  double rms_shadow_torque_error_nm = 0.0, max_abs_shadow_torque_error_nm = 0.0;  // NaN without a T̂ state
};

// Runs the log through runner (built for log.period_s) into sink and returns the statistics.
[[nodiscard]] ObserveStats observe_log(const ConditionedLog& log, ShadowRunner& runner, RowSink& sink);

}  // namespace cats
