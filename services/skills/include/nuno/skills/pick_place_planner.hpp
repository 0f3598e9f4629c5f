#pragma once
// A pick-and-place as the robot executes it: arm choice, IK waypoints, joint trajectories
// timed from the joint velocity limits, gripper commands. No DDS here: nuno-skills sends
// the steps to nuno-hal; tests check them against hal::validate_trajectory.

#include <array>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "nuno/hal/robot_model.hpp"
#include "nuno/hal/trajectory.hpp"
#include "nuno/skills/arm_choice.hpp"
#include "nuno/skills/arm_kinematics.hpp"

namespace nuno::skills {

/// Heights, speeds and search settings of the pick-and-place (docs/skills.md, [planner] keys).
/// Heights are of the tool frame (between the fingertips) above the request's points.
struct PlannerSettings {
  std::string left_group = "larm";
  std::string right_group = "rarm";
  double approach_height_m = 0.10;  // above pick before the descent; above drop after the release
  double grasp_height_m = 0.01;     // above pick.z when the gripper closes
  double lift_height_m = 0.15;      // above pick.z after the grasp, and carried at (above drop.z)
  double release_height_m = 0.05;   // above drop.z when the gripper opens
  double velocity_scale = 0.5;      // peak joint speed of a segment as a fraction of its limit, (0, 1]
  double tool_speed_m_s = 0.25;     // mean tool speed on the straight (vertical, carry) segments
  double min_segment_s = 0.1;       // shortest segment between two waypoints
  double waypoint_spacing_m = 0.02; // IK waypoints on straight segments at most this far apart
  bool return_home = true;          // end at the arm's initial pose (else stay above the drop)
  IkSettings ik;
};

/// What is wrong with `settings`, or nothing: the one check of the planner's settings, run by
/// the config parser (which names the file and line of `key`) and by PickPlacePlanner.
struct SettingsProblem {
  std::string key;      // the [planner] key to change
  std::string problem;  // what is wrong and the fix; empty when the settings can be used
  bool ok() const { return problem.empty(); }
};
SettingsProblem check_settings(const PlannerSettings& settings);

/// A pick-and-place as asked: points in the world frame, metres.
struct PickPlaceRequest {
  Eigen::Vector3d pick = Eigen::Vector3d::Zero();  // z: the height to grasp at (the table top)
  Eigen::Vector3d drop = Eigen::Vector3d::Zero();  // z: the surface to drop onto
  ArmChoice arm = ArmChoice::Auto;
};

/// One thing the executor does, in order.
struct PlanStep {
  enum class Kind { Trajectory, CloseGripper, OpenGripper };
  Kind kind = Kind::Trajectory;
  std::string name;                    // "approach and descend", "close", ...
  hal::TrajectoryRequest trajectory;   // Kind::Trajectory: the arm group's joints, no t = 0 point
  std::vector<double> end_joints_rad;  // every model joint at the end of the step (planned)
  double duration_s = 0;               // trajectory duration, or the gripper's motion time
};

/// Steps run at the same time, one per arm (a fold's two hands); the next phase starts when
/// every step of this one is done.
struct PlanPhase {
  struct ArmStep {
    ArmChoice arm = ArmChoice::Left;
    std::string group;  // larm / rarm
    std::string hand;   // lhand / rhand
    PlanStep step;
  };
  std::string name;
  std::vector<ArmStep> steps;
  double duration_s() const;  // the longest step's
};

/// The plan of one pick-and-place, or why there is none (then the robot must not move).
struct PickPlacePlan {
  bool ok = false;
  std::string reason;
  ArmChoice arm = ArmChoice::Auto;  // Left or Right when ok
  std::string group;                // larm / rarm
  std::string hand;                 // lhand / rhand
  std::vector<PlanStep> steps;
  /// Where the tool should be at the key instants (world): grasp, release.
  Eigen::Isometry3d grasp_tool = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d release_tool = Eigen::Isometry3d::Identity();
  double motion_s() const;  // sum of the step durations (robot time, without waits)
};

/// A pick-and-place as phases of one step each: the executor runs every plan as phases.
std::vector<PlanPhase> phases_of(const PickPlacePlan& plan);

/// Plans pick-and-places for one robot model. Immutable after construction.
class PickPlacePlanner {
 public:
  /// Throws KinematicsError when the model lacks the arm groups, grippers or tool frames,
  /// std::invalid_argument when check_settings() refuses `settings` (naming the setting).
  PickPlacePlanner(std::shared_ptr<const hal::RobotModel> model, PlannerSettings settings = {});

  const PlannerSettings& settings() const { return settings_; }
  const hal::RobotModel& model() const { return *model_; }
  const ArmKinematics& arm(ArmChoice which) const;

  /// Checks the request (finite points, a known arm), chooses the arm (Auto: the arm that
  /// plans both points, the one whose shoulder is nearer by y to the points' mean if
  /// both), and plans from `current_joints_rad` (every model joint): approach above pick,
  /// descend, close, lift, carry above the drop, lower, open, retreat up, home. Every
  /// trajectory passes hal::validate_trajectory from the previous step's end.
  PickPlacePlan plan(const PickPlaceRequest& request, std::span<const double> current_joints_rad) const;

 private:
  PickPlacePlan plan_for_arm(const PickPlaceRequest& request, ArmChoice arm,
                             std::span<const double> current_joints_rad) const;

  std::shared_ptr<const hal::RobotModel> model_;
  PlannerSettings settings_;
  std::unique_ptr<ArmKinematics> left_;
  std::unique_ptr<ArmKinematics> right_;
};

}  // namespace nuno::skills
