#pragma once
// The driver's ROS 1 side: one node on the robot's ROS master that reads /joint_states,
// /motor_states and the camera, sends FollowJointTrajectory goals and hand commands.
// Plain C++17 with no ROS type in sight (see CMakeLists.txt for why); roscpp lives in
// robot_link_ros.cpp. Every method may be called from any thread.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "nuno/nextage_ros1/ros1_types.hpp"

namespace nuno::nextage_ros1 {

struct LinkSettings {
  std::string master_uri;                       // http://host:11311
  std::string ros_ip;                           // this machine's address for the robot; empty: ROS_IP/ROS_HOSTNAME
  std::string node_name = "nuno_hal";           // made unique on the master
  std::string joint_states_topic = "/joint_states";
  std::string motor_states_topic = "/motor_states";  // empty: servo states not watched
  std::vector<std::string> trajectory_actions;  // one FollowJointTrajectory action per group
  std::vector<std::string> image_topics;        // one per camera; empty entry: none
  std::vector<HandCommandRoute> hand_routes;    // indexed by the caller
};

class RobotLink {
 public:
  /// Called on a ROS thread when a goal ends: the action's index, the caller's token.
  using GoalDone = std::function<void(std::size_t action, std::uint64_t token, const GoalOutcome& outcome)>;

  /// Starts roscpp in this process (once: one master per process; a second master URI
  /// throws std::runtime_error) and subscribes, advertises and creates the action clients.
  /// Does not wait for anything: the robot may come later.
  RobotLink(const LinkSettings& settings, GoalDone on_goal_done);
  ~RobotLink();
  RobotLink(const RobotLink&) = delete;
  RobotLink& operator=(const RobotLink&) = delete;

  /// Who the master is (its process id: another one after a restart), or empty when it
  /// does not answer.
  std::string master_identity() const;
  /// Drops and re-creates every subscription, publisher and client: after a master restart
  /// (a new master knows none of them). Goals in flight are forgotten.
  void reconnect();

  /// The latest message of each kind; false while none has arrived.
  bool joint_states(JointStates& out) const;
  /// Only the latest joint_states' stamp and arrival (no copy of the arrays: the waits and
  /// the watchdog ask this at the robot's rate). False while none has arrived.
  bool joint_states_times(double& stamp_s, double& received_wall_s) const;
  bool motor_states(MotorStates& out) const;
  bool image(std::size_t camera, Image& out) const;
  /// Blocks until joint_states newer than `received_wall_s` arrive or `timeout_s` passes.
  bool wait_for_joint_states_after(double received_wall_s, double timeout_s) const;

  bool action_server_connected(std::size_t action) const;
  /// Sends `goal`; a goal of the same action still running is cancelled afterwards, so the
  /// robot never runs two. Returns an error text, empty when sent.
  std::string send_goal(std::size_t action, const TrajectoryGoal& goal, std::uint64_t token);
  /// Cancels the action's goal sent with `token` if it is still the latest and runs (the
  /// robot stops and holds); a newer goal is left alone.
  void cancel_goal(std::size_t action, std::uint64_t token);
  /// Sends one hand command and waits at most `timeout_s` for it to be done (a service call
  /// that hangs is left to itself). Error text or empty.
  std::string send_hand_command(std::size_t route, double timeout_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nuno::nextage_ros1
