// KDL chains from the URDF, LMA inverse kinematics with deterministic restarts and a
// joint-limit check, and the grasp-orientation search.

#include "nuno/skills/arm_kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

namespace nuno::skills {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Isometry3d to_eigen(const KDL::Frame& f) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) t.linear()(r, c) = f.M(r, c);
    t.translation()[r] = f.p[r];
  }
  return t;
}

KDL::Frame to_kdl(const Eigen::Isometry3d& t) {
  KDL::Frame f;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) f.M(r, c) = t.linear()(r, c);
    f.p[r] = t.translation()[r];
  }
  return f;
}

double rotation_error_rad(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

// Joint-index map of a KDL chain: for each chain joint, its index in the model and in the group.
struct ChainJoints {
  std::vector<std::size_t> model_index;
  std::vector<std::size_t> group_index;  // only for the arm chain
};

}  // namespace

std::string format_point(const Eigen::Vector3d& p) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "(%.3f, %.3f, %.3f)", p.x(), p.y(), p.z());
  return buffer;
}

struct ArmKinematics::Kdl {
  KDL::Chain arm;   // base_link -> tool frame
  KDL::Chain base;  // URDF root -> base_link (the torso joint)
  ChainJoints arm_joints;
  ChainJoints base_joints;
  Eigen::Matrix<double, 6, 1> weights;
};

ArmKinematics::ArmKinematics(std::shared_ptr<const hal::RobotModel> model, const std::string& group,
                             IkSettings settings)
    : model_(std::move(model)), group_(group), settings_(settings), kdl_(std::make_unique<Kdl>()) {
  const hal::RobotModel& m = *model_;
  joint_group_ = m.group(group);
  if (joint_group_ == nullptr || joint_group_->joint_names.empty())
    throw KinematicsError("the robot description has no joint group '" + group +
                          "' (fix: add <group name=\"" + group + "\"> with the arm's joints to the URDF)");
  const hal::Gripper* gripper = nullptr;
  for (const auto& g : m.grippers())
    if (g.group == group) gripper = &g;
  if (gripper == nullptr)
    throw KinematicsError("no <gripper> hangs from group '" + group +
                          "' in the robot description (fix: add <gripper group=\"" + group + "\" link=...>)");
  hand_ = gripper->hand;
  tool_frame_ = gripper->link;
  const auto first_joint = m.urdf().getJoint(joint_group_->joint_names.front());
  if (!first_joint)
    throw KinematicsError("group '" + group + "' names joint '" + joint_group_->joint_names.front() +
                          "', which the URDF does not have");
  base_link_ = first_joint->parent_link_name;

  KDL::Tree tree;
  if (!kdl_parser::treeFromUrdfModel(m.urdf(), tree))
    throw KinematicsError("kdl_parser could not build a KDL tree from the robot description");
  const std::string root = m.urdf().getRoot()->name;
  if (!tree.getChain(base_link_, tool_frame_, kdl_->arm))
    throw KinematicsError("no KDL chain from '" + base_link_ + "' to the tool frame '" + tool_frame_ + "'");
  if (!tree.getChain(root, base_link_, kdl_->base))
    throw KinematicsError("no KDL chain from the URDF root '" + root + "' to '" + base_link_ + "'");

  const auto map_joints = [&](const KDL::Chain& chain, ChainJoints& out, bool in_group) {
    for (const auto& segment : chain.segments) {
      if (segment.getJoint().getType() == KDL::Joint::None) continue;
      const std::string& name = segment.getJoint().getName();
      const auto index = m.joint_index(name);
      if (!index)
        throw KinematicsError("joint '" + name + "' on the way to '" + tool_frame_ +
                              "' is not a controlled joint of the robot model (fix: list it in a <group>)");
      out.model_index.push_back(*index);
      if (in_group) {
        const auto it = std::find(joint_group_->joint_names.begin(), joint_group_->joint_names.end(), name);
        if (it == joint_group_->joint_names.end())
          throw KinematicsError("joint '" + name + "' between '" + base_link_ + "' and '" + tool_frame_ +
                                "' is not in group '" + group + "' (fix: put it in the group)");
        out.group_index.push_back(static_cast<std::size_t>(it - joint_group_->joint_names.begin()));
      }
    }
  };
  map_joints(kdl_->arm, kdl_->arm_joints, true);
  map_joints(kdl_->base, kdl_->base_joints, false);
  if (kdl_->arm_joints.model_index.size() != joint_group_->joint_names.size())
    throw KinematicsError("the chain to '" + tool_frame_ + "' has " +
                          std::to_string(kdl_->arm_joints.model_index.size()) + " joints but group '" + group +
                          "' has " + std::to_string(joint_group_->joint_names.size()));
  // Rotations weigh as much as 0.2 m of position per radian: a grasp pose's orientation matters.
  kdl_->weights << 1, 1, 1, 0.2, 0.2, 0.2;
}

