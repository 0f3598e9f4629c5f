#pragma once
// What crosses the line between the ROS 1 side (C++17, roscpp) and nuno's side (C++20):
// plain structs in ROS 1's own terms, no ROS type and no nuno type.

#include <cstdint>
#include <string>
#include <vector>

namespace nuno::nextage_ros1 {

/// sensor_msgs/JointState as received, plus when it arrived.
struct JointStates {
  double stamp_s = 0;            // header.stamp (the robot's clock), seconds
  double received_wall_s = 0;    // this machine's wall clock when it arrived
  std::vector<std::string> names;
  std::vector<double> position;  // rad; velocity and effort may be empty, as ROS allows
  std::vector<double> velocity;
  std::vector<double> effort;
};

/// The goal of control_msgs/FollowJointTrajectory (tolerances left to the robot's defaults).
struct TrajectoryGoal {
  struct Point {
    std::vector<double> positions;   // rad, joint_names order
    std::vector<double> velocities;  // rad/s, empty or one per joint
    double time_from_start_s = 0;
  };
  std::vector<std::string> joint_names;
  std::vector<Point> points;
};

/// How a goal ended, as actionlib says it.
struct GoalOutcome {
  enum class Kind { Succeeded, Aborted, Rejected, Preempted, Lost };
  Kind kind = Kind::Lost;
  std::int32_t error_code = 0;  // FollowJointTrajectoryResult.error_code
  std::string text;             // error_string, else the goal status text
};

/// sensor_msgs/Image, pixels as sent.
struct Image {
  double stamp_s = 0;
  double received_wall_s = 0;
  int width = 0;
  int height = 0;
  std::string encoding;  // rgb8, bgr8, ...
  std::uint32_t step = 0;
  std::vector<std::uint8_t> data;
};

/// What sensor_msgs/CameraInfo says of an ideal pinhole (no distortion).
struct CameraInfo {
  std::string frame_id;
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

/// hrpsys_ros_bridge/MotorStates, the servo part of it.
struct MotorStates {
  double received_wall_s = 0;
  std::vector<std::string> names;
  std::vector<bool> servo_on;
};

/// One way to send one hand command to the robot: call a std_srvs/Trigger service, or
/// publish a std_msgs/String word on a topic.
struct HandCommandRoute {
  enum class Kind { Service, Topic };
  Kind kind = Kind::Service;
  std::string name;  // service or topic name
  std::string word;  // the word published (Topic only)
};

/// Seconds on this machine's wall clock (ros::WallTime), the time base of received_wall_s.
double wall_now_s();

}  // namespace nuno::nextage_ros1
