#include "cats/sim/faults.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "cats/sim/closed_loop.hpp"

namespace cats {

std::string_view fault_kind_name(FaultKind kind) noexcept {
  switch (kind) {
    case FaultKind::stuck: return "stuck";
    case FaultKind::bias: return "bias";
    case FaultKind::drift: return "drift";
    case FaultKind::gain: return "gain";
    case FaultKind::dropout: return "dropout";
    case FaultKind::noise_burst: return "noise_burst";
    case FaultKind::spikes: return "spikes";
    case FaultKind::stuck_spool: return "stuck_spool";
    case FaultKind::null_shift: return "null_shift";
    case FaultKind::dead_zone: return "dead_zone";
    case FaultKind::gain_loss: return "gain_loss";
    case FaultKind::broken_wire: return "broken_wire";
    case FaultKind::spool_bandwidth: return "spool_bandwidth";
    case FaultKind::supply_sag: return "supply_sag";
    case FaultKind::leakage: return "leakage";
    case FaultKind::air: return "air";
    case FaultKind::relief_stuck: return "relief_stuck";
    case FaultKind::load_step: return "load_step";
    case FaultKind::impacts: return "impacts";
  }
  return "?";
}

std::string_view fault_target_name(FaultTarget target) noexcept {
  switch (target) {
    case FaultTarget::x: return "x";
    case FaultTarget::v: return "v";
    case FaultTarget::p1: return "p1";
    case FaultTarget::p2: return "p2";
    case FaultTarget::valve: return "valve";
    case FaultTarget::plant: return "plant";
    case FaultTarget::load: return "load";
  }
  return "?";
}

std::string_view fault_target_unit(FaultTarget target) noexcept {
  switch (target) {
    case FaultTarget::x: return "m";
    case FaultTarget::v: return "mps";
    case FaultTarget::p1:
    case FaultTarget::p2: return "pa";
    case FaultTarget::valve: return "v";
    case FaultTarget::plant: return "pa";
    case FaultTarget::load: return "nm";
  }
  return "?";
}

bool is_valve_fault(FaultKind kind) noexcept { return kind >= FaultKind::stuck_spool && kind <= FaultKind::broken_wire; }

bool is_sensor_fault(FaultKind kind) noexcept { return kind < FaultKind::stuck_spool; }

FaultTarget fixed_target(FaultKind kind) noexcept {
  if (kind <= FaultKind::spool_bandwidth) return is_sensor_fault(kind) ? FaultTarget::x : FaultTarget::valve;
  return kind >= FaultKind::load_step ? FaultTarget::load : FaultTarget::plant;
}

unsigned plant_condition_bit(FaultKind kind) noexcept {
  switch (kind) {
    case FaultKind::spool_bandwidth: return kConditionSpoolBandwidth;
    case FaultKind::supply_sag: return kConditionSupply;
    case FaultKind::leakage: return kConditionLeakage;
    case FaultKind::air: return kConditionAir;
    case FaultKind::relief_stuck: return kConditionRelief;
    case FaultKind::load_step:
    case FaultKind::impacts: return kConditionLoad;
    default: return 0;
  }
}

namespace {
// What a plant lacks when it cannot take a plant-side fault, and where the physics is.
std::string_view missing_physics(unsigned bit) noexcept {
  switch (bit) {
    case kConditionAir: return "has no entrained-air model (model = \"rig\" with [rig.oil] ideal = false has)";
    case kConditionRelief:
      return "has no passive-side relief valve (model = \"rig\" with [rig.circuit] ideal = false has)";
    case kConditionSpoolBandwidth:
      return "has no spool dynamics (model = \"rig\" with [rig.servo_valve] ideal = false has)";
    default: return "does not represent it";
  }
}
}  // namespace

bool needs_samples(FaultKind kind) noexcept {
  return kind == FaultKind::dropout || kind == FaultKind::noise_burst || kind == FaultKind::spikes;
}

std::string fault_problem(std::span<const Fault> faults, const FaultSetting& setting) {
  const ControlMode mode = setting.mode;
  const std::string_view plant_model = setting.plant_model;
  if (faults.size() > kMaxFaults) return fmt::format("expected at most {} faults, got {}", kMaxFaults, faults.size());
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const Fault& f = faults[i];
    const std::string plant = plant_model.empty() ? std::string() : fmt::format(", plant \"{}\"", plant_model);
    const std::string name = fmt::format("fault {} ({} on {}{})", i, fault_kind_name(f.kind), fault_target_name(f.target), plant);
    if (is_sensor_fault(f.kind) ? f.target > FaultTarget::p2 : f.target != fixed_target(f.kind)) {
      return fmt::format("{}: expected target = x, v, p1 or p2 for a sensor fault, \"valve\" for a valve fault, \"plant\" for "
                         "a hydraulic fault and \"load\" for a load fault",
                         name);
    }
    if (!(f.start_s >= 0.0) || !std::isfinite(f.start_s)) return fmt::format("{}: expected start_s >= 0, got {}", name, f.start_s);
    if (!(f.end_s > f.start_s)) return fmt::format("{}: expected end_s > start_s = {}, got {}", name, f.start_s, f.end_s);
    if (needs_samples(f.kind) && mode != ControlMode::sampled) {
      return fmt::format("{}: needs control.mode = \"sampled\": it draws once per sample, and a continuous loop has no "
                         "samples (its integrator needs a right-hand side that is smooth between breakpoints)",
                         name);
    }
    // Both plants have the four sensors and the valve's command input; the plant-side faults
    // are where a plant may lack the physics.
    if (const unsigned bit = plant_condition_bit(f.kind); bit != 0 && (setting.plant_conditions & bit) == 0) {
      return fmt::format("{}: \"{}\" cannot run on {}: it {}", name, fault_kind_name(f.kind),
                         plant_model.empty() ? std::string("this plant") : fmt::format("the plant \"{}\"", plant_model),
                         missing_physics(bit));
    }
    if (f.kind == FaultKind::impacts) {
      const double active_s = std::min(f.end_s, setting.duration_s) - f.start_s;
      if (!std::isfinite(active_s)) return fmt::format("{}: expected an end_s, duration_s or a finite run for impacts", name);
      if (!(f.rate_hz * std::max(active_s, 0.0) <= kMaxExpectedImpacts)) {
        return fmt::format("{}: expected rate_hz × active time <= {:g} impacts, got {} Hz × {} s = {:g}", name, kMaxExpectedImpacts,
                           f.rate_hz, active_s, f.rate_hz * active_s);
      }
    }
  }
  return {};
}

