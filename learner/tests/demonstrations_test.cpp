#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "nuno/learner/demonstrations.hpp"
#include "nuno/learner/toy_corridor.hpp"
#include "error_message.hpp"

namespace nuno::learner {
namespace {

using testing::message_of;

class DemonstrationsTest : public ::testing::Test {
 protected:
  void SetUp() override { std::filesystem::create_directories(dir); }
  void TearDown() override { std::filesystem::remove_all(dir); }

  // Walks right: reaches the goal cell of a 5-cell corridor after 4 steps.
  Demonstrations walk_right(int count, int steps) {
    ToyCorridor env({.cell_count = 5});
    return record_demonstrations(env, [](const Environment&) { return 2; }, count, steps, 7);
  }

  std::filesystem::path dir = std::filesystem::temp_directory_path() / ("nuno_demonstrations_test_" + std::to_string(::getpid()));
};

TEST_F(DemonstrationsTest, RecordingKeepsStatesActionsGoalFlagsAndEvaluationRewards) {
  const auto d = walk_right(2, 6);
  ASSERT_EQ(d.trajectories.size(), 2u);
  const auto& t = d.trajectories[0];
  EXPECT_EQ(t.step_count(), 6u);
  EXPECT_EQ(t.states.size(), 7u);
  EXPECT_EQ(t.goal, (std::vector<std::uint8_t>{0, 0, 0, 0, 1, 1, 1}));
  EXPECT_DOUBLE_EQ(t.evaluation_reward[0], -1.0);
  EXPECT_DOUBLE_EQ(t.evaluation_return(), -0.75 - 0.5 - 0.25 + 3.0);
  EXPECT_NO_THROW(d.validate("test", 3));
  EXPECT_THROW(d.validate("test", 2), std::invalid_argument);  // action 2 outside 0..1
}

TEST_F(DemonstrationsTest, SaveAndLoadRoundTripExactly) {
  const auto d = walk_right(3, 5);
  const auto file = dir / "demos.bin";
  save_demonstrations(d, file);
  const auto back = load_demonstrations(file);
  ASSERT_EQ(back.trajectories.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back.trajectories[i].states, d.trajectories[i].states);
    EXPECT_EQ(back.trajectories[i].actions, d.trajectories[i].actions);
    EXPECT_EQ(back.trajectories[i].goal, d.trajectories[i].goal);
    EXPECT_EQ(back.trajectories[i].evaluation_reward, d.trajectories[i].evaluation_reward);
  }
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".partial"), std::string::npos) << entry.path();
}

TEST_F(DemonstrationsTest, MissingFileErrorNamesTheFileAndTheFix) {
  const auto msg = message_of([&] { load_demonstrations(dir / "nope.bin"); });
  EXPECT_NE(msg.find("nope.bin"), std::string::npos) << msg;
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;
  EXPECT_NE(msg.find("record demonstrations"), std::string::npos) << msg;
}

TEST_F(DemonstrationsTest, RefusesFilesThatAreNotDemonstrationsOrAreTruncated) {
  const auto other = dir / "other.bin";
  std::ofstream(other) << "hello, not demonstrations";
  EXPECT_NE(message_of([&] { load_demonstrations(other); }).find("not a nuno demonstration file"), std::string::npos);

  const auto file = dir / "demos.bin";
  save_demonstrations(walk_right(1, 3), file);
  std::filesystem::resize_file(file, std::filesystem::file_size(file) - 10);
  const auto msg = message_of([&] { load_demonstrations(file); });
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  EXPECT_NE(msg.find("demos.bin"), std::string::npos) << msg;
}

TEST_F(DemonstrationsTest, RefusesToSaveNothingAndNamesTheDirectoryItCannotWrite) {
  EXPECT_THROW(save_demonstrations({}, dir / "empty.bin"), std::invalid_argument);
  const auto msg = message_of([&] { save_demonstrations(walk_right(1, 2), dir / "no" / "such" / "dir.bin"); });
  EXPECT_NE(msg.find("cannot write"), std::string::npos) << msg;
}

TEST_F(DemonstrationsTest, GoalLabelSelectionsFollowThePaperRules) {
  ToyCorridor env({.cell_count = 5});
  // One trajectory reaches the goal at step 4 and stays; one stays at the start.
  auto d = record_demonstrations(env, [](const Environment&) { return 2; }, 1, 6, 1);
  const auto idle = record_demonstrations(env, [](const Environment&) { return 1; }, 1, 6, 1);
  d.trajectories.push_back(idle.trajectories[0]);

  const auto all = select_goal_labels(d, GoalLabelSelection::kAllGoalStates);
  EXPECT_EQ(all.size(), 3u);  // states 4, 5, 6 of the first trajectory
  const auto last = select_goal_labels(d, GoalLabelSelection::kLastFramesOfBest, 2);
  EXPECT_EQ(last.size(), 2u);  // only the first trajectory reached a goal: its last two states
  EXPECT_EQ(last[1], d.trajectories[0].states.back());
  EXPECT_EQ(select_goal_labels(d, GoalLabelSelection::kOneBestGoalState).size(), 1u);

  const auto msg = message_of([&] { select_goal_labels(idle, GoalLabelSelection::kAllGoalStates); });
  EXPECT_NE(msg.find("no demonstration reaches a goal state"), std::string::npos) << msg;
  EXPECT_EQ(parse_goal_label_selection("last-frames-of-best"), GoalLabelSelection::kLastFramesOfBest);
  EXPECT_NE(message_of([] { parse_goal_label_selection("best"); }).find("all-goal-states"), std::string::npos);
}

}  // namespace
}  // namespace nuno::learner
