#pragma once
// SIGINT/SIGTERM handling in the Fast DDS example's way: the signal asks the application to
// stop(). Construct ShutdownSignal first thing in main(), before any thread starts, so that
// every thread inherits the blocked mask and only wait() sees the signals. A thread started
// before main() (a library's, while it loads) does not block them: there a handler counts
// them, and wait() and count() see those too.

#include <chrono>

#include <signal.h>

namespace nuno::common {

class ShutdownSignal {
 public:
  ShutdownSignal();   // blocks SIGINT and SIGTERM in this (and every later) thread; installs the handler
  ~ShutdownSignal();  // restores the mask and the handlers
  ShutdownSignal(const ShutdownSignal&) = delete;
  ShutdownSignal& operator=(const ShutdownSignal&) = delete;
  /// True when SIGINT or SIGTERM arrived within `timeout` (or earlier).
  bool wait(std::chrono::milliseconds timeout);
  bool received() const;
  /// How many arrived so far, taking any pending ones without waiting: a second Ctrl-C can
  /// mean "now" where the first means "when you can".
  int count();

 private:
  int take_caught();  // adds what the handler counted since; returns that many

  int count_ = 0;
  struct sigaction previous_int_ {};
  struct sigaction previous_term_ {};
};

}  // namespace nuno::common
