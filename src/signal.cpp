#include "cats/signal.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

namespace cats {
namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
// C++20 deduces this for aggregates, but clang only from version 17.
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

// Only the derivatives up to `order` are computed (the others are 0): a load needs its value only.
SignalValue eval_paper(double t, int order) noexcept {
  constexpr double pi = std::numbers::pi;
  constexpr double scale = 1e5;  // N, eq. (28)
  if (t < 1.0) {
    const double c = std::cos(pi * t);
    if (order == 0) return {scale * (2.0 - 2.0 * c)};
    const double s = std::sin(pi * t);
    return {scale * (2.0 - 2.0 * c), scale * 2.0 * pi * s, scale * 2.0 * pi * pi * c, -scale * 2.0 * pi * pi * pi * s};
  }
  const double w = 0.5 * pi;
  const double s = std::sin(w * t);
  if (order == 0) return {scale * (7.0 - 3.0 * s)};
  const double c = std::cos(w * t);
  return {scale * (7.0 - 3.0 * s), -scale * 3.0 * w * c, scale * 3.0 * w * w * s, scale * 3.0 * w * w * w * c};
}

SignalValue truncated(SignalValue v, int order) noexcept {
  if (order < 3) v.d3 = 0.0;
  if (order < 2) v.d2 = 0.0;
  if (order < 1) v.d1 = 0.0;
  return v;
}

SignalValue eval_table(const Signal::Table& table, double t) noexcept {
  const auto& ts = table.time_s;
  const auto& vs = table.value;
  if (t <= ts.front()) return {vs.front()};
  if (t >= ts.back()) return {vs.back()};
  // First knot strictly after t; the segment [i-1, i] contains t.
  const auto it = std::upper_bound(ts.begin(), ts.end(), t);
  const auto i = static_cast<std::size_t>(it - ts.begin());
  const double slope = (vs[i] - vs[i - 1]) / (ts[i] - ts[i - 1]);
  return {vs[i - 1] + slope * (t - ts[i - 1]), slope};
}

}  // namespace

SignalValue Signal::eval(double t, int order) const noexcept {
  return std::visit(
      Overloaded{
          [](const Constant& c) { return SignalValue{c.value}; },
          [t, order](const PaperLoad&) { return eval_paper(t, order); },
          [t](const Step& s) { return SignalValue{t < s.time_s ? s.initial : s.final}; },
          [t, order](const Ramp& r) {
            if (t < r.start_s) return SignalValue{r.initial};
            if (t >= r.end_s) return SignalValue{r.initial + r.slope_per_s * (r.end_s - r.start_s)};
            return truncated({r.initial + r.slope_per_s * (t - r.start_s), r.slope_per_s}, order);
          },
          [t, order](const Sine& s) {
            const double w = 2.0 * std::numbers::pi * s.frequency_hz;
            const double ph = w * t + s.phase_rad;
            const double a = s.amplitude;
            const double sn = std::sin(ph);
            if (order == 0) return SignalValue{s.offset + a * sn};
            const double cs = std::cos(ph);
            return truncated({s.offset + a * sn, a * w * cs, -a * w * w * sn, -a * w * w * w * cs}, order);
          },
          [t, order](const Table& tab) { return truncated(eval_table(tab, t), order); },
      },
      kind_);
}

std::string Signal::describe() const {
  return std::visit(
      Overloaded{
          [](const Constant& c) { return fmt::format("constant {}", c.value); },
          [](const PaperLoad&) { return std::string("paper eq. (28)"); },
          [](const Step& s) { return fmt::format("step {} -> {} at {} s", s.initial, s.final, s.time_s); },
          [](const Ramp& r) {
            return fmt::format("ramp from {} at {}/s, {} s to {} s", r.initial, r.slope_per_s,
                               r.start_s, r.end_s);
          },
          [](const Sine& s) {
            return fmt::format("sine {} + {}·sin(2π·{} Hz·t + {})", s.offset, s.amplitude,
                               s.frequency_hz, s.phase_rad);
          },
          [](const Table& t) { return fmt::format("table of {} points", t.time_s.size()); },
      },
      kind_);
}

}  // namespace cats
