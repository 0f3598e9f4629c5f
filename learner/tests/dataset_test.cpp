// Datasets recorded on the robot: round trip, crash safety, the learner's view, bad input.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <cstring>
#include <random>

#include <opencv2/core.hpp>

#include "error_message.hpp"
#include "nuno/learner/dataset.hpp"

namespace nuno::learner {
namespace {

namespace fs = std::filesystem;
using testing::message_of;

DatasetInfo small_info() {
  DatasetInfo info;
  info.actions = {.pick_count = 3, .drop_count = 2};
  info.camera = {.width_px = 64, .height_px = 48, .frame_id = "head_camera", .distortion_model = "plumb_bob",
                 .d = {0, 0, 0, 0, 0}, .k = {50, 0, 32, 0, 50, 24, 0, 0, 1}};
  return info;
}

// A frame with a seeded random image and candidates; red share of the cloth `red`.
DatasetFrame frame(std::uint32_t seed, double red, const DatasetInfo& info = small_info()) {
  std::mt19937 rng(seed);
  DatasetFrame f;
  f.image = cv::Mat(info.camera.height_px, info.camera.width_px, CV_8UC3);
  for (auto it = f.image.begin<cv::Vec3b>(); it != f.image.end<cv::Vec3b>(); ++it) {
    *it = cv::Vec3b(static_cast<uchar>(rng()), static_cast<uchar>(rng()), static_cast<uchar>(rng()));
  }
  f.observation = observation_from_image(f.image);
  f.stamp_s = seed * 0.5;
  f.joint_names = {"CHEST_JOINT0", "HEAD_JOINT0"};
  f.joint_positions_rad = {0.1 * seed, -0.2};
  for (int i = 0; i < info.actions.pick_count; ++i) f.picks.push_back({1.5f * i, 2.0f, 0.3 + 0.01 * i, 0.1, 0.0});
  for (int i = 0; i < info.actions.drop_count; ++i) f.drops.push_back({10.0f + i, 20.0f, 0.5, -0.1 * i, 0.0});
  f.red_share_of_cloth = red;
  f.red_share_of_image = red / 4;
  return f;
}

class DatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nuno_dataset_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Episode with frames of red shares `reds` and actions 0, 1, 2, ...
  void record(DatasetWriter& writer, const std::vector<double>& reds, std::uint32_t seed, int goal_frame = -1) {
    auto e = writer.begin_episode("scripted error_rate=0.3 seed=" + std::to_string(seed));
    for (std::size_t i = 0; i < reds.size(); ++i) {
      if (i > 0) e.add_action(static_cast<int>(i - 1) % writer.info().actions.size());
      e.add_frame(frame(seed + static_cast<std::uint32_t>(i), reds[i]));
    }
    if (goal_frame >= 0) e.set_goal_label(static_cast<std::size_t>(goal_frame), true);
    e.commit();
  }

