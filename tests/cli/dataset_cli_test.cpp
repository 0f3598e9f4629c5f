// nuno dataset info|check|label as a user runs them, on a dataset written by the library.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <opencv2/core.hpp>

#include "child_process.hpp"
#include "nuno/learner/dataset.hpp"

namespace nuno {
namespace {

namespace fs = std::filesystem;
const std::string kNuno = std::string(NUNO_BIN_DIR) + "/nuno";

class DatasetCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nuno_dataset_cli_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    learner::DatasetInfo info;
    info.camera.width_px = 80;
    info.camera.height_px = 60;
    info.camera.frame_id = "head_camera";
    auto writer = learner::DatasetWriter::create(dir_, info);
    // Two episodes of red shares of the cloth; the second reaches the goal (> 0.8) twice.
    for (const auto& reds : {std::vector<double>{0.1, 0.3, 0.5}, std::vector<double>{0.2, 0.85, 0.95}}) {
      auto e = writer.begin_episode("scripted error_rate=0.3 seed=1");
      for (std::size_t i = 0; i < reds.size(); ++i) {
        if (i > 0) e.add_action(static_cast<int>(7 * i));
        learner::DatasetFrame f;
        f.image = cv::Mat(60, 80, CV_8UC3, cv::Scalar(40 * i, 100, 200));
        f.observation = learner::observation_from_image(f.image);
        f.picks.resize(10);
        f.drops.resize(6);
        f.red_share_of_cloth = reds[i];
        f.red_share_of_image = reds[i] / 3;
        e.add_frame(f);
      }
      e.commit();
    }
  }
  void TearDown() override { fs::remove_all(dir_); }
  static testing::RunResult nuno(const std::vector<std::string>& args) { return testing::run(kNuno, args); }
  fs::path dir_;
};

TEST_F(DatasetCliTest, InfoShowsTheActionSpaceAndALinePerEpisode) {
  const auto r = nuno({"dataset", "info", dir_.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("actions: 60 (10 picks x 6 drops"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("camera: 80x60"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 episodes, 4 steps, 0 goal labels; 1 of 2 episodes pass through a goal state"),
            std::string::npos)
      << r.out;
}

TEST_F(DatasetCliTest, LabelByHandAndByTheRulesThenCheckCountsThem) {
  auto r = nuno({"dataset", "label", dir_.string(), "--episode", "0", "--frame", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(learner::dataset_goal_labels(dir_).size(), 1u);

  r = nuno({"dataset", "label", dir_.string(), "--method", "all-goal-states"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2 goal labels: episode 1 frame 1; episode 1 frame 2;"), std::string::npos) << r.out;
  r = nuno({"dataset", "label", dir_.string(), "--method", "one-best-goal-state"});
  EXPECT_NE(r.out.find("1 goal labels: episode 1 frame 2;"), std::string::npos) << r.out;

  r = nuno({"dataset", "check", dir_.string()});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("ok, 2 episodes, 4 steps, 1 goal labels"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("note: episode 0: no frame is labelled a goal state"), std::string::npos) << r.out;
}

TEST_F(DatasetCliTest, CheckFailsOnACorruptImageAndLabelRefusesAFrameOutOfRange) {
  std::ofstream(dir_ / "episodes" / "episode-000001" / "frame-002-84.png", std::ios::trunc) << "garbage";
  auto r = nuno({"dataset", "check", dir_.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("problem: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frame-002-84.png is not a readable PNG"), std::string::npos) << r.out;

  r = nuno({"dataset", "label", dir_.string(), "--episode", "0", "--frame", "9"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("episode 0 has frames 0..2, not 9"), std::string::npos) << r.err;
  r = nuno({"dataset", "info", (dir_ / "nothing").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("does not exist; record one with nuno teach"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace nuno
