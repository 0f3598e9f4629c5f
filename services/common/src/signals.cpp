#include "nuno/common/signals.hpp"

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
}  // namespace

ShutdownSignal::ShutdownSignal() {
  const sigset_t set = shutdown_set();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

ShutdownSignal::~ShutdownSignal() {
  const sigset_t set = shutdown_set();
  pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
}

bool ShutdownSignal::wait(std::chrono::milliseconds timeout) {
  if (count_ > 0) return true;
  const sigset_t set = shutdown_set();
  timespec ts{};
  ts.tv_sec = timeout.count() / 1000;
  ts.tv_nsec = (timeout.count() % 1000) * 1000000;
  if (sigtimedwait(&set, nullptr, &ts) > 0) ++count_;
  return count_ > 0;
}

int ShutdownSignal::count() {
  const sigset_t set = shutdown_set();
  const timespec now{};
  while (sigtimedwait(&set, nullptr, &now) > 0) ++count_;
  return count_;
}

}  // namespace nuno::common
