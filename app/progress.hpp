#pragma once
// Progress of a long command on stderr. On a terminal: a bar redrawn at most 10 times a second.
// Off a terminal (a log, a batch job), or with --progress: one line every interval, e.g.
//   cats: progress paper dobapc t=12.3/1000 s 1.2% elapsed 5.0 s eta 400 s
// --progress-interval-s (or CATS_PROGRESS_INTERVAL_S) sets the interval; 0 turns the lines off.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

#include <fmt/format.h>

namespace cats::cli {

struct ProgressSettings {
  bool lines = false;        // --progress: lines even on a terminal
  double interval_s = 5.0;   // --progress-interval-s
};
inline ProgressSettings& progress_settings() {
  static ProgressSettings s;
  return s;
}

class Progress {
 public:
  // label: what runs ("paper dobapc"); the fraction is of total (e.g. 1000) in unit ("s"),
  // shown with prefix ("t=").
  Progress(std::string label, double total, std::string unit, std::string prefix = {})
      : label_(std::move(label)), total_(total), unit_(std::move(unit)), prefix_(std::move(prefix)) {
    const bool tty = isatty(STDERR_FILENO) == 1;
    const ProgressSettings& s = progress_settings();
    lines_ = (!tty || s.lines) && s.interval_s > 0.0;
    bar_ = tty && !lines_;
    start_ = last_line_ = std::chrono::steady_clock::now();
  }
  ~Progress() { finish(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void operator()(double fraction) {
    if (!bar_ && !lines_) return;
    const auto now = std::chrono::steady_clock::now();
    if (lines_) {
      if (std::chrono::duration<double>(now - last_line_).count() < progress_settings().interval_s) return;
      last_line_ = now;
      const double elapsed = std::chrono::duration<double>(now - start_).count();
      const std::string eta = fraction > 0.0 ? fmt::format("{:.1f} s", elapsed * (1.0 - fraction) / fraction) : "?";
      const std::string line = fmt::format("cats: progress {} {}{:.6g}/{:.6g} {} {:.1f}% elapsed {:.1f} s eta {}{}\n",
                                           label_, prefix_, fraction * total_, total_, unit_, 100.0 * fraction,
                                           elapsed, eta, note_.empty() ? "" : " " + note_);
      std::fputs(line.c_str(), stderr);
      std::fflush(stderr);
      return;
    }
    if (drawn_ && now - last_ < std::chrono::milliseconds(100) && fraction < 1.0) return;
    last_ = now;
    drawn_ = true;
    constexpr int width = 30;
    const int filled = static_cast<int>(fraction * width);
    std::fprintf(stderr, "\r%s [%s%s] %3d%%", label_.c_str(), std::string(filled, '#').c_str(),
                 std::string(width - filled, ' ').c_str(), static_cast<int>(fraction * 100.0));
    std::fflush(stderr);
  }

  void set_total(double total) { total_ = total; }
  // Appended to the lines, e.g. "best 0.0123" (cats tune).
  void set_note(std::string note) { note_ = std::move(note); }

  void finish() {
    if (bar_ && drawn_) std::fprintf(stderr, "\r\033[K");
    drawn_ = false;
  }

 private:
  std::string label_;
  double total_;
  std::string unit_;
  std::string prefix_;
  std::string note_;
  bool bar_ = false;
  bool lines_ = false;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_{};
  std::chrono::steady_clock::time_point last_{};
  std::chrono::steady_clock::time_point last_line_{};
};

}  // namespace cats::cli