ArmKinematics::~ArmKinematics() = default;

std::vector<double> ArmKinematics::arm_joints(std::span<const double> q) const {
  std::vector<double> out;
  for (auto i : joint_group_->joint_indices) out.push_back(q[i]);
  return out;
}

std::vector<double> ArmKinematics::with_arm_joints(std::span<const double> q, std::span<const double> arm) const {
  std::vector<double> out(q.begin(), q.end());
  for (std::size_t k = 0; k < arm.size(); ++k) out[joint_group_->joint_indices[k]] = arm[k];
  return out;
}

Eigen::Isometry3d ArmKinematics::chain_base_world(std::span<const double> q) const {
  KDL::JntArray joints(kdl_->base.getNrOfJoints());
  for (unsigned j = 0; j < joints.rows(); ++j) joints(j) = q[kdl_->base_joints.model_index[j]];
  KDL::ChainFkSolverPos_recursive fk(kdl_->base);
  KDL::Frame f;
  fk.JntToCart(joints, f);
  return to_eigen(f);
}

Eigen::Vector3d ArmKinematics::shoulder_world(std::span<const double> q) const {
  // The first arm segment's joint origin, in the chain base.
  const KDL::Frame tip = kdl_->arm.getSegment(0).pose(0.0);
  return chain_base_world(q) * to_eigen(tip).translation();
}

Eigen::Isometry3d ArmKinematics::tool_pose(std::span<const double> q) const {
  if (q.size() != model_->joints().size())
    throw std::invalid_argument("ArmKinematics::tool_pose: got " + std::to_string(q.size()) +
                                " joint positions, the model has " + std::to_string(model_->joints().size()));
  KDL::JntArray joints(kdl_->arm.getNrOfJoints());
  for (unsigned j = 0; j < joints.rows(); ++j) joints(j) = q[kdl_->arm_joints.model_index[j]];
  KDL::ChainFkSolverPos_recursive fk(kdl_->arm);
  KDL::Frame f;
  fk.JntToCart(joints, f);
  return chain_base_world(q) * to_eigen(f);
}

double ArmKinematics::joint_distance_s(std::span<const double> a, std::span<const double> b) const {
  double worst = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double limit = model_->joints()[joint_group_->joint_indices[k]].limits.velocity_rad_s;
    worst = std::max(worst, std::abs(a[k] - b[k]) / (limit > 0 ? limit : 1.0));
  }
  return worst;
}

IkSolution ArmKinematics::solve(const Eigen::Isometry3d& tool_world, std::span<const double> q) const {
  return solve_weighted(tool_world, q, kdl_->weights);
}

