#pragma once
// A trajectory_msgs/JointTrajectory as the HAL's validator takes it (hal::TrajectoryRequest):
// nuno-hal converts every trajectory it receives with this, and the fuzzer does the same.

#include "trajectory_msgs/msg/JointTrajectory.h"

#include "nuno/common/time.hpp"
#include "nuno/hal/trajectory.hpp"

namespace nuno::common {

inline hal::TrajectoryRequest to_trajectory_request(const trajectory_msgs::msg::JointTrajectory& msg) {
  hal::TrajectoryRequest request;
  request.joint_names = msg.joint_names();
  request.points.reserve(msg.points().size());
  for (const auto& p : msg.points()) {
    hal::TrajectoryRequest::Point point;
    point.positions = p.positions();
    point.velocities = p.velocities();
    point.accelerations = p.accelerations();
    point.effort = p.effort();
    point.time_from_start_s = to_seconds(p.time_from_start());
    request.points.push_back(std::move(point));
  }
  return request;
}

}  // namespace nuno::common
