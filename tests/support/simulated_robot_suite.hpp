#pragma once
// A GoogleTest suite sharing one SimulatedRobot: started before the suite's first test,
// stopped after its last, each service checked to exit cleanly. DomainOffset keeps the
// suites' DDS domains (and config files) apart: one offset per test binary.

#include <cstdint>
#include <string>

#include <gtest/gtest.h>

#include "simulated_robot.hpp"

namespace nuno::testing {

template <std::uint32_t DomainOffset>
class SimulatedRobotSuite : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { robot_ = new SimulatedRobot(DomainOffset, "suite-" + std::to_string(DomainOffset)); }
  static void TearDownTestSuite() {
    std::string why;
    EXPECT_TRUE(robot_->stop(why)) << why;
    delete robot_;
    robot_ = nullptr;
  }
  static inline SimulatedRobot* robot_ = nullptr;
};

}  // namespace nuno::testing
