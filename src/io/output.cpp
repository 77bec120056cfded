#include "cats/io/output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <random>
#include <system_error>
#include <vector>

#include <fmt/format.h>

#include "cats/scenario/scenario.hpp"

namespace cats {
namespace fs = std::filesystem;

OutputError::OutputError(const fs::path& path, std::string_view action, int error_number, std::string_view note)
    : std::runtime_error(fmt::format("{}: {}: {}{}{}", path.string(), action, std::strerror(error_number),
                                     note.empty() ? "" : "; ", note)),
      path_(path),
      action_(action),
      errno_(error_number) {}

namespace {

// Retries on EINTR (a signal handler installed without SA_RESTART, e.g. by a program using the library).
template <class F>
auto retry(F&& f) {
  decltype(f()) r;
  do {
    r = f();
  } while (r == -1 && errno == EINTR);
  return r;
}

void fsync_path(const fs::path& path, bool directory) {
  const int fd = retry([&] { return ::open(path.c_str(), O_RDONLY | O_CLOEXEC | (directory ? O_DIRECTORY : 0)); });
  if (fd < 0) throw OutputError(path, "cannot open to sync", errno);
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    throw OutputError(path, "fsync failed", e);
  }
  if (::close(fd) != 0) throw OutputError(path, "close failed", errno);
}

// The temporary folders of the OutputTransactions not committed yet. A file FileWriter closes in
// one of them is not fsynced at close: commit() fsyncs every file under its folder after the last
// write anyway (it must, for files cats did not write itself, such as gnuplot's figures). That
// second fsync of the same file was 3 of a `cats run`'s 9 fsyncs (trajectory.csv, metrics.json, the
// marker). Durability is unchanged: every file is fsynced after its last write, each folder after
// its last entry, the parent after the rename; a file elsewhere (or a path not recognised as under
// such a folder) is fsynced at close as before.
std::mutex open_transactions_mutex;
std::vector<fs::path> open_transactions;

void transaction_opened(const fs::path& dir) {
  const std::lock_guard lock(open_transactions_mutex);
  open_transactions.push_back(dir);
}

void transaction_closed(const fs::path& dir) noexcept {
  const std::lock_guard lock(open_transactions_mutex);
  std::erase(open_transactions, dir);
}

bool in_open_transaction(const fs::path& file) noexcept {
  std::error_code ec;
  const fs::path abs = fs::absolute(file, ec);
  if (ec) return false;
  const std::string& f = abs.native();
  const std::lock_guard lock(open_transactions_mutex);
  return std::any_of(open_transactions.begin(), open_transactions.end(), [&](const fs::path& dir) {
    const std::string& d = dir.native();
    return f.size() > d.size() && f.compare(0, d.size(), d) == 0 && f[d.size()] == '/';
  });
}

// ".<leaf>.cats-<what>-<pid>-<random>": unique for this process and, by the random part, against
// leftovers of a killed one with the same pid.
fs::path unique_sibling(const fs::path& target, std::string_view what) {
  static std::atomic<unsigned> counter{0};
  static const unsigned seed = std::random_device{}();
  return target.parent_path() /
         fmt::format(".{}.cats-{}-{}-{:08x}{}", target.filename().string(), what, ::getpid(), seed, counter++);
}

// mkdir of a fresh unique sibling folder (mode 0777 less the umask).
fs::path make_unique_dir(const fs::path& target, std::string_view what) {
  for (int attempt = 0;; ++attempt) {
    fs::path dir = unique_sibling(target, what);
    if (::mkdir(dir.c_str(), 0777) == 0) return dir;
    if (errno != EEXIST || attempt > 100) throw OutputError(dir, "cannot create the temporary folder", errno);
  }
}

}  // namespace

constexpr std::size_t kChunk = 1 << 20;

FileWriter::FileWriter(fs::path file) : file_(std::move(file)) {
  fd_ = retry([&] { return ::open(file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666); });
  if (fd_ < 0) throw OutputError(file_, "cannot create", errno);
  buffer_.reserve(kChunk);
}

