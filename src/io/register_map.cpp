#include "cats/io/register_map.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "../scenario/input.hpp"
#include "../scenario/toml.hpp"
#include "cats/scenario/scenario.hpp"

namespace cats {
namespace {

constexpr std::array<std::string_view, 7> kSensorFields = {"counter", "x_m", "v_mps",         "p1_pa",
                                                           "p2_pa",   "u_v", "load_torque_nm"};
constexpr std::array<std::string_view, 5> kShadowFields = {"u_shadow_v", "t_hat_nm", "b_hat_n_m_s", "v_hat_mps",
                                                           "heartbeat"};
constexpr std::array<std::string_view, 5> kRequiredSensors = {"counter", "x_m", "p1_pa", "p2_pa", "u_v"};
constexpr int kMaxBlockRegisters = 123;  // the most one "write multiple registers" request carries

struct Reader {
  std::string file;
  [[nodiscard]] std::string at(const toml::node* n) const {
    return n != nullptr && n->source().begin.line > 0 ? fmt::format("{}:{}", file, n->source().begin.line) : file;
  }
  [[noreturn]] void fail(const toml::node* n, const std::string& what) const {
    throw ScenarioError(fmt::format("{}: {}", at(n), what));
  }
  void only(const toml::table& t, std::initializer_list<std::string_view> keys, std::string_view where) const {
    for (const auto& [k, v] : t) {
      if (std::find(keys.begin(), keys.end(), k.str()) == keys.end()) {
        fail(&v, fmt::format("{}: unknown key '{}' (known keys: {})", where, k.str(), fmt::join(keys, ", ")));
      }
    }
  }
  int integer(const toml::table& t, std::string_view key, std::string_view where, int lo, int hi,
              std::optional<int> def) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (def) return *def;
      fail(&t, fmt::format("{}.{}: missing (expected an integer in [{}, {}])", where, key, lo, hi));
    }
    const auto v = n->value<std::int64_t>();
    if (!n->is_integer() || !v || *v < lo || *v > hi)
      fail(n, fmt::format("{}.{}: expected an integer in [{}, {}]", where, key, lo, hi));
    return static_cast<int>(*v);
  }
  std::optional<double> number(const toml::table& t, std::string_view key, std::string_view where) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return std::nullopt;
    if (!n->is_number()) fail(n, fmt::format("{}.{}: expected a number", where, key));
    const double v = n->is_integer() ? static_cast<double>(*n->value<std::int64_t>()) : *n->value<double>();
    if (!std::isfinite(v)) fail(n, fmt::format("{}.{}: expected a finite number", where, key));
    return v;
  }
  const toml::table& table(const toml::table& t, std::string_view key, std::string_view where) const {
    const toml::node* n = t.get(key);
    if (n == nullptr || !n->is_table())
      fail(n != nullptr ? n : &t, fmt::format("[{}{}{}]: {} (expected a table)", where, where.empty() ? "" : ".", key,
                                              n == nullptr ? "missing" : "not a table"));
    return *n->as_table();
  }

  RegisterBlock block(const toml::table& root, std::string_view name, std::span<const std::string_view> allowed,
                      bool sensors) const {
    const toml::table& t = table(root, name, "");
    only(t,
         sensors ? std::initializer_list<std::string_view>{"table", "start", "count", "fields"}
                 : std::initializer_list<std::string_view>{"start", "count", "fields"},
         name);
    RegisterBlock b;
    b.start = integer(t, "start", name, 0, 65535, std::nullopt);
    b.count = integer(t, "count", name, 2, kMaxBlockRegisters, std::nullopt);
    if (b.start + b.count > 65536) fail(t.get("count"), fmt::format("{}: start + count: expected at most 65536", name));
    const toml::table& fields = table(t, "fields", std::string(name));
    std::vector<const toml::node*> used(static_cast<std::size_t>(b.count), nullptr);
    for (const auto& [k, v] : fields) {
      const std::string where = fmt::format("{}.fields.{}", name, k.str());
      if (std::find(allowed.begin(), allowed.end(), k.str()) == allowed.end()) {
        fail(&v, fmt::format("{}: unknown field (known: {})", where, fmt::join(allowed, ", ")));
      }
      if (!v.is_table()) fail(&v, fmt::format("{}: expected a table {{ address = …, scale = … }}", where));
      const toml::table& ft = *v.as_table();
      if (sensors) {
        only(ft, {"address", "scale", "min", "max"}, where);
      } else {
        only(ft, {"address", "scale"}, where);
      }
      RegisterField f;
      f.name = std::string(k.str());
      f.address = integer(ft, "address", where, b.start, b.start + b.count - 2, std::nullopt);
      f.scale = number(ft, "scale", where).value_or(1.0);
      if (f.scale == 0.0) fail(ft.get("scale"), fmt::format("{}.scale: expected a non-zero number", where));
      f.min = number(ft, "min", where);
      f.max = number(ft, "max", where);
      if (f.min && f.max && !(*f.min < *f.max)) fail(ft.get("max"), fmt::format("{}: expected min < max", where));
      for (int r = 0; r < 2; ++r) {
        const auto i = static_cast<std::size_t>(f.address - b.start + r);
        if (used[i] != nullptr) {
          fail(ft.get("address"),
               fmt::format("{}: register {} is also the field at {}", where, f.address + r, at(used[i])));
        }
        used[i] = &v;
      }
      b.fields.push_back(std::move(f));
    }
    return b;
  }
};

}  // namespace