namespace {
constexpr std::uint64_t splitmix(std::uint64_t z) noexcept {
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double& channel(Measurement& y, FaultTarget target) noexcept {
  switch (target) {
    case FaultTarget::x: return y.x_m;
    case FaultTarget::v: return y.v_mps;
    case FaultTarget::p1: return y.p1_pa;
    default: return y.p2_pa;
  }
}

// Standard normal from two counter-based uniforms (Box–Muller), u1 in (0, 1].
double fault_normal(std::uint64_t seed, std::uint64_t fault, std::uint64_t sample) noexcept {
  const double u1 = 1.0 - fault_uniform(seed, fault, sample, 1);
  const double u2 = fault_uniform(seed, fault, sample, 2);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}
}  // namespace

double fault_uniform(std::uint64_t seed, std::uint64_t fault, std::uint64_t sample, std::uint64_t stream) noexcept {
  const std::uint64_t h = splitmix(splitmix(splitmix(splitmix(seed) ^ fault) ^ sample) ^ stream);
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

FaultRuntime::FaultRuntime(std::vector<Fault> faults, std::uint64_t seed, double sample_period_s, double duration_s)
    : faults_(std::move(faults)), seed_(seed), ts_(sample_period_s), held_(faults_.size(), 0.0), captured_(faults_.size(), 0) {
  impacts_begin_.push_back(0);
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const Fault& f = faults_[i];
    changes_plant_ = changes_plant_ || plant_condition_bit(f.kind) != 0;
    if (f.kind == FaultKind::impacts && f.rate_hz > 0.0) {
      // Poisson arrivals: exponential gaps −ln(1 − U)/λ; |A| uniform on [min, max]; the sign
      // given, or ±1 with probability ½. Streams 10, 11, 12 of (seed, fault, impact index).
      const double until = std::min(f.end_s, duration_s);
      double t = f.start_s;
      for (std::uint64_t k = 0; impacts_.size() - impacts_begin_.back() < kMaxDrawnImpacts; ++k) {
        t -= std::log1p(-fault_uniform(seed_, i, k, 10)) / f.rate_hz;
        if (!(t < until)) break;
        const double a = f.amplitude_min_nm + (f.amplitude_max_nm - f.amplitude_min_nm) * fault_uniform(seed_, i, k, 11);
        const int sign = f.sign != 0 ? f.sign : fault_uniform(seed_, i, k, 12) < 0.5 ? -1 : 1;
        impacts_.push_back({t, sign * a});
      }
    }
    impacts_begin_.push_back(impacts_.size());
  }
}

std::span<const FaultRuntime::Impact> FaultRuntime::impacts(std::size_t i) const noexcept {
  return std::span<const Impact>(impacts_).subspan(impacts_begin_[i], impacts_begin_[i + 1] - impacts_begin_[i]);
}

std::vector<double> FaultRuntime::breakpoints_s() const {
  std::vector<double> out;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const Fault& f = faults_[i];
    if (f.start_s > 0.0) out.push_back(f.start_s);
    if (std::isfinite(f.end_s)) out.push_back(f.end_s);
    if (f.kind == FaultKind::supply_sag && f.ramp_s > 0.0 && f.start_s + f.ramp_s < f.end_s) out.push_back(f.start_s + f.ramp_s);
    for (const Impact& p : impacts(i)) {
      out.push_back(p.start_s);
      if (p.start_s + f.width_s < f.end_s) out.push_back(p.start_s + f.width_s);
    }
  }
  return out;
}

