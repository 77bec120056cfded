#pragma once
// Inside simulate(): the output grid and the row of one output instant (columns.hpp's layout),
// handed to a RowSink. Nothing here allocates after construction or throws.
#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "cats/sim/closed_loop.hpp"
#include "cats/sim/sampling.hpp"
#include "cats/sim/sink.hpp"

namespace cats {

// The output instants m·period (m = 0, 1, …) up to duration, and duration itself if the grid
// misses it; computed on demand, so that memory does not grow with the number of rows.
class OutputGrid {
 public:
  OutputGrid(double duration_s, double period_s) noexcept
      : duration_s_(duration_s),
        period_s_(period_s),
        last_(static_cast<std::size_t>(std::floor(duration_s / period_s * (1.0 + 1e-12)))) {
    size_ = last_ + 1;
    if (at_grid(last_) < duration_s * (1.0 - 1e-12)) ++size_;
  }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] double operator[](std::size_t m) const noexcept { return m <= last_ ? at_grid(m) : duration_s_; }

 private:
  [[nodiscard]] double at_grid(std::size_t m) const noexcept {
    const double t = static_cast<double>(m) * period_s_;
    return t < duration_s_ ? t : duration_s_;
  }
  double duration_s_;
  double period_s_;
  std::size_t last_;
  std::size_t size_ = 0;
};

// Builds the row at an output instant from the closed-loop state and gives it to the sink.
class RowEmitter {
 public:
  // sampled: the sampled loop's state (its held command is u_v), or null for continuous control.
  // safety: the safety net is on (the sampled state's SafetyState gives safety_tripped).
  RowEmitter(const ClosedLoop& loop, const SampledLoopState* sampled, RowSink& sink, bool safety = false);

  [[nodiscard]] const std::vector<std::string>& columns() const noexcept { return columns_; }
  void begin(std::size_t expected_rows) { sink_.begin(columns_, expected_rows); }
  // The row at t_s for the closed-loop state z: measurement, reference and the controller's
  // command and signals evaluated once each.
  void emit(double t_s, std::span<const double> z) noexcept;
  void end(const RunEnd& how) { sink_.end(how); }

 private:
  const ClosedLoop& loop_;
  const SampledLoopState* sampled_;
  RowSink& sink_;
  std::vector<std::string> columns_;
  std::vector<double> row_;
  bool safety_ = false;
};

}  // namespace cats
