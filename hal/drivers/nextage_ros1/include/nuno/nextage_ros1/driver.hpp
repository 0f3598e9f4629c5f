#pragma once
// The real NEXTAGE Open through its ROS 1 bridge (hrpsys_ros_bridge), registered as
// "nextage-ros1": joint states from /joint_states, trajectories as FollowJointTrajectory
// goals to the per-group controllers, the hands through a configurable adapter (the
// robot's hands are digital I/O with no standard ROS interface), the camera from its
// image topic. Limits are checked once more before anything goes to the robot; a lost
// link or servos off put the driver inactive with a fault, and it reconnects by itself.
// docs/nextage-ros1.md.

#include <memory>
#include <string>
#include <vector>

#include "nuno/hal/driver.hpp"
#include "nuno/hal/registry.hpp"
#include "nuno/nextage_ros1/ros1_types.hpp"

namespace nuno::nextage_ros1 {

/// The [nextage-ros1] section of the HAL config, with its defaults (docs/configuration.md).
struct Ros1Settings {
  std::string master_uri;  // default: $ROS_MASTER_URI, else http://localhost:11311
  std::string ros_ip;      // this machine's address as the robot reaches it; empty: $ROS_IP
  std::string node_name = "nuno_hal";
  std::string joint_states_topic = "/joint_states";
  std::string motor_states_topic = "/motor_states";  // empty: servo states not watched
  /// The FollowJointTrajectory action of each group; {group} is the group's name.
  std::string trajectory_action = "/{group}_controller/follow_joint_trajectory_action";
  /// Per camera of the model: its sensor_msgs/Image topic (rgb8 or bgr8, the model's size).
  std::vector<std::pair<std::string, std::string>> image_topics;  // camera -> topic
  /// Per hand of the model: how open and close reach the robot.
  struct HandRoutes {
    std::string hand;
    HandCommandRoute open, close;
  };
  std::vector<HandRoutes> hands;
  double state_timeout_s = 0.5;    // joint_states silent this long = the link is lost
  double connect_timeout_s = 10;   // configure waits this long for the robot
  double result_timeout_s = 5;     // after a trajectory's end, for the robot's result
  double image_timeout_s = 2;      // an image older than this is not served
};

/// Parses the section against `model` (its groups, hands, cameras give the defaults).
/// Throws hal::DriverConfigError naming file, line, key and fix.
Ros1Settings parse_ros1_settings(const hal::DriverConfig& config, const hal::RobotModel& model);

/// The FollowJointTrajectory action of `group`: the `trajectory_action` setting with its
/// {group} replaced.
std::string trajectory_action_of(const Ros1Settings& settings, const std::string& group);

/// Checks what is about to go to the robot, independently of validate_trajectory: every
/// point inside the joint limits, its velocities finite and within the velocity limits, every
/// segment's speed (from `measured_position_rad`, every model joint, for the first) within
/// them too. Empty when fine, else why not.
std::string check_before_forwarding(const hal::RobotModel& model, const hal::Trajectory& trajectory,
                                    const std::vector<double>& measured_position_rad);

std::unique_ptr<hal::Driver> make_nextage_ros1_driver(std::shared_ptr<const hal::RobotModel> model,
                                                      const Ros1Settings& settings);

/// Adds "nextage-ros1" to the registry.
void register_nextage_ros1_driver(hal::DriverRegistry& registry);

}  // namespace nuno::nextage_ros1