double FaultRuntime::impact_torque_nm(std::size_t i, double t_s) const noexcept {
  const std::span<const Impact> pulses = impacts(i);
  const double w = faults_[i].width_s;
  // The pulses started by t, latest first, back to the first that has ended before t.
  auto it = std::upper_bound(pulses.begin(), pulses.end(), t_s, [](double t, const Impact& p) { return t < p.start_s; });
  double sum = 0.0;
  while (it != pulses.begin()) {
    --it;
    const double dt = t_s - it->start_s;
    if (dt > w) break;
    sum += it->amplitude_nm * std::sin(std::numbers::pi * dt / w);
  }
  return sum;
}

PlantCondition FaultRuntime::condition(double t_s) const noexcept {
  PlantCondition c;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (!(mask_ >> i & 1U)) continue;
    const Fault& f = faults_[i];
    switch (f.kind) {
      case FaultKind::spool_bandwidth: c.spool_bandwidth_factor *= f.value; break;
      case FaultKind::supply_sag:
        c.supply_target_pa = f.value;
        c.supply_weight = f.ramp_s > 0.0 ? std::clamp((t_s - f.start_s) / f.ramp_s, 0.0, 1.0) : 1.0;
        break;
      case FaultKind::leakage: c.leakage_factor *= f.value; break;
      case FaultKind::air: c.air_fraction = f.value; break;
      case FaultKind::relief_stuck: c.relief = f.relief_open ? ReliefState::stuck_open : ReliefState::stuck_closed; break;
      case FaultKind::load_step: c.extra_load_torque_nm += f.value; break;
      case FaultKind::impacts: c.extra_load_torque_nm += impact_torque_nm(i, t_s); break;
      default: break;
    }
  }
  return c;
}

double FaultRuntime::apply_continuous(std::size_t i, double t_s, double in) const noexcept {
  const Fault& f = faults_[i];
  switch (f.kind) {
    case FaultKind::stuck:
    case FaultKind::stuck_spool: return held_[i];
    case FaultKind::bias:
    case FaultKind::null_shift: return in + f.value;
    case FaultKind::drift: return in + f.value * (t_s - f.start_s);
    case FaultKind::gain:
    case FaultKind::gain_loss: return in * f.value;
    case FaultKind::dead_zone: return std::copysign(std::max(std::abs(in) - f.value, 0.0), in);
    case FaultKind::broken_wire: return f.value;
    default: return in;  // the random kinds: sampled mode only (fault_problem)
  }
}

void FaultRuntime::begin_instant(double t_s, double eps_s, const ClosedLoop& loop, std::span<const double> z,
                                 const double* held_u_v) noexcept {
  const bool continuous = held_u_v == nullptr;
  Measurement y = loop.plant().measure(t_s, loop.plant_part(z));
  auto update = [&](std::size_t i, double& running, bool apply) {
    const Fault& f = faults_[i];
    const bool active = f.start_s <= t_s + eps_s && t_s + eps_s < f.end_s;
    const std::uint64_t bit = std::uint64_t{1} << i;
    const bool was = (mask_ & bit) != 0;
    if (active && !was) {
      captured_[i] = 0;
      // Continuous sensors and the valve in either mode hold what reaches them at onset; a
      // sampled sensor holds its onset sample (sense_sample).
      if (f.kind == FaultKind::stuck_spool || (f.kind == FaultKind::stuck && continuous)) {
        held_[i] = running;
        captured_[i] = 1;
      }
    }
    mask_ = active ? (mask_ | bit) : (mask_ & ~bit);
    if (active && apply) running = apply_continuous(i, t_s, running);
  };
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (is_sensor_fault(faults_[i].kind)) update(i, channel(y, faults_[i].target), continuous);
  }
  // The command reaching the valve now, with the sensor faults just settled.
  double u = continuous ? loop.controller_command(t_s, z) : *held_u_v;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (is_valve_fault(faults_[i].kind)) update(i, u, true);
  }
  // Plant-side faults: only whether they are active (condition() reads the rest at each t).
  double unused = 0.0;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (plant_condition_bit(faults_[i].kind) != 0) update(i, unused, false);
  }
}

