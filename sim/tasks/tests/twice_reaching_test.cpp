#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "nuno/sim/tasks/twice_reaching.hpp"

namespace nuno::sim::tasks {
namespace {

using learner::Observation;

// Action index for "move `joint` by increment number `increment`" (0..4 = -0.0875 .. +0.0875).
int action(int joint, int increment) { return joint * 5 + increment; }

std::array<int, 3> pixel(const Observation& o, double x, double y) {
  // The task's view: [-1.1, 1.1]^2, 84 px.
  const int col = static_cast<int>((x + 1.1) * 84 / 2.2), row = static_cast<int>((1.1 - y) * 84 / 2.2);
  const auto* p = &o[(static_cast<std::size_t>(row) * 84 + col) * 3];
  return {p[0], p[1], p[2]};
}

TEST(TwiceReaching, HasTheTablesTenActionsAndStartsStretchedOutAlongX) {
  TwiceReaching env;
  EXPECT_EQ(env.action_count(), 10);
  env.reset(123);
  EXPECT_DOUBLE_EQ(env.joint_rad(0), 0.0);
  EXPECT_DOUBLE_EQ(env.joint_rad(1), 0.0);
  EXPECT_NEAR(env.tip_x(), 1.0, 1e-12);
  EXPECT_NEAR(env.tip_y(), 0.0, 1e-12);
  EXPECT_FALSE(env.switched());
  EXPECT_FALSE(env.is_goal());
}

TEST(TwiceReaching, EachActionMovesOnlyItsJointByItsIncrement) {
  TwiceReaching env;
  for (int joint = 0; joint < 2; ++joint) {
    for (int inc = 0; inc < 5; ++inc) {
      env.reset(0);
      env.step(action(joint, inc));
      EXPECT_NEAR(env.joint_rad(joint), TwiceReaching::kIncrements[static_cast<std::size_t>(inc)], 1e-15);
      EXPECT_EQ(env.joint_rad(1 - joint), 0.0);
    }
  }
  env.reset(0);
  for (int i = 0; i < 3; ++i) env.step(action(1, 4));
  env.step(action(1, 0));
  env.step(action(1, 1));
  EXPECT_NEAR(env.joint_rad(1), 3 * 0.0875 - 0.0875 - 0.0175, 1e-12);
}

TEST(TwiceReaching, ShoulderTurnsTheWholeArmAndElbowOnlyTheForearm) {
  TwiceReaching env;
  env.reset(0);
  for (int i = 0; i < 18; ++i) env.step(action(0, 4));  // shoulder +1.575 rad
  EXPECT_NEAR(std::hypot(env.tip_x(), env.tip_y()), 1.0, 1e-12);
  EXPECT_NEAR(std::atan2(env.tip_y(), env.tip_x()), 18 * 0.0875, 1e-12);
  env.reset(0);
  for (int i = 0; i < 18; ++i) env.step(action(1, 4));  // elbow +1.575 rad
  EXPECT_NEAR(env.tip_x(), 0.5 + 0.5 * std::cos(18 * 0.0875), 1e-12);
  EXPECT_NEAR(env.tip_y(), 0.5 * std::sin(18 * 0.0875), 1e-12);
}

TEST(TwiceReaching, EvaluationRewardIsMinusTheManhattanDistanceToTheCurrentTarget) {
  TwiceReaching env;
  env.reset(0);
  const auto& s = env.settings();
  EXPECT_NEAR(env.evaluation_reward(), -(std::fabs(s.switch_x - 1.0) + std::fabs(s.switch_y)), 1e-12);
  env.step(action(0, 0));  // shoulder -0.0875: away from the first target
  const double x = env.tip_x(), y = env.tip_y();
  EXPECT_NEAR(env.evaluation_reward(), -(std::fabs(s.switch_x - x) + std::fabs(s.switch_y - y)), 1e-12);
}

TEST(TwiceReachingScene, SwitchesBackgroundAndTargetWhenTheTipFirstNearsTheFirstTarget) {
  TwiceReaching env;
  env.reset(0);
  const auto& s = env.settings();
  const Observation before = env.observation();
  EXPECT_EQ(pixel(before, -0.9, -0.9), (std::array<int, 3>{25, 25, 30}));   // dark background
  EXPECT_EQ(pixel(before, s.switch_x, s.switch_y), (std::array<int, 3>{230, 200, 0}));  // first target shown
  int steps = 0;
  while (!env.switched() && steps < 40) {
    env.step(action(1, 4));  // bend the elbow: the tip swings towards the first target
    ++steps;
  }
  ASSERT_TRUE(env.switched());
  EXPECT_LT(std::hypot(env.tip_x() - s.switch_x, env.tip_y() - s.switch_y), s.switch_radius);
  const Observation& after = env.observation();
  EXPECT_EQ(pixel(after, -0.9, -0.9), (std::array<int, 3>{150, 150, 170}));  // the light is on
  EXPECT_EQ(pixel(after, s.target_x, s.target_y), (std::array<int, 3>{220, 30, 30}));  // the true target
  EXPECT_NE(pixel(after, s.switch_x - 0.15, s.switch_y + 0.1), (std::array<int, 3>{230, 200, 0}));
  // Now the reward measures the distance to the true target, and the switch stays on.
  EXPECT_NEAR(env.evaluation_reward(), -(std::fabs(s.target_x - env.tip_x()) + std::fabs(s.target_y - env.tip_y())), 1e-12);
  for (int i = 0; i < 10; ++i) env.step(action(1, 0));
  EXPECT_TRUE(env.switched());
  env.reset(0);
  EXPECT_FALSE(env.switched());
  EXPECT_EQ(env.observation(), before);
}

TEST(TwiceReachingScene, DrawsTheStepsSinceTheResetInTheUpperLeftCornerWhenAsked) {
  TwiceReachingSettings settings;
  settings.draw_step_count = true;
  TwiceReaching counted(settings), plain;
  counted.reset(0);
  plain.reset(0);
  const auto white = std::array<int, 3>{255, 255, 255};
  EXPECT_EQ(pixel(counted.observation(), -1.03, 1.03), white);  // the 0's top-left stroke, 2 px in
  EXPECT_EQ(pixel(plain.observation(), -1.03, 1.03), (std::array<int, 3>{25, 25, 30}));
  const Observation at_start = counted.observation();
  for (int i = 0; i < 10; ++i) {
    counted.step(action(0, 2));  // the zero increment: the arm stays, only the count moves
    plain.step(action(0, 2));
  }
  EXPECT_EQ(counted.step_count(), 10);
  int changed = 0;
  for (std::size_t i = 0; i < at_start.size(); ++i) {
    if (at_start[i] == counted.observation()[i]) continue;
    ++changed;
    EXPECT_LT(i / (3 * 84), 14u) << "pixel " << i / 3 << " changed outside the count's rows";
  }
  EXPECT_GT(changed, 0);  // "10" is not "0"
  EXPECT_EQ(plain.observation(), [] { TwiceReaching fresh; fresh.reset(0); return fresh.observation(); }());
  counted.reset(0);
  EXPECT_EQ(counted.step_count(), 0);
  EXPECT_EQ(counted.observation(), at_start);
}

TEST(TwiceReaching, TheTrueTargetBeforeTheSwitchIsNoGoalAndEarnsNoBonus) {
  TwiceReaching env;
  env.reset(0);
  // Straight to (0.683, 0) without passing the first target: bend the elbow to 1.64 rad while
  // turning the shoulder back, so the tip stays low.
  for (int i = 0; i < 19; ++i) {
    env.step(action(1, 4));
    if (i % 2 == 0) env.step(action(0, 0));
  }
  ASSERT_FALSE(env.switched());
  EXPECT_LT(std::hypot(env.tip_x() - 0.683, env.tip_y()), 0.2);
  EXPECT_FALSE(env.is_goal());
  EXPECT_LT(env.evaluation_reward(), 0.0);
}

TEST(TwiceReaching, ScriptedDemonstratorReachesTheGoalWithinThirtyStepsAndEarnsTheBonus) {
  TwiceReaching env;
  env.reset(0);
  int steps = 0;
  while (!env.is_goal() && steps < 30) {
    env.step(env.scripted_action());
    ++steps;
  }
  EXPECT_TRUE(env.is_goal());
  EXPECT_LE(steps, 30);
  const auto& s = env.settings();
  EXPECT_NEAR(env.evaluation_reward(), 5.0 - (std::fabs(s.target_x - env.tip_x()) + std::fabs(s.target_y - env.tip_y())), 1e-12);
  EXPECT_GT(env.evaluation_reward(), 4.6);  // within 0.2 Euclidean: at most 0.283 in Manhattan distance
}

TEST(TwiceReachingDemonstrations, PerfectOnesAllReachTheGoalAndImperfectOnesOnlySometimes) {
  const auto perfect = twice_reaching_demonstrations(0.0);
  ASSERT_EQ(perfect.trajectories.size(), 5u);
  for (const auto& t : perfect.trajectories) {
    EXPECT_EQ(t.step_count(), 30u);
    EXPECT_TRUE(t.goal.back());
  }
  const auto imperfect = twice_reaching_demonstrations(0.5, 5, 30, 3);
  int reached = 0;
  for (const auto& t : imperfect.trajectories) reached += t.goal.back();
  EXPECT_LT(reached, 5);
  EXPECT_LT(imperfect.mean_evaluation_return(), perfect.mean_evaluation_return());
  // Seeded: the same demonstrations again.
  EXPECT_EQ(twice_reaching_demonstrations(0.5, 5, 30, 3).trajectories[2].actions, imperfect.trajectories[2].actions);
}

TEST(TwiceReaching, RefusesTargetsOutOfReach) {
  EXPECT_THROW(TwiceReaching({.target_x = 1.5}), std::invalid_argument);
  EXPECT_THROW(TwiceReaching({.link1_length = -1}), std::invalid_argument);
}

}  // namespace
}  // namespace nuno::sim::tasks
