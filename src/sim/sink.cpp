#include "cats/sim/sink.hpp"

#include <algorithm>
#include <exception>
#include <stdexcept>

#include <fmt/format.h>

namespace cats {

std::size_t column_index(std::span<const std::string> columns, std::string_view name) {
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end()) throw std::out_of_range(fmt::format("no column '{}' in trajectory", name));
  return static_cast<std::size_t>(it - columns.begin());
}

std::size_t Trajectory::column(std::string_view name) const { return column_index(columns, name); }

bool Trajectory::has_column(std::string_view name) const noexcept {
  return std::find(columns.begin(), columns.end(), name) != columns.end();
}

std::vector<double> Trajectory::column_values(std::string_view name) const {
  const std::size_t c = column(name);
  std::vector<double> out(rows());
  for (std::size_t r = 0; r < out.size(); ++r) out[r] = at(r, c);
  return out;
}

void replay(const Trajectory& trajectory, RowSink& sink, const RunEnd& how) {
  const std::size_t cols = trajectory.columns.size();
  sink.begin(trajectory.columns, trajectory.rows());
  for (std::size_t r = 0; r < trajectory.rows(); ++r) {
    sink.row(std::span<const double>(trajectory.values.data() + r * cols, cols));
  }
  sink.end(how);
}

void TrajectoryRecorder::begin(std::span<const std::string> columns, std::size_t expected_rows) {
  trajectory_.columns.assign(columns.begin(), columns.end());
  trajectory_.values.clear();
  trajectory_.values.reserve(expected_rows * columns.size());
}

void TrajectoryRecorder::row(std::span<const double> values) noexcept {
  // Within the reserved rows this never allocates; beyond them a failed allocation ends the
  // program, as any std::bad_alloc in a noexcept path would.
  trajectory_.values.insert(trajectory_.values.end(), values.begin(), values.end());
}

void FanOut::begin(std::span<const std::string> columns, std::size_t expected_rows) {
  for (RowSink* s : sinks_) s->begin(columns, expected_rows);
}

void FanOut::row(std::span<const double> values) noexcept {
  for (RowSink* s : sinks_) s->row(values);
}

void FanOut::end(const RunEnd& how) {
  std::exception_ptr first;
  for (RowSink* s : sinks_) {
    try {
      s->end(how);
    } catch (...) {
      if (!first) first = std::current_exception();
    }
  }
  if (first) std::rethrow_exception(first);
}

}  // namespace cats
