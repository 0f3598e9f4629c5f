#pragma once
// Include Simbody through this header only.
//
// Simbody 3.7's index types (MobilizedBodyIndex, SubsystemIndex, ...) compare through
// operator==(int) plus a conversion to int; C++20's reversed comparison candidates make
// `id == id` ambiguous, and Simbody's own headers then fail to compile. An exact-match
// operator== for those types, declared before Simbody's headers, resolves it without
// changing what any comparison means.
//
// Also remember: Debian's Simbody is built without NDEBUG, so every file that includes
// this must be compiled with -UNDEBUG (sim/CMakeLists.txt does that).

#include <concepts>

namespace SimTK {

template <class T>
concept UniqueIndexType = requires(T t) {
  { t.isValidExtended() } -> std::same_as<bool>;
  t.invalidate();
  { static_cast<int>(t) } -> std::same_as<int>;
};

template <UniqueIndexType T>
inline bool operator==(const T& a, const T& b) {
  return static_cast<int>(a) == static_cast<int>(b);
}

}  // namespace SimTK

#include <Simbody.h>
