// Parsing of the [sim] section of the HAL config.

#include <charconv>
#include <cmath>
#include <string>

#include "nuno/sim/sim_driver.hpp"

namespace nuno::sim {
namespace {

[[noreturn]] void fail(const hal::DriverConfig::Entry& entry, const std::string& key, const std::string& what,
                       const std::string& fix) {
  const std::string where = entry.source.empty() ? std::string("sim config") : entry.source;
  throw hal::DriverConfigError(where + ": key '" + key + "': " + what + " (fix: " + fix + ")");
}

}  // namespace

SimSettings parse_sim_settings(const hal::DriverConfig& config) {
  SimSettings settings;
  for (const auto& [key, entry] : config.entries) {
    const std::string& value = entry.value;
    if (key == "clock") {
      if (value != "realtime" && value != "fast") {
        fail(entry, key, "'" + value + "' is not a clock mode", "write clock = realtime or clock = fast");
      }
      settings.clock = value;
    } else if (key == "physics_rate_hz") {
      double rate = 0;
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), rate);
      if (ec != std::errc() || end != value.data() + value.size() || !std::isfinite(rate)) {
        fail(entry, key, "'" + value + "' is not a number", "write a rate in Hz, e.g. physics_rate_hz = 1000");
      }
      if (rate < 100 || rate > 10000) {
        fail(entry, key, "rate " + value + " Hz is outside 100..10000",
             "choose a rate between 100 and 10000 Hz (1000 is the default)");
      }
      settings.physics_rate_hz = rate;
    } else if (key == "random_seed") {
      std::uint64_t seed = 0;
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), seed);
      if (ec != std::errc() || end != value.data() + value.size()) {
        fail(entry, key, "'" + value + "' is not a non-negative integer", "write e.g. random_seed = 0");
      }
      settings.random_seed = seed;
    } else if (key == "realtime_priority") {
      int priority = 0;
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), priority);
      if (ec != std::errc() || end != value.data() + value.size() || priority < 0 || priority > 99) {
        fail(entry, key, "'" + value + "' is not a priority in 0..99", "write e.g. realtime_priority = 49, or 0 for none");
      }
      settings.realtime_priority = priority;
    } else if (key == "rest_time_scale") {
      double scale = 0;
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), scale);
      if (ec != std::errc() || end != value.data() + value.size() || !std::isfinite(scale) || scale < 1 || scale > 1000) {
        fail(entry, key, "'" + value + "' is not a number in 1..1000",
             "write e.g. rest_time_scale = 20, or 1 for a clock that runs with the wall clock at rest");
      }
      settings.rest_time_scale = scale;
    } else if (key == "put_back_fallen_cloth") {
      if (value != "true" && value != "false") {
        fail(entry, key, "'" + value + "' is not true or false", "write put_back_fallen_cloth = true or false");
      }
      settings.put_back_fallen_cloth = value == "true";
    } else {
      fail(entry, key, "unknown setting of the sim driver",
           "remove it, or use one of clock, physics_rate_hz, random_seed, realtime_priority, rest_time_scale, "
           "put_back_fallen_cloth");
    }
  }
  return settings;
}

}  // namespace nuno::sim
