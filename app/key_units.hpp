#pragma once
// The unit a scenario key's SI suffix names, for `cats list` and the form of `cats serve`.
#include <array>
#include <string>
#include <string_view>
#include <utility>

namespace cats::cli {

// The unit a key's SI suffix names (longest suffix first); "" for a key without one.
inline std::string unit_of(std::string_view key) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 32> kSuffixes = {{
      {"_n_s_per_m", "N·s/m"},
      {"_n_per_m", "N/m"},
      {"_rad_s", "rad/s"},
      {"_per_k", "1/K"},
      {"_c", "°C"},
      {"_m3_per_s_v_sqrt_pa", "m³/(s·V·√Pa)"},
      {"_m3_per_s_pa", "m³/(s·Pa)"},
      {"_mps3_per_v", "m/s³/V"},
      {"_v_per_m_s", "V/(m·s)"},
      {"_v_s_per_m", "V·s/m"},
      {"_v_per_m", "V/m"},
      {"_rad_per_s", "rad/s"},
      {"_m_per_s", "m/s"},
      {"_n_per_s", "N/s"},
      {"_n_m_s", "N·m·s"},
      {"_kg_m2", "kg·m²"},
      {"_m3_per_s", "m³/s"},
      {"_mps2", "m/s²"},
      {"_mps", "m/s"},
      {"_m2", "m²"},
      {"_m3", "m³"},
      {"_nm", "N·m"},
      {"_pa", "Pa"},
      {"_hz", "Hz"},
      {"_rad", "rad"},
      {"_kg", "kg"},
      {"_deg_c", "°C"},
      {"_s", "s"},
      {"_m", "m"},
      {"_n", "N"},
      {"_v", "V"},
      {"_bits", "bits"},
  }};
  std::string_view best_unit;
  std::size_t best = 0;
  for (const auto& [suffix, unit] : kSuffixes) {
    if (key.size() > suffix.size() && key.ends_with(suffix) && suffix.size() > best) {
      best = suffix.size();
      best_unit = unit;
    }
  }
  return std::string(best_unit);
}

}  // namespace cats::cli
