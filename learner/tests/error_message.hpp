#pragma once
// What a call throws, for tests that check an error names the thing and the fix.

#include <exception>
#include <functional>
#include <string>

namespace nuno::learner::testing {

/// The what() of the std::exception `f` throws; empty when it throws none.
inline std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace nuno::learner::testing
