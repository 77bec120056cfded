#include "cats/io/h5_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>

#include <fmt/format.h>
#include <hdf5.h>

#include "cats/sim/columns.hpp"
#include "column_chunk.hpp"

namespace cats {
namespace {

// HDF5 prints its error stack to stderr unless told not to: while one lives, this thread's
// printing is off (restored after), and the OutputError says what failed.
class Quiet {
 public:
  Quiet() noexcept {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~Quiet() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  Quiet(const Quiet&) = delete;
  Quiet& operator=(const Quiet&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// Closes an HDF5 id when it goes out of scope.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t)) noexcept : id_(id), close_(close) {}
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  Id(Id&& other) noexcept : id_(other.release()), close_(other.close_) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id& operator=(Id&&) = delete;
  [[nodiscard]] hid_t get() const noexcept { return id_; }
  [[nodiscard]] bool ok() const noexcept { return id_ >= 0; }
  [[nodiscard]] hid_t release() noexcept {
    const hid_t id = id_;
    id_ = -1;
    return id;
  }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

[[noreturn]] void fail(const std::filesystem::path& file, std::string_view what) {
  const int e = errno;
  throw OutputError(file, what, e != 0 ? e : EIO);
}

// A variable-length UTF-8 string type (h5py reads it as str).
Id string_type() {
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return Id(H5Tcopy(t.get()), H5Tclose);
}

void string_attribute(hid_t where, const char* name, std::string_view text, const std::filesystem::path& file) {
  const Id type = string_type();
  const Id space(H5Screate(H5S_SCALAR), H5Sclose);
  const Id attr(H5Acreate2(where, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const std::string value(text);
  const char* p = value.c_str();
  if (!attr.ok() || H5Awrite(attr.get(), type.get(), &p) < 0)
    fail(file, fmt::format("cannot write attribute {}", name));
}

// Object creation properties without times (which would make every file differ).
Id untimed(hid_t cls) {
  Id p(H5Pcreate(cls), H5Pclose);
  H5Pset_obj_track_times(p.get(), false);
  return p;
}

// The root's attribute "columns": the names in order.
void columns_attribute(hid_t file_id, const std::vector<const char*>& names, const std::filesystem::path& file) {
  const Id type = string_type();
  const hsize_t n = names.size();
  const Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  const Id attr(H5Acreate2(file_id, "columns", type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok() || H5Awrite(attr.get(), type.get(), names.data()) < 0) fail(file, "cannot write attribute columns");
}

// The root's attribute "incomplete": why, line breaks as spaces.
void incomplete_attribute(hid_t file_id, std::string_view why, const std::filesystem::path& file) {
  std::string text(why);
  for (char& ch : text) {
    if (ch == '\n' || ch == '\r') ch = ' ';
  }
  string_attribute(file_id, "incomplete", text, file);
}

// A file whose links (datasets) are listed in creation order, so that h5py lists the columns as
// the CSV has them; object times off.
hid_t create_file(const std::filesystem::path& file) {
  // A first byte written by us: HDF5 1.10.8 reports a file it cannot write (ENOSPC, /dev/full)
  // but then keeps a free list it cannot release ("HDF5: infinite loop closing library" at exit).
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(file, "cannot create");
  const bool wrote = ::write(fd, "\0", 1) == 1;
  const int e = errno;
  ::close(fd);
  if (!wrote) throw OutputError(file, "write failed", e != 0 ? e : EIO);
  const Id fcpl = untimed(H5P_FILE_CREATE);
  H5Pset_link_creation_order(fcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  errno = 0;
  const hid_t id = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT);
  if (id < 0) fail(file, "cannot create");
  return id;
}

}  // namespace

H5TrajectoryWriter::H5TrajectoryWriter(const std::filesystem::path& file)
    : file_(file), chunk_(std::make_unique<detail::ColumnChunk>()) {
  const Quiet quiet;
  file_id_ = create_file(file);
}

H5TrajectoryWriter::~H5TrajectoryWriter() { close_all(); }

void H5TrajectoryWriter::close_all() noexcept {
  const Quiet quiet;
  for (const hid_t d : datasets_) H5Dclose(d);
  datasets_.clear();
  if (file_id_ >= 0) H5Fclose(file_id_);
  file_id_ = -1;
}

void H5TrajectoryWriter::begin(std::span<const std::string> columns, std::size_t /*expected_rows*/) {
  const Quiet quiet;
  if (file_id_ < 0) throw OutputError(file_, "begin() after end()", EINVAL);
  const hsize_t zero = 0, unlimited = H5S_UNLIMITED, chunk = detail::ColumnChunk::kRows;
  const Id space(H5Screate_simple(1, &zero, &unlimited), H5Sclose);
  const Id dcpl = untimed(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl.get(), 1, &chunk);
  H5Pset_shuffle(dcpl.get());  // bytes of equal significance together: deflate gains on doubles
  H5Pset_deflate(dcpl.get(), 6);
  for (const std::string& name : columns) {
    errno = 0;
    const hid_t d =
        H5Dcreate2(file_id_, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT);
    if (d < 0) fail(file_, fmt::format("cannot create dataset {}", name));
    datasets_.push_back(d);
    string_attribute(d, "unit", column_unit(name), file_);
  }
  std::vector<const char*> names;
  for (const std::string& n : columns) names.push_back(n.c_str());
  columns_attribute(file_id_, names, file_);
  chunk_->reset(columns.size());
  written_ = 0;
  failed_ = false;
}

void H5TrajectoryWriter::write_chunk() noexcept {
  const std::size_t rows = chunk_->rows();
  if (failed_ || rows == 0) {
    chunk_->clear();
    return;
  }
  const Quiet quiet;
  const hsize_t start = written_, count = rows, size = written_ + rows;
  const Id memory(H5Screate_simple(1, &count, nullptr), H5Sclose);
  for (std::size_t c = 0; c < datasets_.size() && !failed_; ++c) {
    const hid_t d = datasets_[c];
    if (H5Dset_extent(d, &size) < 0) {
      failed_ = true;
      break;
    }
    const Id space(H5Dget_space(d), H5Sclose);
    failed_ = !space.ok() || H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, &start, nullptr, &count, nullptr) < 0 ||
              H5Dwrite(d, H5T_NATIVE_DOUBLE, memory.get(), space.get(), H5P_DEFAULT, chunk_->column(c).data()) < 0;
  }
  written_ = size;
  chunk_->clear();
}

void H5TrajectoryWriter::row(std::span<const double> values) noexcept {
  if (chunk_->push(values)) write_chunk();
}

void H5TrajectoryWriter::end(const RunEnd& how) {
  if (file_id_ < 0) throw OutputError(file_, "end() called twice", EINVAL);
  write_chunk();
  if (failed_) {
    close_all();
    throw OutputError(file_, "write failed", EIO);
  }
  {
    const Quiet quiet;
    if (!how.complete) {
      incomplete_attribute(file_id_, how.error.empty() ? std::string_view("stopped early") : how.error, file_);
    }
    bool ok = true;
    for (const hid_t d : datasets_) ok = H5Dclose(d) >= 0 && ok;
    datasets_.clear();
    errno = 0;
    ok = H5Fclose(file_id_) >= 0 && ok;
    file_id_ = -1;
    if (!ok) fail(file_, "close failed");
  }
}

void H5TrajectoryWriter::add_metrics(const Metrics& metrics) {
  const Quiet quiet;
  errno = 0;
  Id file(H5Fopen(file_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) fail(file_, "cannot open to add the metrics");
  {
    const Id gcpl = untimed(H5P_GROUP_CREATE);
    H5Pset_attr_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
    const Id group(H5Gcreate2(file.get(), "metrics", H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose);
    if (!group.ok()) fail(file_, "cannot create group metrics");
    const Id scalar(H5Screate(H5S_SCALAR), H5Sclose);
    for (const auto& [name, value] : metrics) {
      const Id attr(H5Acreate2(group.get(), name.c_str(), H5T_IEEE_F64LE, scalar.get(), H5P_DEFAULT, H5P_DEFAULT),
                    H5Aclose);
      if (!attr.ok() || H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, &value) < 0) {
        fail(file_, fmt::format("cannot write metric {}", name));
      }
    }
  }
  errno = 0;
  if (H5Fclose(file.release()) < 0) fail(file_, "close failed");
}

void write_h5_table(const std::filesystem::path& file, const std::vector<TableColumn>& columns,
                    std::string_view incomplete) {
  const Quiet quiet;
  Id f(create_file(file), H5Fclose);
  {
    const Id dcpl = untimed(H5P_DATASET_CREATE);
    const Id text_type = string_type();
    std::vector<const char*> names;
    for (const TableColumn& c : columns) {
      names.push_back(c.name.c_str());
      const hsize_t n = c.numeric ? c.numbers.size() : c.texts.size();
      const Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
      const Id d(H5Dcreate2(f.get(), c.name.c_str(), c.numeric ? H5T_IEEE_F64LE : text_type.get(), space.get(),
                            H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                 H5Dclose);
      if (!d.ok()) fail(file, fmt::format("cannot create dataset {}", c.name));
      herr_t rc = 0;
      if (c.numeric) {
        if (n > 0) rc = H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.numbers.data());
        string_attribute(d.get(), "unit", c.unit, file);
      } else if (n > 0) {
        std::vector<const char*> texts;
        for (const std::string& t : c.texts) texts.push_back(t.c_str());
        rc = H5Dwrite(d.get(), text_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, texts.data());
      }
      if (rc < 0) fail(file, fmt::format("cannot write dataset {}", c.name));
    }
    columns_attribute(f.get(), names, file);
    if (!incomplete.empty()) incomplete_attribute(f.get(), incomplete, file);
  }
  errno = 0;
  if (H5Fclose(f.release()) < 0) fail(file, "close failed");
}

}  // namespace cats
