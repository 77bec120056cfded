#pragma once
// What every parameter struct shares: the problems validate() reports, the ranges a key's value
// must lie in, and the reader a registry entry parses its TOML section with.
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace cats {

// One invalid parameter: the key (as in the TOML section), what was expected, what was given.
struct ParamProblem {
  std::string key;
  std::string expected;
  std::string got;
};

// The loop that parameters are checked for: some checks depend on the mode (PID's τ = 0, a pure
// difference, needs a sample period to divide by; ADRC's Euler ESO is stable only for ω_o·Ts < 2).
struct ValidationContext {
  bool sampled = false;
  double sample_period_s = 0.0;  // sampled only

  [[nodiscard]] static constexpr ValidationContext continuous() { return {}; }
  [[nodiscard]] static constexpr ValidationContext sampled_every(double period_s) { return {true, period_s}; }
};

// "who: invalid parameters: key expected …, got …; …" (the text of std::invalid_argument).
[[nodiscard]] std::string describe_problems(std::string_view who, const std::vector<ParamProblem>& problems);
// Throws std::invalid_argument listing every problem, if there is any (constructors call it).
void throw_if_invalid(std::string_view who, const std::vector<ParamProblem>& problems);

// The interval a key's value must lie in: [lo, hi], or (lo, hi] when lo_open. Every number a
// scenario gives has one, wide but physical (docs/scenario.md says why for each), so that a typo
// such as 1e300 is an input error and not a run that "completes" on nonsense.
struct Range {
  double lo;
  double hi;
  bool lo_open = false;

  // (0, hi]
  static constexpr Range positive(double hi) { return {0.0, hi, true}; }
  // [0, hi]
  static constexpr Range non_negative(double hi) { return {0.0, hi, false}; }
  // [lo, hi]
  static constexpr Range closed(double lo, double hi) { return {lo, hi, false}; }
  // [-bound, bound]
  static constexpr Range symmetric(double bound) { return {-bound, bound, false}; }

  [[nodiscard]] bool contains(double v) const { return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi; }
  // "a finite number >= 0 and <= 1e+10"
  [[nodiscard]] std::string text() const;
  // Appends {key, text(), v} to problems when v is outside.
  void check(std::string_view key, double v, std::vector<ParamProblem>& problems) const;
};

// One enum's names, in one place: {name, value} pairs (the first is listed first).
template <class E>
using NameTable = std::vector<std::pair<std::string, E>>;

template <class E>
[[nodiscard]] std::string_view enum_name(const NameTable<E>& table, E value) {
  for (const auto& [name, v] : table) {
    if (v == value) return name;
  }
  return "?";
}
template <class E>
[[nodiscard]] std::optional<E> enum_value(const NameTable<E>& table, std::string_view name) {
  for (const auto& [n, v] : table) {
    if (n == name) return v;
  }
  return std::nullopt;
}
template <class E>
[[nodiscard]] std::vector<std::string> enum_names(const NameTable<E>& table) {
  std::vector<std::string> out;
  for (const auto& [n, v] : table) out.push_back(n);
  return out;
}

// Documentation of one key for `cats list`: a one-line description, and its unit where the
// key's name has no SI suffix (beta1) or the suffix needs saying (V/m).
struct KeyDoc {
  constexpr KeyDoc() = default;
  constexpr KeyDoc(std::string_view text_, std::string_view unit_ = {}) : text(text_), unit(unit_) {}  // NOLINT: {"…"}
  std::string_view text;
  std::string_view unit;
};

// Typed, validating access to one [section] of a scenario file, for a registry entry's parser.
// Every getter returns the default when the key is absent, checks the value otherwise, and
// throws ScenarioError naming file, line, section.key, what was expected and what was given.
// Keys not read are rejected after parsing, listing the known ones.
class SectionReader {
 public:
  virtual ~SectionReader() = default;

  [[nodiscard]] virtual bool has(std::string_view key) const = 0;
  virtual double number(std::string_view key, double def, Range range, KeyDoc doc = {}) = 0;
  virtual std::optional<double> optional_number(std::string_view key, Range range, KeyDoc doc = {}) = 0;
  // A non-empty array of numbers, each in range; nullopt when absent (listed as "unset").
  virtual std::optional<std::vector<double>> optional_numbers(std::string_view key, Range range, KeyDoc doc = {}) = 0;
  // An integer in [lo, hi].
  virtual long long integer(std::string_view key, long long def, long long lo, long long hi, KeyDoc doc = {}) = 0;
  virtual bool boolean(std::string_view key, bool def, KeyDoc doc = {}) = 0;
  virtual std::string string(std::string_view key, std::string def, KeyDoc doc = {}) = 0;
  virtual std::string choice(std::string_view key, std::string def, const std::vector<std::string>& allowed,
                             KeyDoc doc = {}) = 0;
  // [section.key], a table inside this one (absent: an empty one); what says what it holds.
  // Call finish() on it when read.
  [[nodiscard]] virtual std::unique_ptr<SectionReader> sub_table(std::string_view key, const std::string& what) = 0;
  // Rejects every key not read (UnknownKeyError, listing the known ones).
  virtual void finish() const = 0;
  // "file:line: section.key: message" as a ScenarioError.
  [[noreturn]] virtual void fail(std::string_view key, const std::string& message) const = 0;
  // The same text, for a warning about a value that loads.
  [[nodiscard]] virtual std::string note(std::string_view key, const std::string& message) const = 0;
  // Every problem at once, each "file:line: section.key: expected …, got …" (one per line).
  [[noreturn]] void fail(const std::vector<ParamProblem>& problems) const;

  template <class E>
  E enumeration(std::string_view key, E def, const NameTable<E>& table, KeyDoc doc = {}) {
    return *enum_value(table, choice(key, std::string(enum_name(table, def)), enum_names(table), doc));
  }
};

}  // namespace cats
