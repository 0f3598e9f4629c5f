#pragma once
// Small text helpers for the HAL's error messages (internal to the module).

#include <string>
#include <vector>

namespace nuno::hal::text {

/// "a, b, c"; "(none)" for an empty list.
inline std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out.empty() ? "(none)" : out;
}

}  // namespace nuno::hal::text
