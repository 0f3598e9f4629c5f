#pragma once
// Small text helpers for error messages that list names ("known groups: larm, rarm").

#include <functional>
#include <string>

namespace nuno::hal::text {

/// "a, b, c" from the names `name(item)` of `items`; "(none)" for an empty range.
template <typename Range, typename Name = std::identity>
std::string join(const Range& items, Name name = {}) {
  std::string out;
  for (const auto& item : items) {
    if (!out.empty()) out += ", ";
    out += std::invoke(name, item);
  }
  return out.empty() ? "(none)" : out;
}

}  // namespace nuno::hal::text
