// PickPlacePlanner: the motion sequence, arm choice, refusals, and every trajectory through
// hal's validator from where the previous step ends, as nuno-hal will see it.

#include "nuno/skills/pick_place_planner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "nuno/hal/kinematics.hpp"
#include "nuno/hal/trajectory.hpp"

namespace nuno::skills {
namespace {

std::shared_ptr<const hal::RobotModel> nextage() {
  static const auto model = hal::RobotModel::from_urdf_file(NUNO_URDF_PATH);
  return model;
}

const PickPlacePlanner& planner() {
  static const PickPlacePlanner instance(nextage());
  return instance;
}

PickPlaceRequest request(double px, double py, double dx, double dy, ArmChoice arm = ArmChoice::Auto) {
  PickPlaceRequest r;
  r.pick = {px, py, 0.80};
  r.drop = {dx, dy, 0.80};
  r.arm = arm;
  return r;
}

// Replays the plan: each trajectory validated from the planned end of the step before it,
// and the tool where the plan says at the grasp and at the release.
void expect_executable(const PickPlacePlan& plan, std::vector<double> q) {
  ASSERT_TRUE(plan.ok) << plan.reason;
  const auto& model = *nextage();
  const std::string tool = plan.hand == "lhand" ? "LHAND_TOOL_FRAME" : "RHAND_TOOL_FRAME";
  int closes = 0, opens = 0;
  for (const PlanStep& step : plan.steps) {
    if (step.kind == PlanStep::Kind::Trajectory) {
      const auto validation = hal::validate_trajectory(model, plan.group, step.trajectory, q);
      EXPECT_TRUE(validation.ok()) << step.name << ": " << validation.error;
      EXPECT_GT(step.duration_s, 0);
    } else {
      const Eigen::Isometry3d at = hal::link_pose(model, tool, q);
      const Eigen::Isometry3d& expected = step.kind == PlanStep::Kind::CloseGripper ? plan.grasp_tool : plan.release_tool;
      EXPECT_LT((at.translation() - expected.translation()).norm(), 1e-3) << step.name;
      (step.kind == PlanStep::Kind::CloseGripper ? closes : opens) += 1;
    }
    q = step.end_joints_rad;
  }
  EXPECT_EQ(closes, 1);
  EXPECT_EQ(opens, 1);
}

TEST(PickPlacePlanner, PlansTheWholeSequenceWithValidTrajectories) {
  const auto q0 = nextage()->initial_positions_rad();
  const PickPlacePlan plan = planner().plan(request(0.40, 0.15, 0.45, 0.05), q0);
  expect_executable(plan, q0);
  ASSERT_EQ(plan.steps.size(), 5u);
  EXPECT_EQ(plan.steps[0].kind, PlanStep::Kind::Trajectory);
  EXPECT_EQ(plan.steps[1].kind, PlanStep::Kind::CloseGripper);
  EXPECT_EQ(plan.steps[2].kind, PlanStep::Kind::Trajectory);
  EXPECT_EQ(plan.steps[3].kind, PlanStep::Kind::OpenGripper);
  EXPECT_EQ(plan.steps[4].kind, PlanStep::Kind::Trajectory);
  const auto& s = planner().settings();
  EXPECT_NEAR(plan.grasp_tool.translation().z(), 0.80 + s.grasp_height_m, 1e-9);
  EXPECT_NEAR(plan.release_tool.translation().z(), 0.80 + s.release_height_m, 1e-9);
  // ends at home
  const auto& group = *nextage()->group(plan.group);
  for (auto i : group.joint_indices) EXPECT_NEAR(plan.steps.back().end_joints_rad[i], q0[i], 1e-12);
}

TEST(PickPlacePlanner, DescendsAndLiftsStraightUpAndDown) {
  const auto& model = *nextage();
  const auto q0 = model.initial_positions_rad();
  const PickPlacePlan plan = planner().plan(request(0.42, 0.12, 0.36, 0.20, ArmChoice::Left), q0);
  ASSERT_TRUE(plan.ok) << plan.reason;
  // Every waypoint of the descent after the approach point sits on the vertical above the grasp.
  const auto& descend = plan.steps[0].trajectory;
  for (std::size_t i = 1; i < descend.points.size(); ++i) {
    auto q = q0;
    const auto& group = *model.group(plan.group);
    for (std::size_t k = 0; k < group.joint_indices.size(); ++k) q[group.joint_indices[k]] = descend.points[i].positions[k];
    const Eigen::Vector3d p = hal::link_pose(model, "LHAND_TOOL_FRAME", q).translation();
    EXPECT_NEAR(p.x(), plan.grasp_tool.translation().x(), 1e-3);
    EXPECT_NEAR(p.y(), plan.grasp_tool.translation().y(), 1e-3);
  }
  EXPECT_GE(descend.points.size(), 5u);  // 0.09 m in 0.02 m steps plus the approach
}

TEST(PickPlacePlanner, AutoChoosesTheArmOnThePointsSide) {
  const auto q0 = nextage()->initial_positions_rad();
  const PickPlacePlan left = planner().plan(request(0.40, 0.20, 0.40, 0.10), q0);
  ASSERT_TRUE(left.ok) << left.reason;
  EXPECT_EQ(left.arm, ArmChoice::Left);
  EXPECT_EQ(left.group, "larm");
  EXPECT_EQ(left.hand, "lhand");
  const PickPlacePlan right = planner().plan(request(0.40, -0.20, 0.40, -0.10), q0);
  ASSERT_TRUE(right.ok) << right.reason;
  EXPECT_EQ(right.arm, ArmChoice::Right);
  expect_executable(right, q0);
}

TEST(PickPlacePlanner, ForcedArmIsUsedEvenAcrossTheMiddle) {
  const auto q0 = nextage()->initial_positions_rad();
  const PickPlacePlan plan = planner().plan(request(0.40, -0.05, 0.40, 0.05, ArmChoice::Left), q0);
  ASSERT_TRUE(plan.ok) << plan.reason;
  EXPECT_EQ(plan.arm, ArmChoice::Left);
  expect_executable(plan, q0);
}

TEST(PickPlacePlanner, PlansFromAnyReachablePairOnTheTableSeeded) {
  const auto q0 = nextage()->initial_positions_rad();
  std::mt19937_64 random(42);
  std::uniform_real_distribution<double> x(0.32, 0.48), y(-0.25, 0.25);
  for (int trial = 0; trial < 10; ++trial) {
    const auto r = request(x(random), y(random), x(random), y(random));
    const PickPlacePlan plan = planner().plan(r, q0);
    expect_executable(plan, q0);
  }
}

TEST(PickPlacePlanner, RefusesUnreachablePointsWithTheReasonAndNoSteps) {
  const auto q0 = nextage()->initial_positions_rad();
  const PickPlacePlan far = planner().plan(request(1.20, 0.0, 0.40, 0.0), q0);
  EXPECT_FALSE(far.ok);
  EXPECT_TRUE(far.steps.empty());
  EXPECT_NE(far.reason.find("out of reach"), std::string::npos) << far.reason;
  EXPECT_NE(far.reason.find("neither arm"), std::string::npos) << far.reason;
  const PickPlacePlan drop_far = planner().plan(request(0.40, 0.1, 0.40, -0.9, ArmChoice::Left), q0);
  EXPECT_FALSE(drop_far.ok);
  EXPECT_NE(drop_far.reason.find("drop"), std::string::npos) << drop_far.reason;
}

TEST(PickPlacePlanner, RefusesNaNAndUnknownArmsWithAReason) {
  const auto q0 = nextage()->initial_positions_rad();
  auto nan = request(0.40, 0.1, 0.40, 0.0);
  nan.drop.y() = std::numeric_limits<double>::quiet_NaN();
  const PickPlacePlan a = planner().plan(nan, q0);
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.reason.find("drop.y is NaN"), std::string::npos) << a.reason;
  auto inf = request(0.40, 0.1, 0.40, 0.0);
  inf.pick.x() = std::numeric_limits<double>::infinity();
  EXPECT_NE(planner().plan(inf, q0).reason.find("pick.x is infinite"), std::string::npos);
  auto unknown = request(0.40, 0.1, 0.40, 0.0, static_cast<ArmChoice>(7));
  const PickPlacePlan b = planner().plan(unknown, q0);
  EXPECT_FALSE(b.ok);
  EXPECT_NE(b.reason.find("arm 7 is unknown"), std::string::npos) << b.reason;
}

TEST(PickPlacePlanner, RefusesSettingsThatCannotWork) {
  PlannerSettings s;
  s.velocity_scale = 1.5;
  EXPECT_THROW(PickPlacePlanner(nextage(), s), std::invalid_argument);
  s = {};
  s.lift_height_m = 0.0;
  EXPECT_THROW(PickPlacePlanner(nextage(), s), std::invalid_argument);
}

TEST(PickPlacePlanner, CheckSettingsNamesTheKeyToChange) {
  EXPECT_TRUE(check_settings(PlannerSettings{}).ok());
  PlannerSettings s;
  s.approach_height_m = 0.04;  // below the release height (0.05)
  const SettingsProblem approach = check_settings(s);
  EXPECT_EQ(approach.key, "approach_height_m");
  EXPECT_NE(approach.problem.find("fix"), std::string::npos) << approach.problem;
  s = {};
  s.right_group = s.left_group;
  EXPECT_EQ(check_settings(s).key, "right_group");
  // The constructor refuses exactly what check_settings refuses, naming the key.
  try {
    PickPlacePlanner planner(nextage(), s);
    ADD_FAILURE() << "the planner took left_group = right_group";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("right_group"), std::string::npos) << e.what();
  }
}

