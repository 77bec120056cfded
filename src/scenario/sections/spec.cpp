// [spec]: each limit a number, or "off" (docs/spec.md).
#include <fmt/format.h>

#include "../sections.hpp"

namespace cats::detail {

void parse_spec_section(Section& spec, Scenario& sc) {
  sc.spec.settle_time_s = spec.number("settle_time_s", sc.spec.settle_time_s, Range::non_negative(1e6));
  for (const SpecKey& k : spec_keys()) {
    std::optional<double>& limit = sc.spec.*k.limit;
    const Range range = k.zero_allowed ? Range::non_negative(1e15) : Range::positive(1e15);
    const toml::node* n = spec.raw(k.name);
    if (n && n->is_string()) {
      if (n->value_or(std::string()) != "off") spec.expected(k.name, fmt::format("{} or \"off\"", range.text()));
      spec.mark(k.name);
      limit.reset();
    } else {
      limit = spec.number(k.name, limit.value_or(0.0), range);
    }
  }
}

}  // namespace cats::detail
