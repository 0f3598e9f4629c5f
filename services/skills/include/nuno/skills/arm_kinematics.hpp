#pragma once
// Inverse kinematics of one NEXTAGE arm with KDL, built from the URDF through kdl_parser:
// the chain runs from the parent of the arm group's first joint (CHEST_JOINT0_Link) to the
// hand's tool frame (*HAND_TOOL_FRAME, between the fingertips). The torso is not part of
// the chain: it is held where it is, and world targets are taken into the chain's base
// through the torso's current angle.

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "nuno/hal/robot_model.hpp"

namespace nuno::skills {

/// "(x, y, z)" in metres with 3 decimals, as the failure reasons print points.
std::string format_point(const Eigen::Vector3d& p);

/// The URDF lacks what the planner needs (an arm group, its gripper, a tool frame), or KDL
/// could not parse it. what() names the element and the fix.
class KinematicsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Settings of the IK search (the [planner] keys of docs/skills.md).
struct IkSettings {
  int max_iterations = 100;          // per LMA solve (a reachable pose converges in far fewer)
  double position_tolerance_m = 1e-4;     // accepted FK error of a solution
  double orientation_tolerance_rad = 1e-3;
  int restarts = 4;                  // deterministic seeds tried after the given one
  int yaw_samples = 6;               // grasp yaws tried, evenly over half a turn (the wrist flip gives the rest)
  double max_tilt_rad = 0.7854;      // largest tilt of the tool axis from straight down (45 deg)
  double tilt_step_rad = 0.2618;     // tilts tried: 0, +-step, +-2 step, ... up to max_tilt_rad
};

/// One IK answer: arm joints in group order, or why there is none.
struct IkSolution {
  bool ok = false;
  std::vector<double> joints_rad;   // group order (JointGroup::joint_names), within the limits
  Eigen::Isometry3d tool_world = Eigen::Isometry3d::Identity();  // the target reached (world)
  double tilt_rad = 0;              // grasp poses: tilt of the tool axis from straight down
  double yaw_rad = 0;               // grasp poses: direction of the finger axis about world z
  std::string reason;               // when !ok
};

/// The kinematics of one arm group. Immutable after construction; solve() keeps its KDL
/// solver state per call, so one object may be used from one thread at a time.
class ArmKinematics {
 public:
  /// Builds the chain of `group` (larm or rarm) to the tool frame of the gripper that hangs
  /// from it. Throws KinematicsError naming what the URDF lacks.
  ArmKinematics(std::shared_ptr<const hal::RobotModel> model, const std::string& group,
                IkSettings settings = {});
  ~ArmKinematics();
  ArmKinematics(const ArmKinematics&) = delete;
  ArmKinematics& operator=(const ArmKinematics&) = delete;

  const std::string& group() const { return group_; }
  const std::string& hand() const { return hand_; }
  const std::string& tool_frame() const { return tool_frame_; }
  const hal::JointGroup& joint_group() const { return *joint_group_; }
  /// World position of the arm's first joint (its shoulder), for choosing the nearer arm.
  Eigen::Vector3d shoulder_world(std::span<const double> model_joints_rad) const;

  /// Tool frame pose in the world for `model_joints_rad` (every model joint, RobotModel
  /// order), by KDL's forward kinematics.
  Eigen::Isometry3d tool_pose(std::span<const double> model_joints_rad) const;

  /// Joints of this arm (group order) that put the tool frame at `tool_world`, the torso
  /// and every other joint as in `model_joints_rad`. Seeds: this arm's joints in
  /// `model_joints_rad` first, then `restarts` deterministic spreads over the joint range.
  /// Solutions outside the joint limits are refused (with 2 pi wraps tried first).
  IkSolution solve(const Eigen::Isometry3d& tool_world, std::span<const double> model_joints_rad) const;

  /// Every grasp orientation the search tries at `position_world`, as tool poses: the tool
  /// axis (tool +x) straight down first, then tilted by +-tilt_step, +-2 tilt_step, ...
  /// away from and towards the shoulder, each at yaw_samples finger directions over half a
  /// turn. The order is the preference order (smaller tilt first).
  std::vector<IkSolution> grasp_orientations(const Eigen::Vector3d& position_world,
                                             std::span<const double> model_joints_rad) const;

  /// IK for a grasp pose at `position_world`: of the orientations of grasp_orientations()
  /// at the smallest tilt that has any solution, the solution nearest `model_joints_rad`'s
  /// arm joints (weighted by each joint's velocity limit, i.e. the quickest to reach). Each
  /// solution also counts with the wrist roll turned by pi (the fingers swapped).
  IkSolution solve_grasp(const Eigen::Vector3d& position_world, std::span<const double> model_joints_rad) const;

  /// All solutions at the smallest reachable tilt, nearest first (solve_grasp's candidates).
  std::vector<IkSolution> grasp_candidates(const Eigen::Vector3d& position_world,
                                           std::span<const double> model_joints_rad) const;
  /// Why grasp_candidates() found nothing at `position_world` (without searching again).
  std::string no_grasp_reason(const Eigen::Vector3d& position_world) const;

  /// Upper bound of the distance from the shoulder to the tool frame (sum of the link offsets).
  double reach_m() const;

  /// Time-weighted joint distance: max over joints of |a - b| / velocity limit (seconds at full speed).
  double joint_distance_s(std::span<const double> a_group, std::span<const double> b_group) const;

  /// This arm's joints (group order) picked out of every model joint.
  std::vector<double> arm_joints(std::span<const double> model_joints_rad) const;
  /// `model_joints_rad` with this arm's joints replaced by `arm_joints_rad`.
  std::vector<double> with_arm_joints(std::span<const double> model_joints_rad,
                                      std::span<const double> arm_joints_rad) const;

 private:
  struct Kdl;
  Eigen::Isometry3d chain_base_world(std::span<const double> model_joints_rad) const;
  IkSolution solve_weighted(const Eigen::Isometry3d& tool_world, std::span<const double> model_joints_rad,
                            const Eigen::Matrix<double, 6, 1>& weights) const;

  std::shared_ptr<const hal::RobotModel> model_;
  std::string group_;
  std::string hand_;
  std::string tool_frame_;
  std::string base_link_;
  const hal::JointGroup* joint_group_ = nullptr;
  IkSettings settings_;
  std::unique_ptr<Kdl> kdl_;
};

}  // namespace nuno::skills