  fs::path dir_;
};

TEST_F(DatasetTest, EpisodesReadBackAsTheyWereRecorded) {
  auto writer = DatasetWriter::create(dir_, small_info());
  record(writer, {0.1, 0.5, 0.9}, 7, 2);
  record(writer, {0.2, 0.3}, 20);
  EXPECT_EQ(dataset_episode_indices(dir_), (std::vector<int>{0, 1}));

  const DatasetInfo info = read_dataset_info(dir_);
  EXPECT_EQ(info.task, "handkerchief");
  EXPECT_EQ(info.actions, small_info().actions);
  EXPECT_EQ(info.camera, small_info().camera);

  const DatasetEpisode e = read_dataset_episode(dir_, 0);
  EXPECT_EQ(e.demonstrator, "scripted error_rate=0.3 seed=7");
  ASSERT_EQ(e.frames.size(), 3u);
  EXPECT_EQ(e.actions, (std::vector<int>{0, 1}));
  for (std::size_t i = 0; i < 3; ++i) {
    const DatasetFrame want = frame(7 + static_cast<std::uint32_t>(i), e.frames[i].red_share_of_cloth);
    EXPECT_EQ(cv::norm(e.frames[i].image, want.image, cv::NORM_INF), 0.0) << "PNG is lossless, frame " << i;
    EXPECT_EQ(cv::norm(e.frames[i].observation, want.observation, cv::NORM_INF), 0.0);
    EXPECT_EQ(e.frames[i].joint_positions_rad, want.joint_positions_rad);
    ASSERT_EQ(e.frames[i].picks.size(), 3u);
    EXPECT_FLOAT_EQ(e.frames[i].picks[2].u_px, 3.0f);
    EXPECT_DOUBLE_EQ(e.frames[i].drops[1].y_m, -0.1);
    EXPECT_EQ(e.frames[i].goal_label, i == 2);
  }
  EXPECT_DOUBLE_EQ(e.frames[1].red_share_of_cloth, 0.5);

  const DatasetCheck check = check_dataset(dir_);
  EXPECT_TRUE(check.ok()) << (check.problems.empty() ? "" : check.problems.front());
  EXPECT_EQ(check.episodes, 2);
  EXPECT_EQ(check.steps, 3);
  EXPECT_EQ(check.goal_labels, 1);
}

TEST_F(DatasetTest, TheLearnerSeesObservationsTheImageGoalTestAndTheMarkedGoalLabels) {
  auto writer = DatasetWriter::create(dir_, small_info());
  record(writer, {0.1, 0.85, 0.95}, 1, 1);
  const Demonstrations d = dataset_demonstrations(dir_);
  ASSERT_EQ(d.trajectories.size(), 1u);
  const Trajectory& t = d.trajectories[0];
  EXPECT_EQ(t.goal, (std::vector<std::uint8_t>{0, 1, 1}));  // red share of the cloth above 0.8
  EXPECT_DOUBLE_EQ(t.evaluation_reward[2], 0.95 / 4);       // the red share of the image
  const DatasetFrame f1 = frame(2, 0.85);
  EXPECT_EQ(std::memcmp(t.states[1].data(), f1.observation.data, kObservationBytes), 0);

  const auto labels = dataset_goal_labels(dir_);
  ASSERT_EQ(labels.size(), 1u);  // only the marked frame, not every goal state
  EXPECT_EQ(labels[0], t.states[1]);

  // An automatic rule, written back as labels (what nuno dataset label --method does).
  const auto picked = select_goal_states(d, GoalLabelSelection::kOneBestGoalState);
  ASSERT_EQ(picked.size(), 1u);
  EXPECT_EQ(picked[0], (StateIndex{0, 2}));
  write_dataset_goal_labels(dir_, 0, {false, false, true});
  EXPECT_EQ(dataset_goal_labels(dir_).front(), t.states[2]);
}

TEST_F(DatasetTest, KillNineDuringARecordingLosesOnlyThatEpisode) {
  {
    auto writer = DatasetWriter::create(dir_, small_info());
    record(writer, {0.1, 0.9}, 3, 1);
  }
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto writer = DatasetWriter::open_for_append(dir_, small_info());
    auto e = writer.begin_episode("human");
    e.add_frame(frame(30, 0.2));
    e.add_action(1);
    e.add_frame(frame(31, 0.4));
    ::raise(SIGKILL);  // mid-episode, as kill -9 would
    ::_exit(3);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));

  const DatasetCheck check = check_dataset(dir_);
  EXPECT_TRUE(check.ok()) << (check.problems.empty() ? "" : check.problems.front());
  EXPECT_EQ(check.episodes, 1);
  ASSERT_EQ(check.notes.size(), 1u);
  EXPECT_NE(check.notes[0].find("unfinished recording"), std::string::npos) << check.notes[0];
  EXPECT_EQ(read_dataset_episode(dir_, 0).frames.size(), 2u);

  // The next writer clears the leftover and goes on after the last finished episode.
  auto writer = DatasetWriter::open_for_append(dir_, small_info());
  EXPECT_EQ(writer.next_episode_index(), 1);
  EXPECT_TRUE(check_dataset(dir_).notes.empty());
  record(writer, {0.3, 0.6}, 40);
  EXPECT_EQ(dataset_episode_indices(dir_), (std::vector<int>{0, 1}));
}

TEST_F(DatasetTest, AnEpisodeLeftUncommittedOrDiscardedLeavesNothing) {
  auto writer = DatasetWriter::create(dir_, small_info());
  {
    auto e = writer.begin_episode("human");
    e.add_frame(frame(1, 0.1));
  }  // destroyed without commit
  auto e = writer.begin_episode("human");
  e.add_frame(frame(1, 0.1));
  e.add_action(0);
  e.add_frame(frame(2, 0.1));
  e.discard();
  EXPECT_TRUE(dataset_episode_indices(dir_).empty());
  EXPECT_TRUE(fs::is_empty(dir_ / "episodes"));
  EXPECT_EQ(writer.next_episode_index(), 0);
}

