#pragma once
// Internal: typed, validating access to one [section] of a scenario file.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include "toml.hpp"

#include "cats/params.hpp"
#include "cats/registry.hpp"
#include "cats/scenario/scenario.hpp"
#include "plausible.hpp"

namespace cats::detail {

using cats::Range;

// `cats list`: while set, every Section records the keys its getters are asked for.
inline thread_local std::vector<KeyDescription>* key_sink = nullptr;
// scenario_numbers(): while set, every number() records the value it returns.
inline thread_local std::vector<NumericKeyValue>* value_sink = nullptr;

// The number a node holds. An integer is converted even where it has no exact double (above
// 2^53), so that an out-of-range integer is reported as itself rather than as "nan".
inline double node_number(const toml::node& n) {
  if (n.is_integer()) return static_cast<double>(n.value<std::int64_t>().value_or(0));
  return n.value<double>().value_or(std::numeric_limits<double>::quiet_NaN());
}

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

// A number node as the user wrote it: an integer exactly, a float in its shortest form.
inline std::string number_text(const toml::node& n) {
  if (n.is_integer()) return fmt::format("{}", n.value<std::int64_t>().value_or(0));
  return fmt::format("{}", node_number(n));
}

// "file:line" for a node read from the file (the overlay's file for a node an overlay gave);
// "file (--set)" for one an override put there (toml++ does not copy source positions, so those
// have line 0); "file" without a node.
inline std::string where(const std::string& file, const toml::node* n) {
  if (n && n->source().begin.line > 0) {
    const auto& path = n->source().path;
    return fmt::format("{}:{}", path && !path->empty() ? *path : file, n->source().begin.line);
  }
  if (n) return fmt::format("{} (--set)", file);
  return file;
}

// One [section] of the file: typed getters that remember which keys were read, and a finish()
// that rejects the rest. Every error names file, line, section.key and what was expected.
class Section final : public SectionReader {
 public:
  using SectionReader::fail;
  Section(const toml::table* table, std::string name, const std::string& file)
      : table_(table), name_(std::move(name)), file_(file) {}

  [[nodiscard]] bool present() const { return table_ != nullptr; }
  [[nodiscard]] bool has(std::string_view key) const override { return table_ && table_->get(key); }

  // key may name a key of a sub-table ("cylinders.rod_m"), as a ParamProblem of nested params does.
  [[noreturn]] void fail(std::string_view key, const std::string& message) const override {
    throw ScenarioError(note(key, message));
  }

  // "file:line: section.key: message", for a warning about a value that loads.
  [[nodiscard]] std::string note(std::string_view key, const std::string& message) const override {
    return fmt::format("{}: {}.{}: {}", where(node_at(key)), name_, key, message);
  }

  [[noreturn]] void expected(std::string_view key, const std::string& what) const {
    const toml::node* n = table_->get(key);
    fail(key, fmt::format("expected {}, got {}", what, describe_node(*n)));
  }

  double number(std::string_view key, double def, Range range, KeyDoc doc = {}) override {
    record(key, fmt::format("{}", def), range.text(), doc, range);
    const toml::node* n = take(key);
    double v = def;
    if (n) {
      if (!n->is_number()) expected(key, fmt::format("a number ({})", range.text()));
      v = node_number(*n);
      if (!range.contains(v)) fail(key, fmt::format("expected {}, got {}", range.text(), number_text(*n)));
    }
    if (value_sink) value_sink->push_back({name_, std::string(key), v, range});
    return v;
  }

  std::optional<double> optional_number(std::string_view key, Range range, KeyDoc doc = {}) override {
    record(key, "unset", range.text(), doc, range);
    if (!has(key)) {
      take(key);
      return std::nullopt;
    }
    return read_number(key, range);
  }

  std::optional<std::vector<double>> optional_numbers(std::string_view key, Range range, KeyDoc doc = {}) override {
    record(key, "unset", "an array, each " + range.text(), doc);
    if (!has(key)) {
      take(key);
      return std::nullopt;
    }
    return read_numbers(key, range);
  }

