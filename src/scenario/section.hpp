#pragma once
// Internal: typed, validating access to one [section] of a scenario file.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include "cats/scenario/scenario.hpp"

namespace cats::detail {

enum class Range { finite, positive, non_negative };

inline std::string describe_node(const toml::node& n) {
  std::ostringstream os;
  if (n.is_string()) {
    os << '"' << n.value_or(std::string()) << '"';
  } else if (n.is_table()) {
    os << "a table";
  } else if (n.is_array()) {
    os << "an array";
  } else {
    n.visit([&os](auto&& v) { os << v; });
  }
  return os.str();
}

// "file:line" for a node read from the file; "file (--set)" for one an override put there
// (toml++ does not copy source positions, so those have line 0); "file" without a node.
inline std::string where(const std::string& file, const toml::node* n) {
  if (n && n->source().begin.line > 0) return fmt::format("{}:{}", file, n->source().begin.line);
  if (n) return fmt::format("{} (--set)", file);
  return file;
}

// One [section] of the file: typed getters that remember which keys were read, and a finish()
// that rejects the rest. Every error names file, line, section.key and what was expected.
class Section {
 public:
  Section(const toml::table* table, std::string name, const std::string& file)
      : table_(table), name_(std::move(name)), file_(file) {}

  [[nodiscard]] bool present() const { return table_ != nullptr; }
  [[nodiscard]] bool has(std::string_view key) const { return table_ && table_->get(key); }

  [[noreturn]] void fail(std::string_view key, const std::string& message) const {
    const toml::node* n = table_ ? table_->get(key) : nullptr;
    throw ScenarioError(fmt::format("{}: {}.{}: {}", where(n), name_, key, message));
  }

  [[noreturn]] void expected(std::string_view key, const std::string& what) const {
    const toml::node* n = table_->get(key);
    fail(key, fmt::format("expected {}, got {}", what, describe_node(*n)));
  }

  double number(std::string_view key, double def, Range range = Range::finite) {
    const toml::node* n = take(key);
    if (!n) return def;
    if (!n->is_number()) expected(key, fmt::format("a number ({})", range_text(range)));
    const double v = n->value<double>().value_or(std::numeric_limits<double>::quiet_NaN());
    check_range(key, v, range);
    return v;
  }

  std::optional<double> optional_number(std::string_view key, Range range = Range::finite) {
    if (!has(key)) {
      take(key);
      return std::nullopt;
    }
    return number(key, 0.0, range);
  }

  // An integer in [lo, hi] (a float with an integral value is accepted, e.g. 1e3).
  long long integer(std::string_view key, long long def, long long lo, long long hi) {
    const toml::node* n = take(key);
    if (!n) return def;
    const std::string what = fmt::format("an integer in [{}, {}]", lo, hi);
    if (!n->is_number()) expected(key, what);
    const double v = n->value<double>().value_or(std::numeric_limits<double>::quiet_NaN());
    if (!(v >= static_cast<double>(lo) && v <= static_cast<double>(hi)) || v != std::floor(v)) expected(key, what);
    if (n->is_integer()) return n->value<long long>().value_or(def);
    return static_cast<long long>(v);
  }

  bool boolean(std::string_view key, bool def) {
    const toml::node* n = take(key);
    if (!n) return def;
    if (!n->is_boolean()) expected(key, "true or false");
    return n->value_or(def);
  }

  std::string string(std::string_view key, std::string def) {
    const toml::node* n = take(key);
    if (!n) return def;
    if (!n->is_string()) expected(key, "a string");
    return n->value_or(def);
  }

  std::string choice(std::string_view key, std::string def, const std::vector<std::string>& allowed) {
    std::string v = string(key, def);
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      expected(key, fmt::format("one of {}", fmt::join(allowed, ", ")));
    }
    return v;
  }

  std::vector<double> numbers(std::string_view key, Range range = Range::finite) {
    const toml::node* n = take(key);
    if (!n) fail(key, "missing (an array of numbers is required)");
    const toml::array* arr = n->as_array();
    if (!arr || arr->empty()) expected(key, "a non-empty array of numbers");
    std::vector<double> out;
    for (const toml::node& item : *arr) {
      if (!item.is_number()) expected(key, "an array of numbers");
      out.push_back(item.value<double>().value_or(0.0));
      check_range(key, out.back(), range);
    }
    return out;
  }

  [[nodiscard]] const toml::node* raw(std::string_view key) const { return table_ ? table_->get(key) : nullptr; }
  void mark(std::string_view key) { used_.emplace(key); }

  void check_range(std::string_view key, double v, Range range) const {
    const bool ok = std::isfinite(v) && (range == Range::finite || (range == Range::positive && v > 0.0) ||
                                         (range == Range::non_negative && v >= 0.0));
    if (!ok) fail(key, fmt::format("expected {}, got {}", range_text(range), v));
  }

  // Rejects every key not read. Call after all getters.
  void finish() const {
    if (!table_) return;
    for (auto&& [key, node] : *table_) {
      if (used_.count(key.str())) continue;
      throw UnknownKeyError(fmt::format("{}: [{}]: unknown key '{}' (known keys: {})", where(&node), name_, key.str(),
                                      fmt::join(used_, ", ")));
    }
  }

  [[nodiscard]] std::string where(const toml::node* n) const { return detail::where(file_, n); }

  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  static std::string range_text(Range r) {
    switch (r) {
      case Range::positive: return "a finite number > 0";
      case Range::non_negative: return "a finite number >= 0";
      case Range::finite: break;
    }
    return "a finite number";
  }

  const toml::node* take(std::string_view key) {
    used_.emplace(key);
    return table_ ? table_->get(key) : nullptr;
  }

  const toml::table* table_;
  std::string name_;
  const std::string& file_;
  std::set<std::string, std::less<>> used_;
};

inline Section section(const toml::table& root, std::string_view name, const std::string& file) {
  const toml::node* n = root.get(name);
  if (n && !n->is_table()) {
    throw ScenarioError(fmt::format("{}: [{}] must be a table", where(file, n), name));
  }
  return Section(n ? n->as_table() : nullptr, std::string(name), file);
}

// A load or reference signal from its section. unit is the suffix its value keys carry ("n", "m").
Signal parse_signal(Section& sec, const std::string& unit, const std::string& default_type,
                    const std::filesystem::path& base_dir);
// Table 1 parameters read over defaults p, validated (positive J, A, V0, L, βe, kq·kv; Ps > Pt; ...).
ReducedParams parse_reduced(Section& sec, ReducedParams p);

}  // namespace cats::detail
