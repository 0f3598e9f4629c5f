// ArmKinematics: KDL's IK checked against hal::link_pose, the URDF walk written without KDL.

#include "nuno/skills/arm_kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "nuno/hal/kinematics.hpp"

namespace nuno::skills {
namespace {

std::shared_ptr<const hal::RobotModel> nextage() {
  static const auto model = hal::RobotModel::from_urdf_file(NUNO_URDF_PATH);
  return model;
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

void expect_within_limits(const hal::RobotModel& model, const ArmKinematics& arm, const std::vector<double>& q) {
  const auto& group = arm.joint_group();
  ASSERT_EQ(q.size(), group.joint_names.size());
  for (std::size_t k = 0; k < q.size(); ++k) {
    const auto& limits = model.joints()[group.joint_indices[k]].limits;
    EXPECT_GE(q[k], limits.lower_rad) << group.joint_names[k];
    EXPECT_LE(q[k], limits.upper_rad) << group.joint_names[k];
  }
}

TEST(ArmKinematics, ForwardKinematicsAgreesWithHalsUrdfWalk) {
  const auto model = nextage();
  std::mt19937_64 random(7);
  for (const char* group : {"larm", "rarm"}) {
    ArmKinematics arm(model, group);
    for (int trial = 0; trial < 20; ++trial) {
      auto q = model->initial_positions_rad();
      for (std::size_t i = 0; i < q.size(); ++i) {
        const auto& l = model->joints()[i].limits;
        q[i] = std::uniform_real_distribution<double>(l.lower_rad, l.upper_rad)(random);
      }
      const Eigen::Isometry3d kdl = arm.tool_pose(q);
      const Eigen::Isometry3d hal = hal::link_pose(*model, arm.tool_frame(), q);
      EXPECT_LT((kdl.translation() - hal.translation()).norm(), 1e-9);
      EXPECT_LT(angle_between(kdl.linear(), hal.linear()), 1e-9);
    }
  }
}

TEST(ArmKinematics, GraspPoseReproducesTheTargetThroughIndependentForwardKinematics) {
  const auto model = nextage();
  for (const char* group : {"larm", "rarm"}) {
    ArmKinematics arm(model, group);
    const double side = std::string(group) == "larm" ? 1.0 : -1.0;
    for (const Eigen::Vector3d& target : {Eigen::Vector3d(0.40, side * 0.15, 0.81), Eigen::Vector3d(0.35, 0.0, 0.85),
                                         Eigen::Vector3d(0.45, side * 0.25, 0.95)}) {
      const auto q0 = model->initial_positions_rad();
      const IkSolution s = arm.solve_grasp(target, q0);
      ASSERT_TRUE(s.ok) << group << " " << target.transpose() << ": " << s.reason;
      expect_within_limits(*model, arm, s.joints_rad);
      const auto q = arm.with_arm_joints(q0, s.joints_rad);
      const Eigen::Isometry3d reached = hal::link_pose(*model, arm.tool_frame(), q);
      EXPECT_LT((reached.translation() - target).norm(), 1e-3) << group;
      EXPECT_LT(angle_between(reached.linear(), s.tool_world.linear()), std::numbers::pi / 180) << group;
      // straight down when it can be: the tool axis is tool +x
      EXPECT_NEAR(s.tilt_rad, 0.0, 1e-12);
      EXPECT_LT(reached.linear().col(0).z(), -0.999) << group;
    }
  }
}

TEST(ArmKinematics, TiltsTheToolWhereStraightDownIsOutOfReach) {
  const auto model = nextage();
  ArmKinematics arm(model, "larm");
  const auto q0 = model->initial_positions_rad();
  // Far out on the table, beyond the straight-down region (nuno_skills_bench --reach-map).
  const Eigen::Vector3d target(0.50, 0.20, 0.81);
  const IkSolution s = arm.solve_grasp(target, q0);
  ASSERT_TRUE(s.ok) << s.reason;
  EXPECT_GT(std::abs(s.tilt_rad), 0.0);
  const auto reached = hal::link_pose(*model, arm.tool_frame(), arm.with_arm_joints(q0, s.joints_rad));
  EXPECT_LT((reached.translation() - target).norm(), 1e-3);
  EXPECT_LT(angle_between(reached.linear(), s.tool_world.linear()), std::numbers::pi / 180);
  expect_within_limits(*model, arm, s.joints_rad);
}

TEST(ArmKinematics, ChoosesTheSolutionNearestTheCurrentJoints) {
  const auto model = nextage();
  ArmKinematics arm(model, "larm");
  const auto q0 = model->initial_positions_rad();
  const Eigen::Vector3d target(0.40, 0.15, 0.85);
  const auto candidates = arm.grasp_candidates(target, q0);
  ASSERT_GE(candidates.size(), 2u);
  const auto reference = arm.arm_joints(q0);
  const IkSolution best = arm.solve_grasp(target, q0);
  for (const auto& c : candidates)
    EXPECT_LE(arm.joint_distance_s(best.joints_rad, reference), arm.joint_distance_s(c.joints_rad, reference) + 1e-12);
}

TEST(ArmKinematics, HoldsTheTorsoWhereItIs) {
  const auto model = nextage();
  ArmKinematics arm(model, "rarm");
  auto q0 = model->initial_positions_rad();
  q0[*model->joint_index("CHEST_JOINT0")] = 0.3;
  const Eigen::Vector3d target(0.40, -0.10, 0.85);
  const IkSolution s = arm.solve_grasp(target, q0);
  ASSERT_TRUE(s.ok) << s.reason;
  const auto q = arm.with_arm_joints(q0, s.joints_rad);
  EXPECT_EQ(q[*model->joint_index("CHEST_JOINT0")], 0.3);
  EXPECT_LT((hal::link_pose(*model, arm.tool_frame(), q).translation() - target).norm(), 1e-3);
}

TEST(ArmKinematics, RefusesPointsOutOfReachAndNaNWithAReason) {
  const auto model = nextage();
  ArmKinematics arm(model, "larm");
  const auto q0 = model->initial_positions_rad();
  for (const Eigen::Vector3d& target : {Eigen::Vector3d(1.5, 0.0, 0.8), Eigen::Vector3d(0.40, -0.9, 0.80),
                                       Eigen::Vector3d(0.40, 0.1, 0.2)}) {
    const IkSolution s = arm.solve_grasp(target, q0);
    EXPECT_FALSE(s.ok) << target.transpose();
    EXPECT_NE(s.reason.find("out of reach"), std::string::npos) << s.reason;
  }
  const IkSolution nan = arm.solve_grasp(Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 0.8), q0);
  EXPECT_FALSE(nan.ok);
  EXPECT_NE(nan.reason.find("not finite"), std::string::npos) << nan.reason;
}

TEST(ArmKinematics, RefusesAGroupWithoutAGripper) {
  EXPECT_THROW(ArmKinematics(nextage(), "head"), KinematicsError);
  EXPECT_THROW(ArmKinematics(nextage(), "tail"), KinematicsError);
}

}  // namespace
}  // namespace nuno::skills
