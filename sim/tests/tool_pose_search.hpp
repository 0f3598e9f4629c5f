#pragma once
// A test's and a benchmark's way to place the tool: joint positions (every model joint)
// that put `tool_link` at `target_m` with orientation `world_from_tool_rotation`, moving
// only `group`'s joints from `q`. Damped least squares on the URDF forward kinematics with
// a numerical Jacobian — not the skills' IK (KDL, services/skills), which sim/ must not use.

#include <algorithm>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "nuno/hal/kinematics.hpp"
#include "nuno/hal/robot_model.hpp"

namespace nuno::sim::testing {

inline std::vector<double> solve_tool_pose(const hal::RobotModel& model, const hal::JointGroup& group,
                                           const std::string& tool_link, const Eigen::Vector3d& target_m,
                                           const Eigen::Matrix3d& world_from_tool_rotation, std::vector<double> q) {
  constexpr double kFingerOpening_m = 0.04;
  constexpr double kStep = 1e-6;
  auto error_of = [&](const std::vector<double>& joints) {
    const Eigen::Isometry3d pose = hal::link_pose(model, tool_link, joints, kFingerOpening_m);
    const Eigen::AngleAxisd turn(world_from_tool_rotation * pose.linear().transpose());
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = target_m - pose.translation();
    e.tail<3>() = turn.angle() * turn.axis();
    return e;
  };
  const std::size_t n = group.joint_indices.size();
  for (int iteration = 0; iteration < 200; ++iteration) {
    const Eigen::Matrix<double, 6, 1> e = error_of(q);
    if (e.norm() < 1e-7) break;
    Eigen::MatrixXd jacobian(6, static_cast<Eigen::Index>(n));
    for (std::size_t k = 0; k < n; ++k) {
      std::vector<double> moved = q;
      moved[group.joint_indices[k]] += kStep;
      jacobian.col(static_cast<Eigen::Index>(k)) = (e - error_of(moved)) / kStep;  // -d(error)/dq = d(pose)/dq
    }
    const Eigen::MatrixXd jjt = jacobian * jacobian.transpose() + 1e-6 * Eigen::MatrixXd::Identity(6, 6);
    const Eigen::VectorXd dq = jacobian.transpose() * jjt.ldlt().solve(e);
    for (std::size_t k = 0; k < n; ++k) {
      const auto& limits = model.joints()[group.joint_indices[k]].limits;
      double& value = q[group.joint_indices[k]];
      value = std::clamp(value + dq[static_cast<Eigen::Index>(k)], limits.lower_rad, limits.upper_rad);
    }
  }
  return q;
}

}  // namespace nuno::sim::testing
