// The `nuno` command's output against a real nuno-hal on a private DDS domain, as a user
// would type it.

#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include "child_process.hpp"

namespace nuno {
namespace {

using namespace std::chrono_literals;

constexpr const char* kHalBinary = NUNO_BIN_DIR "/nuno-hal";
constexpr const char* kNuno = NUNO_BIN_DIR "/nuno";

class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    domain_ = testing::test_domain(2);
    const auto config = testing::write_temp_file(
        "hal.conf", "[hal]\ndriver = sim\ncamera_rate_hz = 10\n[sim]\nclock = fast\n");
    hal_ = new testing::ChildProcess(kHalBinary, {"--config", config.string()}, env());
    // Ready once `robot state` answers.
    for (int i = 0; i < 60; ++i) {
      if (nuno({"robot", "state", "--timeout", "1"}).exit_code == 0) return;
    }
    ADD_FAILURE() << "nuno-hal did not come up:\n" << hal_->stderr_text();
  }
  static void TearDownTestSuite() {
    hal_->stop();
    delete hal_;
  }
  static std::map<std::string, std::string> env() { return {{"ROS_DOMAIN_ID", std::to_string(domain_)}}; }
  static testing::RunResult nuno(const std::vector<std::string>& args) { return testing::run(kNuno, args, env(), 60s); }

  static inline std::uint32_t domain_ = 0;
  static inline testing::ChildProcess* hal_ = nullptr;
};

