#include "input.hpp"

#include <cctype>
#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/scenario/scenario.hpp"

namespace cats::detail {
namespace {

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  [[nodiscard]] int get() const { return fd_; }

 private:
  int fd_;
};

std::string open_error(int err) {
  switch (err) {
    case ELOOP: return "cannot be opened: too many levels of symbolic links (a symlink loop?)";
    case ENOTDIR: return "cannot be opened: a component of the path is not a folder";
    case EACCES: return "cannot be opened: permission denied";
    default: return fmt::format("cannot be opened: {}", std::strerror(err));
  }
}

const char* kind(mode_t mode) {
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a file";
}

std::string size_text(std::uintmax_t bytes) {
  return bytes % (1u << 20) == 0 ? fmt::format("{} MiB", bytes >> 20) : fmt::format("{} bytes", bytes);
}

// Bytes a UTF-8 sequence starting with lead takes (0: not a lead byte), and the range its second
// byte must lie in (excluding overlong forms, surrogates and code points above U+10FFFF).
int utf8_length(unsigned char lead, unsigned char& lo, unsigned char& hi) {
  lo = 0x80;
  hi = 0xBF;
  if (lead >= 0xC2 && lead <= 0xDF) return 2;
  if (lead >= 0xE0 && lead <= 0xEF) {
    if (lead == 0xE0) lo = 0xA0;
    if (lead == 0xED) hi = 0x9F;
    return 3;
  }
  if (lead >= 0xF0 && lead <= 0xF4) {
    if (lead == 0xF0) lo = 0x90;
    if (lead == 0xF4) hi = 0x8F;
    return 4;
  }
  return 0;
}

}  // namespace

bool valid_utf8(std::string_view text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) continue;
    unsigned char lo = 0, hi = 0;
    const int len = utf8_length(c, lo, hi);
    if (len == 0 || i + static_cast<std::size_t>(len) > text.size()) return false;
    for (int k = 1; k < len; ++k) {
      const auto b = static_cast<unsigned char>(text[i + static_cast<std::size_t>(k)]);
      if (!(k == 1 ? b >= lo && b <= hi : b >= 0x80 && b <= 0xBF)) return false;
    }
    i += static_cast<std::size_t>(len) - 1;
  }
  return true;
}

std::string read_input_file(const std::filesystem::path& file, std::string_view what, std::uintmax_t max_bytes) {
  const std::string name = file.string();
  auto fail = [&](const std::string& why) -> ScenarioError {
    return ScenarioError(fmt::format("{}: {} file {}", name, what, why));
  };
  const Fd fd(::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
  if (fd.get() < 0 && errno == ENOENT) {
    std::error_code ec;
    const std::filesystem::path tried = std::filesystem::absolute(file, ec);
    throw ScenarioError(ec || tried == file ? fmt::format("{}: no such {} file", name, what)
                                            : fmt::format("{}: no such {} file (tried {})", name, what, tried.string()));
  }
  if (fd.get() < 0) throw fail(open_error(errno));
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) throw fail(fmt::format("cannot be read: {}", std::strerror(errno)));
  if (S_ISDIR(st.st_mode)) throw fail("is a directory");
  if (!S_ISREG(st.st_mode)) throw fail(fmt::format("is not a regular file (it is {})", kind(st.st_mode)));
  const auto too_big = [&](std::uintmax_t got) {
    return fail(fmt::format("is too large: {} bytes, more than the limit of {}", got, size_text(max_bytes)));
  };
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes) throw too_big(static_cast<std::uintmax_t>(st.st_size));
  std::string text;
  text.resize(static_cast<std::size_t>(st.st_size));
  std::size_t used = 0;
  while (true) {
    if (used == text.size()) {
      if (text.size() > max_bytes) throw too_big(text.size());  // it grew while we read it
      text.resize(std::min<std::uintmax_t>(max_bytes + 1, text.size() + 4096));
    }
    const ssize_t n = ::read(fd.get(), text.data() + used, text.size() - used);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw fail(fmt::format("cannot be read: {}", std::strerror(errno)));
    if (n == 0) break;
    used += static_cast<std::size_t>(n);
  }
  if (used > max_bytes) throw too_big(used);
  text.resize(used);
  return text;
}

void check_toml_text(std::string_view text, const std::string& file) {
  if (std::string why = toml_text_problem(text, file); !why.empty()) throw ScenarioError(why);
}

