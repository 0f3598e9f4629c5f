#pragma once
// SIGINT/SIGTERM handling in the Fast DDS example's way: the signal asks the application to
// stop(). Construct ShutdownSignal first thing in main(), before any thread starts, so that
// every thread inherits the blocked mask and only wait() sees the signals.

#include <chrono>

namespace nuno::common {

class ShutdownSignal {
 public:
  ShutdownSignal();   // blocks SIGINT and SIGTERM in this (and every later) thread
  ~ShutdownSignal();  // restores the mask
  /// True when SIGINT or SIGTERM arrived within `timeout` (or earlier).
  bool wait(std::chrono::milliseconds timeout);
  bool received() const { return received_; }

 private:
  bool received_ = false;
};

}  // namespace nuno::common
