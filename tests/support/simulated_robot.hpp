#pragma once
// The simulated robot's services as separate processes on a private DDS domain, for the
// cross-process tests: nuno-hal (driver sim, fast clock, camera at 10 Hz), nuno-perception
// and nuno-skills, each with the default settings otherwise.

#include <map>
#include <memory>
#include <string>

#include "child_process.hpp"

namespace nuno::testing {

class SimulatedRobot {
 public:
  /// Starts the three services on test_domain(domain_offset); `name` keeps the config files apart.
  SimulatedRobot(std::uint32_t domain_offset, const std::string& name);
  ~SimulatedRobot();
  /// Stops them (SIGTERM) and returns whether each exited 0; `why` gets the logs otherwise.
  bool stop(std::string& why);

  std::uint32_t domain() const { return domain_; }
  /// {"ROS_DOMAIN_ID": domain()}: the environment for a `nuno` command run against them.
  const std::map<std::string, std::string>& environment() const { return environment_; }
  /// Every service's stderr, headed by its name: for failure messages.
  std::string logs() const;

 private:
  std::uint32_t domain_;
  std::map<std::string, std::string> environment_;
  std::unique_ptr<ChildProcess> hal_, perception_, skills_;
};

}  // namespace nuno::testing