std::string toml_text_problem(std::string_view text, const std::string& file) {
  enum class State { bare, comment, basic, literal, multiline_basic, multiline_literal };
  State state = State::bare;
  std::size_t line = 1, line_start = 0;
  auto problem = [&](std::size_t at, const std::string& why) {
    return fmt::format("{}:{}:{}: {}", file, line, at - line_start + 1, why);
  };
  auto run_of = [&](std::size_t at, char c) {
    std::size_t k = 0;
    while (at + k < text.size() && text[at + k] == c) ++k;
    return k;
  };
  // Where a '[' opens a table header rather than an array: outside any array value, as the
  // first thing on its line. toml++ 3.3.0 asserts (Debug) that a header's first key starts with
  // a key character or a quote, so a header such as "[#" is reported here instead.
  std::size_t array_depth = 0;
  char last = '\n';  // the last significant byte outside strings and comments
  auto header_problem = [&](std::size_t at) -> std::string {
    std::size_t k = at + 1;
    if (k < text.size() && text[k] == '[') ++k;
    while (k < text.size() && (text[k] == ' ' || text[k] == '\t')) ++k;
    const char n = k < text.size() ? text[k] : '\n';
    const bool key_start = std::isalnum(static_cast<unsigned char>(n)) != 0 || n == '_' || n == '-' || n == '"' ||
                           n == '\'';
    if (key_start) return {};
    return problem(k, "a table header must begin with a key (letters, digits, '_', '-' or a quoted key)");
  };
  // A value that begins with a digit or a sign (a number, a date or a time): toml++ 3.3.0 reads
  // ahead of such a value, so a quote inside it does not open a string there and a non-ASCII
  // byte behind that quote reaches the same "unreachable" branch (tests/fuzz found a=6'·' and
  // a=[6['·']). TOML never allows a quote inside or directly after a value: reported here.
  // Its lookahead ends only at whitespace, ',', ']', '}', '#' or a line end (a space between a
  // date and a time does not end it).
  bool in_number = false;
  auto ends_value = [](unsigned char b) {
    return b == ' ' || b == '\t' || b == '\r' || b == '\n' || b == ',' || b == ']' || b == '}' || b == '#';
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (state == State::bare) {
      if (in_number) {
        const bool date_time_space =
            c == ' ' && i + 1 < text.size() && std::isdigit(static_cast<unsigned char>(text[i + 1])) != 0;
        if (c == '"' || c == '\'') {
          return problem(i, "a quote inside or directly after a value (TOML needs ',', ']', '}', a comment or a line end "
                            "after a value)");
        }
        in_number = !ends_value(c) || date_time_space;
      } else if ((std::isdigit(c) != 0 || c == '+' || c == '-') &&
                 (last == '=' || (array_depth > 0 && (last == '[' || last == ',')))) {
        in_number = true;
      }
    }
    if (state == State::bare && c == '[') {
      if (array_depth > 0 || last == '=' || last == ',') {
        ++array_depth;
      } else if (last == '\n') {
        if (std::string why = header_problem(i); !why.empty()) return why;
      }
    } else if (state == State::bare && c == ']' && array_depth > 0) {
      --array_depth;
    }
    if (c == '\n') {
      if (array_depth == 0 && state != State::multiline_basic && state != State::multiline_literal) last = '\n';
    } else if (state == State::bare && c != ' ' && c != '\t' && c != '\r' && c != '#' && c != '"' && c != '\'') {
      last = static_cast<char>(c);
    } else if (state == State::bare && (c == '"' || c == '\'')) {
      last = 'v';  // a string value or a quoted key
    }
    if (c >= 0x80) {
      if (state == State::bare) {
        return problem(i, fmt::format("non-ASCII byte 0x{:02X} outside a string or comment (TOML allows them only "
                                      "inside quoted strings and comments)", c));
      }
      unsigned char lo = 0, hi = 0;
      const int len = utf8_length(c, lo, hi);
      bool ok = len > 0 && i + static_cast<std::size_t>(len) <= text.size();
      for (int k = 1; ok && k < len; ++k) {
        const auto b = static_cast<unsigned char>(text[i + static_cast<std::size_t>(k)]);
        ok = k == 1 ? b >= lo && b <= hi : b >= 0x80 && b <= 0xBF;
      }
      if (!ok) return problem(i, fmt::format("invalid UTF-8 (byte 0x{:02X})", c));
      i += static_cast<std::size_t>(len) - 1;
      continue;
    }
    if (c == '\n') {
      ++line;
      line_start = i + 1;
      if (state == State::comment || state == State::basic || state == State::literal) state = State::bare;
      continue;
    }
    switch (state) {
      case State::bare:
        if (c == '#') {
          state = State::comment;
        } else if (c == '"' || c == '\'') {
          const std::size_t k = run_of(i, static_cast<char>(c));
          if (k >= 3) {
            state = c == '"' ? State::multiline_basic : State::multiline_literal;
            i += 2;
          } else if (k == 2) {
            i += 1;  // an empty string
          } else {
            state = c == '"' ? State::basic : State::literal;
          }
        }
        break;
      case State::comment: break;
      case State::basic:
      case State::multiline_basic:
        if (c == '\\') {
          // An escape: the next byte is not a delimiter (a line ending continues the line).
          if (i + 1 < text.size() && text[i + 1] != '\n' && static_cast<unsigned char>(text[i + 1]) < 0x80) ++i;
        } else if (c == '"') {
          if (state == State::basic) {
            state = State::bare;
          } else if (const std::size_t k = run_of(i, '"'); k >= 3) {
            i += std::min<std::size_t>(k, 5) - 1;  // up to two quotes belong to the content
            state = State::bare;
          }
        }
        break;
      case State::literal:
      case State::multiline_literal:
        if (c == '\'') {
          if (state == State::literal) {
            state = State::bare;
          } else if (const std::size_t k = run_of(i, '\''); k >= 3) {
            i += std::min<std::size_t>(k, 5) - 1;
            state = State::bare;
          }
        }
        break;
    }
  }
  return {};
}

