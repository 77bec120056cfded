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

SignalValue eval_paper(double t) noexcept {
  constexpr double pi = std::numbers::pi;
  constexpr double scale = 1e5;  // N, eq. (28)
  if (t < 1.0) {
    return {scale * (2.0 - 2.0 * std::cos(pi * t)), scale * 2.0 * pi * std::sin(pi * t),
            scale * 2.0 * pi * pi * std::cos(pi * t), -scale * 2.0 * pi * pi * pi * std::sin(pi * t)};
  }
  const double w = 0.5 * pi;
  return {scale * (7.0 - 3.0 * std::sin(w * t)), -scale * 3.0 * w * std::cos(w * t),
          scale * 3.0 * w * w * std::sin(w * t), scale * 3.0 * w * w * w * std::cos(w * t)};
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

SignalValue Signal::eval(double t) const noexcept {
  return std::visit(
      Overloaded{
          [](const Constant& c) { return SignalValue{c.value}; },
          [t](const PaperLoad&) { return eval_paper(t); },
          [t](const Step& s) { return SignalValue{t < s.time_s ? s.initial : s.final}; },
          [t](const Ramp& r) {
            if (t < r.start_s) return SignalValue{r.initial};
            if (t >= r.end_s) return SignalValue{r.initial + r.slope_per_s * (r.end_s - r.start_s)};
            return SignalValue{r.initial + r.slope_per_s * (t - r.start_s), r.slope_per_s};
          },
          [t](const Sine& s) {
            const double w = 2.0 * std::numbers::pi * s.frequency_hz;
            const double ph = w * t + s.phase_rad;
            const double a = s.amplitude;
            return SignalValue{s.offset + a * std::sin(ph), a * w * std::cos(ph),
                               -a * w * w * std::sin(ph), -a * w * w * w * std::cos(ph)};
          },
          [t](const Table& tab) { return eval_table(tab, t); },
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
