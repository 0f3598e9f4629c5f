#pragma once
// Robot time (seconds, double) to and from builtin_interfaces Time and Duration.

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "builtin_interfaces/msg/Duration.h"
#include "builtin_interfaces/msg/Time.h"

namespace nuno::common {

/// t_s must be finite and within Time's range (int32 seconds); otherwise this is a bug of
/// the caller, and it fails loudly rather than wrapping.
inline builtin_interfaces::msg::Time to_time_msg(double t_s) {
  if (!std::isfinite(t_s) || t_s < -2147483648.0 || t_s >= 2147483647.0)
    throw std::out_of_range("to_time_msg: " + std::to_string(t_s) + " s does not fit builtin_interfaces/Time");
  builtin_interfaces::msg::Time msg;
  const double whole = std::floor(t_s);
  auto nanosec = static_cast<std::int64_t>(std::llround((t_s - whole) * 1e9));
  auto sec = static_cast<std::int64_t>(whole);
  if (nanosec >= 1000000000) { nanosec -= 1000000000; ++sec; }
  msg.sec(static_cast<std::int32_t>(sec));
  msg.nanosec(static_cast<std::uint32_t>(nanosec));
  return msg;
}

inline double to_seconds(const builtin_interfaces::msg::Time& msg) { return msg.sec() + msg.nanosec() * 1e-9; }
inline double to_seconds(const builtin_interfaces::msg::Duration& msg) { return msg.sec() + msg.nanosec() * 1e-9; }

inline builtin_interfaces::msg::Duration to_duration_msg(double d_s) {
  const auto t = to_time_msg(d_s);
  builtin_interfaces::msg::Duration msg;
  msg.sec(t.sec());
  msg.nanosec(t.nanosec());
  return msg;
}

/// Seconds on the wall clock (system_clock), for stamping commands a person sends.
double wall_time_s();

}  // namespace nuno::common