CsvColumns read_csv_columns(const std::filesystem::path& file, const std::vector<std::string>& required,
                            const std::vector<std::string>& optional, bool missing_as_nan) {
  const std::string name = file.string();
  std::string text = read_input_file(file, "CSV", kMaxCsvBytes);
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // a UTF-8 byte order mark (spreadsheets write one)
  // Cells are trimmed and may be quoted ("t_s"); cats reads commas only.
  auto split = [](std::string_view line) {
    std::vector<std::string> cells;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      std::string_view cell = line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
      const auto b = cell.find_first_not_of(" \t\r");
      const auto e = cell.find_last_not_of(" \t\r");
      cell = b == std::string_view::npos ? std::string_view() : cell.substr(b, e - b + 1);
      if (cell.size() >= 2 && cell.front() == '"' && cell.back() == '"') cell = cell.substr(1, cell.size() - 2);
      cells.emplace_back(cell);
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    return cells;
  };
  auto delimiter_hint = [](std::string_view line) -> std::string {
    if (line.find(',') != std::string_view::npos) return "";
    if (line.find(';') != std::string_view::npos) return " (the line has ';' but no ',': cats reads comma-separated values)";
    if (line.find('\t') != std::string_view::npos) return " (the line has tabs but no ',': cats reads comma-separated values)";
    return "";
  };
  std::string_view rest = text;
  std::size_t line_no = 0;
  auto next_line = [&](std::string_view& line) {
    if (rest.empty()) return false;
    const std::size_t nl = rest.find('\n');
    line = rest.substr(0, nl);
    rest.remove_prefix(nl == std::string_view::npos ? rest.size() : nl + 1);
    ++line_no;
    return true;
  };
  std::string_view line;
  if (!next_line(line)) throw ScenarioError(fmt::format("{}:1: empty CSV file (expected a header row)", name));
  CsvColumns out;
  out.header = split(line);
  std::vector<std::size_t> index;
  auto find = [&](const std::string& col) {
    const auto it = std::find(out.header.begin(), out.header.end(), col);
    return it == out.header.end() ? std::string::npos : static_cast<std::size_t>(it - out.header.begin());
  };
  for (const std::string& col : required) {
    const std::size_t c = find(col);
    if (c == std::string::npos) {
      throw ScenarioError(fmt::format("{}:1: no column '{}' in header (columns: {}){}", name, col,
                                      fmt::join(out.header, ", "), delimiter_hint(line)));
    }
    out.names.push_back(col);
    index.push_back(c);
  }
  for (const std::string& col : optional) {
    if (const std::size_t c = find(col); c != std::string::npos) {
      out.names.push_back(col);
      index.push_back(c);
    }
  }
  out.columns.resize(out.names.size());
  while (next_line(line)) {
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    if (line.rfind("# incomplete:", 0) == 0) {  // cats/io/results.hpp: a run that did not finish
      throw ScenarioError(fmt::format("{}:{}: the file is marked incomplete ({}); expected a complete table", name,
                                      line_no, line.substr(2)));
    }
    const std::vector<std::string> cells = split(line);
    for (std::size_t i = 0; i < index.size(); ++i) {
      const std::size_t c = index[i];
      const std::string& col = out.names[i];
      if (c >= cells.size()) {
        throw ScenarioError(fmt::format("{}:{}: missing column '{}'{}", name, line_no, col, delimiter_hint(line)));
      }
      std::size_t used = 0;
      double x = std::numeric_limits<double>::quiet_NaN();
      if (missing_as_nan && (cells[c].empty() || cells[c] == "nan" || cells[c] == "NaN" || cells[c] == "NA")) {
        out.columns[i].push_back(x);
        continue;
      }
      try {
        x = std::stod(cells[c], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != cells[c].size() || cells[c].empty() || !std::isfinite(x)) {
        throw ScenarioError(fmt::format("{}:{}: column '{}': expected a finite number, got '{}'{}", name, line_no, col,
                                        cells[c], delimiter_hint(line)));
      }
      out.columns[i].push_back(x);
    }
    out.lines.push_back(line_no);
  }
  if (out.lines.empty()) throw ScenarioError(fmt::format("{}: no data rows after the header", name));
  return out;
}

}  // namespace cats::detail
