#include "cats/io/mat_writer.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <limits>

#include <fmt/format.h>
#include <matio.h>

#include "cats/sim/columns.hpp"
#include "column_chunk.hpp"

namespace cats {
namespace {

// Fixed (MATLAB shows it as the file's description): no date, so that reruns are byte-identical.
constexpr const char* kMatHeader = "MATLAB 5.0 MAT-file, written by cats (docs/formats.md)";

// MAT v5 sizes are 32-bit: a variable holds less than 2^31 bytes (268 million doubles).
constexpr std::size_t kMaxMatBytes = (std::size_t{1} << 31) - 1;

mat_t* as_mat(void* p) { return static_cast<mat_t*>(p); }

// A char row vector (matio keeps the pointer: text must outlive the variable).
matvar_t* char_var(const char* name, std::string_view text) {
  size_t dims[2] = {1, text.size()};
  return Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(text.data()), MAT_F_DONT_COPY_DATA);
}

// Writes var (zlib) and frees it; throws OutputError naming what failed.
void write_var(mat_t* mat, matvar_t* var, const std::filesystem::path& file, std::string_view what,
               matio_compression compression = MAT_COMPRESSION_NONE) {
  if (var == nullptr) throw OutputError(file, fmt::format("cannot make the MAT variable {}", what), ENOMEM);
  errno = 0;
  const int rc = Mat_VarWrite(mat, var, compression);
  const int e = errno;
  Mat_VarFree(var);
  if (rc != 0) throw OutputError(file, fmt::format("cannot write the MAT variable {}", what), e != 0 ? e : EIO);
}

// matio does not check its fwrite()s nor fclose() (1.5.23): a full disk leaves a short file and no
// error. So after closing, the file's layout is checked: the 128-byte header, then exactly
// `variables` elements (an 8-byte tag: type, byte count; then the bytes, padded to 8 when not
// compressed), ending at the file's end. Throws OutputError otherwise.
void check_layout(const std::filesystem::path& file, std::size_t variables) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw OutputError(file, "cannot reopen to check", errno);
  struct stat st {};
  const bool stat_ok = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
  const std::uint64_t size = stat_ok ? static_cast<std::uint64_t>(st.st_size) : 0;
  std::uint64_t at = 128;
  std::size_t found = 0;
  while (at + 8 <= size) {
    std::uint32_t tag[2] = {0, 0};
    if (::pread(fd, tag, sizeof tag, static_cast<off_t>(at)) != static_cast<ssize_t>(sizeof tag)) break;
    const std::uint64_t bytes = tag[1];
    at += 8 + (tag[0] == MAT_T_COMPRESSED ? bytes : (bytes + 7) / 8 * 8);
    ++found;
  }
  ::close(fd);
  if (size < 128 || at != size || found != variables) {
    throw OutputError(file,
                      fmt::format("write failed: {} bytes hold {} of the {} variables written (a full disk? "
                                  "matio does not report failed writes)",
                                  size, found, variables),
                      stat_ok ? ENOSPC : EIO);
  }
}

void close_mat(void*& mat, const std::filesystem::path& file, std::size_t variables) {
  if (mat == nullptr) return;
  errno = 0;
  const int rc = Mat_Close(as_mat(mat));
  const int e = errno;
  mat = nullptr;
  if (rc != 0) throw OutputError(file, "close failed", e != 0 ? e : EIO);
  check_layout(file, variables);
}

// columns (a 1×n cell of char: the names as the CSV has them) and units (a struct, one char
// field per variable, under its MAT name).
void write_columns_and_units(mat_t* mat, const std::vector<std::string>& variables,
                             const std::vector<std::string>& columns, const std::vector<std::string>& units,
                             const std::filesystem::path& file) {
  const std::size_t n = columns.size();
  {
    size_t dims[2] = {1, n};
    std::vector<matvar_t*> cells(n, nullptr);  // copied by Mat_VarCreate; the cell owns the elements
    for (std::size_t c = 0; c < n; ++c) cells[c] = char_var(nullptr, columns[c]);
    write_var(mat, Mat_VarCreate("columns", MAT_C_CELL, MAT_T_CELL, 2, dims, cells.data(), 0), file, "columns");
  }
  std::vector<const char*> names;
  for (const std::string& v : variables) names.push_back(v.c_str());
  size_t dims[2] = {1, 1};
  matvar_t* s = Mat_VarCreateStruct("units", 2, dims, names.data(), static_cast<unsigned>(n));
  if (s != nullptr) {
    for (std::size_t c = 0; c < n; ++c) Mat_VarSetStructFieldByName(s, names[c], 0, char_var(nullptr, units[c]));
  }
  write_var(mat, s, file, "units");
}

