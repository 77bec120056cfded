// Durability of a committed result with each fsync done once (cats/io/output.hpp): every file is
// fsynced after its last write, every folder after its last entry, the parent after the rename,
// and a file FileWriter writes in a transaction's folder is not fsynced twice (at close and at
// commit). fsync is interposed here: this program's definition counts each call by the path of its
// descriptor, then syncs.
#include <gtest/gtest.h>

#include <sys/syscall.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>

#include "cats/io/output.hpp"

namespace {
std::mutex calls_mutex;
std::map<std::string, int> calls;  // path -> fsync calls
}  // namespace

extern "C" int fsync(int fd) {
  char link[64];
  char target[4096];
  std::snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const ssize_t n = ::readlink(link, target, sizeof target - 1);
  {
    const std::lock_guard lock(calls_mutex);
    calls[n > 0 ? std::string(target, static_cast<std::size_t>(n)) : std::string("?")]++;
  }
  return static_cast<int>(::syscall(SYS_fsync, fd));
}

namespace cats {
namespace {
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("cats-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return fs::canonical(dir);
}

int total(const std::map<std::string, int>& m) {
  int n = 0;
  for (const auto& [path, count] : m) n += count;
  return n;
}

TEST(Fsync, EachFileOnceFoldersAfterTheirEntriesParentAfterTheRename) {
  const fs::path root = fresh_dir("fsync-once");
  for (const bool replace : {false, true}) {  // a fresh target, then one replaced by renameat2's exchange
    calls.clear();
    OutputTransaction tx(root / "out", "run");
    const fs::path tmp = tx.dir();
    write_file(tmp / "metrics.json", "{}\n");
    fs::create_directories(tmp / "sub");
    write_file(tmp / "sub" / "a.txt", "a\n");
    tx.commit();
    // Written by FileWriter (fsynced at close) and the marker: once each; the folders once; the parent once.
    EXPECT_EQ(calls[(tmp / "metrics.json").string()], 1) << replace;
    EXPECT_EQ(calls[(tmp / "sub" / "a.txt").string()], 1);
    EXPECT_EQ(calls[(tmp / kResultMarker).string()], 1);
    EXPECT_EQ(calls[(tmp / "sub").string()], 1);
    EXPECT_EQ(calls[tmp.string()], 1);
    EXPECT_EQ(calls[root.string()], 1);
    EXPECT_EQ(total(calls), 6) << "every fsync is one of the above";  // main before this change: 9 / 10
    EXPECT_TRUE(fs::is_regular_file(root / "out" / "sub" / "a.txt"));
  }
}

TEST(Fsync, EveryFileAtCommitAfterItsLastWrite) {
  const fs::path root = fresh_dir("fsync-changed");
  calls.clear();
  OutputTransaction tx(root / "out", "run");
  const fs::path tmp = tx.dir();
  write_file(tmp / "appended.txt", "first\n");
  write_file(tmp / "rewritten.txt", "first\n");
  { std::ofstream(tmp / "appended.txt", std::ios::app) << "second\n"; }
  { std::ofstream(tmp / "rewritten.txt", std::ios::trunc) << "other\n"; }  // same size, same tick
  { std::ofstream(tmp / "plot.png") << "not through FileWriter\n"; }        // e.g. gnuplot's figures
  EXPECT_EQ(total(calls), 0) << "nothing is synced before the commit, which follows every write";
  tx.commit();
  for (const char* name : {"appended.txt", "rewritten.txt", "plot.png"}) EXPECT_EQ(calls[(tmp / name).string()], 1) << name;
}

TEST(Fsync, AFileOutsideATransactionAtClose) {
  const fs::path root = fresh_dir("fsync-outside");
  calls.clear();
  const fs::path file = root / "plain.txt";
  write_file(file, "x\n");
  EXPECT_EQ(calls[file.string()], 1);
  // A folder whose name begins like a transaction's is not one.
  OutputTransaction tx(root / "out", "run");
  const fs::path look_alike = tx.dir().string() + "x";
  fs::create_directories(look_alike);
  write_file(look_alike / "f.txt", "x\n");
  EXPECT_EQ(calls[(look_alike / "f.txt").string()], 1);
}

}  // namespace
}  // namespace cats
