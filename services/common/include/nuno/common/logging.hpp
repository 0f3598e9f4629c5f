#pragma once
// One logger per component ("hal.sim", "svc.hal", "cli"), all writing to stderr, so that
// a service's stdout stays free for machine-readable output.

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace nuno::common {

/// The logger named `component`, made on first use. Level from $NUNO_LOG_LEVEL (info).
std::shared_ptr<spdlog::logger> logger(const std::string& component);

}  // namespace nuno::common
