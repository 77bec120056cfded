#pragma once
// trajectory.mat: a MATLAB v5 MAT file (matio), read by MATLAB, Octave and scipy.io.loadmat
// (docs/formats.md). Variables:
//   one double column vector per trajectory column, under the column's name (t_s, x_m, …);
//   columns  a 1×n cell of the column names, in order;
//   units    a struct with one char field per column: its SI unit (column_unit(), "" if none);
//   incomplete  (only for a run that did not finish) a char array: why, as the CSV's marker;
//   metrics  (add_metrics) a struct with one double field per metric.
// MAT v5 stores a variable whole, so the rows are streamed while the run goes into an unlinked
// temporary file beside the MAT file, in column-major chunks of ColumnChunk::kRows rows; end()
// reads back one column at a time and writes it (uncompressed: docs/formats.md). Memory: one
// column (8 bytes a row) at end(), not the table. The header text is fixed (no date): reruns are byte-identical.
#include <cstddef>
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

class MatTrajectoryWriter final : public TrajectoryFile {
 public:
  // Creates (truncates) file and the temporary file; throws OutputError.
  explicit MatTrajectoryWriter(const std::filesystem::path& file);
  ~MatTrajectoryWriter() override;
  MatTrajectoryWriter(const MatTrajectoryWriter&) = delete;
  MatTrajectoryWriter& operator=(const MatTrajectoryWriter&) = delete;

  // Throws OutputError for a column name MATLAB cannot take as a variable (letters, digits and
  // '_', starting with a letter, at most 63 characters).
  void begin(std::span<const std::string> columns, std::size_t expected_rows) override;
  // Never throws nor allocates: a failed write of the temporary file is recorded, end() reports it.
  void row(std::span<const double> values) noexcept override;
  // Writes the variables and closes the file; throws OutputError.
  void end(const RunEnd& how) override;
  void add_metrics(const Metrics& metrics) override;

 private:
  void spill() noexcept;
  std::filesystem::path file_;
  void* mat_ = nullptr;  // mat_t*
  int tmp_fd_ = -1;
  int deferred_errno_ = 0;
  std::vector<std::string> columns_;
  std::unique_ptr<detail::ColumnChunk> chunk_;
  std::size_t variables_ = 0;  // in the file, once end() has written it
  std::size_t rows_ = 0;       // rows received; all but the last chunk's are in the temporary file
};

// A table (sweep.mat): one variable per column, numbers as doubles, text as an n×1 cell of char;
// columns, units and incomplete as in trajectory.mat. Throws OutputError.
void write_mat_table(const std::filesystem::path& file, const std::vector<TableColumn>& columns,
                     std::string_view incomplete);

// A MATLAB name: a letter, then letters, digits or '_', at most 63 characters.
[[nodiscard]] bool is_matlab_name(std::string_view name) noexcept;

}  // namespace cats