// incomplete: why the run (or sweep) stopped early, line breaks as spaces.
void write_incomplete(mat_t* mat, std::string_view why, const std::filesystem::path& file) {
  std::string text(why);
  for (char& ch : text) {
    if (ch == '\n' || ch == '\r') ch = ' ';
  }
  write_var(mat, char_var("incomplete", text), file, "incomplete");
}

void check_names(const std::vector<std::string>& columns, const std::filesystem::path& file) {
  for (const std::string& c : columns) {
    if (!is_matlab_name(c) || c == "columns" || c == "units" || c == "metrics" || c == "incomplete") {
      throw OutputError(file,
                        fmt::format("column '{}' cannot be a MAT variable (a letter, then letters, digits or "
                                    "'_', at most 63, and not columns, units, metrics or incomplete)",
                                    c),
                        EINVAL);
    }
  }
}

}  // namespace

bool is_matlab_name(std::string_view name) noexcept {
  if (name.empty() || name.size() > 63) return false;
  const auto letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); };
  if (!letter(name.front())) return false;
  for (const char c : name) {
    if (!letter(c) && !(c >= '0' && c <= '9') && c != '_') return false;
  }
  return true;
}

MatTrajectoryWriter::MatTrajectoryWriter(const std::filesystem::path& file)
    : file_(file), chunk_(std::make_unique<detail::ColumnChunk>()) {
  errno = 0;
  mat_ = Mat_CreateVer(file.c_str(), kMatHeader, MAT_FT_MAT5);
  if (mat_ == nullptr) throw OutputError(file, "cannot create", errno != 0 ? errno : EIO);
  // The rows' temporary file: named beside the file (same filesystem, inside the result's
  // temporary folder), unlinked at once, so that nothing is left behind whatever happens.
  const std::filesystem::path tmp = file.string() + ".columns.tmp";
  tmp_fd_ = ::open(tmp.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  const int e = errno;
  if (tmp_fd_ < 0) {
    Mat_Close(as_mat(mat_));
    mat_ = nullptr;
    throw OutputError(tmp, "cannot create", e);
  }
  ::unlink(tmp.c_str());
}

MatTrajectoryWriter::~MatTrajectoryWriter() {
  if (mat_ != nullptr) Mat_Close(as_mat(mat_));
  if (tmp_fd_ >= 0) ::close(tmp_fd_);
}

void MatTrajectoryWriter::begin(std::span<const std::string> columns, std::size_t /*expected_rows*/) {
  columns_.assign(columns.begin(), columns.end());
  check_names(columns_, file_);
  chunk_->reset(columns.size());
  rows_ = 0;
  deferred_errno_ = 0;
}

void MatTrajectoryWriter::spill() noexcept {
  if (deferred_errno_ == 0) {
    for (std::size_t c = 0; c < chunk_->columns(); ++c) {
      const std::span<const double> col = chunk_->column(c);
      const char* p = reinterpret_cast<const char*>(col.data());
      std::size_t left = col.size_bytes();
      while (left > 0) {
        const ssize_t n = ::write(tmp_fd_, p, left);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
          deferred_errno_ = n < 0 ? errno : EIO;
          break;
        }
        p += n;
        left -= static_cast<std::size_t>(n);
      }
      if (deferred_errno_ != 0) break;
    }
  }
  chunk_->clear();
}

void MatTrajectoryWriter::row(std::span<const double> values) noexcept {
  ++rows_;
  if (chunk_->push(values)) spill();
}

