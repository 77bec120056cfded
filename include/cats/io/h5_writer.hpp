#pragma once
// trajectory.h5: an HDF5 file (libhdf5), read by h5py, MATLAB's h5read and any HDF5 tool
// (docs/formats.md). Layout:
//   /<column>     one 1-D double dataset per trajectory column (t_s, x_m, …), attribute "unit"
//                 (column_unit(), "" if none); chunked (ColumnChunk::kRows rows), shuffled and
//                 deflate-compressed, extended as the rows arrive;
//   / attributes  "columns": the column names in order; "incomplete" (only for a run that did
//                 not finish): why, as the CSV's marker;
//   /metrics      (add_metrics) a group with one double attribute per metric.
// Rows are gathered in a chunk allocated in begin(); row() writes a chunk when it is full (HDF5
// allocates inside H5Dwrite then, once per kRows rows; our code does not). Object times are not
// recorded: reruns are byte-identical.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cats/io/output.hpp"
#include "cats/io/table_file.hpp"
#include "cats/io/trajectory_file.hpp"

namespace cats {

namespace detail {
class ColumnChunk;
}

class H5TrajectoryWriter final : public TrajectoryFile {
 public:
  // Creates (truncates) file; throws OutputError.
  explicit H5TrajectoryWriter(const std::filesystem::path& file);
  ~H5TrajectoryWriter() override;
  H5TrajectoryWriter(const H5TrajectoryWriter&) = delete;
  H5TrajectoryWriter& operator=(const H5TrajectoryWriter&) = delete;

  // Creates the datasets; throws OutputError.
  void begin(std::span<const std::string> columns, std::size_t expected_rows) override;
  // Never throws: a failed write is recorded, later rows are dropped, end() reports it.
  void row(std::span<const double> values) noexcept override;
  // Writes the last rows, the marks, and closes the file; throws OutputError.
  void end(const RunEnd& how) override;
  void add_metrics(const Metrics& metrics) override;

 private:
  void write_chunk() noexcept;
  void close_all() noexcept;
  std::filesystem::path file_;
  std::int64_t file_id_ = -1;  // hid_t
  std::vector<std::int64_t> datasets_;
  std::unique_ptr<detail::ColumnChunk> chunk_;
  std::uint64_t written_ = 0;  // rows in the datasets
  bool failed_ = false;
};

// A table (sweep.h5): one dataset per column, numbers as doubles with their "unit", text as
// variable-length strings; "columns" and "incomplete" as in trajectory.h5. Throws OutputError.
void write_h5_table(const std::filesystem::path& file, const std::vector<TableColumn>& columns,
                    std::string_view incomplete);

}  // namespace cats
