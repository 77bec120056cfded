#pragma once
// The register map of a PLC for cats shadow and cats plc-sim (docs/observe.md, "The map file"):
// where the sensors are read and the one holding-register block cats shadow writes. Every value
// is a signed 32-bit integer over two consecutive 16-bit registers, high word first; the value in
// SI units is raw·scale. Pure data and encoding: the Modbus transport is the CLI's (app/modbus.*).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cats {

enum class RegisterTable { input, holding };  // Modbus function 4 or 3 for the sensor block

struct RegisterField {
  std::string name;
  int address = 0;  // the first of its two registers
  double scale = 1.0;
  std::optional<double> min, max;  // plausible range in SI units (sensors only); none: unchecked
};

struct RegisterBlock {
  int start = 0;
  int count = 0;
  std::vector<RegisterField> fields;
  // nullptr when absent.
  [[nodiscard]] const RegisterField* find(std::string_view name) const noexcept;
};

struct RegisterMap {
  std::filesystem::path file;
  int unit_id = 1;
  RegisterTable sensor_table = RegisterTable::input;
  RegisterBlock sensors;  // counter, x_m, p1_pa, p2_pa, u_v required; v_mps, load_torque_nm optional
  RegisterBlock shadow;   // holding registers; u_shadow_v, t_hat_nm, b_hat_n_m_s, v_hat_mps, heartbeat (any)
};

// The sensor and shadow field names a map may use.
[[nodiscard]] std::span<const std::string_view> sensor_field_names() noexcept;
[[nodiscard]] std::span<const std::string_view> shadow_field_names() noexcept;

// Reads and validates a map (TOML, at most 64 KiB): every field inside its block, no two fields
// sharing a register, blocks within 0…65535 and at most 123 registers (one Modbus request), the
// shadow block not overlapping the sensors when both are holding registers, scale ≠ 0, unknown
// keys refused. Throws ScenarioError "<file>:<line>: …".
[[nodiscard]] RegisterMap load_register_map(const std::filesystem::path& file);

// value/scale rounded to the nearest integer, saturated to int32, into regs[address − block.start]
// (two registers, high word first). NaN is written as 0.
void encode_field(const RegisterBlock& block, const RegisterField& f, double value,
                  std::span<std::uint16_t> regs) noexcept;
[[nodiscard]] double decode_field(const RegisterBlock& block, const RegisterField& f,
                                  std::span<const std::uint16_t> regs) noexcept;
// The raw int32 of a field (the counter).
[[nodiscard]] std::int32_t decode_raw(const RegisterBlock& block, const RegisterField& f,
                                      std::span<const std::uint16_t> regs) noexcept;

}  // namespace cats
