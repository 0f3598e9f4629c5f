#pragma once
// A client of nuno-hal's topics, for the CLI and the tests: learns the robot from its
// robot_description, reads joint states, gripper states and camera images, sends
// trajectories and gripper commands and waits for their outcome.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "nuno_msgs/msg/GripperCommandPubSubTypes.h"
#include "nuno_msgs/msg/GripperStatePubSubTypes.h"
#include "nuno_msgs/msg/HalCommandPubSubTypes.h"
#include "std_msgs/msg/BoolPubSubTypes.h"
#include "nuno_msgs/msg/HalStatePubSubTypes.h"
#include "nuno_msgs/msg/TrajectoryStatusPubSubTypes.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "std_msgs/msg/StringPubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

#include "nuno/common/dds.hpp"
#include "nuno/common/signals.hpp"
#include "nuno/hal/robot_model.hpp"

namespace nuno::cli {

/// Outcome of a command sent to the HAL.
struct CommandResult {
  bool ok = false;
  std::string outcome;  // SUCCEEDED, REJECTED, ABORTED, PREEMPTED, CLOSED, OPEN, TIMEOUT, INTERRUPTED
  std::string reason;
};

class RobotClient {
 public:
  using Duration = std::chrono::milliseconds;

  /// Subscribes to the robot's description and state topics. Call connect() next.
  RobotClient(common::DdsNode& node, std::string robot, common::ShutdownSignal* shutdown = nullptr);
  ~RobotClient();

  /// Waits for robot_description and the first joint_states, then creates the per-group
  /// and per-hand endpoints. Returns an error text naming what did not arrive, or "".
  std::string connect(Duration timeout);

  const hal::RobotModel& model() const { return *model_; }
  std::optional<sensor_msgs::msg::JointState> joint_state() const;
  std::optional<nuno_msgs::msg::GripperState> gripper_state(const std::string& hand) const;
  std::optional<nuno_msgs::msg::HalState> hal_state() const;
  /// The newest image of `camera` received after `after_count` images (see image_count()).
  std::optional<sensor_msgs::msg::Image> wait_for_image(const std::string& camera, std::uint64_t after_count,
                                                        Duration timeout);
  std::uint64_t image_count(const std::string& camera) const;

  /// Sends `trajectory` to `group` (its header stamp is set to a fresh id) and waits for
  /// its final status.
  CommandResult execute(const std::string& group, trajectory_msgs::msg::JointTrajectory trajectory,
                        Duration timeout);
  /// One-point trajectory moving `joints` of `group` to `positions_rad` in `duration_s`
  /// (0: the shortest time that keeps every joint at half its velocity limit, at least 1 s).
  CommandResult move(const std::string& group, const std::vector<std::string>& joints,
                     const std::vector<double>& positions_rad, double duration_s, Duration timeout);
  CommandResult gripper(const std::string& hand, bool close, Duration timeout);
  CommandResult set_active(bool active, Duration timeout);
  /// Engages (every group holds, the driver inactive, activation refused) or releases the
  /// emergency stop on rt/<robot>/emergency_stop and waits for HalState to show it.
  CommandResult set_emergency_stop(bool engaged, Duration timeout);

  /// Sleeps up to `timeout` unless SIGINT/SIGTERM arrives; false when interrupted.
  bool sleep(Duration timeout);

 private:
  struct Group;
  struct Hand;
  struct Camera;
  bool wait_until(const std::function<bool()>& condition, Duration timeout);
  /// Polls `matched` (DDS match counts) without holding mutex_: a reader's match status takes
  /// the reader's own lock, which Fast DDS holds while it runs our listener, and the listener
  /// takes mutex_; asking under mutex_ deadlocked nuno-skills (seen in 2 of about 30 runs).
  bool wait_until_matched(const std::function<bool()>& matched, Duration timeout);

  common::DdsNode& node_;
  std::string robot_;
  common::ShutdownSignal* shutdown_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::shared_ptr<const hal::RobotModel> model_;
  std::optional<std::string> description_;
  std::optional<sensor_msgs::msg::JointState> joint_state_;
  std::optional<nuno_msgs::msg::HalState> hal_state_;
  std::unique_ptr<common::Reader<std_msgs::msg::String, std_msgs::msg::StringPubSubType>> description_reader_;
  std::unique_ptr<common::Reader<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>>
      joint_state_reader_;
  std::unique_ptr<common::Reader<nuno_msgs::msg::HalState, nuno_msgs::msg::HalStatePubSubType>> hal_state_reader_;
  std::unique_ptr<common::Writer<nuno_msgs::msg::HalCommand, nuno_msgs::msg::HalCommandPubSubType>>
      hal_command_writer_;
  std::unique_ptr<common::Writer<std_msgs::msg::Bool, std_msgs::msg::BoolPubSubType>> emergency_stop_writer_;
  std::map<std::string, std::unique_ptr<Group>> groups_;
  std::map<std::string, std::unique_ptr<Hand>> hands_;
  std::map<std::string, std::unique_ptr<Camera>> cameras_;
};

/// "0.3", "-1.2rad" or "30deg" -> radians; nullopt when not a finite number.
std::optional<double> parse_angle_rad(const std::string& text);

}  // namespace nuno::cli
