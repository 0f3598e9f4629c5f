#include "nuno/common/signals.hpp"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <ctime>

#include <pthread.h>

namespace nuno::common {
namespace {
sigset_t shutdown_set() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

// Signals that reached a thread started before main() (OpenBLAS starts its pool while the
// library loads, so nuno-hal through Simbody's LAPACK has one), whose mask does not block
// them: without a handler the default action killed the process with 143 whenever the
// waiting thread was between two waits.
std::atomic<int> caught_elsewhere{0};
static_assert(std::atomic<int>::is_always_lock_free, "the handler needs a lock-free counter");

void count_signal(int) { caught_elsewhere.fetch_add(1, std::memory_order_relaxed); }

// How long a wait sleeps in sigtimedwait before it looks at what the handler counted.
constexpr std::chrono::milliseconds kHandlerPoll{50};
}  // namespace

ShutdownSignal::ShutdownSignal() {
  caught_elsewhere.store(0, std::memory_order_relaxed);
  const sigset_t set = shutdown_set();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  struct sigaction action {};
  action.sa_handler = count_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // the other thread's calls carry on
  sigaction(SIGINT, &action, &previous_int_);
  sigaction(SIGTERM, &action, &previous_term_);
}

ShutdownSignal::~ShutdownSignal() {
  // Unblocked first, with the counting handler still there: a signal pending or arriving now
  // is counted, not the default kill; then the handlers as they were.
  const sigset_t set = shutdown_set();
  pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
  sigaction(SIGINT, &previous_int_, nullptr);
  sigaction(SIGTERM, &previous_term_, nullptr);
}

int ShutdownSignal::take_caught() {
  const int caught = caught_elsewhere.exchange(0, std::memory_order_relaxed);
  count_ += caught;
  return caught;
}

bool ShutdownSignal::wait(std::chrono::milliseconds timeout) {
  if (count() > 0) return true;
  const sigset_t set = shutdown_set();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    const auto slice = std::min(left, kHandlerPoll);
    timespec ts{};
    ts.tv_sec = slice.count() / 1000;
    ts.tv_nsec = (slice.count() % 1000) * 1000000;
    if (sigtimedwait(&set, nullptr, &ts) > 0) ++count_;
    take_caught();
    if (count_ > 0) return true;
  }
}

bool ShutdownSignal::received() const {
  return count_ > 0 || caught_elsewhere.load(std::memory_order_relaxed) > 0;
}

int ShutdownSignal::count() {
  const sigset_t set = shutdown_set();
  const timespec now{};
  while (sigtimedwait(&set, nullptr, &now) > 0) ++count_;
  take_caught();
  return count_;
}

}  // namespace nuno::common
