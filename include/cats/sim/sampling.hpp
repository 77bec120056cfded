#pragma once
// What lies between a sampled controller and the plant on a real machine (docs/sampling.md):
//   sensors   y_k = Q(y(t_k) + n_k)    noise n_k ~ N(0, σ²) from a seeded generator, then
//                                      quantisation Q (displacement resolution, pressure ADC);
//             optionally the velocity v_k is not measured but differentiated from x_k:
//             v_k = (x_k − w_{k−1})/(τ + Ts),  w_k = x_k − τ·v_k    (backward-Euler of s/(τs+1))
//   actuator  u applied = DAC(limit(u_k)) at t_k + d·Ts           (computation delay d samples)
// Every effect is off by default; with all off the sampled loop is the ideal one of eq. (29) /
// eq. (24) evaluated at the sample instants. Nothing here allocates after construction.
#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "cats/plant/plant.hpp"
#include "cats/sim/safety.hpp"

namespace cats {

class FaultRuntime;

enum class VelocitySource {
  measured,        // the velocity sensor (ideal plus noise)
  differentiated,  // filtered backward difference of the (quantised) displacement
};

struct SensorSettings {
  double displacement_resolution_m = 0.0;  // LSB of the displacement encoder; 0: ideal
  double displacement_noise_m = 0.0;       // standard deviation of additive white noise
  double velocity_noise_mps = 0.0;         // only with VelocitySource::measured
  int pressure_adc_bits = 0;               // 0: ideal pressure transducers
  double pressure_range_min_pa = 0.0;      // ADC span [min, max]; values outside saturate
  double pressure_range_max_pa = 4e7;      // 400 bar, a common transducer range (our assumption)
  double pressure_noise_pa = 0.0;
  VelocitySource velocity_source = VelocitySource::measured;
  double velocity_filter_time_constant_s = 0.0;  // τ of the differentiator; 0: pure difference
};

struct SamplingEffects {
  SensorSettings sensors;
  int dac_bits = 0;             // valve command DAC over ±command_limit_v; 0: ideal
  double delay_samples = 0.0;   // d ≥ 0: the command computed at t_k is applied at t_k + d·Ts
  std::uint64_t seed = 1;       // the noise generator's seed (scenario.seed)

  [[nodiscard]] bool any() const noexcept;
};

// Mid-tread uniform quantiser: lsb·round(v/lsb). lsb ≤ 0 leaves v as it is.
[[nodiscard]] double quantise(double v, double lsb) noexcept;

// Unipolar ADC of `bits` over [lo, hi]: 2^bits codes, lsb = (hi − lo)/(2^bits − 1), so that both
// ends are codes; out-of-range inputs saturate at lo or hi. bits ≤ 0 leaves v as it is.
[[nodiscard]] double adc(double v, int bits, double lo, double hi) noexcept;

// Bipolar two's-complement DAC of `bits` over ±limit: codes −2^(bits−1) … 2^(bits−1) − 1,
// lsb = limit/2^(bits−1); so +limit itself maps to limit − lsb. bits ≤ 0 leaves u as it is.
[[nodiscard]] double dac(double u_v, int bits, double limit_v) noexcept;

// Standard normal deviates from std::mt19937_64 (whose output sequence the C++ standard fixes)
// by the Box–Muller transform written out here, because std::normal_distribution may differ
// between standard libraries: the same seed gives the same noise on every platform.
class GaussianNoise {
 public:
  explicit GaussianNoise(std::uint64_t seed) : engine_(seed) {}
  [[nodiscard]] double next() noexcept;

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// The discrete differentiator's memory: w (m), and whether the first sample has set it.
struct DifferentiatorMemory {
  double w_m = 0.0;
  bool primed = false;
};

// The discrete differentiator above; its memory is the caller's.
class FilteredDifference {
 public:
  FilteredDifference(double time_constant_s, double period_s) noexcept : tau_(time_constant_s), ts_(period_s) {}
  // Velocity estimate (m/s) at the sample with position x_m; the first call primes w = x and
  // returns 0 (the machine starts at rest: our assumption).
  [[nodiscard]] double update(DifferentiatorMemory& memory, double x_m) const noexcept;

 private:
  double tau_, ts_;
};

// The sensors' memory between samples: the noise generator and the differentiator.
struct SensorMemory {
  GaussianNoise noise;
  DifferentiatorMemory differentiator;
};

// The sensor chain at the sample instants: noise (always four draws per sample, in the order
// x, v, p1, p2, so that the streams do not shift when one σ changes), then quantisation, then the
// differentiator if the velocity is not measured.
class SensorChain {
 public:
  SensorChain(const SensorSettings& settings, double period_s) noexcept;
  // faults (may be null): the sensor faults (faults.hpp), applied to the read values, before the
  // differentiator for x (so that a faulty x reaches a differentiated v) and after it for v.
  [[nodiscard]] Measurement sample(SensorMemory& memory, const Measurement& truth,
                                   FaultRuntime* faults = nullptr) const noexcept;

 private:
  SensorSettings s_;
  FilteredDifference diff_;
};

// Commands waiting for their application time, first in first out. Capacity is fixed at
// construction (⌈d⌉ + 2 commands can be in flight); push never allocates.
class DelayLine {
 public:
  explicit DelayLine(double delay_samples);
  void push(double apply_at_s, double u_v) noexcept;
  [[nodiscard]] bool empty() const noexcept { return count_ == 0; }
  [[nodiscard]] double front_time_s() const noexcept { return slots_[head_].t_s; }
  [[nodiscard]] double pop() noexcept;

 private:
  struct Slot {
    double t_s, u_v;
  };
  std::vector<Slot> slots_;
  std::size_t head_ = 0, count_ = 0;
};

// Everything a sampled loop remembers outside the plant and the controller memory, as one value
// the simulator owns: the command the valve holds, the commands computed but not yet applied, and
// the sensors' memory. The continuous loop (ClosedLoop::rhs, the linearisation) sees none of it.
struct SampledLoopState {
  double held_u_v = 0.0;  // the command the valve receives until the next application (V)
  DelayLine pending;      // (application time, DAC(u)) in order
  SensorMemory sensors;
  SafetyState safety;     // the safety net's memory ([safety], safety.hpp); unused when it is off
};

// What a sampled loop puts between plant and controller, as rules on a SampledLoopState: sense()
// at each sample, submit() the limited command, then apply_due() every command due by now.
class SampledIo {
 public:
  SampledIo(const SamplingEffects& effects, double period_s, double command_limit_v);
  // The state at t = 0: nothing held (0 V) or queued, the noise generator seeded, the
  // differentiator unprimed.
  [[nodiscard]] SampledLoopState initial_state() const;
  // faults: the run's faults (faults.hpp), or null.
  [[nodiscard]] Measurement sense(SampledLoopState& state, const Measurement& truth,
                                  FaultRuntime* faults = nullptr) const noexcept {
    return sensors_.sample(state.sensors, truth, faults);
  }
  // Queues DAC(u_v) for t_s + d·Ts.
  void submit(SampledLoopState& state, double t_s, double u_limited_v) const noexcept;
  // Moves every command due by t_s into held_u_v (the last one wins); true if any was.
  bool apply_due(SampledLoopState& state, double t_s) const noexcept;
  // The next application instant, or +∞ when nothing is waiting.
  [[nodiscard]] static double next_due_s(const SampledLoopState& state) noexcept;

 private:
  SensorChain sensors_;
  SamplingEffects effects_;
  double delay_s_;
  double limit_v_;
};

}  // namespace cats