// Forward kinematics along every segment of the plan (straight in joint space between the
// points: every joint-space segment starts and ends at rest): the tool never goes below
// the table top.
TEST(PickPlacePlanner, NoSegmentSweepsTheToolBelowTheTable) {
  const auto& model = *nextage();
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> x(0.30, 0.48), y(-0.25, 0.25);
  int planned = 0, detours = 0;
  double lowest = 10;
  for (int i = 0; i < 60; ++i) {
    // Half the plans start from home, half with the tool low over the table (as after a
    // failed request), where a joint-space approach is likelier to sweep low.
    std::vector<double> start = model.initial_positions_rad();
    if (i % 2 == 1) {
      const ArmChoice side = y(random) > 0 ? ArmChoice::Left : ArmChoice::Right;
      const Eigen::Vector3d low(x(random), side == ArmChoice::Left ? 0.15 : -0.15, 0.83);
      const IkSolution s = planner().arm(side).solve_grasp(low, start);
      if (s.ok) start = planner().arm(side).with_arm_joints(start, s.joints_rad);
    }
    const std::vector<double> q0 = start;
    const PickPlacePlan plan = planner().plan(request(x(random), y(random), x(random), y(random)), q0);
    if (!plan.ok) continue;
    ++planned;
    const std::string tool = plan.hand == "lhand" ? "LHAND_TOOL_FRAME" : "RHAND_TOOL_FRAME";
    const auto& group = *model.group(plan.group);
    std::vector<double> q = q0;
    {  // a detour: the approach starts straight up from home
      std::vector<double> first = q0;
      for (std::size_t j = 0; j < group.joint_indices.size(); ++j)
        first[group.joint_indices[j]] = plan.steps[0].trajectory.points[0].positions[j];
      const Eigen::Vector3d home = hal::link_pose(model, tool, q0).translation();  // where it starts
      const Eigen::Vector3d next = hal::link_pose(model, tool, first).translation();
      if ((next - home).head<2>().norm() < 1e-3 && next.z() > home.z()) ++detours;
    }
    for (const PlanStep& step : plan.steps) {
      if (step.kind == PlanStep::Kind::Trajectory) {
        std::vector<double> from;
        for (auto j : group.joint_indices) from.push_back(q[j]);
        for (const auto& point : step.trajectory.points) {
          for (int k = 1; k <= 20; ++k) {
            std::vector<double> at = q;
            for (std::size_t j = 0; j < from.size(); ++j)
              at[group.joint_indices[j]] = from[j] + (point.positions[j] - from[j]) * k / 20.0;
            const double z = hal::link_pose(model, tool, at).translation().z();
            lowest = std::min(lowest, z);
            EXPECT_GE(z, 0.80 + 0.005) << "plan " << i << ", " << step.name;
          }
          from = point.positions;
        }
      }
      q = step.end_joints_rad;
    }
  }
  EXPECT_GT(planned, 40);
  RecordProperty("lowest_tool_z_m", std::to_string(lowest));
  RecordProperty("approach_detours", detours);
}

}  // namespace
}  // namespace nuno::skills
