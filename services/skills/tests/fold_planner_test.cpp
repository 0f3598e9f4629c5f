// FoldPlanner: the folds of the shirt and the shorts as nuno-perception proposes them on the
// spread garments (their picks and drops, docs/perception.md), the hands given, the arcs over
// the fold line, both hands in step, and refusals that leave the robot still.

#include "nuno/skills/fold_planner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "nuno/hal/kinematics.hpp"
#include "nuno/hal/trajectory.hpp"

namespace nuno::skills {
namespace {

std::shared_ptr<const hal::RobotModel> nextage() {
  static const auto model = hal::RobotModel::from_urdf_file(NUNO_URDF_PATH);
  return model;
}

const PickPlacePlanner& arms() {
  static const PickPlacePlanner instance(nextage());
  return instance;
}

struct Fold {
  const char* name;
  FoldRequest request;
};

// nuno-perception's picks and drops of the goal folds, in the goal's order, on the
// simulation's garments (scenes shirt and shorts, seed 0), as its fold-line test prints them.
std::vector<Fold> goal_folds() {
  const auto table = [](double x, double y) { return Eigen::Vector3d(x, y, 0.80); };
  return {
      {"shirt left-side", {{table(0.328, 0.092), table(0.443, 0.150)}, {table(0.328, 0.026), table(0.443, -0.032)}}},
      {"shirt right-side", {{table(0.325, -0.092), table(0.444, -0.150)}, {table(0.328, -0.009), table(0.451, 0.040)}}},
      {"shirt bottom-half", {{table(0.280, -0.020), table(0.280, 0.031)}, {table(0.505, -0.025), table(0.508, 0.025)}}},
      {"shorts centre", {{table(0.328, 0.136), table(0.443, 0.135)}, {table(0.328, -0.136), table(0.443, -0.135)}}},
      {"shorts bottom-half", {{table(0.280, -0.113), table(0.280, -0.042)}, {table(0.503, -0.110), table(0.502, -0.040)}}},
  };
}

// Replays the plan phase by phase: every trajectory validated from where its arm's previous
// step ended, the tool at each pick when its hand closes and at its drop when it opens.
void expect_executable(const FoldPlan& plan, const FoldRequest& request, const std::string& what) {
  ASSERT_TRUE(plan.ok) << what << ": " << plan.reason;
  const auto& model = *nextage();
  std::vector<std::vector<double>> q(plan.arms.size(), model.initial_positions_rad());
  ASSERT_EQ(plan.phases.size(), 5u) << what;
  for (const PlanPhase& phase : plan.phases) {
    ASSERT_EQ(phase.steps.size(), plan.arms.size()) << what << ": " << phase.name;
    for (std::size_t k = 0; k < phase.steps.size(); ++k) {
      const auto& s = phase.steps[k];
      EXPECT_EQ(s.arm, plan.arms[k]);
      if (s.step.kind == PlanStep::Kind::Trajectory) {
        const auto validation = hal::validate_trajectory(model, s.group, s.step.trajectory, q[k]);
        EXPECT_TRUE(validation.ok()) << what << ": " << phase.name << ": " << validation.error;
      } else {
        const std::string tool = s.hand == "lhand" ? "LHAND_TOOL_FRAME" : "RHAND_TOOL_FRAME";
        const Eigen::Vector3d at = hal::link_pose(model, tool, q[k]).translation();
        const bool close = s.step.kind == PlanStep::Kind::CloseGripper;
        const Eigen::Vector3d target = close ? request.picks[k] : request.drops[k];
        EXPECT_LT((at - target).head<2>().norm(), 1e-3) << what << ": " << phase.name << " hand " << k;
        EXPECT_NEAR(at.z(), target.z() + arms().settings().grasp_height_m + (close ? 0.0 : 0.01), 1e-3) << what;
      }
      q[k] = s.step.end_joints_rad;
    }
  }
  // Home again.
  const auto q0 = model.initial_positions_rad();
  for (std::size_t k = 0; k < plan.arms.size(); ++k)
    for (auto i : model.group(plan.phases.back().steps[k].group)->joint_indices) EXPECT_NEAR(q[k][i], q0[i], 1e-9) << what;
}

TEST(FoldPlanner, PlansTheGoalFoldsOfBothGarmentsWithBothHands) {
  const FoldPlanner planner(arms());
  const auto q0 = nextage()->initial_positions_rad();
  for (const Fold& fold : goal_folds()) {
    const FoldPlan plan = planner.plan(fold.request, q0);
    expect_executable(plan, fold.request, fold.name);
    ASSERT_EQ(plan.arms.size(), 2u) << fold.name;
    EXPECT_NE(plan.arms[0], plan.arms[1]) << fold.name;
  }
}

TEST(FoldPlanner, TheLeftHandTakesTheLeftPointWhenItCan) {
  const FoldPlanner planner(arms());
  const FoldPlan plan = planner.plan(goal_folds()[2].request, nextage()->initial_positions_rad());  // shirt bottom-half
  ASSERT_TRUE(plan.ok) << plan.reason;
  EXPECT_EQ(plan.arms[0], ArmChoice::Right);  // pick 0 is at y = -0.020
  EXPECT_EQ(plan.arms[1], ArmChoice::Left);
}

TEST(FoldPlanner, BothHandsTurnOverTheLineInStep) {
  const FoldPlanner planner(arms());
  const auto& model = *nextage();
  const Fold fold = goal_folds()[0];  // shirt left-side
  const FoldPlan plan = planner.plan(fold.request, model.initial_positions_rad());
  ASSERT_TRUE(plan.ok) << plan.reason;
  const PlanPhase& over = plan.phases[2];
  ASSERT_EQ(over.name, "fold over");
  const auto& a = over.steps[0].step.trajectory.points, &b = over.steps[1].step.trajectory.points;
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_DOUBLE_EQ(a[i].time_from_start_s, b[i].time_from_start_s);
  // Each tool turns about its fold line (the bisector of its pick and drop) and stays above
  // the table: at its highest about 0.9 of its distance to the line above the grasp.
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& s = over.steps[k];
    const std::string tool = s.hand == "lhand" ? "LHAND_TOOL_FRAME" : "RHAND_TOOL_FRAME";
    std::vector<double> q = plan.phases[1].steps[k].step.end_joints_rad;
    const auto& group = *model.group(s.group);
    const Eigen::Vector3d pick = fold.request.picks[k], drop = fold.request.drops[k];
    const double r = 0.5 * (pick - drop).head<2>().norm();
    double highest = 0;
    for (const auto& point : s.step.trajectory.points) {
      for (std::size_t j = 0; j < group.joint_indices.size(); ++j) q[group.joint_indices[j]] = point.positions[j];
      const Eigen::Vector3d at = hal::link_pose(model, tool, q).translation();
      highest = std::max(highest, at.z() - 0.80);
      EXPECT_GT(at.z(), 0.80) << "hand " << k;
    }
    EXPECT_NEAR(highest, arms().settings().grasp_height_m + 0.9 * r, 0.01) << "hand " << k;
  }
}

TEST(FoldPlanner, OnePickFoldsWithTheNearerHand) {
  const FoldPlanner planner(arms());
  FoldRequest request;
  request.picks = {{0.40, 0.15, 0.80}};
  request.drops = {{0.40, 0.05, 0.80}};
  const FoldPlan plan = planner.plan(request, nextage()->initial_positions_rad());
  expect_executable(plan, request, "one pick");
  ASSERT_EQ(plan.arms.size(), 1u);
  EXPECT_EQ(plan.arms[0], ArmChoice::Left);
}

TEST(FoldPlanner, FoldsWithOneHandAtTheMiddleWhenEachHandCannotReachItsSide) {
  // A garment lying on the robot's right, folded away from it: the left hand reaches
  // neither put-down at x = 0.50, so the right hand folds at the middle of the two.
  const FoldPlanner planner(arms());
  FoldRequest request;
  request.picks = {{0.28, -0.17, 0.80}, {0.28, -0.09, 0.80}};
  request.drops = {{0.50, -0.17, 0.80}, {0.50, -0.09, 0.80}};
  const FoldPlan plan = planner.plan(request, nextage()->initial_positions_rad());
  FoldRequest middle;
  middle.picks = {{0.28, -0.13, 0.80}};
  middle.drops = {{0.50, -0.13, 0.80}};
  expect_executable(plan, middle, "one hand at the middle");
  ASSERT_EQ(plan.arms.size(), 1u);
  EXPECT_EQ(plan.arms[0], ArmChoice::Right);
}

TEST(FoldPlanner, RefusesWhatCannotBeFoldedWithTheReasonAndNoPhases) {
  const FoldPlanner planner(arms());
  const auto q0 = nextage()->initial_positions_rad();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto refused = [&](const FoldRequest& r, const std::string& part) {
    const FoldPlan plan = planner.plan(r, q0);
    EXPECT_FALSE(plan.ok) << part;
    EXPECT_TRUE(plan.phases.empty()) << part;
    EXPECT_NE(plan.reason.find(part), std::string::npos) << plan.reason;
  };
  refused({}, "1 or 2 picks");
  refused({{{0.4, 0, 0.8}, {0.4, 0.1, 0.8}, {0.4, -0.1, 0.8}}, {{0.3, 0, 0.8}, {0.3, 0.1, 0.8}, {0.3, -0.1, 0.8}}}, "1 or 2 picks");
  refused({{{0.4, 0, 0.8}}, {}}, "as many drops");
  refused({{{nan, 0, 0.8}}, {{0.4, 0, 0.8}}}, "not finite");
  refused({{{0.4, 0.1, 0.8}}, {{0.4, 0.105, 0.8}}}, "less than 1 cm apart");
  refused({{{0.80, 0.0, 0.8}}, {{0.70, 0.0, 0.8}}}, "out of reach");
}

}  // namespace
}  // namespace nuno::skills
