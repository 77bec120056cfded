#include "plausible.hpp"

#include <fmt/format.h>

namespace cats::detail {

std::string below_one_bar(double v_pa) {
  return fmt::format("{} Pa is below 1 bar (1e5 Pa): a value in bar given in Pa?", v_pa);
}

}  // namespace cats::detail
