#pragma once
// Drivers are chosen by name from config (`driver = sim`), the way ros2_control picks a
// hardware plugin from the robot description. Each driver library offers a
// register_*_driver(DriverRegistry&) function that the service calls at start.

#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "nuno/hal/driver.hpp"

namespace nuno::hal {

/// A driver setting that is unknown or has a bad value; what() names file, line, key, fix.
class DriverConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Makes a driver for a model from its config section. Throws DriverConfigError on a bad
/// setting (unknown key, bad value).
using DriverFactory = std::function<std::unique_ptr<Driver>(
    std::shared_ptr<const RobotModel> model, const DriverConfig& config)>;

class DriverRegistry {
 public:
  /// A registry that already holds the "fake" driver.
  DriverRegistry();
  void add(const std::string& name, DriverFactory factory);
  /// Throws DriverConfigError naming the known drivers when `name` is not registered.
  std::unique_ptr<Driver> create(const std::string& name, std::shared_ptr<const RobotModel> model,
                                 const DriverConfig& config) const;
  std::vector<std::string> names() const;

 private:
  std::map<std::string, DriverFactory> factories_;
};

}  // namespace nuno::hal
