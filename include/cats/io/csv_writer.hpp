#pragma once
// trajectory.csv written row by row while the run goes (a RowSink, cats/sim/sink.hpp): the
// header, one line per output instant, and for a run that did not finish a last line
// "# incomplete: <why>" (kIncompleteMarker). Values are written as the shortest text that reads
// back to the same double (fmt's "{}", compiled): reruns are bit-identical.
// The other formats (MAT, HDF5) are TrajectoryFiles beside this one (cats/io/trajectory_file.hpp).
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cats/io/output.hpp"
#include "cats/io/trajectory_file.hpp"

namespace cats {

// The last line of a CSV that cats wrote for a run that did not finish (diverged or
// interrupted): "# incomplete: <why>". The scenario loader refuses such a file as a table.
inline constexpr std::string_view kIncompleteMarker = "# incomplete:";

// The longest text format_shortest() writes ("-2.2250738585072014e-308").
inline constexpr std::size_t kMaxShortestChars = 32;

// Writes v as fmt::format("{}", v) does (shortest round-trip) at out; returns the end. Needs
// kMaxShortestChars of room.
char* format_shortest(double v, char* out) noexcept;

class CsvTrajectoryWriter final : public TrajectoryFile {
 public:
  // Creates (truncates) file; throws OutputError. Meant for a file inside an OutputTransaction's
  // folder: a failed run leaves a partial file that the uncommitted transaction removes.
  explicit CsvTrajectoryWriter(const std::filesystem::path& file);

  void begin(std::span<const std::string> columns, std::size_t expected_rows) override;
  // Never throws: a write failure is recorded, later rows are dropped, and end() reports it.
  void row(std::span<const double> values) noexcept override;
  // The incomplete marker if the run did not finish; flush, fsync, close. Throws OutputError.
  void end(const RunEnd& how) override;
  // The metrics stay in metrics.json only.
  void add_metrics(const Metrics& /*metrics*/) override {}

 private:
  FileWriter out_;
  std::vector<char> line_;
};

}  // namespace cats
