#pragma once
// systemd's notify protocol (sd_notify; `nuno up` speaks it too) for a program whose main
// loop is not run_service_main's: nuno-learner's training run as nuno-learner@.service.
// Without $NOTIFY_SOCKET every call does nothing.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace nuno::common {

void notify_ready(const std::string& status);  // READY=1 and STATUS=
void notify_status(const std::string& status);
void notify_stopping();

/// WATCHDOG=1 from a thread of its own every third of the unit's WatchdogSec=, for as long as
/// beat() was called within half of it: a program stuck in one place stops pinging, and is
/// killed and restarted. Without WatchdogSec= it starts no thread.
class ProgressWatchdog {
 public:
  ProgressWatchdog();
  ~ProgressWatchdog();
  ProgressWatchdog(const ProgressWatchdog&) = delete;
  ProgressWatchdog& operator=(const ProgressWatchdog&) = delete;
  /// Progress was made (any thread).
  void beat();

 private:
  std::chrono::microseconds interval_{0};
  std::atomic<std::int64_t> last_beat_ns_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace nuno::common
