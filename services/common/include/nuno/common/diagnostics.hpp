#pragma once
// A service's health and the messages it refused, as ROS 2's diagnostics: one
// DiagnosticStatus in a diagnostic_msgs/DiagnosticArray on rt/diagnostics (ROS 2's
// /diagnostics), once a second and at each change of health, as diagnostic_updater does —
// rqt_robot_monitor, `ros2 topic echo /diagnostics` and `nuno topic echo rt/diagnostics`
// read it. run_service_main publishes it from the service's own participant.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "nuno/common/dds.hpp"

namespace nuno::common {

class DiagnosticsPublisher {
 public:
  /// `name`: the service ("nuno-hal"); `hardware_id`: the robot it serves ("nextage").
  DiagnosticsPublisher(DdsNode& node, std::string name, std::string hardware_id);
  ~DiagnosticsPublisher();
  DiagnosticsPublisher(const DiagnosticsPublisher&) = delete;
  DiagnosticsPublisher& operator=(const DiagnosticsPublisher&) = delete;

  /// Publishes when a second has passed since the last, or when `problem` ("" while healthy)
  /// changed from unhealthy to healthy or back. Level ERROR while unhealthy, WARN when
  /// messages were refused since the last report, else OK; the values count the refusals.
  void update(const std::string& problem);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nuno::common
