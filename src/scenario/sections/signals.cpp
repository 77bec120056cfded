// [load] and [reference]: a signal each, by type (docs/scenario.md), and CSV time series.
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cats/names.hpp"
#include "../input.hpp"
#include "../sections.hpp"

namespace cats {

namespace detail {
// A load or reference signal. unit is the suffix its value keys carry: "n" or "m".
Signal parse_signal(Section& sec, const std::string& unit, const std::string& default_type,
                    const std::filesystem::path& base_dir) {
  const std::string type = sec.choice("type", default_type, signal_type_names(unit == "n"));
  auto key = [&unit](const char* stem) { return fmt::format("{}_{}", stem, unit); };
  // Values: |F| <= 1e12 N (2e5 times eq. 28's peak), |x| <= 100 m; slopes reach that in 1 ms;
  // times within 1e9 s; frequencies up to 10 kHz (100 times the servo valve's bandwidth).
  const Range value = unit == "n" ? Range::symmetric(1e12) : Range::symmetric(100.0);
  const Range slope = unit == "n" ? Range::symmetric(1e15) : Range::symmetric(1e5);
  constexpr Range time = Range::non_negative(1e9);
  if (type == "paper") return Signal::paper_load();
  if (type == "constant") return Signal::constant(sec.number(key("value"), 0.0, value));
  if (type == "step") {
    return Signal(Signal::Step{sec.number(key("initial"), 0.0, value), sec.number(key("final"), 0.0, value),
                               sec.number("time_s", 0.0, time)});
  }
  if (type == "ramp") {
    const double start = sec.number("start_s", 0.0, time);
    const double end = sec.number("end_s", std::numeric_limits<double>::max(), time);
    if (end < start) sec.fail("end_s", fmt::format("expected end_s >= start_s = {}, got {}", start, end));
    return Signal(Signal::Ramp{sec.number(key("initial"), 0.0, value),
                               sec.number(fmt::format("slope_{}_per_s", unit), 0.0, slope), start, end});
  }
  if (type == "sine") {
    return Signal(Signal::Sine{sec.number(key("offset"), 0.0, value), sec.number(key("amplitude"), 0.0, value),
                               sec.number("frequency_hz", 1.0, Range::non_negative(1e4)),
                               sec.number("phase_rad", 0.0, Range::symmetric(1e3))});
  }
  if (type == "table") {
    std::vector<double> t = sec.numbers("time_s", time);
    std::vector<double> v = sec.numbers(key("value"), value);
    if (t.size() != v.size()) {
      sec.fail(key("value"), fmt::format("expected as many values as time_s entries ({}), got {}", t.size(), v.size()));
    }
    for (std::size_t i = 1; i < t.size(); ++i) {
      if (!(t[i] > t[i - 1])) sec.fail("time_s", fmt::format("expected strictly increasing times, entry {} is {} after {}", i, t[i], t[i - 1]));
    }
    return Signal(Signal::Table{std::move(t), std::move(v)});
  }
  // csv
  const std::string file = sec.string("file", "");
  if (file.empty()) sec.fail("file", "missing (the CSV file of a csv signal is required)");
  const std::string time_col = sec.string("time_column", "t_s");
  const std::string value_col = sec.string("value_column", "");
  if (value_col.empty()) sec.fail("value_column", "missing (the CSV column holding the values is required)");
  const std::filesystem::path path = std::filesystem::path(file).is_absolute() ? std::filesystem::path(file) : base_dir / file;
  try {
    return load_csv_signal(path, time_col, value_col);
  } catch (const ScenarioError& e) {
    // The CSV's own file and line, prefixed by the scenario key that names it.
    sec.fail("file", e.what());
  }
}

void parse_load_section(Section& load, Scenario& sc) {
  sc.load_lever_arm_m = load.number("lever_arm_m", 5.0, Range::positive(100.0));
  sc.load_force_n = parse_signal(load, "n", "paper", sc.file.parent_path());
}

void parse_reference_section(Section& ref, Scenario& sc) {
  sc.reference_m = parse_signal(ref, "m", "constant", sc.file.parent_path());
}

}  // namespace detail

Signal load_csv_signal(const std::filesystem::path& file, const std::string& time_column,
                       const std::string& value_column) {
  const std::string name = file.string();
  std::string text = detail::read_input_file(file, "CSV", detail::kMaxCsvBytes);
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
  const std::vector<std::string> header = split(line);
  auto find = [&](const std::string& col) {
    const auto it = std::find(header.begin(), header.end(), col);
    if (it == header.end()) {
      throw ScenarioError(fmt::format("{}:1: no column '{}' in header (columns: {}){}", name, col, fmt::join(header, ", "),
                                      delimiter_hint(line)));
    }
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t tc = find(time_column);
  const std::size_t vc = find(value_column);
  std::vector<double> t, v;
  while (next_line(line)) {
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    if (line.rfind("# incomplete:", 0) == 0) {  // cats/io/results.hpp: a run that did not finish
      throw ScenarioError(fmt::format("{}:{}: the file is marked incomplete ({}); expected a complete table", name,
                                      line_no, line.substr(2)));
    }
    const std::vector<std::string> cells = split(line);
    auto cell = [&](std::size_t c, const std::string& col) {
      if (c >= cells.size()) {
        throw ScenarioError(fmt::format("{}:{}: missing column '{}'{}", name, line_no, col, delimiter_hint(line)));
      }
      std::size_t used = 0;
      double x = std::numeric_limits<double>::quiet_NaN();
      try {
        x = std::stod(cells[c], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != cells[c].size() || cells[c].empty() || !std::isfinite(x)) {
        throw ScenarioError(fmt::format("{}:{}: column '{}': expected a finite number, got '{}'{}", name, line_no, col,
                                        cells[c], delimiter_hint(line)));
      }
      return x;
    };
    const double ti = cell(tc, time_column);
    const double vi = cell(vc, value_column);
    if (!(ti >= 0.0 && ti <= 1e9)) {  // as for time_s of a table
      throw ScenarioError(fmt::format("{}:{}: column '{}': expected a time >= 0 and <= 1e+09 s, got {}", name, line_no,
                                      time_column, ti));
    }
    if (!t.empty() && !(ti > t.back())) {
      throw ScenarioError(fmt::format("{}:{}: column '{}': expected strictly increasing times, got {} after {}", name,
                                      line_no, time_column, ti, t.back()));
    }
    t.push_back(ti);
    v.push_back(vi);
  }
  if (t.empty()) throw ScenarioError(fmt::format("{}: no data rows after the header", name));
  return Signal(Signal::Table{std::move(t), std::move(v)});
}

}  // namespace cats