const RegisterField* RegisterBlock::find(std::string_view name) const noexcept {
  for (const RegisterField& f : fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

std::span<const std::string_view> sensor_field_names() noexcept { return kSensorFields; }
std::span<const std::string_view> shadow_field_names() noexcept { return kShadowFields; }

RegisterMap load_register_map(const std::filesystem::path& file) {
  const std::string name = file.string();
  const std::string text = detail::read_input_file(file, "register map", std::uintmax_t{64} << 10);
  detail::check_toml_text(text, name);
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(fmt::format("{}:{}: {}", name, e.source().begin.line, e.description()));
  }
  const Reader r{name};
  r.only(root, {"modbus", "sensors", "shadow"}, "map");
  RegisterMap map;
  map.file = file;
  if (const toml::node* m = root.get("modbus")) {
    if (!m->is_table()) r.fail(m, "[modbus]: expected a table");
    r.only(*m->as_table(), {"unit_id"}, "modbus");
    map.unit_id = r.integer(*m->as_table(), "unit_id", "modbus", 0, 255, 1);
  }
  map.sensors = r.block(root, "sensors", kSensorFields, true);
  if (const toml::node* t = r.table(root, "sensors", "").get("table")) {
    const auto s = t->value<std::string>();
    if (!s || (*s != "input" && *s != "holding")) r.fail(t, "sensors.table: expected \"input\" or \"holding\"");
    map.sensor_table = *s == "input" ? RegisterTable::input : RegisterTable::holding;
  }
  for (std::string_view req : kRequiredSensors) {
    if (map.sensors.find(req) == nullptr) {
      throw ScenarioError(
          fmt::format("{}: sensors.fields.{}: missing (required: {})", name, req, fmt::join(kRequiredSensors, ", ")));
    }
  }
  map.shadow = r.block(root, "shadow", kShadowFields, false);
  if (map.shadow.fields.empty())
    throw ScenarioError(fmt::format("{}: shadow.fields: expected at least one field", name));
  if (map.sensor_table == RegisterTable::holding && map.sensors.start < map.shadow.start + map.shadow.count &&
      map.shadow.start < map.sensors.start + map.sensors.count) {
    throw ScenarioError(fmt::format("{}: shadow: the block [{}, {}) overlaps the sensors' holding registers [{}, {})",
                                    name, map.shadow.start, map.shadow.start + map.shadow.count, map.sensors.start,
                                    map.sensors.start + map.sensors.count));
  }
  return map;
}

void encode_field(const RegisterBlock& block, const RegisterField& f, double value,
                  std::span<std::uint16_t> regs) noexcept {
  const double raw = std::isnan(value) ? 0.0 : std::nearbyint(value / f.scale);
  const double lo = std::numeric_limits<std::int32_t>::min(), hi = std::numeric_limits<std::int32_t>::max();
  const auto v = static_cast<std::int32_t>(std::clamp(raw, lo, hi));
  const auto u = static_cast<std::uint32_t>(v);
  const auto i = static_cast<std::size_t>(f.address - block.start);
  regs[i] = static_cast<std::uint16_t>(u >> 16);
  regs[i + 1] = static_cast<std::uint16_t>(u & 0xFFFFu);
}

std::int32_t decode_raw(const RegisterBlock& block, const RegisterField& f,
                        std::span<const std::uint16_t> regs) noexcept {
  const auto i = static_cast<std::size_t>(f.address - block.start);
  const std::uint32_t u = (static_cast<std::uint32_t>(regs[i]) << 16) | regs[i + 1];
  return static_cast<std::int32_t>(u);
}

double decode_field(const RegisterBlock& block, const RegisterField& f, std::span<const std::uint16_t> regs) noexcept {
  return static_cast<double>(decode_raw(block, f, regs)) * f.scale;
}

}  // namespace cats
