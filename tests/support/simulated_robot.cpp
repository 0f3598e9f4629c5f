#include "simulated_robot.hpp"

namespace nuno::testing {

SimulatedRobot::SimulatedRobot(std::uint32_t domain_offset, const std::string& name)
    : domain_(test_domain(domain_offset)), environment_{{"ROS_DOMAIN_ID", std::to_string(domain_)}} {
  const std::string bin = NUNO_BIN_DIR;
  const auto hal_config = write_temp_file(
      name + "-hal.conf", "[hal]\ndriver = sim\ncamera_rate_hz = 10\nrealtime_priority = 0\n[sim]\nclock = fast\n");
  const auto perception_config = write_temp_file(name + "-perception.conf", "[perception]\n");
  const auto skills_config = write_temp_file(name + "-skills.conf", "[skills]\n");
  hal_ = std::make_unique<ChildProcess>(bin + "/nuno-hal", std::vector<std::string>{"--config", hal_config.string()},
                                        environment_);
  perception_ = std::make_unique<ChildProcess>(
      bin + "/nuno-perception", std::vector<std::string>{"--config", perception_config.string()}, environment_);
  skills_ = std::make_unique<ChildProcess>(bin + "/nuno-skills",
                                           std::vector<std::string>{"--config", skills_config.string()}, environment_);
}

SimulatedRobot::~SimulatedRobot() = default;  // each ChildProcess stops its own

bool SimulatedRobot::stop(std::string& why) {
  // Clients first: skills and perception talk to nuno-hal.
  const int skills = skills_->stop(), perception = perception_->stop(), hal = hal_->stop();
  if (skills == 0 && perception == 0 && hal == 0) return true;
  why = "exit codes: nuno-skills " + std::to_string(skills) + ", nuno-perception " + std::to_string(perception) +
        ", nuno-hal " + std::to_string(hal) + logs();
  return false;
}

std::string SimulatedRobot::logs() const {
  return "\n--- nuno-hal:\n" + hal_->stderr_text() + "\n--- nuno-perception:\n" + perception_->stderr_text() +
         "\n--- nuno-skills:\n" + skills_->stderr_text();
}

}  // namespace nuno::testing
