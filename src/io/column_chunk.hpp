#pragma once
// Rows gathered into column-major chunks in memory allocated once (begin), for the writers of
// column formats (MAT, HDF5): push() copies a row and says when the chunk is full; column(c) is
// column c's values in the chunk. Allocates nothing after reset().
#include <algorithm>
#include <cstddef>
#include <span>
#include <vector>

namespace cats::detail {

class ColumnChunk {
 public:
  // Rows per chunk: HDF5's chunk, and the unit the MAT writer spills to its temporary file.
  static constexpr std::size_t kRows = 4096;

  void reset(std::size_t columns) {
    columns_ = columns;
    rows_ = 0;
    values_.assign(columns * kRows, 0.0);
  }
  // Copies one row (values.size() == columns); true when the chunk is then full.
  bool push(std::span<const double> values) noexcept {
    const std::size_t n = std::min(values.size(), columns_);
    for (std::size_t c = 0; c < n; ++c) values_[c * kRows + rows_] = values[c];
    return ++rows_ == kRows;
  }
  [[nodiscard]] std::size_t rows() const noexcept { return rows_; }
  [[nodiscard]] std::size_t columns() const noexcept { return columns_; }
  [[nodiscard]] std::span<const double> column(std::size_t c) const noexcept {
    return std::span<const double>(values_).subspan(c * kRows, rows_);
  }
  void clear() noexcept { rows_ = 0; }

 private:
  std::size_t columns_ = 0;
  std::size_t rows_ = 0;
  std::vector<double> values_;
};

}  // namespace cats::detail
