#pragma once
// Scalar time signals with analytic derivatives: load forces and position references.
//
// A Signal is immutable once built and evaluates without allocating. Each kind returns the
// value and its first three time derivatives (a controller tracking x_d needs x_d, dx_d/dt,
// d2x_d/dt2 and d3x_d/dt3). At a kink or jump the one-sided derivative from the right is
// returned; distributional parts (the impulse of a step) are dropped.
#include <string>
#include <variant>
#include <vector>

namespace cats {

struct SignalValue {
  double value = 0.0;
  double d1 = 0.0;  // first time derivative, per s
  double d2 = 0.0;  // per s²
  double d3 = 0.0;  // per s³
};

class Signal {
 public:
  struct Constant {
    double value;
  };
  // eq. (28): F = (2 − 2cos πt)·1e5 N for t < 1 s, else (7 − 3 sin 0.5πt)·1e5 N.
  struct PaperLoad {};
  struct Step {
    double initial, final, time_s;
  };
  // initial until start_s, then slope until end_s, then held.
  struct Ramp {
    double initial, slope_per_s, start_s, end_s;
  };
  struct Sine {
    double offset, amplitude, frequency_hz, phase_rad;
  };
  // Piecewise linear through (time_s[i], value[i]); held constant outside the table.
  struct Table {
    std::vector<double> time_s, value;
  };
  using Kind = std::variant<Constant, PaperLoad, Step, Ramp, Sine, Table>;

  Signal() : kind_(Constant{0.0}) {}
  explicit Signal(Kind kind) : kind_(std::move(kind)) {}

  static Signal constant(double value) { return Signal(Constant{value}); }
  static Signal paper_load() { return Signal(PaperLoad{}); }

  // The value and its derivatives up to `order` (0–3); the higher ones are returned as 0 and not
  // computed (the paper load's derivatives cost a sine and a cosine that a plant never uses).
  [[nodiscard]] SignalValue eval(double t_s, int order = 3) const noexcept;
  [[nodiscard]] double value(double t_s) const noexcept { return eval(t_s, 0).value; }
  [[nodiscard]] const Kind& kind() const noexcept { return kind_; }
  // Short human-readable description, e.g. "sine(offset=0, amplitude=1e-3, 0.5 Hz)".
  [[nodiscard]] std::string describe() const;

 private:
  Kind kind_;
};

}  // namespace cats