FileWriter::~FileWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void FileWriter::append(std::string_view text) {
  buffer_.append(text);
  if (buffer_.size() >= kChunk) flush_buffer();
}

void FileWriter::append_deferred(std::string_view text) noexcept {
  if (deferred_errno_ != 0) return;
  if (buffer_.size() + text.size() > buffer_.capacity()) {
    deferred_errno_ = write_out(buffer_);
    buffer_.clear();
    if (deferred_errno_ != 0) return;
  }
  if (text.size() > buffer_.capacity()) {
    deferred_errno_ = write_out(text);
  } else {
    buffer_.append(text);  // within the capacity: no allocation
  }
}

int FileWriter::write_out(std::string_view text) noexcept {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = retry([&] { return ::write(fd_, text.data() + done, text.size() - done); });
    if (n < 0) return errno;
    done += static_cast<std::size_t>(n);
  }
  return 0;
}

void FileWriter::flush_buffer() {
  const int e = write_out(buffer_);
  buffer_.clear();
  if (e != 0) throw OutputError(file_, "write failed", e);
}

void FileWriter::close() {
  if (deferred_errno_ != 0) throw OutputError(file_, "write failed", deferred_errno_);
  flush_buffer();
  if (!in_open_transaction(file_) && ::fsync(fd_) != 0) throw OutputError(file_, "fsync failed", errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw OutputError(file_, "close failed", errno);
}

void write_file(const fs::path& file, std::string_view text) {
  FileWriter w(file);
  w.append(text);
  w.close();
}

bool looks_like_cats_result(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_empty(dir, ec) && !ec) return true;
  for (const char* name : {kResultMarker.data(), "metrics.json", "comparison.txt", "sweep.csv"}) {
    if (fs::is_regular_file(dir / name, ec)) return true;
  }
  return false;
}

OutputTransaction::OutputTransaction(const fs::path& target, std::string_view kind) : shown_(target), kind_(kind) {
  std::error_code ec;
  fs::path t = fs::absolute(target, ec).lexically_normal();
  if (ec) throw OutputError(target, "cannot resolve", ec.value());
  if (t.filename().empty()) t = t.parent_path();  // "out/" names the folder out
  // A symlink as the target: replace what it points to, keep the link.
  if (fs::is_symlink(fs::symlink_status(t, ec))) {
    t = fs::canonical(t, ec);
    if (ec) throw ScenarioError(fmt::format("output folder {}: a symbolic link that cannot be followed ({})",
                                            target.string(), ec.message()));
  }
  if (t == t.root_path() || t.filename() == "..") {
    throw ScenarioError(fmt::format("output folder {}: cannot be used as a result folder", target.string()));
  }
  const fs::file_status st = fs::status(t, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st)) {
      throw ScenarioError(fmt::format("output folder {}: exists and is not a folder", target.string()));
    }
    if (!looks_like_cats_result(t)) {
      throw ScenarioError(fmt::format(
          "output folder {}: exists, is not empty and is not a cats result (no {}, metrics.json, comparison.txt or "
          "sweep.csv in it); cats replaces its output folder as a whole, so it will not replace this one: remove "
          "it or choose another folder",
          target.string(), kResultMarker));
    }
  }
  fs::create_directories(t.parent_path(), ec);
  if (ec || !fs::is_directory(t.parent_path())) {
    throw OutputError(t.parent_path(), "cannot create the folder", ec ? ec.value() : ENOTDIR);
  }
  target_ = t;
  tmp_ = make_unique_dir(target_, "tmp");
  transaction_opened(tmp_);
}

OutputTransaction::~OutputTransaction() {
  if (!tmp_.empty()) transaction_closed(tmp_);
  if (committed_ || tmp_.empty()) return;
  std::error_code ec;
  fs::remove_all(tmp_, ec);
}

