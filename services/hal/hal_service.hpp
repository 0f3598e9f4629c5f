#pragma once
// nuno-hal: serves one robot driver on DDS. The only process that owns a driver; every
// other component sees the robot through the topics it publishes (docs/topics.md).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "nuno_msgs/msg/GripperCommand.h"
#include "nuno_msgs/msg/HalCommand.h"
#include "nuno_msgs/msg/SimControl.h"
#include "trajectory_msgs/msg/JointTrajectory.h"

#include "nuno/common/config.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/heartbeat.hpp"
#include "nuno/hal/driver.hpp"
#include "nuno/hal/registry.hpp"
#include "nuno/hal/simulation_control.hpp"

namespace nuno::services {

/// The [hal] section of the service config, with its defaults (docs/configuration.md).
struct HalSettings {
  std::string robot = "nextage";        // topic namespace: rt/<robot>/...
  std::string driver = "sim";           // registry name: sim, fake, nextage-ros1
  std::filesystem::path urdf;           // robot description; relative paths are under deploy/
  std::uint32_t domain_id = 0;          // overridden by ROS_DOMAIN_ID
  double joint_states_rate_hz = 200;    // 1..1000
  double camera_rate_hz = 30;           // 0 turns the cameras off
  double gripper_state_rate_hz = 10;    // besides every change
  bool activate_at_start = true;        // as ros2_control: configure and activate at start
  int realtime_priority = 50;           // SCHED_FIFO priority of the joint_states thread; 0 = normal
  double sim_state_rate_hz = 10;        // simulation only: rt/<robot>/sim/cloth_state rate, 0..100 (0 = off)
};

/// Reads [hal] from `file` and leaves the driver's own section for the driver. The sections
/// of the other `known_drivers` may stay in the file unused, so that swapping `driver =`
/// is a one-line change; any other section is an error. Throws common::ConfigError naming
/// file, line and key.
HalSettings parse_hal_settings(common::ConfigFile& file, const std::vector<std::string>& known_drivers);

class HalService {
 public:
  /// Creates the DDS entities for `driver`'s model and configures (and, when set, activates)
  /// the driver. Throws on a DDS or driver failure.
  HalService(const HalSettings& settings, std::unique_ptr<hal::Driver> driver);
  ~HalService();

  /// Starts the publishing threads; returns at once.
  void run();
  /// Stops the threads and shuts the driver down. Idempotent.
  void stop();
  /// "" while every publishing loop keeps turning, else which one stopped and for how long:
  /// a driver call that never returns (a deadlock, a hung link) shows here, and
  /// run_service_main then withholds the watchdog's pings, so that systemd restarts nuno-hal.
  std::string health_problem() const;
  /// Its participant (run_service_main publishes rt/diagnostics from it).
  common::DdsNode& node() { return *node_; }

 private:
  struct GroupChannel;
  struct HandChannel;
  struct CameraChannel;

  void joint_states_loop();
  void camera_loop();
  void status_loop();
  /// Sleeps until `until`; false at once when the service stops meanwhile.
  bool sleep_while_running_until(std::chrono::steady_clock::time_point until) const;
  void sim_state_loop();    // simulation only: ClothState at sim_state_rate_hz
  void scene_reset_loop();  // simulation only: runs SimControl RESET_SCENE requests
  void refuse_scene_reset_locked(const std::string& reason);  // under scene_mutex_: logged and published
  void on_trajectory(GroupChannel& group, const trajectory_msgs::msg::JointTrajectory& msg, const common::Sender& sender);
  /// A participant that vanished without saying goodbye (its lease ran out): the trajectories
  /// it sent are stopped, so that no arm goes on blindly for a dead client.
  void on_participant_dropped(const eprosima::fastrtps::rtps::GuidPrefix_t& participant);
  void on_gripper_command(HandChannel& hand, const nuno_msgs::msg::GripperCommand& msg);
  void on_hal_command(const nuno_msgs::msg::HalCommand& msg);
  void on_emergency_stop(bool engaged);
  void remember_emergency_stop(bool engaged);
  void on_sim_control(const nuno_msgs::msg::SimControl& msg);
  void publish_trajectory_status(GroupChannel& group, const builtin_interfaces::msg::Time& stamp,
                                 std::uint8_t status, const std::string& reason, double progress);
  void publish_gripper_state(HandChannel& hand);
  void publish_hal_state();

  HalSettings settings_;
  std::unique_ptr<hal::Driver> driver_;
  class ParticipantWatch;
  std::unique_ptr<ParticipantWatch> participant_watch_;  // before node_: it outlives the participant
  std::unique_ptr<common::DdsNode> node_;
  std::vector<std::unique_ptr<GroupChannel>> groups_;
  std::vector<std::unique_ptr<HandChannel>> hands_;
  std::vector<std::unique_ptr<CameraChannel>> cameras_;
  struct Writers;
  std::unique_ptr<Writers> writers_;
  struct Readers;
  std::unique_ptr<Readers> readers_;

  // Each publishing loop beats once a turn and may be quiet for max(5 s, 10 periods);
  // health_problem() names the first one quiet for longer.
  struct LoopBeat {
    common::Heartbeat heartbeat;
    std::chrono::steady_clock::duration allowed{};
    void beat() { heartbeat.beat(allowed); }
  };
  LoopBeat joint_states_beat_{common::Heartbeat{"joint_states loop"}}, status_beat_{common::Heartbeat{"status loop"}},
      camera_beat_{common::Heartbeat{"camera loop"}}, sim_state_beat_{common::Heartbeat{"sim_state loop"}};

  std::atomic<bool> running_{false};
  std::vector<std::thread> threads_;
  std::atomic<std::uint64_t> next_trajectory_id_{1};
  std::atomic<bool> reset_requested_{false};  // SimControl RESET_ROBOT, done by the status loop
  // Engaged by rt/<robot>/emergency_stop; lifecycle_mutex_ orders it against HalCommands, so
  // that an activation never slips in after a stop.
  std::atomic<bool> emergency_stop_{false};
  // $STATE_DIRECTORY/emergency_stop exists while it is engaged, so that it outlives a restart
  // (empty without a StateDirectory=: not kept).
  std::filesystem::path emergency_stop_file_;
  std::mutex lifecycle_mutex_;
  std::mutex scene_mutex_;  // guards the scene_ members below that are not atomic
  std::condition_variable scene_wake_;
  std::optional<hal::SceneReset> scene_requested_;  // SimControl RESET_SCENE, done by scene_reset_loop
  std::string scene_name_{hal::to_string(hal::SceneKind::FlatGreen)};  // the last scene laid out (the sim starts flat green-up)
  std::string scene_reset_error_;                    // why the last refused or failed scene reset was
  std::atomic<std::uint32_t> scene_resets_{0};          // scene resets done, for ClothState
  std::atomic<std::uint32_t> scene_reset_failures_{0};  // scene resets refused or failed, for ClothState
  std::atomic<double> real_time_factor_{1.0};  // robot s per wall s over the last second
};

}  // namespace nuno::services
