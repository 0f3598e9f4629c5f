#include "nuno/common/logging.hpp"

#include <cstdlib>
#include <mutex>

#include <spdlog/sinks/stdout_color_sinks.h>

namespace nuno::common {

std::shared_ptr<spdlog::logger> logger(const std::string& component) {
  static std::mutex mutex;
  std::lock_guard lock(mutex);
  if (auto existing = spdlog::get(component)) return existing;
  auto log = spdlog::stderr_color_mt(component);
  log->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  const char* level = std::getenv("NUNO_LOG_LEVEL");
  log->set_level(level ? spdlog::level::from_str(level) : spdlog::level::info);
  return log;
}

}  // namespace nuno::common