TEST_F(DatasetTest, BadRecordingsAreRefusedNamingWhatIsWrong) {
  auto writer = DatasetWriter::create(dir_, small_info());
  auto e = writer.begin_episode("human");
  DatasetFrame f = frame(1, 0.1);
  f.picks.pop_back();
  EXPECT_NE(message_of([&] { e.add_frame(f); }).find("2 picks and 2 drops, but the dataset's actions need 3 and 2"),
            std::string::npos);
  f = frame(1, 0.1);
  f.image = cv::Mat(10, 10, CV_8UC3, cv::Scalar(0, 0, 0));
  EXPECT_NE(message_of([&] { e.add_frame(f); }).find("the image must be 64x48 RGB"), std::string::npos);
  EXPECT_NE(message_of([&] { e.add_action(0); }).find("no frame awaits an action"), std::string::npos);
  e.add_frame(frame(1, 0.1));
  EXPECT_NE(message_of([&] { e.add_action(6); }).find("action 6 is outside the dataset's 6 actions"), std::string::npos);
  EXPECT_NE(message_of([&] { e.commit(); }).find("needs at least one step"), std::string::npos);
  EXPECT_NE(message_of([&] { DatasetWriter::create(dir_, small_info()); }).find("already holds a dataset"),
            std::string::npos);
  e.discard();

  // A frame without the cloth in view (no picks) may end an episode, but no action follows it.
  auto lost = writer.begin_episode("human");
  lost.add_frame(frame(2, 0.1));
  lost.add_action(1);
  f = frame(3, 0.0);
  f.picks.clear();
  lost.add_frame(f);
  EXPECT_NE(message_of([&] { lost.add_action(0); }).find("has no pick candidates"), std::string::npos);
  lost.commit();
  EXPECT_TRUE(check_dataset(dir_).ok());
}

TEST_F(DatasetTest, BadDatasetsGiveErrorsThatNameTheFileAndTheFix) {
  EXPECT_NE(message_of([&] { read_dataset_info(dir_); }).find("does not exist; record one with nuno teach"),
            std::string::npos);
  auto writer = DatasetWriter::create(dir_, small_info());
  record(writer, {0.1, 0.9}, 5);

  // Another action space.
  DatasetInfo other = small_info();
  other.actions.pick_count = 10;
  EXPECT_NE(message_of([&] { DatasetWriter::open_for_append(dir_, other); }).find("has 3 x 2 actions, not 10 x 2"),
            std::string::npos);

  // A corrupt PNG: reading names the file, check reports it and does not throw.
  const fs::path png = dir_ / "episodes" / "episode-000000" / "frame-001.png";
  std::ofstream(png, std::ios::trunc) << "not a png";
  const std::string read_error = message_of([&] { read_dataset_episode(dir_, 0); });
  EXPECT_NE(read_error.find("frame-001.png is not a readable PNG"), std::string::npos) << read_error;
  const DatasetCheck check = check_dataset(dir_);
  ASSERT_EQ(check.problems.size(), 1u);
  EXPECT_NE(check.problems[0].find("frame-001.png"), std::string::npos);

  // Metadata from another schema version.
  std::ifstream in(dir_ / "dataset.json");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.replace(text.find("\"schema_version\": 1"), 19, "\"schema_version\": 9");
  std::ofstream(dir_ / "dataset.json", std::ios::trunc) << text;
  EXPECT_NE(message_of([&] { read_dataset_info(dir_); }).find("schema_version 9; this nuno reads version 1"),
            std::string::npos);
  std::ofstream(dir_ / "dataset.json", std::ios::trunc) << "{ not json";
  EXPECT_NE(message_of([&] { read_dataset_info(dir_); }).find("dataset.json is not valid JSON"), std::string::npos);
}

// The folding task's datasets: six fold lines per frame, action = the line's index.
DatasetInfo folding_info() {
  DatasetInfo info = small_info();
  info.task = "shirt";
  info.action_kind = kFoldLinesKind;
  return info;
}

