#pragma once
// The emulator's ROS 1 side: what a NEXTAGE Open's ROS bridge serves (hrpsys_ros_bridge's
// /joint_states, /motor_states and FollowJointTrajectory actions, a camera), plus the hand
// services of nuno's hand adapter and a servo switch for tests. Plain C++17, no ROS type;
// roscpp lives in bridge_server_ros.cpp.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "nuno/nextage_ros1/ros1_types.hpp"

namespace nuno::nextage_ros1 {

struct ServerSettings {
  std::string master_uri;
  std::string node_name = "nextage_emulator";
  std::string joint_states_topic = "/joint_states";
  std::string motor_states_topic = "/motor_states";
  std::vector<std::string> trajectory_actions;  // one per group
  std::vector<std::string> image_topics;        // one per camera: <ns>/image_raw ...
  std::vector<std::string> camera_info_topics;  // ... and <ns>/camera_info
  std::vector<std::string> hand_services;       // std_srvs/Trigger, indexed
  std::string servo_service = "/nextage/servo";  // std_srvs/SetBool: true = servo on
};

class BridgeServer {
 public:
  struct Handlers {
    /// A new goal (token unique per server). Empty: accepted; else the rejection's reason.
    std::function<std::string(std::size_t action, const TrajectoryGoal& goal, std::uint64_t token)> on_goal;
    /// A client cancels the goal; the server reports it cancelled after this returns.
    std::function<void(std::size_t action, std::uint64_t token)> on_cancel;
    /// A hand service is called. Empty: done; else why not.
    std::function<std::string(std::size_t service)> on_hand;
    /// The servo switch. Empty: done; else why not.
    std::function<std::string(bool on)> on_servo;
  };

  /// Starts roscpp (start_ros_once) and serves everything at once.
  BridgeServer(const ServerSettings& settings, Handlers handlers);
  ~BridgeServer();
  BridgeServer(const BridgeServer&) = delete;
  BridgeServer& operator=(const BridgeServer&) = delete;

  void publish_joint_states(const JointStates& states);  // stamped with ROS time now
  void publish_motor_states(const MotorStates& states);
  void publish_image(std::size_t camera, const Image& image, const CameraInfo& info);
  /// Ends an accepted goal (a token that is no longer active is ignored): Succeeded, or
  /// Aborted with `outcome.error_code` and text. Preempted goals are ended by the server.
  void finish_goal(std::size_t action, std::uint64_t token, const GoalOutcome& outcome);
  /// Ends every active goal as aborted, with `reason` (the servos went off).
  void abort_all(const std::string& reason);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nuno::nextage_ros1
