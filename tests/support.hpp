#pragma once
// Shared helpers of the test programs: temporary folders, files and the paper scenario.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace cats::test {

inline std::filesystem::path paper_scenario() {
  return std::filesystem::path(CATS_SOURCE_DIR) / "scenarios" / "paper.toml";
}

// A fresh folder under the system temporary directory, removed when the object dies.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string test = info ? std::string(info->test_suite_name()) + "." + info->name() : "cats";
    std::string leaf = "cats_" + test + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
    for (char& c : leaf) {
      if (c == '/') c = '_';
    }
    path_ = std::filesystem::temp_directory_path() / leaf;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::filesystem::path operator/(const std::string& leaf) const { return path_ / leaf; }

  // Writes text to path()/leaf and returns the full path.
  std::filesystem::path write(const std::string& leaf, const std::string& text) const {
    const std::filesystem::path file = path_ / leaf;
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << text;
    return file;
  }

 private:
  std::filesystem::path path_;
};

inline std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// s in single quotes for the shell ('\'' for each quote in s).
inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q.append("'\\''");
    } else {
      q.push_back(c);
    }
  }
  q.push_back('\'');
  return q;
}

// The exit status and the combined stdout and stderr of a shell command line the test wrote
// itself (never user input): "<command_line> 2>&1".
struct ShellOutcome {
  int status = -1;  // -1: killed by a signal
  std::string out;
};

inline ShellOutcome run_shell(const std::string& command_line) {
  const std::string cmd = command_line + " 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ShellOutcome o;
  if (pipe == nullptr) return o;
  std::array<char, 4096> buf{};
  while (const std::size_t n = std::fread(buf.data(), 1, buf.size(), pipe)) o.out.append(buf.data(), n);
  const int raw = ::pclose(pipe);
  o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return o;
}

}  // namespace cats::test