IkSolution ArmKinematics::solve_weighted(const Eigen::Isometry3d& tool_world, std::span<const double> q,
                                         const Eigen::Matrix<double, 6, 1>& weights) const {
  IkSolution out;
  const bool position_only = weights.tail<3>().isZero();
  if (q.size() != model_->joints().size())
    throw std::invalid_argument("ArmKinematics::solve: got " + std::to_string(q.size()) +
                                " joint positions, the model has " + std::to_string(model_->joints().size()));
  if (!tool_world.matrix().allFinite()) {
    out.reason = "the target pose is not finite";
    return out;
  }
  const Eigen::Isometry3d goal_in_base = chain_base_world(q).inverse() * tool_world;
  const KDL::Frame goal = to_kdl(goal_in_base);
  const unsigned n = kdl_->arm.getNrOfJoints();
  const auto& joints = model_->joints();
  const auto& model_index = kdl_->arm_joints.model_index;

  KDL::ChainIkSolverPos_LMA solver(kdl_->arm, weights, 1e-6, settings_.max_iterations, 1e-12);
  KDL::ChainFkSolverPos_recursive fk(kdl_->arm);
  KDL::JntArray seed(n), result(n);
  bool any_converged = false;
  for (int attempt = 0; attempt <= settings_.restarts; ++attempt) {
    for (unsigned j = 0; j < n; ++j) {
      const auto& limits = joints[model_index[j]].limits;
      if (attempt == 0) {
        seed(j) = q[model_index[j]];
      } else {
        // Deterministic spread: joint j at fraction ((attempt * (j + 1) * 0.618...) mod 1) of its range.
        const double f = std::fmod(attempt * (j + 1) * 0.6180339887 + 0.25, 1.0);
        seed(j) = limits.lower_rad + f * (limits.upper_rad - limits.lower_rad);
      }
    }
    solver.CartToJnt(seed, goal, result);
    // Wrap into the limits where a 2 pi turn lands there.
    bool within = true;
    for (unsigned j = 0; j < n; ++j) {
      const auto& limits = joints[model_index[j]].limits;
      double v = std::remainder(result(j), 2 * kPi);
      if (v < limits.lower_rad) v += 2 * kPi;
      if (v > limits.upper_rad) v -= 2 * kPi;
      result(j) = v;
      within = within && v >= limits.lower_rad && v <= limits.upper_rad;
    }
    KDL::Frame reached;
    fk.JntToCart(result, reached);
    const Eigen::Isometry3d reached_base = to_eigen(reached);
    const double position_error = (reached_base.translation() - goal_in_base.translation()).norm();
    const double rotation_error = rotation_error_rad(reached_base.linear(), goal_in_base.linear());
    const bool converged = position_error <= settings_.position_tolerance_m &&
                           (position_only || rotation_error <= settings_.orientation_tolerance_rad);
    any_converged = any_converged || converged;
    if (!converged || !within) continue;
    out.ok = true;
    out.joints_rad.assign(n, 0.0);
    for (unsigned j = 0; j < n; ++j) out.joints_rad[kdl_->arm_joints.group_index[j]] = result(j);
    out.tool_world = tool_world;
    return out;
  }
  out.reason = any_converged ? "the " + group_ + " tool reaches " + format_point(tool_world.translation()) +
                                   " only outside its joint limits"
                             : "the " + group_ + " tool cannot reach " + format_point(tool_world.translation()) +
                                   " with the asked orientation";
  return out;
}

std::vector<IkSolution> ArmKinematics::grasp_orientations(const Eigen::Vector3d& position,
                                                          std::span<const double> q) const {
  std::vector<IkSolution> poses;
  // Tilts towards (+) and away from (-) the shoulder in the vertical plane through it.
  Eigen::Vector3d radial = position - shoulder_world(q);
  radial.z() = 0;
  radial = radial.norm() > 1e-6 ? radial.normalized() : Eigen::Vector3d::UnitX();
  std::vector<double> tilts{0.0};
  for (double t = settings_.tilt_step_rad; settings_.tilt_step_rad > 0 && t <= settings_.max_tilt_rad + 1e-9;
       t += settings_.tilt_step_rad) {
    tilts.push_back(t);
    tilts.push_back(-t);
  }
  const int yaws = std::max(1, settings_.yaw_samples);
  for (double tilt : tilts) {
    // Tool axis: down, leaning outwards (tip further from the shoulder than the wrist) for tilt > 0.
    const Eigen::Vector3d axis = (-std::cos(tilt) * Eigen::Vector3d::UnitZ() + std::sin(tilt) * radial).normalized();
    for (int k = 0; k < yaws; ++k) {
      // Half a turn: the two fingers are alike, and the wrist roll's pi flip gives the other half.
      const double yaw = -kPi / 2 + kPi * k / yaws;
      Eigen::Vector3d finger(std::cos(yaw), std::sin(yaw), 0);
      finger -= finger.dot(axis) * axis;
      if (finger.norm() < 1e-3) continue;
      finger.normalize();
      IkSolution pose;
      pose.tool_world = Eigen::Isometry3d::Identity();
      pose.tool_world.linear().col(0) = axis;
      pose.tool_world.linear().col(1) = finger;
      pose.tool_world.linear().col(2) = axis.cross(finger);
      pose.tool_world.translation() = position;
      pose.tilt_rad = tilt;
      pose.yaw_rad = yaw;
      poses.push_back(pose);
    }
  }
  return poses;
}