Measurement FaultRuntime::sensed(double t_s, const Measurement& y) const noexcept {
  Measurement out = y;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if ((mask_ >> i & 1U) && is_sensor_fault(faults_[i].kind)) {
      double& c = channel(out, faults_[i].target);
      c = apply_continuous(i, t_s, c);
    }
  }
  return out;
}

void FaultRuntime::sense_sample(double t_s, Measurement& y, bool x_p_channels, bool v_channel) noexcept {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const Fault& f = faults_[i];
    if (!is_sensor_fault(f.kind)) continue;
    if (f.target == FaultTarget::v ? !v_channel : !x_p_channels) continue;
    double& c = channel(y, f.target);
    if (!(mask_ >> i & 1U)) {
      if (f.kind == FaultKind::dropout) held_[i] = c;  // the last value delivered
      continue;
    }
    switch (f.kind) {
      case FaultKind::stuck:
        if (!captured_[i]) {
          held_[i] = c;
          captured_[i] = 1;
        }
        c = held_[i];
        break;
      case FaultKind::dropout:
        if (fault_uniform(seed_, i, sample_, 0) < f.probability) c = f.hold_last ? held_[i] : 0.0;
        held_[i] = c;
        break;
      case FaultKind::noise_burst: c += f.value * fault_normal(seed_, i, sample_); break;
      case FaultKind::spikes: {
        // At least one event of a Poisson process of rate λ within one period: 1 − e^(−λ·Ts).
        const double p = -std::expm1(-f.rate_hz * ts_);
        if (fault_uniform(seed_, i, sample_, 0) < p) c += fault_uniform(seed_, i, sample_, 3) < 0.5 ? -f.value : f.value;
        break;
      }
      default: c = apply_continuous(i, t_s, c); break;
    }
  }
}

double FaultRuntime::received(double u_v) const noexcept {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if ((mask_ >> i & 1U) && is_valve_fault(faults_[i].kind)) u_v = apply_continuous(i, 0.0, u_v);
  }
  return u_v;
}

FaultMetricsAccumulator::FaultMetricsAccumulator(std::span<const Fault> faults, double error_limit_m) : limit_m_(error_limit_m) {
  for (const Fault& f : faults) per_.push_back({f.start_s});
}

void FaultMetricsAccumulator::begin(std::span<const std::string> columns, std::size_t /*expected_rows*/) {
  t_col_ = column_index(columns, "t_s");
  e_col_ = column_index(columns, "error_m");
}

void FaultMetricsAccumulator::row(std::span<const double> v) noexcept {
  const double t = v[t_col_];
  const double e = std::abs(v[e_col_]);
  for (PerFault& p : per_) {
    // Rows within round-off of the onset count as after it (the onset is a breakpoint).
    if (!(t >= p.start_s - 1e-9 * std::max(1.0, p.start_s))) continue;
    if (!p.seen) {
      p.seen = true;
      p.max_abs_m = e;
      p.inside_since_s = e <= limit_m_ ? p.start_s : std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    p.max_abs_m = std::max(p.max_abs_m, e);
    if (!(e <= limit_m_)) {
      p.inside_since_s = std::numeric_limits<double>::quiet_NaN();
    } else if (std::isnan(p.inside_since_s)) {
      p.inside_since_s = t;
    }
  }
}

std::vector<std::pair<std::string, double>> FaultMetricsAccumulator::metrics() const {
  std::vector<std::pair<std::string, double>> out;
  for (std::size_t i = 0; i < per_.size(); ++i) {
    out.emplace_back(fmt::format("fault{}_max_abs_error_m", i), per_[i].max_abs_m);
    out.emplace_back(fmt::format("fault{}_recovery_s", i), per_[i].inside_since_s - per_[i].start_s);
  }
  return out;
}

}  // namespace cats
