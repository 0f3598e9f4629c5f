#pragma once
// A worker thread's sign of life, for a service's health (service_main.hpp, Serving::problem).
// Before each wait that is bounded the worker beats, saying how long it may now be quiet;
// a worker quiet for longer is stuck in a call that never returns, and the watchdog's
// restart is what helps. Lock-free: read from the main loop, written by the worker.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

#include <fmt/format.h>

namespace nuno::common {

class Heartbeat {
 public:
  using Clock = std::chrono::steady_clock;

  /// `name` says which worker in the problem: "joint_states loop", "image worker".
  explicit Heartbeat(const char* name) : name_(name) {}

  /// Alive now, and beats again within `allowed`.
  void beat(Clock::duration allowed) {
    const std::int64_t now_ns = nanoseconds(Clock::now());
    last_ns_.store(now_ns, std::memory_order_relaxed);
    deadline_ns_.store(now_ns + std::chrono::duration_cast<std::chrono::nanoseconds>(allowed).count(),
                       std::memory_order_relaxed);
  }
  /// Not watched until the next beat (the worker is stopping, or has not started).
  void rest() { deadline_ns_.store(0, std::memory_order_relaxed); }

  /// "" while on time; else "the <name> has not turned for 5.2 s (allowed 5.0 s)".
  std::string overdue() const {
    const std::int64_t deadline = deadline_ns_.load(std::memory_order_relaxed);
    if (deadline == 0) return "";
    const std::int64_t now_ns = nanoseconds(Clock::now());
    if (now_ns <= deadline) return "";
    const std::int64_t last = last_ns_.load(std::memory_order_relaxed);
    return fmt::format("the {} has not turned for {:.1f} s (allowed {:.1f} s)", name_, 1e-9 * double(now_ns - last),
                       1e-9 * double(deadline - last));
  }

 private:
  static std::int64_t nanoseconds(Clock::time_point t) {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  }
  const char* name_;
  std::atomic<std::int64_t> last_ns_{0};
  std::atomic<std::int64_t> deadline_ns_{0};  // 0: not watched
};

}  // namespace nuno::common
