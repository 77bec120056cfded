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
  detail::CsvColumns csv = detail::read_csv_columns(file, {time_column, value_column}, {});
  std::vector<double>& t = csv.columns[0];
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!(t[i] >= 0.0 && t[i] <= 1e9)) {  // as for time_s of a table
      throw ScenarioError(fmt::format("{}:{}: column '{}': expected a time >= 0 and <= 1e+09 s, got {}", name,
                                      csv.lines[i], time_column, t[i]));
    }
    if (i > 0 && !(t[i] > t[i - 1])) {
      throw ScenarioError(fmt::format("{}:{}: column '{}': expected strictly increasing times, got {} after {}", name,
                                      csv.lines[i], time_column, t[i], t[i - 1]));
    }
  }
  return Signal(Signal::Table{std::move(t), std::move(csv.columns[1])});
}

}  // namespace cats
