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
  bool received() const { return count_ > 0; }
  /// How many arrived so far, taking any pending ones without waiting: a second Ctrl-C can
  /// mean "now" where the first means "when you can".
  int count();

 private:
  int count_ = 0;
};

}  // namespace nuno::common
