#include "nuno/common/service_notify.hpp"

#include <systemd/sd-daemon.h>

namespace nuno::common {

namespace {
std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

void notify_ready(const std::string& status) { sd_notifyf(0, "READY=1\nSTATUS=%s", status.c_str()); }
void notify_status(const std::string& status) { sd_notifyf(0, "STATUS=%s", status.c_str()); }
void notify_stopping() { sd_notify(0, "STOPPING=1"); }

ProgressWatchdog::ProgressWatchdog() : last_beat_ns_(now_ns()) {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) <= 0 || usec == 0) return;
  interval_ = std::chrono::microseconds(usec);
  thread_ = std::thread([this] {
    const auto stale_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(interval_ / 2).count();
    std::unique_lock lock(mutex_);
    while (!wake_.wait_for(lock, interval_ / 3, [this] { return stop_; }))
      if (now_ns() - last_beat_ns_.load() < stale_ns) sd_notify(0, "WATCHDOG=1");
  });
}

ProgressWatchdog::~ProgressWatchdog() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void ProgressWatchdog::beat() { last_beat_ns_.store(now_ns()); }

}  // namespace nuno::common
