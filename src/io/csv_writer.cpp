#include "cats/io/csv_writer.hpp"

#include <fmt/compile.h>
#include <fmt/format.h>

namespace cats {

char* format_shortest(double v, char* out) noexcept { return fmt::format_to(out, FMT_COMPILE("{}"), v); }

CsvTrajectoryWriter::CsvTrajectoryWriter(const std::filesystem::path& file) : out_(file) {}

void CsvTrajectoryWriter::begin(std::span<const std::string> columns, std::size_t /*expected_rows*/) {
  std::string header;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (c) header += ',';
    header += columns[c];
  }
  header += '\n';
  out_.append(header);
  line_.resize(columns.size() * (kMaxShortestChars + 1) + 1);
}

void CsvTrajectoryWriter::row(std::span<const double> values) noexcept {
  char* p = line_.data();
  for (std::size_t c = 0; c < values.size(); ++c) {
    if (c) *p++ = ',';
    p = format_shortest(values[c], p);
  }
  *p++ = '\n';
  out_.append_deferred(std::string_view(line_.data(), static_cast<std::size_t>(p - line_.data())));
}

void CsvTrajectoryWriter::end(const RunEnd& how) {
  if (!how.complete) {
    std::string why(how.error.empty() ? std::string_view("stopped early") : how.error);
    for (char& ch : why) {
      if (ch == '\n' || ch == '\r') ch = ' ';
    }
    out_.append(fmt::format("{} {}\n", kIncompleteMarker, why));
  }
  out_.close();
}

}  // namespace cats
