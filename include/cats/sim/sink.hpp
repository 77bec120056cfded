#pragma once
// Where a run's rows go as they are computed. simulate() calls begin() once with the columns
// (cats/sim/columns.hpp), row() at every output instant and end() once with how the run ended.
// row() is on the hot path: it allocates nothing and throws nothing. A sink that fails there (a
// file that cannot be written) records the failure and reports it from end().
// Sinks: TrajectoryRecorder (the whole table in memory, for library users, tests and figures),
// CsvTrajectoryWriter (cats/io/csv_writer.hpp), MetricsAccumulator and SpecAccumulator
// (cats/sim/metrics.hpp, cats/sim/spec.hpp), and FanOut to feed several.
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cats {

// How a run ended, for end(): complete, or the reason it stopped early.
struct RunEnd {
  bool complete = true;
  bool interrupted = false;
  std::string_view error;  // empty when complete
  double end_time_s = 0.0;
};

class RowSink {
 public:
  virtual ~RowSink() = default;
  // expected_rows: how many rows a complete run gives (a hint, e.g. for reserving memory).
  virtual void begin(std::span<const std::string> columns, std::size_t expected_rows) = 0;
  // One value per column, in begin()'s order.
  virtual void row(std::span<const double> values) noexcept = 0;
  // After the last row. May throw (e.g. OutputError for a file that could not be written).
  virtual void end(const RunEnd& how) = 0;
};

// Index of a column by name; throws std::out_of_range naming it if absent.
[[nodiscard]] std::size_t column_index(std::span<const std::string> columns, std::string_view name);

// A table of samples: named columns, row-major values.
struct Trajectory {
  std::vector<std::string> columns;
  std::vector<double> values;

  [[nodiscard]] std::size_t rows() const noexcept { return columns.empty() ? 0 : values.size() / columns.size(); }
  [[nodiscard]] double at(std::size_t row, std::size_t col) const noexcept { return values[row * columns.size() + col]; }
  // Index of a column by name; throws std::out_of_range if absent.
  [[nodiscard]] std::size_t column(std::string_view name) const;
  [[nodiscard]] bool has_column(std::string_view name) const noexcept;
  [[nodiscard]] std::vector<double> column_values(std::string_view name) const;
};

// Feeds the rows of a recorded trajectory to a sink, as a run would (begin, rows, end).
void replay(const Trajectory& trajectory, RowSink& sink, const RunEnd& how);

// Keeps every row in memory (memory grows with the run's duration). begin() reserves for the
// expected rows, so that row() does not allocate for a run that ends in time.
class TrajectoryRecorder final : public RowSink {
 public:
  void begin(std::span<const std::string> columns, std::size_t expected_rows) override;
  void row(std::span<const double> values) noexcept override;
  void end(const RunEnd& /*how*/) override {}
  [[nodiscard]] Trajectory& trajectory() noexcept { return trajectory_; }

 private:
  Trajectory trajectory_;
};

// Passes everything on to each sink, in order. end() is called on every sink even if one throws;
// the first exception is rethrown afterwards.
class FanOut final : public RowSink {
 public:
  FanOut() = default;
  explicit FanOut(std::vector<RowSink*> sinks) : sinks_(std::move(sinks)) {}
  void add(RowSink& sink) { sinks_.push_back(&sink); }
  void begin(std::span<const std::string> columns, std::size_t expected_rows) override;
  void row(std::span<const double> values) noexcept override;
  void end(const RunEnd& how) override;

 private:
  std::vector<RowSink*> sinks_;
};

}  // namespace cats
