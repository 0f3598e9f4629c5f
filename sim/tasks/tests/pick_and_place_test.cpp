#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "nuno/sim/tasks/pick_and_place.hpp"

namespace nuno::sim::tasks {
namespace {

// Move action: direction 0..7 (0 = +x, counter-clockwise), size 0 = 0.7, 1 = 0.2.
int move(int direction, int size) { return size * 8 + direction; }

TEST(PickAndPlace, HasTheTablesEighteenActionsAndAFixedInitialState) {
  PickAndPlace env;
  EXPECT_EQ(env.action_count(), 18);
  env.reset(1);
  const double x = env.block_x();
  env.step(move(0, 0));
  env.reset(99);  // the seed changes nothing
  EXPECT_EQ(env.hand_x(), 0.0);
  EXPECT_EQ(env.block_x(), x);
  EXPECT_FALSE(env.holding());
}

TEST(PickAndPlace, MovesGoInEightDirectionsByTheTwoStepSizes) {
  PickAndPlace env;
  const double expected[8][2] = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
  for (int size = 0; size < 2; ++size) {
    for (int d = 0; d < 8; ++d) {
      env.reset(0);
      env.step(move(d, size));
      const double step = size == 0 ? 0.7 : 0.2;
      EXPECT_NEAR(env.hand_x(), expected[d][0] * step, 1e-12) << d << " " << size;
      EXPECT_NEAR(env.hand_y(), expected[d][1] * step, 1e-12) << d << " " << size;
    }
  }
  env.reset(0);
  for (int i = 0; i < 5; ++i) env.step(move(0, 0));
  EXPECT_NEAR(env.hand_x(), env.settings().workspace_half_width, 1e-12);  // held in the workspace
  env.step(PickAndPlace::kStop);
  EXPECT_NEAR(env.hand_x(), env.settings().workspace_half_width, 1e-12);
}

TEST(PickAndPlace, PicksOnlyWithTheBlockUnderTheHandAndPlacesWhereTheHandIs) {
  PickAndPlace env;
  env.reset(0);
  env.step(PickAndPlace::kPickOrPlace);  // the block is elsewhere: nothing happens
  EXPECT_FALSE(env.holding());
  env.step(move(1, 1));  // (0.2, 0.2)
  env.step(move(0, 0));  // (0.9, 0.2): on the block
  env.step(PickAndPlace::kPickOrPlace);
  ASSERT_TRUE(env.holding());
  env.step(move(2, 0));  // carry it up by 0.7
  EXPECT_NEAR(env.block_y(), 0.9, 1e-12);
  env.step(PickAndPlace::kPickOrPlace);
  EXPECT_FALSE(env.holding());
  env.step(move(4, 1));  // the hand leaves; the block stays
  EXPECT_NEAR(env.block_x(), 0.9, 1e-12);
  EXPECT_NEAR(env.block_y(), 0.9, 1e-12);
}

TEST(PickAndPlace, EvaluationRewardIsReachingPlusDistancePlusPlaceTerms) {
  PickAndPlace env;
  env.reset(0);
  const auto& s = env.settings();
  EXPECT_NEAR(env.evaluation_reward(),
              -std::hypot(s.block_x, s.block_y) - std::hypot(s.block_x - s.goal_x, s.block_y - s.goal_y), 1e-12);
  EXPECT_FALSE(env.is_goal());
  int steps = 0;
  while (!(env.is_goal() && !env.holding()) && steps < 30) {
    env.step(env.scripted_action());
    ++steps;
    // Carried onto the goal counts as a goal state (the table's rule is the block's distance).
    if (steps == 5) {
      EXPECT_TRUE(env.is_goal() && env.holding());
    }
  }
  ASSERT_TRUE(env.is_goal());
  EXPECT_EQ(steps, 6);  // two moves, pick, two moves, place
  EXPECT_NEAR(env.evaluation_reward(), 2.0, 1e-12);  // on the goal, hand on the block: 0 + 0 + 2
  EXPECT_EQ(env.scripted_action(), PickAndPlace::kStop);
}

TEST(PickAndPlace, PlaceTermIsOneBetweenTheTwoRadii) {
  // Goal 0.07 from where the block ends up: within 0.1, outside 0.05.
  PickAndPlace env({.goal_x = -0.5, .goal_y = 0.97});
  env.reset(0);
  for (int a : {move(1, 1), move(0, 0), PickAndPlace::kPickOrPlace, move(3, 0), move(4, 0), PickAndPlace::kPickOrPlace}) {
    env.step(a);
  }
  EXPECT_TRUE(env.is_goal());
  EXPECT_NEAR(env.evaluation_reward(), -0.07 + 1.0, 1e-9);
}

TEST(PickAndPlace, ObservationShowsTheHandClosingOnTheBlock) {
  PickAndPlace env;
  env.reset(0);
  const auto before = env.observation();
  env.step(move(1, 1));
  env.step(move(0, 0));
  const auto open = env.observation();
  env.step(PickAndPlace::kPickOrPlace);
  EXPECT_NE(env.observation(), open);
  EXPECT_NE(open, before);
}

TEST(PickAndPlaceDemonstrations, PerfectOnesAllReachTheGoalAndImperfectOnesLessOften) {
  const auto perfect = pick_and_place_demonstrations(0.0);
  for (const auto& t : perfect.trajectories) EXPECT_TRUE(t.goal.back());
  const auto imperfect = pick_and_place_demonstrations(0.5, 5, 30, 2);
  EXPECT_LT(imperfect.mean_evaluation_return(), perfect.mean_evaluation_return());
}

TEST(PickAndPlace, RefusesPositionsOutsideTheWorkspace) {
  EXPECT_THROW(PickAndPlace({.goal_x = 2.0}), std::invalid_argument);
  EXPECT_THROW(PickAndPlace({.place_radius_2 = 0.2}), std::invalid_argument);
}

}  // namespace
}  // namespace nuno::sim::tasks