DatasetFrame folding_frame(std::uint32_t seed, bool garment = true) {
  DatasetFrame f = frame(seed, 0.0);
  f.picks.clear();
  f.drops.clear();
  if (!garment) return f;
  const char* names[] = {"left-side", "centre", "right-side", "bottom-quarter", "bottom-half", "top-quarter"};
  for (int k = 0; k < 6; ++k) {
    DatasetFoldLine line;
    line.name = names[k];
    line.valid = k != 3;
    if (line.valid) {
      line.picks = {{1.0f * k, 2.0f, 0.33 + 0.01 * k, 0.09, 0.8}, {3.0f, 4.0f * k, 0.44, 0.15, 0.8}};
      line.drops = {{5.0f, 6.0f, 0.33, 0.02, 0.8}, {7.0f, 8.0f, 0.44, -0.03 * k, 0.8}};
    }
    f.fold_lines.push_back(line);
  }
  return f;
}

TEST_F(DatasetTest, FoldLineEpisodesReadBackWithTheirLinesAndLabelledGoals) {
  auto writer = DatasetWriter::create(dir_, folding_info());
  {
    auto e = writer.begin_episode("scripted mistakes=1 seed=3");
    e.add_frame(folding_frame(1));
    e.add_action(0);
    e.add_frame(folding_frame(2));
    e.add_action(4);
    e.add_frame(folding_frame(3));
    e.set_goal_label(2, true);
    e.commit();
  }
  const DatasetInfo info = read_dataset_info(dir_);
  EXPECT_TRUE(info.fold_lines());
  EXPECT_EQ(info.task, "shirt");
  EXPECT_EQ(info.action_count(), 6);
  const DatasetEpisode e = read_dataset_episode(dir_, 0);
  ASSERT_EQ(e.frames.size(), 3u);
  EXPECT_EQ(e.actions, (std::vector<int>{0, 4}));
  const auto& lines = e.frames[1].fold_lines;
  ASSERT_EQ(lines.size(), 6u);
  EXPECT_EQ(lines[4].name, "bottom-half");
  EXPECT_FALSE(lines[3].valid);
  EXPECT_TRUE(lines[3].picks.empty());
  ASSERT_EQ(lines[4].picks.size(), 2u);
  EXPECT_DOUBLE_EQ(lines[4].picks[0].x_m, 0.37);
  EXPECT_DOUBLE_EQ(lines[4].drops[1].y_m, -0.12);
  // The learner's view: goal flags are the labels (there is no image measure of folded).
  const Demonstrations demos = dataset_demonstrations(dir_);
  ASSERT_EQ(demos.trajectories.size(), 1u);
  EXPECT_EQ(demos.trajectories[0].goal, (std::vector<std::uint8_t>{0, 0, 1}));
  EXPECT_EQ(demos.trajectories[0].evaluation_reward, (std::vector<double>{0, 0, 0}));
  EXPECT_EQ(dataset_goal_labels(dir_).size(), 1u);
  EXPECT_TRUE(check_dataset(dir_).ok());
  // The steps name their line.
  std::ifstream in(dir_ / "episodes" / "episode-000000" / "episode.json");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"line\": \"bottom-half\""), std::string::npos);
}

TEST_F(DatasetTest, BadFoldLineRecordingsAreRefusedNamingWhatIsWrong) {
  auto writer = DatasetWriter::create(dir_, folding_info());
  auto e = writer.begin_episode("human");
  DatasetFrame five = folding_frame(1);
  five.fold_lines.pop_back();
  EXPECT_NE(message_of([&] { e.add_frame(five); }).find("5 fold lines, but the dataset's actions need 6"), std::string::npos);
  e.add_frame(folding_frame(1));
  EXPECT_NE(message_of([&] { e.add_action(6); }).find("action 6 is outside the dataset's 6 actions"), std::string::npos);
  e.add_action(1);
  e.add_frame(folding_frame(2, /*garment=*/false));
  EXPECT_NE(message_of([&] { e.add_action(0); }).find("has no fold lines (no garment in view)"), std::string::npos);
  e.discard();
  // A folding dataset is not a handkerchief one: appending with the other actions is refused.
  EXPECT_NE(message_of([&] { DatasetWriter::open_for_append(dir_, small_info()); }).find("holds task \"shirt\""),
            std::string::npos);
  DatasetInfo pick_drop_shirt = small_info();
  pick_drop_shirt.task = "shirt";
  EXPECT_NE(message_of([&] { DatasetWriter::open_for_append(dir_, pick_drop_shirt); }).find("6 fold-lines actions, not 6 pick-drop actions; record into another folder"),
            std::string::npos);
}

}  // namespace
}  // namespace nuno::learner
