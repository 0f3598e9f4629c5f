#pragma once
// The fake driver: joints follow their trajectories exactly (sampled on the robot clock,
// which is the wall clock), grippers switch after their motion time, cameras give a
// flat grey image. It exists for the HAL contract tests and runs the same suite as the
// simulation driver. Registered as "fake".

#include <memory>

#include "nuno/hal/driver.hpp"

namespace nuno::hal {

std::unique_ptr<Driver> make_fake_driver(std::shared_ptr<const RobotModel> model,
                                         const DriverConfig& config);

}  // namespace nuno::hal
