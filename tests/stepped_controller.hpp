#pragma once
// A test-only Controller that runs a cats_embedded controller through its step API (init once,
// then one step per sample, its memory its own): the call sequence of a target. The simulator
// logs the memory the step leaves (its memory function) as the controller's state, so that a
// run with it and a run with cats' own controller can be compared row by row, to the bit.
#include <cmath>
#include <cstring>
#include <limits>
#include <span>
#include <string_view>
#include <type_traits>
#include <vector>

#include "cats/control/controller.hpp"
#include "cats/sim/sink.hpp"
#include "cats_embedded/cats_embedded.h"

namespace cats::test {

// R: the law's scalar type (double: the _d API, float: the _f one).
template <class C, class R = double>
class SteppedController final : public Controller {
 public:
  using M = std::conditional_t<std::is_same_v<R, float>, cats_measurement_f, cats_measurement_d>;
  using Ref = std::conditional_t<std::is_same_v<R, float>, cats_reference_f, cats_reference_d>;
  using Step = R (*)(C*, const M*, const Ref*);
  using Memory = void (*)(const C*, R*);

  // like: cats' controller of the same law (names, sizes, validation); c: an initialised C
  // controller; memory writes its memory in like's state order.
  SteppedController(const Controller& like, const C& c, Step step, Memory memory)
      : like_(like), c_(c), step_(step), memory_(memory) {}

  [[nodiscard]] std::string_view name() const noexcept override { return "stepped"; }
  [[nodiscard]] std::size_t state_size() const noexcept override { return like_.state_size(); }
  [[nodiscard]] std::span<const std::string_view> state_names() const noexcept override { return like_.state_names(); }
  void initial_state(std::span<double> xc) const noexcept override { read_memory(xc); }
  void state_scale(std::span<double> scale) const noexcept override { like_.state_scale(scale); }
  [[nodiscard]] int reference_derivatives() const noexcept override { return like_.reference_derivatives(); }
  [[nodiscard]] std::vector<ParamProblem> validate(const ValidationContext& loop) const override { return like_.validate(loop); }
  // Sampled mode only.
  [[nodiscard]] double command(std::span<const double>, const Measurement&, const Reference&) const noexcept override {
    return std::numeric_limits<double>::quiet_NaN();
  }
  void derivative(std::span<const double>, const Measurement&, const Reference&, double,
                  std::span<double> dxc) const noexcept override {
    for (double& d : dxc) d = std::numeric_limits<double>::quiet_NaN();
  }
  double sampled_command_and_advance(std::span<const double> /*xc*/, const Measurement& y, const Reference& r,
                                     double /*limit_v*/, double /*period_s*/, std::span<double> xc_next) const noexcept override {
    const M ym{static_cast<R>(y.x_m), static_cast<R>(y.v_mps), static_cast<R>(y.p1_pa), static_cast<R>(y.p2_pa)};
    const Ref rr{static_cast<R>(r.x_m), static_cast<R>(r.v_mps), static_cast<R>(r.a_mps2), static_cast<R>(r.j_mps3)};
    const R u = step_(&c_, &ym, &rr);
    read_memory(xc_next);
    return static_cast<double>(u);
  }
  [[nodiscard]] const C& embedded() const noexcept { return c_; }

 private:
  void read_memory(std::span<double> xc) const noexcept {
    R m[kMaxControllerStates] = {};
    memory_(&c_, m);
    for (std::size_t i = 0; i < xc.size(); ++i) xc[i] = static_cast<double>(m[i]);
  }

  const Controller& like_;
  mutable C c_;
  Step step_;
  Memory memory_;
};

// The first column of a that b has too, at the first row where the two differ in any bit
// (NaN equal to NaN); "" when every common column is identical and the row counts match.
inline std::string first_difference(const Trajectory& a, const Trajectory& b) {
  if (a.rows() != b.rows()) return "rows " + std::to_string(a.rows()) + " vs " + std::to_string(b.rows());
  for (std::size_t row = 0; row < a.rows(); ++row) {
    for (std::size_t i = 0; i < a.columns.size(); ++i) {
      if (!b.has_column(a.columns[i])) continue;
      const double x = a.at(row, i), y = b.at(row, b.column(a.columns[i]));
      if (std::memcmp(&x, &y, sizeof x) != 0 && !(std::isnan(x) && std::isnan(y))) {
        return a.columns[i] + " at row " + std::to_string(row);
      }
    }
  }
  return "";
}

}  // namespace cats::test
