// The driver registry: name -> factory, with the fake driver always present.

#include "nuno/hal/registry.hpp"

#include "nuno/hal/fake_driver.hpp"
#include "nuno/hal/text.hpp"

namespace nuno::hal {

DriverRegistry::DriverRegistry() { add("fake", &make_fake_driver); }

void DriverRegistry::add(const std::string& name, DriverFactory factory) {
  if (name.empty()) throw std::invalid_argument("DriverRegistry::add: the driver name is empty");
  if (!factory) throw std::invalid_argument("DriverRegistry::add: no factory for driver '" + name + "'");
  if (!factories_.emplace(name, std::move(factory)).second) {
    throw std::invalid_argument("DriverRegistry::add: driver '" + name + "' is registered twice");
  }
}

std::unique_ptr<Driver> DriverRegistry::create(const std::string& name, std::shared_ptr<const RobotModel> model,
                                               const DriverConfig& config) const {
  const auto it = factories_.find(name);
  if (it == factories_.end()) {
    throw DriverConfigError("unknown driver '" + name + "'; known drivers: " + text::join(names()) +
                            " (set driver = <one of them> in the service config)");
  }
  if (!model) throw std::invalid_argument("DriverRegistry::create: the robot model must not be null");
  std::unique_ptr<Driver> driver = it->second(std::move(model), config);
  if (!driver) throw std::logic_error("DriverRegistry::create: the factory of '" + name + "' returned no driver");
  return driver;
}

std::vector<std::string> DriverRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& [name, factory] : factories_) out.push_back(name);
  return out;
}

}  // namespace nuno::hal