OutputError OutputTransaction::relocated(const OutputError& e) const {
  const std::string note = fmt::format("{} is left as it was", shown_.string());
  const fs::path rel = e.path().lexically_relative(tmp_);
  if (rel.empty() || *rel.begin() == "..") return {e.path(), e.action(), e.error_number(), note};
  return {rel == "." ? shown_ : shown_ / rel, e.action(), e.error_number(), note};
}

void OutputTransaction::commit() { write([this] { commit_unmapped(); }); }

void OutputTransaction::commit_unmapped() {
  write_file(tmp_ / kResultMarker, fmt::format("cats {}\n", kind_));
  transaction_closed(tmp_);  // from here on a file closed under tmp_ is fsynced at close
  std::error_code ec;
  // Files first, then the folders that name them, the temporary folder last.
  std::vector<fs::path> dirs;
  for (auto it = fs::recursive_directory_iterator(tmp_, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it->is_directory(ec)) {
      dirs.push_back(it->path());
    } else if (it->is_regular_file(ec)) {
      fsync_path(it->path(), false);
    }
  }
  if (ec) throw OutputError(tmp_, "cannot list", ec.value());
  for (auto d = dirs.rbegin(); d != dirs.rend(); ++d) fsync_path(*d, true);
  fsync_path(tmp_, true);

  const fs::path parent = target_.parent_path();
  if (!fs::exists(fs::symlink_status(target_, ec))) {
    if (std::rename(tmp_.c_str(), target_.c_str()) != 0) throw OutputError(target_, "cannot rename into place", errno);
    committed_ = true;
    fsync_path(parent, true);
    return;
  }
  fs::path old;  // where the previous result is after the swap
#ifdef RENAME_EXCHANGE
  if (::renameat2(AT_FDCWD, tmp_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
    old = tmp_;
  } else if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP) {
    throw OutputError(target_, "cannot swap the new result in", errno);
  }
#endif
  if (old.empty()) {
    // No atomic exchange here: move the old result aside (onto an empty folder of our own),
    // put the new one in, and the old one back if that fails.
    old = make_unique_dir(target_, "old");
    if (std::rename(target_.c_str(), old.c_str()) != 0) {
      const int e = errno;
      fs::remove(old, ec);
      throw OutputError(target_, "cannot move the previous result aside", e);
    }
    if (std::rename(tmp_.c_str(), target_.c_str()) != 0) {
      const int e = errno;
      if (std::rename(old.c_str(), target_.c_str()) != 0) {
        throw OutputError(target_, fmt::format("cannot rename into place; the previous result is in {}", old.string()), e);
      }
      throw OutputError(target_, "cannot rename into place", e);
    }
  }
  committed_ = true;
  // Results nested in the previous one by other commands (results/<name>/sweep inside a compare's
  // results/<name>) are results of their own: carry them over unless the new result has that name.
  bool carried_all = true;
  bool carried = false;
  for (const auto& child : fs::directory_iterator(old, ec)) {
    const fs::path name = child.path().filename();
    std::error_code cec;
    const bool nested = child.is_directory(cec) && !child.is_symlink(cec) &&
                        (fs::exists(child.path() / kResultMarker, cec) || fs::exists(child.path() / "sweep.csv", cec));
    if (!nested || fs::exists(fs::symlink_status(target_ / name, cec))) continue;
    if (std::rename(child.path().c_str(), (target_ / name).c_str()) != 0) {
      carried_all = false;
    } else {
      carried = true;
    }
  }
  try {
    // The new folder was fsynced before the swap (as tmp_); again only if a carried-over result
    // added an entry to it since.
    if (carried) fsync_path(target_, true);
    fsync_path(parent, true);
  } catch (const OutputError&) {
    if (carried_all) fs::remove_all(old, ec);
    throw;
  }
  // The new result is in place; a leftover here is only disk space (or a nested result that could
  // not be carried over, kept rather than lost).
  if (carried_all) fs::remove_all(old, ec);
}

}  // namespace cats