TEST_F(CliTest, TopicListShowsTheContractTopics) {
  // --wait: Fast DDS now and then takes up to 3 s to discover a participant (topic_command.cpp).
  const auto result = nuno({"topic", "list", "--wait", "4"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  for (const char* topic :
       {"rt/nextage/joint_states", "rt/nextage/robot_description", "rt/nextage/larm/joint_trajectory",
        "rt/nextage/rarm/trajectory_status", "rt/nextage/head/joint_trajectory", "rt/nextage/torso/joint_trajectory",
        "rt/nextage/lhand/gripper/command", "rt/nextage/rhand/gripper/state", "rt/nextage/head_camera/image_raw",
        "rt/nextage/head_camera/camera_info", "rt/clock", "rt/nextage/hal/state"})
    EXPECT_NE(result.out.find(topic), std::string::npos) << topic << " missing from:\n" << result.out;
}

TEST_F(CliTest, TopicListWithTypesSpellsThemLikeRos) {
  const auto result = nuno({"topic", "list", "-t", "--wait", "4"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("sensor_msgs/msg/JointState"), std::string::npos) << result.out;
}

TEST_F(CliTest, TopicEchoPrintsOneJointStateAsYaml) {
  const auto result = nuno({"topic", "echo", "rt/nextage/joint_states", "--once"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("LARM_JOINT0"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("position:"), std::string::npos) << result.out;
}

TEST_F(CliTest, TopicEchoAcceptsRosNamesAndReadsLatchedTopics) {
  const auto result = nuno({"topic", "echo", "/nextage/robot_description", "--once", "--full"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("<robot"), std::string::npos) << result.out;
}

TEST_F(CliTest, TopicHzMeasuresTheJointStateRate) {
  const auto result = nuno({"topic", "hz", "rt/nextage/joint_states", "--duration", "3"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("average rate"), std::string::npos) << result.out;
}

TEST_F(CliTest, TopicInfoCountsPublishers) {
  const auto result = nuno({"topic", "info", "rt/nextage/joint_states"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("sensor_msgs/msg/JointState"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("Publisher count: 1"), std::string::npos) << result.out;
}

TEST_F(CliTest, TopicEchoOfAnUnknownTopicFailsWithAHint) {
  const auto result = nuno({"topic", "echo", "rt/nextage/no_such_topic", "--once", "--timeout", "2"});
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.err.find("no_such_topic"), std::string::npos) << result.err;
}

TEST_F(CliTest, RobotMoveMovesTheArmAndStateShowsIt) {
  const auto moved = nuno({"robot", "move", "larm", "LARM_JOINT0=0.3", "--duration", "1"});
  ASSERT_EQ(moved.exit_code, 0) << moved.err;
  EXPECT_NE(moved.out.find("SUCCEEDED"), std::string::npos) << moved.out;
  const auto state = nuno({"robot", "state"});
  ASSERT_EQ(state.exit_code, 0) << state.err;
  const auto line = state.out.find("LARM_JOINT0");
  ASSERT_NE(line, std::string::npos) << state.out;
  const double position = std::stod(state.out.substr(line + std::string("LARM_JOINT0").size()));
  EXPECT_NEAR(position, 0.3, 0.02) << state.out;
  const auto back = nuno({"robot", "move", "larm", "LARM_JOINT0=0.6deg"});
  EXPECT_EQ(back.exit_code, 0) << back.err;
}

TEST_F(CliTest, RobotMoveOutsideTheLimitsIsRejectedWithTheReason) {
  const auto result = nuno({"robot", "move", "larm", "LARM_JOINT0=3.0"});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("REJECTED"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("LARM_JOINT0"), std::string::npos) << result.err;
}

TEST_F(CliTest, RobotMoveWithAMalformedTargetSaysHowToWriteIt) {
  const auto result = nuno({"robot", "move", "larm", "LARM_JOINT0:0.3"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("JOINT=VALUE"), std::string::npos) << result.err;
}

TEST_F(CliTest, RobotSnapshotSavesTheCameraImageAndItShowsTheArmMove) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto before = dir / ("nuno-cli-test-before-" + std::to_string(getpid()) + ".png");
  const auto after = dir / ("nuno-cli-test-after-" + std::to_string(getpid()) + ".png");
  ASSERT_EQ(nuno({"robot", "move", "larm", "LARM_JOINT0=0", "LARM_JOINT1=0"}).exit_code, 0);
  const auto first = nuno({"robot", "snapshot", "--out", before.string()});
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_NE(first.out.find("640x480"), std::string::npos) << first.out;
  ASSERT_EQ(nuno({"robot", "move", "larm", "LARM_JOINT0=0.5", "LARM_JOINT1=-0.8"}).exit_code, 0);
  ASSERT_EQ(nuno({"robot", "snapshot", "--out", after.string()}).exit_code, 0);
  const cv::Mat a = cv::imread(before.string()), b = cv::imread(after.string());
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(diff > 30), 1000) << "the arm moved but the saved frames are alike";
  std::filesystem::remove(before);
  std::filesystem::remove(after);
  EXPECT_EQ(nuno({"robot", "move", "larm", "LARM_JOINT0=0.6deg", "LARM_JOINT1=0"}).exit_code, 0);
}

TEST_F(CliTest, RobotSnapshotOfAnUnknownCameraNamesTheKnownOnes) {
  const auto result = nuno({"robot", "snapshot", "--camera", "chest_camera"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("head_camera"), std::string::npos) << result.err;
}

TEST_F(CliTest, RobotGripperClosesAndOpens) {
  const auto closed = nuno({"robot", "gripper", "rhand", "close"});
  ASSERT_EQ(closed.exit_code, 0) << closed.err;
  EXPECT_NE(closed.out.find("CLOSED"), std::string::npos) << closed.out;
  const auto opened = nuno({"robot", "gripper", "rhand", "open"});
  ASSERT_EQ(opened.exit_code, 0) << opened.err;
  EXPECT_NE(opened.out.find("OPEN"), std::string::npos) << opened.out;
}

TEST_F(CliTest, RobotEstopStopsEverythingUntilReleasedAndActivated) {
  const auto engaged = nuno({"robot", "estop"});
  ASSERT_EQ(engaged.exit_code, 0) << engaged.out << engaged.err;
  const auto state = nuno({"robot", "state"});
  EXPECT_NE(state.out.find("(inactive)"), std::string::npos) << state.out;
  EXPECT_NE(state.out.find("EMERGENCY STOP ENGAGED"), std::string::npos) << state.out;
  const auto activate = nuno({"robot", "activate", "--timeout", "3"});
  EXPECT_NE(activate.exit_code, 0);
  EXPECT_NE((activate.out + activate.err).find("estop --release"), std::string::npos) << activate.out << activate.err;
  const auto released = nuno({"robot", "estop", "--release"});
  ASSERT_EQ(released.exit_code, 0) << released.out << released.err;
  EXPECT_EQ(nuno({"robot", "activate"}).exit_code, 0);
  EXPECT_EQ(nuno({"robot", "move", "larm", "LARM_JOINT0=0.05"}).exit_code, 0) << "commands are accepted again";
}

TEST_F(CliTest, RobotCommandsWithoutAHalSayWhatToCheck) {
  const auto result = testing::run(kNuno, {"robot", "state", "--timeout", "1"}, {{"ROS_DOMAIN_ID", std::to_string(testing::test_domain(9))}}, 30s);
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.err.find("is nuno-hal running"), std::string::npos) << result.err;
}

TEST_F(CliTest, HelpListsTheSubcommands) {
  const auto result = nuno({"--help"});
  EXPECT_EQ(result.exit_code, 0);
  for (const char* word : {"topic", "robot", "demo", "sim", "skill", "perception"})
    EXPECT_NE(result.out.find(word), std::string::npos) << result.out;
}

TEST_F(CliTest, BadSceneResetsAndSkillsAreRefusedBeforeAnythingIsSent) {
  struct Case {
    std::vector<std::string> args;
    const char* expected;
  };
  const Case cases[] = {
      {{"sim", "reset", "--scene", "folded"}, "folded not in {flat-green,flat-red,crumpled,shirt,shorts}"},
      {{"skill", "fold", "--line", "diagonal"}, "--line 'diagonal' is no fold line (fix: one of left-side, centre, right-side"},
      {{"sim", "reset", "--scene", "crumpled", "--count", "51"}, "not in range 0 to 50"},
      {{"skill", "pick-place", "--pick", "0.4", "0", "--drop", "0.4", "0", "--arm", "middle"}, "middle not in"},
      {{"skill", "pick-place", "--pick", "0.4", "--drop", "0.4", "0"}, "--pick"},
  };
  for (const Case& c : cases) {
    const auto result = nuno(c.args);
    EXPECT_NE(result.exit_code, 0) << c.expected;
    EXPECT_NE(result.err.find(c.expected), std::string::npos) << result.err;
  }
}

}  // namespace
}  // namespace nuno