std::vector<IkSolution> ArmKinematics::grasp_candidates(const Eigen::Vector3d& position,
                                                        std::span<const double> q) const {
  std::vector<IkSolution> found;
  if (!position.allFinite()) return found;
  if ((position - shoulder_world(q)).norm() > reach_m()) return found;  // hopeless: spare the search
  // Where not even the position can be reached within the limits, no orientation helps.
  Eigen::Isometry3d position_target = Eigen::Isometry3d::Identity();
  position_target.translation() = position;
  Eigen::Matrix<double, 6, 1> position_weights;
  position_weights << 1, 1, 1, 0, 0, 0;
  if (!solve_weighted(position_target, q, position_weights).ok) return found;

  const std::vector<double> reference = arm_joints(q);
  const std::size_t roll = kdl_->arm_joints.group_index.back();  // the chain's last joint: the wrist roll
  const auto& roll_limits = model_->joints()[joint_group_->joint_indices[roll]].limits;
  double tilt_found = -1;
  for (const IkSolution& pose : grasp_orientations(position, q)) {
    if (tilt_found >= 0 && std::abs(pose.tilt_rad) > tilt_found + 1e-9) break;
    IkSolution s = solve(pose.tool_world, q);
    if (!s.ok) continue;
    s.tilt_rad = pose.tilt_rad;
    s.yaw_rad = pose.yaw_rad;
    tilt_found = std::abs(pose.tilt_rad);
    // The same grasp with the fingers swapped: the wrist roll turned by pi, if the tool axis
    // is the roll axis (checked by forward kinematics) and the limits allow.
    for (const double turn : {kPi, -kPi}) {
      IkSolution flipped = s;
      flipped.joints_rad[roll] += turn;
      if (flipped.joints_rad[roll] < roll_limits.lower_rad || flipped.joints_rad[roll] > roll_limits.upper_rad) continue;
      const Eigen::Isometry3d reached = tool_pose(with_arm_joints(q, flipped.joints_rad));
      flipped.tool_world.linear().col(1) *= -1;
      flipped.tool_world.linear().col(2) *= -1;
      if ((reached.translation() - position).norm() > settings_.position_tolerance_m ||
          rotation_error_rad(reached.linear(), flipped.tool_world.linear()) > settings_.orientation_tolerance_rad)
        continue;
      flipped.yaw_rad = std::remainder(s.yaw_rad + kPi, 2 * kPi);
      found.push_back(std::move(flipped));
    }
    found.push_back(std::move(s));
  }
  std::stable_sort(found.begin(), found.end(), [&](const IkSolution& a, const IkSolution& b) {
    return joint_distance_s(a.joints_rad, reference) < joint_distance_s(b.joints_rad, reference);
  });
  return found;
}

double ArmKinematics::reach_m() const {
  // Sum of the link offsets from the shoulder joint to the tool frame: no pose reaches further.
  double total = 0;
  for (unsigned i = 1; i < kdl_->arm.getNrOfSegments(); ++i) total += kdl_->arm.getSegment(i).getFrameToTip().p.Norm();
  return total;
}

IkSolution ArmKinematics::solve_grasp(const Eigen::Vector3d& position, std::span<const double> q) const {
  auto candidates = grasp_candidates(position, q);
  if (!candidates.empty()) return candidates.front();
  IkSolution out;
  out.reason = no_grasp_reason(position);
  return out;
}

std::string ArmKinematics::no_grasp_reason(const Eigen::Vector3d& position) const {
  if (!position.allFinite()) return "the grasp position is not finite";
  char tilt[32];
  std::snprintf(tilt, sizeof tilt, "%.0f", settings_.max_tilt_rad * 180 / kPi);
  return "out of reach of " + group_ + ": its tool frame cannot be at " + format_point(position) +
         " pointing down or tilted up to " + tilt + " deg within the joint limits";
}

}  // namespace nuno::skills
