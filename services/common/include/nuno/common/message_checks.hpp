#pragma once
// What every message of the topic contract must be before any nuno code acts on it, whoever
// sent it: finite numbers, sequences within bounds and of matching lengths, an image's data
// exactly step x height, known enum values. common::Reader runs check_message() on every
// sample and refuses a bad one whole (counted and logged by Rejections, rejections.hpp), so a
// callback never sees it.
//
// A request that has an answer — a JointTrajectory (TrajectoryStatus), a GripperCommand
// (GripperState.last_rejection), a SkillRequest (SkillResult), a SimControl scene reset
// (ClothState.scene_reset_error) — is checked here only for its header: the service checks
// the rest, with the robot model where it needs one, and answers with its reason, because a
// client waiting for an answer is better told than ignored. Those refusals are counted and
// logged through Rejections too.

#include <cstddef>
#include <string>

#include "builtin_interfaces/msg/Time.h"
#include "diagnostic_msgs/msg/DiagnosticArray.h"
#include "geometry_msgs/msg/PoseStamped.h"
#include "nuno_msgs/msg/ClothState.h"
#include "nuno_msgs/msg/FoldLines.h"
#include "nuno_msgs/msg/GraspCandidates.h"
#include "nuno_msgs/msg/GripperCommand.h"
#include "nuno_msgs/msg/GripperState.h"
#include "nuno_msgs/msg/HalCommand.h"
#include "nuno_msgs/msg/HalState.h"
#include "nuno_msgs/msg/LearnerStatus.h"
#include "nuno_msgs/msg/SimControl.h"
#include "nuno_msgs/msg/SkillRequest.h"
#include "nuno_msgs/msg/SkillResult.h"
#include "nuno_msgs/msg/TrajectoryStatus.h"
#include "rosgraph_msgs/msg/Clock.h"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/JointState.h"
#include "std_msgs/msg/Bool.h"
#include "std_msgs/msg/String.h"
#include "trajectory_msgs/msg/JointTrajectory.h"

namespace nuno::common {

/// Bounds on what one message may hold; a larger one is refused, never truncated.
struct MessageLimits {
  static constexpr std::size_t kMaxJoints = 64;              // names in a JointState or JointTrajectory
  static constexpr std::size_t kMaxTrajectoryPoints = 10000;  // as hal::TrajectoryRules::max_points
  static constexpr std::size_t kMaxText = 4096;               // a frame id, a name, a reason
  static constexpr std::size_t kMaxDocument = 16u << 20;      // a URDF
  static constexpr std::size_t kMaxImageSide_px = 16384;
  static constexpr std::size_t kMaxPoints = 1024;             // grasp candidates or drop points
  static constexpr std::size_t kMaxParticles = 200 * 200;     // as ClothSettings' largest cloth
  static constexpr std::size_t kMaxDiagnostics = 1024;        // statuses in a DiagnosticArray, values in a status
};

/// "" when `msg` may be used; otherwise what is wrong, naming the field and the fix.
std::string check_message(const sensor_msgs::msg::Image& msg);
std::string check_message(const sensor_msgs::msg::CameraInfo& msg);
std::string check_message(const sensor_msgs::msg::JointState& msg);
std::string check_message(const trajectory_msgs::msg::JointTrajectory& msg);
std::string check_message(const std_msgs::msg::String& msg);
std::string check_message(const std_msgs::msg::Bool& msg);
std::string check_message(const rosgraph_msgs::msg::Clock& msg);
std::string check_message(const geometry_msgs::msg::PoseStamped& msg);
std::string check_message(const nuno_msgs::msg::GripperCommand& msg);
std::string check_message(const nuno_msgs::msg::GripperState& msg);
std::string check_message(const nuno_msgs::msg::HalCommand& msg);
std::string check_message(const nuno_msgs::msg::HalState& msg);
std::string check_message(const nuno_msgs::msg::SimControl& msg);
std::string check_message(const nuno_msgs::msg::ClothState& msg);
std::string check_message(const nuno_msgs::msg::GraspCandidates& msg);
std::string check_message(const nuno_msgs::msg::FoldLines& msg);
std::string check_message(const nuno_msgs::msg::SkillRequest& msg);
std::string check_message(const nuno_msgs::msg::SkillResult& msg);
std::string check_message(const nuno_msgs::msg::TrajectoryStatus& msg);
std::string check_message(const nuno_msgs::msg::LearnerStatus& msg);
std::string check_message(const diagnostic_msgs::msg::DiagnosticArray& msg);

/// Bytes per pixel of a sensor_msgs/Image encoding nuno knows (rgb8, bgr8, rgba8, bgra8, mono8,
/// mono16, 8UC1, 8UC3, 16UC1, 32FC1); 0 for any other.
std::size_t bytes_per_pixel(const std::string& encoding);

}  // namespace nuno::common
