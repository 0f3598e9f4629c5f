// nuno teach as a user runs it, against the simulated robot's services on a private domain:
// scripted imperfect demonstrations land in a dataset that nuno dataset check accepts, and
// kill -9 in the middle of an episode leaves every finished episode intact.

#include <signal.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "nuno/learner/dataset.hpp"
#include "simulated_robot_suite.hpp"

namespace nuno {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr const char* kNuno = NUNO_BIN_DIR "/nuno";

class TeachTest : public testing::SimulatedRobotSuite<12> {
 protected:
  void SetUp() override {
    dataset_ = fs::temp_directory_path() / ("nuno_teach_test_" + std::to_string(::getpid()));
    fs::remove_all(dataset_);
  }
  void TearDown() override { fs::remove_all(dataset_); }
  static testing::RunResult nuno(const std::vector<std::string>& args) {
    return testing::run(kNuno, args, robot_->environment(), 300s);
  }
  fs::path dataset_;
};

TEST_F(TeachTest, ScriptedDemonstrationsMakeADatasetThatChecksAndKillNineLosesOnlyTheRunningEpisode) {
  auto r = nuno({"teach", "--dataset", dataset_.string(), "--scripted", "--error-rate", "0.3", "--seed", "3",
                 "--episodes", "2", "--max-steps", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  EXPECT_NE(r.out.find("episode 1 saved"), std::string::npos) << r.out;
  ASSERT_EQ(learner::dataset_episode_indices(dataset_), (std::vector<int>{0, 1}));
  const auto info = learner::read_dataset_info(dataset_);
  EXPECT_EQ(info.actions.size(), 60);
  EXPECT_EQ(info.camera.width_px, 640);
  const auto episode = learner::read_dataset_episode(dataset_, 0);
  EXPECT_EQ(episode.demonstrator.find("scripted error_rate=0.3"), 0u) << episode.demonstrator;
  ASSERT_GE(episode.frames.size(), 2u);
  EXPECT_EQ(episode.frames[0].picks.size(), 10u);
  EXPECT_EQ(episode.frames[0].joint_names.size(), 15u);  // NEXTAGE's joints, from joint_states

  r = nuno({"dataset", "check", dataset_.string()});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;

  // Resume, and kill -9 while an episode is being recorded (the first of the three that has
  // a frame after its first: one can reach the goal at its first step and be saved at once).
  testing::ChildProcess teach(kNuno,
                              {"teach", "--dataset", dataset_.string(), "--resume", "--scripted", "--error-rate", "1",
                               "--seed", "4", "--episodes", "3", "--max-steps", "3"},
                              robot_->environment());
  const auto recording_one = [&] {
    for (int k = 2; k <= 4; ++k) {
      char partial[32];
      std::snprintf(partial, sizeof partial, ".partial-%06d", k);
      if (fs::exists(dataset_ / "episodes" / partial / "frame-001.png")) return true;
    }
    return false;
  };
  bool recording = false;
  for (int i = 0; i < 6000 && !recording && teach.running(); ++i) {
    std::this_thread::sleep_for(20ms);
    recording = recording_one();
  }
  ASSERT_TRUE(recording) << teach.stdout_text() << teach.stderr_text();
  ::kill(teach.pid(), SIGKILL);
  teach.wait(10s);

  // The episodes saved before stay and check; the one killed is not in the dataset (it may
  // have been saved in the moment between seeing its frame and the kill).
  const auto check = learner::check_dataset(dataset_);
  EXPECT_TRUE(check.ok()) << (check.problems.empty() ? "" : check.problems.front());
  const auto saved = learner::dataset_episode_indices(dataset_);
  ASSERT_GE(saved.size(), 2u);
  EXPECT_EQ(saved[0], 0);
  EXPECT_EQ(saved[1], 1);
  EXPECT_EQ(check.episodes, static_cast<int>(saved.size()));
  r = nuno({"dataset", "check", dataset_.string()});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  if (recording_one()) {
    EXPECT_NE(r.out.find("an unfinished recording"), std::string::npos) << r.out;
  }
}

TEST_F(TeachTest, CtrlCInTheSecondEpisodeExits130AndKeepsTheFirst) {
  testing::ChildProcess teach(kNuno,
                              {"teach", "--dataset", dataset_.string(), "--scripted", "--error-rate", "1", "--seed", "7",
                               "--episodes", "3", "--max-steps", "3"},
                              robot_->environment());
  bool second = false;
  for (int i = 0; i < 1200 && !second && teach.running(); ++i) {
    std::this_thread::sleep_for(100ms);
    second = teach.stdout_text().find("episode 1: reset") != std::string::npos;
  }
  ASSERT_TRUE(second) << teach.stdout_text() << teach.stderr_text();
  ::kill(teach.pid(), SIGINT);  // in the reset or the first steps of episode 1
  const auto code = teach.wait(60s);
  ASSERT_TRUE(code.has_value()) << "still running after Ctrl-C: " << teach.stdout_text();
  EXPECT_EQ(*code, 130) << teach.stdout_text() << teach.stderr_text();
  EXPECT_EQ(learner::dataset_episode_indices(dataset_), std::vector<int>{0});
  const auto check = learner::check_dataset(dataset_);
  EXPECT_TRUE(check.ok()) << (check.problems.empty() ? "" : check.problems.front());
}

TEST_F(TeachTest, TheWindowRecordsWhatIsTypedHeadless) {
  // No display: Qt draws offscreen and the lines typed in the terminal answer the window.
  auto env = robot_->environment();
  env["QT_QPA_PLATFORM"] = "offscreen";
  const auto r = testing::run(kNuno, {"teach", "--dataset", dataset_.string(), "--window", "--seed", "6", "--episodes", "1"},
                              env, 300s, "3 4\ng\ne\n");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  EXPECT_NE(r.out.find("episode 0 saved: 1 steps"), std::string::npos) << r.out;
  const auto episode = learner::read_dataset_episode(dataset_, 0, false);
  ASSERT_EQ(episode.actions, std::vector<int>{3 * 6 + 4});
  ASSERT_EQ(episode.frames.size(), 2u);
  EXPECT_FALSE(episode.frames[0].goal_label);
  EXPECT_TRUE(episode.frames[1].goal_label);
  EXPECT_EQ(episode.demonstrator, "human");
}

}  // namespace
}  // namespace nuno
