#include <gtest/gtest.h>

#include <stdexcept>

#include "nuno/learner/toy_corridor.hpp"

namespace nuno::learner {
namespace {

std::array<int, 3> pixel(const Observation& o, int row, int col) {
  const auto* p = &o[(static_cast<std::size_t>(row) * kObservationWidth_px + col) * kObservationChannels];
  return {p[0], p[1], p[2]};
}

TEST(ToyCorridor, RefusesStepBeforeResetAndActionsOutOfRange) {
  ToyCorridor env;
  EXPECT_THROW(env.step(0), std::logic_error);
  env.reset(1);
  EXPECT_THROW(env.step(-1), std::out_of_range);
  EXPECT_THROW(env.step(env.action_count()), std::out_of_range);
  EXPECT_NO_THROW(env.step(env.action_count() - 1));
}

TEST(ToyCorridor, WalkingRightReachesTheGoalWithTheBestEvaluationReward) {
  ToyCorridor env({.cell_count = 5});
  env.reset(0);
  EXPECT_EQ(env.cell(), 0);
  EXPECT_FALSE(env.is_goal());
  EXPECT_DOUBLE_EQ(env.evaluation_reward(), -1.0);
  for (int i = 0; i < 4; ++i) env.step(2);
  EXPECT_TRUE(env.is_goal());
  EXPECT_DOUBLE_EQ(env.evaluation_reward(), 1.0);
  env.step(2);  // the wall holds it
  EXPECT_EQ(env.cell(), 4);
  env.step(0);
  EXPECT_FALSE(env.is_goal());
}

TEST(ToyCorridor, ObservationShowsTheAgentAsARedSquareThatMoves) {
  ToyCorridor env;
  env.reset(0);
  const Observation before = env.observation();
  EXPECT_EQ(pixel(before, 42, 8), (std::array<int, 3>{220, 30, 30}));
  env.step(2);
  EXPECT_NE(before, env.observation());
  EXPECT_EQ(pixel(env.observation(), 42, 8), (std::array<int, 3>{40, 40, 40}));
  EXPECT_EQ(pixel(env.observation(), 42, 14), (std::array<int, 3>{220, 30, 30}));
}

TEST(ToyCorridor, RandomStartIsSeededAndNeverTheGoal) {
  ToyCorridor a({.cell_count = 7, .random_start = true}), b({.cell_count = 7, .random_start = true});
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    a.reset(seed);
    b.reset(seed);
    EXPECT_EQ(a.cell(), b.cell());
    EXPECT_FALSE(a.is_goal());
  }
}

TEST(ToyCorridor, RefusesCorridorsThatDoNotFitTheImage) {
  EXPECT_THROW(ToyCorridor({.cell_count = 1}), std::invalid_argument);
  EXPECT_THROW(ToyCorridor({.cell_count = 13}), std::invalid_argument);
}

}  // namespace
}  // namespace nuno::learner
