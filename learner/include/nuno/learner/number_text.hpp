#pragma once
// Numbers in error messages of the learner and the simulation tasks: the shortest text that
// reads back as the same double ("0.25", "-1", "1e+06"; common::config_number's form, which
// these libraries cannot link), not std::to_string's six fixed decimals ("-1.000000",
// "0.000000" for 1e-9).
#include <charconv>
#include <string>

namespace nuno::learner {

inline std::string number_text(double value) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, value).ptr;
  return std::string(text, end);
}

}  // namespace nuno::learner
