#pragma once
// Result folders written as a whole. A command writes everything into a fresh temporary folder
// beside its target (same filesystem), and commit() swaps it in with one rename: a reader sees
// either the previous result or the new one, never a mix, and a failed or interrupted write leaves
// the previous result untouched. Every write is checked (write, close, fsync of files and folders).
#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace cats {

// A result file or folder could not be written: names the path and the system's reason
// (strerror of errno), e.g. "out/trajectory.csv: write failed: File too large". The CLI's exit 4.
class OutputError : public std::runtime_error {
 public:
  // note, if any, follows after "; ".
  OutputError(const std::filesystem::path& path, std::string_view action, int error_number, std::string_view note = {});
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }
  [[nodiscard]] const std::string& action() const noexcept { return action_; }
  [[nodiscard]] int error_number() const noexcept { return errno_; }

 private:
  std::filesystem::path path_;
  std::string action_;
  int errno_;
};

// A file written in pieces: open (create, truncate), append, close() with fsync; every step
// checked and reported as OutputError. Not closing it (an exception) leaves a partial file,
// which is why it is meant for files inside an OutputTransaction's folder.
class FileWriter {
 public:
  explicit FileWriter(std::filesystem::path file);
  ~FileWriter();
  FileWriter(const FileWriter&) = delete;
  FileWriter& operator=(const FileWriter&) = delete;

  void append(std::string_view text);
  // For hot paths: never throws and, for pieces shorter than the buffer (1 MiB), never
  // allocates. A failure is recorded, what follows is dropped, and close() reports it.
  void append_deferred(std::string_view text) noexcept;
  // Writes what is buffered, fsyncs and closes; throws OutputError (also for a deferred failure).
  // Inside the folder of an OutputTransaction not committed yet the fsync is left to commit(),
  // which fsyncs every file there after its last write.
  void close();

 private:
  void flush_buffer();
  [[nodiscard]] int write_out(std::string_view text) noexcept;  // 0 or errno
  std::filesystem::path file_;
  int fd_ = -1;
  std::string buffer_;
  int deferred_errno_ = 0;
};

// Writes text to file (open, write, fsync, close, each checked); throws OutputError.
void write_file(const std::filesystem::path& file, std::string_view text);

// The name of the marker file every committed result folder holds (its content: the command).
inline constexpr std::string_view kResultMarker = ".cats-result";

// Whether dir may be replaced by a new result: it is empty, or it holds the marker, or (a result
// written before the marker existed) a metrics.json, comparison.txt or sweep.csv at its top.
[[nodiscard]] bool looks_like_cats_result(const std::filesystem::path& dir);

class OutputTransaction {
 public:
  // Checks the target first: absent, or a folder looks_like_cats_result() accepts; anything else
  // is refused with ScenarioError (a result replaces its folder as a whole, so cats never
  // replaces a folder it did not write). Creates the target's parent folders (OutputError if it
  // cannot) and a uniquely named temporary folder beside the target, .<leaf>.cats-tmp-<unique>.
  // kind: "run", "compare" or "sweep", written into the marker.
  OutputTransaction(const std::filesystem::path& target, std::string_view kind);
  // Without commit(): removes the temporary folder and everything in it.
  ~OutputTransaction();
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;

  // Where the command writes everything (the temporary folder).
  [[nodiscard]] const std::filesystem::path& dir() const noexcept { return tmp_; }

  // Runs write (which writes under dir()) and rethrows an OutputError about a path under dir()
  // as one about the same path under the target, saying that the target is left as it was.
  template <class F>
  void write(F&& write) const {
    try {
      write();
    } catch (const OutputError& e) {
      throw relocated(e);
    }
  }

  // Writes the marker, fsyncs every file and folder under dir(), swaps dir() in for the target
  // (Linux renameat2 RENAME_EXCHANGE; elsewhere the old folder is renamed aside first and put
  // back if the second rename fails), fsyncs the parent and removes the previous result. A folder
  // inside the previous result that is a result of its own (it holds the marker, or a sweep.csv)
  // and has no namesake in the new one is moved into the new one first: a compare into
  // results/<name> keeps the sweep in results/<name>/sweep.
  // Throws OutputError; the previous result then stays where it was.
  void commit();

 private:
  [[nodiscard]] OutputError relocated(const OutputError& e) const;
  void commit_unmapped();

  std::filesystem::path shown_;   // the target as given
  std::filesystem::path target_;  // absolute, normalised
  std::filesystem::path tmp_;
  std::string kind_;
  bool committed_ = false;
};

}  // namespace cats