  // An integer in [lo, hi] (a float with an integral value is accepted, e.g. 1e3).
  long long integer(std::string_view key, long long def, long long lo, long long hi, KeyDoc doc = {}) override {
    const std::string what = fmt::format("an integer in [{}, {}]", lo, hi);
    record(key, fmt::format("{}", def), what, doc);
    const toml::node* n = take(key);
    if (!n) return def;
    if (!n->is_number()) expected(key, what);
    if (n->is_integer()) {  // compared as an integer: above 2^53 a double would round into range
      const std::int64_t i = n->value<std::int64_t>().value_or(0);
      if (i < lo || i > hi) fail(key, fmt::format("expected {}, got {} (integer out of range)", what, i));
      return i;
    }
    const double v = node_number(*n);
    if (!(v >= static_cast<double>(lo) && v <= static_cast<double>(hi)) || v != std::floor(v)) {
      fail(key, fmt::format("expected {}, got {}", what, number_text(*n)));
    }
    return static_cast<long long>(v);
  }

  bool boolean(std::string_view key, bool def, KeyDoc doc = {}) override {
    record(key, def ? "true" : "false", "true or false", doc);
    const toml::node* n = take(key);
    if (!n) return def;
    if (!n->is_boolean()) expected(key, "true or false");
    return n->value_or(def);
  }

  std::string string(std::string_view key, std::string def, KeyDoc doc = {}) override {
    record(key, fmt::format("\"{}\"", def), "a string", doc);
    const toml::node* n = take(key);
    if (!n) return def;
    if (!n->is_string()) expected(key, "a string");
    return n->value_or(def);
  }

  std::string choice(std::string_view key, std::string def, const std::vector<std::string>& allowed,
                     KeyDoc doc = {}) override {
    record(key, fmt::format("\"{}\"", def), fmt::format("one of {}", fmt::join(allowed, ", ")), doc);
    std::string v = read_string(key, def);
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      expected(key, fmt::format("one of {}", fmt::join(allowed, ", ")));
    }
    return v;
  }

  std::vector<double> numbers(std::string_view key, Range range, KeyDoc doc = {}) {
    record(key, "required", "an array, each " + range.text(), doc);
    return read_numbers(key, range);
  }

 private:
  std::vector<double> read_numbers(std::string_view key, Range range) {
    const toml::node* n = take(key);
    if (!n) fail(key, "missing (an array of numbers is required)");
    const toml::array* arr = n->as_array();
    if (!arr || arr->empty()) expected(key, "a non-empty array of numbers");
    std::vector<double> out;
    for (const toml::node& item : *arr) {
      if (!item.is_number()) expected(key, "an array of numbers");
      out.push_back(node_number(item));
      if (!range.contains(out.back())) {
        fail(key, fmt::format("expected {}, got {} (entry {})", range.text(), number_text(item), out.size() - 1));
      }
    }
    return out;
  }
  [[nodiscard]] const toml::node* node_at(std::string_view key) const {
    if (!table_) return nullptr;
    if (key.find('.') == std::string_view::npos) return table_->get(key);
    return table_->at_path(key).node();
  }

 public:
  // [name.key]: a sub-table (absent: an empty one). what says what the key holds, for the error.
  [[nodiscard]] Section table(std::string_view key, const std::string& what) {
    mark(key);
    const toml::node* n = raw(key);
    if (n && !n->is_table()) expected(key, what);
    return Section(n ? n->as_table() : nullptr, name_ + "." + std::string(key), file_);
  }

  [[nodiscard]] std::unique_ptr<SectionReader> sub_table(std::string_view key, const std::string& what) override {
    return std::make_unique<Section>(table(key, what));
  }

  [[nodiscard]] const toml::node* raw(std::string_view key) const { return table_ ? table_->get(key) : nullptr; }
  void mark(std::string_view key) { used_.emplace(key); }

  // Rejects every key not read. Call after all getters.
  void finish() const override {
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
  double read_number(std::string_view key, Range range) {
    const toml::node* n = take(key);
    if (!n->is_number()) expected(key, fmt::format("a number ({})", range.text()));
    const double v = node_number(*n);
    if (!range.contains(v)) fail(key, fmt::format("expected {}, got {}", range.text(), number_text(*n)));
    return v;
  }
  std::string read_string(std::string_view key, const std::string& def) {
    const toml::node* n = take(key);
    if (!n) return def;
    if (!n->is_string()) expected(key, "a string");
    return n->value_or(def);
  }
  void record(std::string_view key, std::string def, std::string allowed, KeyDoc doc,
              std::optional<Range> range = std::nullopt) const {
    if (!key_sink) return;
    for (const KeyDescription& k : *key_sink) {
      if (k.section == name_ && k.key == key) return;
    }
    key_sink->push_back({name_, std::string(key), std::string(doc.unit), std::move(def), std::move(allowed), std::string(doc.text),
                         range});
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

}  // namespace cats::detail
