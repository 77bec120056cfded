#include "cats/sim/sampling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "cats/sim/faults.hpp"

namespace cats {

bool SamplingEffects::any() const noexcept {
  const SensorSettings& s = sensors;
  return s.displacement_resolution_m > 0.0 || s.displacement_noise_m > 0.0 || s.velocity_noise_mps > 0.0 ||
         s.pressure_adc_bits > 0 || s.pressure_noise_pa > 0.0 || s.velocity_source != VelocitySource::measured ||
         dac_bits > 0 || delay_samples > 0.0;
}

double quantise(double v, double lsb) noexcept { return lsb > 0.0 ? lsb * std::nearbyint(v / lsb) : v; }

double adc(double v, int bits, double lo, double hi) noexcept {
  if (bits <= 0) return v;
  const double top = std::ldexp(1.0, bits) - 1.0;  // largest code
  const double lsb = (hi - lo) / top;
  const double code = std::clamp(std::nearbyint((v - lo) / lsb), 0.0, top);
  return lo + code * lsb;
}

double dac(double u_v, int bits, double limit_v) noexcept {
  if (bits <= 0) return u_v;
  const double half = std::ldexp(1.0, bits - 1);  // 2^(bits−1)
  const double lsb = limit_v / half;
  const double code = std::clamp(std::nearbyint(u_v / lsb), -half, half - 1.0);
  return code * lsb;
}

double GaussianNoise::next() noexcept {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Two uniforms on (0, 1] from the top 53 bits; u1 > 0 keeps the logarithm finite.
  constexpr double scale = 1.0 / 9007199254740992.0;  // 2^-53
  const double u1 = (static_cast<double>(engine_() >> 11) + 1.0) * scale;
  const double u2 = static_cast<double>(engine_() >> 11) * scale;
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * std::numbers::pi * u2;
  spare_ = radius * std::sin(angle);
  has_spare_ = true;
  return radius * std::cos(angle);
}

double FilteredDifference::update(DifferentiatorMemory& memory, double x_m) const noexcept {
  if (!memory.primed) {
    memory.primed = true;
    memory.w_m = x_m;
    return 0.0;
  }
  const double v = (x_m - memory.w_m) / (tau_ + ts_);
  memory.w_m = x_m - tau_ * v;
  return v;
}

SensorChain::SensorChain(const SensorSettings& settings, double period_s) noexcept
    : s_(settings), diff_(settings.velocity_filter_time_constant_s, period_s) {}

Measurement SensorChain::sample(SensorMemory& memory, const Measurement& truth, FaultRuntime* faults) const noexcept {
  GaussianNoise& noise = memory.noise;
  const double nx = noise.next(), nv = noise.next(), n1 = noise.next(), n2 = noise.next();
  Measurement y = truth;
  y.x_m = quantise(truth.x_m + s_.displacement_noise_m * nx, s_.displacement_resolution_m);
  y.v_mps = truth.v_mps + s_.velocity_noise_mps * nv;
  const double lo = s_.pressure_range_min_pa, hi = s_.pressure_range_max_pa;
  y.p1_pa = adc(truth.p1_pa + s_.pressure_noise_pa * n1, s_.pressure_adc_bits, lo, hi);
  y.p2_pa = adc(truth.p2_pa + s_.pressure_noise_pa * n2, s_.pressure_adc_bits, lo, hi);
  const bool differentiated = s_.velocity_source == VelocitySource::differentiated;
  if (faults != nullptr) faults->sense_sample(truth.t_s, y, true, !differentiated);
  if (differentiated) y.v_mps = diff_.update(memory.differentiator, y.x_m);
  if (faults != nullptr) {
    if (differentiated) faults->sense_sample(truth.t_s, y, false, true);
    faults->end_sample();
  }
  return y;
}

DelayLine::DelayLine(double delay_samples)
    : slots_(static_cast<std::size_t>(std::ceil(std::max(delay_samples, 0.0))) + 2) {}

void DelayLine::push(double apply_at_s, double u_v) noexcept {
  // Full only if the caller pushes faster than once per sample, which the simulator never does;
  // the oldest command is then dropped rather than allocating.
  if (count_ == slots_.size()) (void)pop();
  slots_[(head_ + count_) % slots_.size()] = {apply_at_s, u_v};
  ++count_;
}

double DelayLine::pop() noexcept {
  const double u = slots_[head_].u_v;
  head_ = (head_ + 1) % slots_.size();
  --count_;
  return u;
}

SampledIo::SampledIo(const SamplingEffects& effects, double period_s, double command_limit_v)
    : sensors_(effects.sensors, period_s),
      effects_(effects),
      delay_s_(effects.delay_samples * period_s),
      limit_v_(command_limit_v) {}

SampledLoopState SampledIo::initial_state() const {
  return SampledLoopState{0.0, DelayLine(effects_.delay_samples), SensorMemory{GaussianNoise(effects_.seed), {}}, SafetyState{}};
}

void SampledIo::submit(SampledLoopState& state, double t_s, double u_limited_v) const noexcept {
  state.pending.push(t_s + delay_s_, dac(u_limited_v, effects_.dac_bits, limit_v_));
}

bool SampledIo::apply_due(SampledLoopState& state, double t_s) const noexcept {
  bool any = false;
  while (!state.pending.empty() && state.pending.front_time_s() <= t_s) {
    state.held_u_v = state.pending.pop();
    any = true;
  }
  return any;
}

double SampledIo::next_due_s(const SampledLoopState& state) noexcept {
  return state.pending.empty() ? std::numeric_limits<double>::infinity() : state.pending.front_time_s();
}

}  // namespace cats