void MatTrajectoryWriter::end(const RunEnd& how) {
  if (mat_ == nullptr) throw OutputError(file_, "end() called twice", EINVAL);
  const std::size_t last_rows = chunk_->rows();
  spill();
  if (deferred_errno_ != 0) throw OutputError(file_.string() + ".columns.tmp", "write failed", deferred_errno_);
  if (rows_ > kMaxMatBytes / sizeof(double)) {
    throw OutputError(file_,
                      fmt::format("{} rows do not fit a MAT v5 variable (at most {}); use --format h5", rows_,
                                  kMaxMatBytes / sizeof(double)),
                      EFBIG);
  }
  mat_t* mat = as_mat(mat_);
  const std::size_t ncols = columns_.size();
  const std::size_t full_chunks = rows_ / detail::ColumnChunk::kRows;
  const std::size_t chunk_bytes = detail::ColumnChunk::kRows * ncols * sizeof(double);
  std::vector<double> column(rows_);
  for (std::size_t c = 0; c < ncols; ++c) {
    // Chunk k holds kRows values of each column, one column after the other; the last, last_rows.
    for (std::size_t k = 0; k <= full_chunks; ++k) {
      const std::size_t n = k < full_chunks ? detail::ColumnChunk::kRows : last_rows;
      if (n == 0) continue;
      const off_t at = static_cast<off_t>(k * chunk_bytes + c * n * sizeof(double));
      char* p = reinterpret_cast<char*>(column.data() + k * detail::ColumnChunk::kRows);
      std::size_t left = n * sizeof(double), done = 0;
      while (left > 0) {
        const ssize_t r = ::pread(tmp_fd_, p + done, left, at + static_cast<off_t>(done));
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) throw OutputError(file_.string() + ".columns.tmp", "read failed", r < 0 ? errno : EIO);
        done += static_cast<std::size_t>(r);
        left -= static_cast<std::size_t>(r);
      }
    }
    size_t dims[2] = {rows_, 1};
    write_var(
        mat,
        Mat_VarCreate(columns_[c].c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, column.data(), MAT_F_DONT_COPY_DATA),
        file_, columns_[c]);
  }
  column = {};
  ::close(tmp_fd_);
  tmp_fd_ = -1;

  std::vector<std::string> units;
  for (const std::string& c : columns_) units.emplace_back(column_unit(c));
  write_columns_and_units(mat, columns_, columns_, units, file_);
  if (!how.complete) write_incomplete(mat, how.error.empty() ? std::string_view("stopped early") : how.error, file_);
  variables_ = ncols + 2 + (how.complete ? 0 : 1);
  close_mat(mat_, file_, variables_);
}

void MatTrajectoryWriter::add_metrics(const Metrics& metrics) {
  errno = 0;
  void* mat = Mat_Open(file_.c_str(), MAT_ACC_RDWR);
  if (mat == nullptr) throw OutputError(file_, "cannot open to add the metrics", errno != 0 ? errno : EIO);
  std::vector<const char*> names;
  std::vector<double> values;
  for (const auto& [name, value] : metrics) {
    if (!is_matlab_name(name)) continue;  // every metric cats computes is one; docs/formats.md
    names.push_back(name.c_str());
    values.push_back(value);
  }
  try {
    size_t dims[2] = {1, 1};
    matvar_t* s = Mat_VarCreateStruct("metrics", 2, dims, names.data(), static_cast<unsigned>(names.size()));
    if (s != nullptr) {
      for (std::size_t i = 0; i < names.size(); ++i) {
        Mat_VarSetStructFieldByName(
            s, names[i], 0,
            Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &values[i], MAT_F_DONT_COPY_DATA));
      }
    }
    write_var(as_mat(mat), s, file_, "metrics");
  } catch (...) {
    Mat_Close(as_mat(mat));
    throw;
  }
  close_mat(mat, file_, ++variables_);
}

void write_mat_table(const std::filesystem::path& file, const std::vector<TableColumn>& columns,
                     std::string_view incomplete) {
  // A key such as pid.kp_v_per_m is the variable pid_kp_v_per_m (columns keeps the key).
  std::vector<std::string> names, shown, units;
  for (const TableColumn& c : columns) {
    std::string v = c.name;
    for (char& ch : v) {
      if (!((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9'))) ch = '_';
    }
    if (std::find(names.begin(), names.end(), v) != names.end()) {
      throw OutputError(file, fmt::format("columns '{}' and another both become the MAT variable '{}'", c.name, v),
                        EINVAL);
    }
    names.push_back(std::move(v));
    shown.push_back(c.name);
    units.push_back(c.unit);
  }
  check_names(names, file);
  errno = 0;
  void* mat = Mat_CreateVer(file.c_str(), kMatHeader, MAT_FT_MAT5);
  if (mat == nullptr) throw OutputError(file, "cannot create", errno != 0 ? errno : EIO);
  try {
    for (std::size_t i = 0; i < columns.size(); ++i) {
      const TableColumn& c = columns[i];
      if (c.numeric) {
        size_t dims[2] = {c.numbers.size(), 1};
        write_var(as_mat(mat),
                  Mat_VarCreate(names[i].c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                const_cast<double*>(c.numbers.data()), MAT_F_DONT_COPY_DATA),
                  file, c.name);
      } else {
        size_t dims[2] = {c.texts.size(), 1};
        std::vector<matvar_t*> cells;
        for (const std::string& t : c.texts) cells.push_back(char_var(nullptr, t));
        write_var(as_mat(mat), Mat_VarCreate(names[i].c_str(), MAT_C_CELL, MAT_T_CELL, 2, dims, cells.data(), 0), file,
                  c.name);
      }
    }
    write_columns_and_units(as_mat(mat), names, shown, units, file);
    if (!incomplete.empty()) write_incomplete(as_mat(mat), incomplete, file);
  } catch (...) {
    Mat_Close(as_mat(mat));
    throw;
  }
  close_mat(mat, file, columns.size() + 2 + (incomplete.empty() ? 0 : 1));
}

}  // namespace cats
