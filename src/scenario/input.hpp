#pragma once
// Internal: the first checks on untrusted input, before any parser sees it.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace cats::detail {

// Size limits (docs/scenario.md): a scenario is text a person writes (the largest shipped one is
// 4 kB); a CSV signal of 64 MiB holds ~3 million rows, 14 hours at 60 Hz.
inline constexpr std::uintmax_t kMaxScenarioBytes = std::uintmax_t{1} << 20;
inline constexpr std::uintmax_t kMaxCsvBytes = std::uintmax_t{64} << 20;

// The whole of file, which must be a regular file (not a directory, device, FIFO or socket) of at
// most max_bytes. Opens without blocking (a FIFO cannot hang the caller) and checks the opened
// file, not the name. what names the kind of file in messages ("scenario", "CSV"). Throws
// ScenarioError: "<file>: <what> file <what is wrong>".
[[nodiscard]] std::string read_input_file(const std::filesystem::path& file, std::string_view what,
                                          std::uintmax_t max_bytes);

// Numeric columns of a comma-separated file (at most kMaxCsvBytes): a header row naming the
// columns, then one row of numbers each. Cells are trimmed and may be quoted ("t_s"); a UTF-8 byte
// order mark and blank lines are skipped; a file cats marked incomplete (results.hpp) is refused.
struct CsvColumns {
  std::vector<std::string> header;
  std::vector<std::string> names;             // required, then the optional ones present
  std::vector<std::vector<double>> columns;   // in the order of names, one value per data row
  std::vector<std::size_t> lines;             // the file line of each data row (from 1)
};
// Every name in required must be in the header; each in optional is read when it is. Every cell
// read must be a finite number. Throws ScenarioError "<file>:<line>: column '<name>': expected …".
// missing_as_nan: an empty cell or "nan", "NaN", "NA" is read as NaN instead (a logger's dropout).
[[nodiscard]] CsvColumns read_csv_columns(const std::filesystem::path& file, const std::vector<std::string>& required,
                                          const std::vector<std::string>& optional, bool missing_as_nan = false);

[[nodiscard]] bool valid_utf8(std::string_view text);

// Rejects TOML text that toml++ 3.3.0 cannot be trusted with: a non-ASCII byte outside strings
// and comments (where TOML allows none, and where 3.3.0 reaches an "unreachable" branch on some
// of them, e.g. C2 B7), and malformed UTF-8 anywhere. Throws ScenarioError
// "<file>:<line>:<column>: ..." (column in bytes, from 1); file may be "--set x.y".
void check_toml_text(std::string_view text, const std::string& file);
// The same check: the message, or "" when text may be parsed.
[[nodiscard]] std::string toml_text_problem(std::string_view text, const std::string& file);

}  // namespace cats::detail
