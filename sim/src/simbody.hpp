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
#include <stdexcept>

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

namespace nuno::sim {

// A Simbody vector's elements in place. SimTK::Vector's operator[] is a library call per
// element (about 2% of a pick-and-drop in the physics step); the state's q and u and the
// vectors we allocate are contiguous, which the first call checks.
inline const double* elements(const SimTK::Vector& v) {
  if (!v.hasContiguousData()) throw std::logic_error("a Simbody vector is not contiguous");
  return v.getContiguousScalarData();
}
inline double* elements(SimTK::Vector& v) {
  if (!v.hasContiguousData()) throw std::logic_error("a Simbody vector is not contiguous");
  return v.updContiguousScalarData();
}

}  // namespace nuno::sim
