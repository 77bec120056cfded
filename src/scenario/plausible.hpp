#pragma once
// Internal: the plausibility bounds that several section parsers share (no toml++ here, so that
// the plant parsers in src/plant/ can use them).
#include <string>

namespace cats::detail {

// Pressure bounds: 1 bar, under which a pressure is probably bar given as Pa (a warning; for Ps an
// error), and 10 kbar, above any hydraulic component (700 bar is the top of industrial ranges).
inline constexpr double kOneBar_pa = 1e5;
inline constexpr double kMaxPressure_pa = 1e9;
// The warning text for a pressure below 1 bar.
[[nodiscard]] std::string below_one_bar(double v_pa);

}  // namespace cats::detail
