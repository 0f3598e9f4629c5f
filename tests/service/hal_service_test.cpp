// nuno-hal as a real process on a private DDS domain, driven through its topics by a
// RobotClient in this process: the topic contract, motion, every kind of bad command,
// the lifecycle, the camera, and bad configs.

#include <algorithm>
#include <cmath>
#include <csignal>
#include <limits>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include <unistd.h>

#include "child_process.hpp"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "geometry_msgs/msg/PoseStampedPubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"
#include "sensor_msgs/msg/CameraInfoPubSubTypes.h"
#include "nuno/common/latest.hpp"
#include "nuno/common/time.hpp"
#include "nuno/hal/kinematics.hpp"
#include "nuno_msgs/msg/HalCommandPubSubTypes.h"
#include "nuno_msgs/msg/ClothStatePubSubTypes.h"
#include "nuno_msgs/msg/SimControlPubSubTypes.h"
#include "robot_client.hpp"

namespace nuno {
namespace {

using namespace std::chrono_literals;
using cli::CommandResult;
using cli::RobotClient;

/// True once `condition` holds, polling every 10 ms for at most `timeout`.
bool eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout = 5s) {
  for (auto deadline = std::chrono::steady_clock::now() + timeout; !condition();) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

/// The newest sample of a topic, read straight from DDS (not through RobotClient).
using common::Latest;

constexpr const char* kHalBinary = NUNO_BIN_DIR "/nuno-hal";
constexpr const char* kNuno = NUNO_BIN_DIR "/nuno";

std::string sim_config(const std::string& clock) {
  return "[hal]\nrobot = nextage\ndriver = sim\njoint_states_rate_hz = 200\ncamera_rate_hz = 10\n"
         "[sim]\nclock = " + clock + "\n";
}

class HalServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    domain_ = testing::test_domain(1);
    config_ = testing::write_temp_file("hal.conf", sim_config("fast"));
    hal_ = new testing::ChildProcess(kHalBinary, {"--config", config_.string()},
                                     {{"ROS_DOMAIN_ID", std::to_string(domain_)}});
    node_ = new common::DdsNode("hal-service-test", domain_);
    client_ = new RobotClient(*node_, "nextage");
    connect_error_ = client_->connect(30s);
  }
  static void TearDownTestSuite() {
    delete client_;
    delete node_;
    const int code = hal_->stop();
    EXPECT_EQ(code, 0) << "nuno-hal did not shut down cleanly on SIGTERM:\n" << hal_->stderr_text();
    delete hal_;
  }
  void SetUp() override {
    ASSERT_EQ(connect_error_, "") << hal_->stderr_text();
    // Every test starts from the initial pose with open grippers.
    const auto& model = client_->model();
    const auto initial = model.initial_positions_rad();
    for (const auto& group : model.groups()) {
      std::vector<double> positions;
      for (auto i : group.joint_indices) positions.push_back(initial[i]);
      ASSERT_TRUE(client_->move(group.name, group.joint_names, positions, 0, 10s).ok);
    }
    client_->sleep(300ms);  // SUCCEEDED means within tolerance: let the arms come to rest
  }

  static double position_of(const std::string& joint) {
    const auto state = client_->joint_state();
    for (std::size_t i = 0; i < state->name().size(); ++i)
      if (state->name()[i] == joint) return state->position()[i];
    return std::numeric_limits<double>::quiet_NaN();
  }

  static trajectory_msgs::msg::JointTrajectory one_point(std::vector<std::string> joints, std::vector<double> positions,
                                                        double time_s) {
    trajectory_msgs::msg::JointTrajectory t;
    t.joint_names(std::move(joints));
    trajectory_msgs::msg::JointTrajectoryPoint p;
    p.positions(std::move(positions));
    p.time_from_start(common::to_duration_msg(time_s));
    t.points().push_back(p);
    return t;
  }

  /// Sends `bad`, expects a REJECTED whose reason mentions `word`, and no motion.
  static void expect_rejected(const std::string& group, const trajectory_msgs::msg::JointTrajectory& bad,
                              const std::string& word) {
    const double before = position_of("LARM_JOINT0");
    const CommandResult result = client_->execute(group, bad, 10s);
    EXPECT_EQ(result.outcome, "REJECTED") << result.reason;
    EXPECT_NE(result.reason.find(word), std::string::npos) << "reason: " << result.reason;
    client_->sleep(100ms);
    EXPECT_NEAR(position_of("LARM_JOINT0"), before, 1e-3) << "a rejected trajectory moved the arm";
  }

  static inline std::uint32_t domain_ = 0;
  static inline std::filesystem::path config_;
  static inline testing::ChildProcess* hal_ = nullptr;
  static inline common::DdsNode* node_ = nullptr;
  static inline RobotClient* client_ = nullptr;
  static inline std::string connect_error_;
};

TEST_F(HalServiceTest, PublishesTheFifteenNextageJointsInHrpsysOrder) {
  const auto state = client_->joint_state();
  ASSERT_TRUE(state);
  const std::vector<std::string> expected = {
      "CHEST_JOINT0", "HEAD_JOINT0", "HEAD_JOINT1", "RARM_JOINT0", "RARM_JOINT1",
      "RARM_JOINT2",  "RARM_JOINT3", "RARM_JOINT4", "RARM_JOINT5", "LARM_JOINT0",
      "LARM_JOINT1",  "LARM_JOINT2", "LARM_JOINT3", "LARM_JOINT4", "LARM_JOINT5"};
  EXPECT_EQ(state->name(), expected);
  EXPECT_EQ(state->position().size(), 15u);
  EXPECT_EQ(state->velocity().size(), 15u);
  EXPECT_EQ(state->effort().size(), 15u);
  EXPECT_EQ(client_->model().groups().size(), 4u);  // from robot_description
}

TEST_F(HalServiceTest, MovesAnArmAndJointStatesFollow) {
  const CommandResult result = client_->move("larm", {"LARM_JOINT0"}, {0.3}, 1.0, 10s);
  ASSERT_TRUE(result.ok) << result.outcome << " " << result.reason;
  client_->sleep(200ms);
  EXPECT_NEAR(position_of("LARM_JOINT0"), 0.3, 0.02);
}

TEST_F(HalServiceTest, RejectsUnknownJointNames) {
  expect_rejected("larm", one_point({"LARM_JOINT9"}, {0.1}, 1.0), "LARM_JOINT9");
}

TEST_F(HalServiceTest, RejectsJointsOfAnotherGroup) {
  expect_rejected("larm", one_point({"RARM_JOINT0"}, {0.1}, 1.0), "RARM_JOINT0");
}

TEST_F(HalServiceTest, RejectsNaNAndInfinity) {
  expect_rejected("larm", one_point({"LARM_JOINT0"}, {std::nan("")}, 1.0), "LARM_JOINT0");
  expect_rejected("larm", one_point({"LARM_JOINT0"}, {std::numeric_limits<double>::infinity()}, 1.0), "LARM_JOINT0");
}

TEST_F(HalServiceTest, RejectsPositionsOutsideJointLimits) {
  expect_rejected("larm", one_point({"LARM_JOINT0"}, {2.0}, 5.0), "limit");
}

TEST_F(HalServiceTest, RejectsMotionFasterThanVelocityLimits) {
  expect_rejected("larm", one_point({"LARM_JOINT0"}, {1.5}, 0.05), "velocity");
}

TEST_F(HalServiceTest, RejectsNonIncreasingTimeFromStart) {
  auto t = one_point({"LARM_JOINT0"}, {0.1}, 1.0);
  auto second = t.points().front();
  second.positions({0.2});
  second.time_from_start(common::to_duration_msg(1.0));
  t.points().push_back(second);
  expect_rejected("larm", t, "time_from_start");
}

TEST_F(HalServiceTest, RejectsEmptyTrajectories) {
  trajectory_msgs::msg::JointTrajectory empty;
  empty.joint_names({"LARM_JOINT0"});
  expect_rejected("larm", empty, "point");
}

TEST_F(HalServiceTest, RejectsMismatchedArrayLengths) {
  expect_rejected("larm", one_point({"LARM_JOINT0", "LARM_JOINT1"}, {0.1}, 1.0), "position");
}

TEST_F(HalServiceTest, ReportsAReplacedTrajectoryAsPreempted) {
  // Straight on the topics, so that the second trajectory follows the first at once.
  common::Writer<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType> writer(
      *node_, "rt/nextage/larm/joint_trajectory", "command");
  std::mutex mutex;
  std::vector<nuno_msgs::msg::TrajectoryStatus> statuses;
  common::Reader<nuno_msgs::msg::TrajectoryStatus, nuno_msgs::msg::TrajectoryStatusPubSubType> reader(
      *node_, "rt/nextage/larm/trajectory_status", "command", [&](const nuno_msgs::msg::TrajectoryStatus& msg) {
        std::lock_guard lock(mutex);
        statuses.push_back(msg);
      });
  ASSERT_TRUE(eventually([&] { return writer.matched_readers() > 0 && reader.matched_writers() > 0; }));
  client_->sleep(100ms);
  // The first lasts a robot minute: the fast clock runs tens of times real time, and on a
  // loaded machine a 2 s one could end before the second arrived (seen in CI: SUCCEEDED).
  auto first = one_point({"LARM_JOINT0"}, {0.4}, 60.0);
  first.header().stamp(common::to_time_msg(1.0));
  auto second = one_point({"LARM_JOINT0"}, {0.2}, 2.0);
  second.header().stamp(common::to_time_msg(2.0));
  writer.write(first);
  writer.write(second);
  const auto final_status_of = [&](double stamp_s) -> int {
    std::lock_guard lock(mutex);
    for (const auto& s : statuses)
      if (common::to_seconds(s.trajectory_stamp()) == stamp_s && s.status() >= nuno_msgs::msg::TrajectoryStatus_Constants::SUCCEEDED)
        return s.status();
    return -1;
  };
  eventually([&] { return final_status_of(1.0) >= 0 && final_status_of(2.0) >= 0; }, 10s);
  EXPECT_EQ(final_status_of(1.0), nuno_msgs::msg::TrajectoryStatus_Constants::PREEMPTED);
  EXPECT_EQ(final_status_of(2.0), nuno_msgs::msg::TrajectoryStatus_Constants::SUCCEEDED);
  // The newest joint_states sample may predate SUCCEEDED (best effort, and on a loaded machine
  // the fast clock runs far ahead of it): where the arm ends is what counts.
  EXPECT_TRUE(eventually([&] { return std::fabs(position_of("LARM_JOINT0") - 0.2) < 0.02; }, 2s))
      << "LARM_JOINT0 at " << position_of("LARM_JOINT0");
}

TEST_F(HalServiceTest, ClosesAndOpensAGripper) {
  auto closed = client_->gripper("lhand", true, 10s);
  EXPECT_TRUE(closed.ok) << closed.outcome << " " << closed.reason;
  auto opened = client_->gripper("lhand", false, 10s);
  EXPECT_TRUE(opened.ok) << opened.outcome << " " << opened.reason;
}

TEST_F(HalServiceTest, RejectsUnknownGripperActions) {
  // Straight on the topic: RobotClient only sends valid actions.
  common::Writer<nuno_msgs::msg::GripperCommand, nuno_msgs::msg::GripperCommandPubSubType> writer(
      *node_, "rt/nextage/lhand/gripper/command", "command");
  const auto before = client_->gripper_state("lhand");
  ASSERT_TRUE(before);
  nuno_msgs::msg::GripperCommand bad;
  bad.action(7);
  ASSERT_TRUE(eventually([&] { return writer.matched_readers() > 0; }))
      << "nuno-hal does not read rt/nextage/lhand/gripper/command";
  writer.write(bad);
  ASSERT_TRUE(eventually([&] { return client_->gripper_state("lhand")->rejected_commands() > before->rejected_commands(); }, 2s))
      << "the bad gripper command was not reported as rejected";
  const auto state = client_->gripper_state("lhand");
  EXPECT_NE(state->last_rejection().find("unknown gripper action"), std::string::npos) << state->last_rejection();
}

TEST_F(HalServiceTest, RefusesCommandsWhileInactiveAndAcceptsThemAgainWhenActive) {
  ASSERT_TRUE(client_->set_active(false, 10s).ok);
  const auto refused = client_->move("larm", {"LARM_JOINT0"}, {0.2}, 1.0, 10s);
  EXPECT_EQ(refused.outcome, "REJECTED");
  EXPECT_NE(refused.reason.find("inactive"), std::string::npos) << refused.reason;
  const auto gripper = client_->gripper("rhand", true, 5s);
  EXPECT_EQ(gripper.outcome, "REJECTED") << gripper.reason;
  ASSERT_TRUE(client_->set_active(true, 10s).ok);
  EXPECT_TRUE(client_->move("larm", {"LARM_JOINT0"}, {0.2}, 1.0, 10s).ok);
}

TEST_F(HalServiceTest, EmergencyStopHoldsAMovingArmAndRefusesActivationUntilReleased) {
  namespace TS = nuno_msgs::msg::TrajectoryStatus_Constants;
  namespace HS = nuno_msgs::msg::HalState_Constants;
  common::Writer<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType> writer(
      *node_, "rt/nextage/larm/joint_trajectory", "command");
  std::mutex mutex;
  int final_status = -1;
  common::Reader<nuno_msgs::msg::TrajectoryStatus, nuno_msgs::msg::TrajectoryStatusPubSubType> reader(
      *node_, "rt/nextage/larm/trajectory_status", "command", [&](const nuno_msgs::msg::TrajectoryStatus& msg) {
        std::lock_guard lock(mutex);
        if (common::to_seconds(msg.trajectory_stamp()) == 30.0 && msg.status() >= TS::SUCCEEDED) final_status = msg.status();
      });
  ASSERT_TRUE(eventually([&] { return writer.matched_readers() > 0 && reader.matched_writers() > 0; }));
  // Slow in robot time: 0.5 rad in 60 s, stopped part-way.
  const double start = position_of("LARM_JOINT0");
  auto slow = one_point({"LARM_JOINT0"}, {start + 0.5}, 60.0);
  slow.header().stamp(common::to_time_msg(30.0));
  writer.write(slow);
  ASSERT_TRUE(eventually([&] { return position_of("LARM_JOINT0") > start + 0.01; }, 10s)) << "the arm did not move";

  const auto engaged = client_->set_emergency_stop(true, 10s);
  ASSERT_TRUE(engaged.ok) << engaged.reason;
  client_->sleep(200ms);
  const double held = position_of("LARM_JOINT0");
  EXPECT_LT(held, start + 0.45) << "the trajectory ran to its end";
  client_->sleep(500ms);
  EXPECT_NEAR(position_of("LARM_JOINT0"), held, 2e-3) << "the arm went on moving after the emergency stop";
  EXPECT_TRUE(eventually([&] {
    std::lock_guard lock(mutex);
    return final_status == TS::ABORTED;
  }, 5s)) << "the stopped trajectory was not reported ABORTED";
  ASSERT_TRUE(client_->hal_state());
  EXPECT_TRUE(client_->hal_state()->emergency_stop());
  EXPECT_EQ(client_->hal_state()->lifecycle_state(), HS::INACTIVE);
  EXPECT_EQ(client_->move("rarm", {"RARM_JOINT0"}, {-0.1}, 1.0, 10s).outcome, "REJECTED");
  const auto refused = client_->set_active(true, 5s);
  EXPECT_FALSE(refused.ok);
  EXPECT_NE(refused.reason.find("emergency stop"), std::string::npos) << refused.reason;
  // Straight on the topic too: the HAL itself refuses to activate while the stop is engaged.
  common::Writer<nuno_msgs::msg::HalCommand, nuno_msgs::msg::HalCommandPubSubType> hal_writer(
      *node_, "rt/nextage/hal/command", "command");
  ASSERT_TRUE(eventually([&] { return hal_writer.matched_readers() > 0; }));
  nuno_msgs::msg::HalCommand activate;
  activate.command(nuno_msgs::msg::HalCommand_Constants::ACTIVATE);
  hal_writer.write(activate);
  client_->sleep(300ms);
  EXPECT_EQ(client_->hal_state()->lifecycle_state(), HS::INACTIVE);

  const auto released = client_->set_emergency_stop(false, 10s);
  ASSERT_TRUE(released.ok) << released.reason;
  EXPECT_EQ(client_->hal_state()->lifecycle_state(), HS::INACTIVE) << "releasing the stop must not activate";
  ASSERT_TRUE(client_->set_active(true, 10s).ok);
  EXPECT_TRUE(client_->move("larm", {"LARM_JOINT0"}, {start}, 0.0, 20s).ok);
}

// On its own nuno-hal with the realtime clock: a client's trajectory must still be running
// when the dead client's lease runs out, which the fast clock would not wait for.
TEST(HalServiceFaults, ATrajectoryWhoseClientDiesMidWayIsStoppedAndTheArmHolds) {
  namespace TS = nuno_msgs::msg::TrajectoryStatus_Constants;
  const std::uint32_t domain = testing::test_domain(18);
  const std::map<std::string, std::string> env{{"ROS_DOMAIN_ID", std::to_string(domain)}};
  testing::ChildProcess hal(kHalBinary,
                            {"--config", testing::write_temp_file("faults-hal.conf",
                                                                  "[hal]\ndriver = sim\ncamera_rate_hz = 0\n"
                                                                  "realtime_priority = 0\n[sim]\nclock = realtime\n"
                                                                  "realtime_priority = 0\n")
                                             .string()},
                            env);
  common::DdsNode node("hal-faults-test", domain);
  RobotClient watcher(node, "nextage");
  ASSERT_EQ(watcher.connect(30s), "") << hal.stderr_text();
  std::mutex mutex;
  std::string aborted_reason;
  common::Reader<nuno_msgs::msg::TrajectoryStatus, nuno_msgs::msg::TrajectoryStatusPubSubType> reader(
      node, "rt/nextage/larm/trajectory_status", "command", [&](const nuno_msgs::msg::TrajectoryStatus& msg) {
        std::lock_guard lock(mutex);
        if (msg.status() == TS::ABORTED) aborted_reason = msg.reason();
      });
  auto larm0 = [&] {
    const auto state = watcher.joint_state();
    for (std::size_t i = 0; i < state->name().size(); ++i)
      if (state->name()[i] == "LARM_JOINT0") return state->position()[i];
    return std::numeric_limits<double>::quiet_NaN();
  };
  // A client in its own process: 0.4 rad in 60 s, killed with SIGKILL part-way.
  const double start = larm0();
  testing::ChildProcess client(kNuno,
                               {"robot", "move", "larm", "LARM_JOINT0=" + std::to_string(start + 0.4), "--duration",
                                "60", "--timeout", "120"},
                               env);
  ASSERT_TRUE(eventually([&] { return larm0() > start + 0.002; }, 20s)) << "the arm did not move: " << client.stderr_text();
  ASSERT_EQ(kill(client.pid(), SIGKILL), 0);
  // Its participant's 5 s lease runs out; the HAL stops the trajectory and holds.
  ASSERT_TRUE(eventually([&] {
    std::lock_guard lock(mutex);
    return !aborted_reason.empty();
  }, 15s)) << "the dead client's trajectory was not stopped:\n" << hal.stderr_text();
  EXPECT_NE(aborted_reason.find("vanished"), std::string::npos) << aborted_reason;
  watcher.sleep(300ms);
  const double held = larm0();
  EXPECT_LT(held, start + 0.2) << "the trajectory ran on";
  watcher.sleep(1000ms);
  EXPECT_NEAR(larm0(), held, 2e-3) << "the arm went on after its client died";
  EXPECT_TRUE(watcher.move("larm", {"LARM_JOINT0"}, {start}, 0.0, 20s).ok) << "the group takes new trajectories";
}

TEST_F(HalServiceTest, CameraImagesHaveTheirSizeAndShowTheArmMoving) {
  const std::string camera = "head_camera";
  auto before = client_->wait_for_image(camera, client_->image_count(camera), 10s);
  ASSERT_TRUE(before);
  EXPECT_EQ(before->encoding(), "rgb8");
  EXPECT_EQ(before->width(), 640u);
  EXPECT_EQ(before->height(), 480u);
  EXPECT_EQ(before->step(), 3u * 640u);
  EXPECT_EQ(before->data().size(), std::size_t(before->step()) * before->height());
  ASSERT_TRUE(client_->move("larm", {"LARM_JOINT0", "LARM_JOINT1"}, {0.5, -0.8}, 1.0, 10s).ok);
  auto after = client_->wait_for_image(camera, client_->image_count(camera), 10s);
  ASSERT_TRUE(after);
  std::size_t changed = 0;
  for (std::size_t i = 0; i < after->data().size(); ++i)
    if (std::abs(int(after->data()[i]) - int(before->data()[i])) > 30) ++changed;
  EXPECT_GT(changed, 1000u) << "the arm moved but the image did not change";
}

TEST_F(HalServiceTest, PublishesTheCameraPoseOfTheImageItComesWith) {
  Latest<geometry_msgs::msg::PoseStamped, geometry_msgs::msg::PoseStampedPubSubType> latest(
      *node_, "rt/nextage/head_camera/pose", "sensor_data");
  ASSERT_TRUE(client_->move("head", {"HEAD_JOINT0", "HEAD_JOINT1"}, {0.3, 0.2}, 1.0, 10s).ok);
  client_->sleep(500ms);
  const auto pose = latest.get();
  ASSERT_TRUE(pose) << "no pose on rt/nextage/head_camera/pose";
  EXPECT_EQ(pose->header().frame_id(), "world");
  // Independently: forward kinematics of the URDF at the published joint positions.
  const auto state = client_->joint_state();
  const auto expected = hal::link_pose(client_->model(), "head_camera_optical_frame", state->position());
  EXPECT_NEAR(pose->pose().position().x(), expected.translation().x(), 2e-3);
  EXPECT_NEAR(pose->pose().position().y(), expected.translation().y(), 2e-3);
  EXPECT_NEAR(pose->pose().position().z(), expected.translation().z(), 2e-3);
  const Eigen::Quaterniond q_expected(expected.rotation());
  const Eigen::Quaterniond q(pose->pose().orientation().w(), pose->pose().orientation().x(),
                             pose->pose().orientation().y(), pose->pose().orientation().z());
  EXPECT_LT(q.angularDistance(q_expected), 5e-3);
}

TEST_F(HalServiceTest, CameraInfoIsLatchedAndDescribesThePinholeOfTheImages) {
  // Created long after nuno-hal published it: transient local delivers it anyway.
  Latest<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType> latest(
      *node_, "rt/nextage/head_camera/camera_info", "latched");
  ASSERT_TRUE(eventually([&] { return latest.get().has_value(); })) << "no camera_info";
  const auto info = latest.get();
  const auto* camera = client_->model().camera("head_camera");
  ASSERT_NE(camera, nullptr);
  EXPECT_EQ(info->width(), 640u);
  EXPECT_EQ(info->height(), 480u);
  EXPECT_EQ(info->header().frame_id(), camera->optical_frame);
  EXPECT_EQ(info->distortion_model(), "plumb_bob");
  const double fx = 0.5 * 640 / std::tan(0.5 * camera->horizontal_fov_rad);
  // K = [fx 0 cx; 0 fy cy; 0 0 1], P = [fx 0 cx 0; 0 fy cy 0; 0 0 1 0], row-major as ROS has them.
  EXPECT_NEAR(info->k()[0], fx, 1e-6);
  EXPECT_NEAR(info->k()[4], fx, 1e-6);
  EXPECT_DOUBLE_EQ(info->k()[2], 319.5);
  EXPECT_DOUBLE_EQ(info->k()[5], 239.5);
  EXPECT_DOUBLE_EQ(info->k()[8], 1.0);
  EXPECT_NEAR(info->p()[0], fx, 1e-6);
  EXPECT_DOUBLE_EQ(info->p()[2], 319.5);
  EXPECT_DOUBLE_EQ(info->p()[10], 1.0);
}

TEST_F(HalServiceTest, PublishesSimulationTimeOnTheClockAndStampsJointStatesWithIt) {
  std::mutex mutex;
  std::vector<double> clock_s;
  common::Reader<rosgraph_msgs::msg::Clock, rosgraph_msgs::msg::ClockPubSubType> reader(
      *node_, "rt/clock", "sensor_data", [&](const rosgraph_msgs::msg::Clock& msg) {
        std::lock_guard lock(mutex);
        clock_s.push_back(common::to_seconds(msg.clock()));
      });
  client_->sleep(500ms);
  std::lock_guard lock(mutex);
  ASSERT_GT(clock_s.size(), 10u);
  EXPECT_TRUE(std::is_sorted(clock_s.begin(), clock_s.end())) << "rt/clock went backwards";
  const double joint_states_s = common::to_seconds(client_->joint_state()->header().stamp());
  EXPECT_NEAR(joint_states_s, clock_s.back(), 1.0) << "joint_states are not stamped in simulation time";
}

TEST_F(HalServiceTest, SimControlResetsTheRobotToItsInitialPose) {
  ASSERT_TRUE(client_->move("rarm", {"RARM_JOINT0"}, {-0.5}, 1.0, 10s).ok);
  common::Writer<nuno_msgs::msg::SimControl, nuno_msgs::msg::SimControlPubSubType> writer(
      *node_, "rt/nextage/sim/control", "command");
  ASSERT_TRUE(eventually([&] { return writer.matched_readers() > 0; })) << "nuno-hal does not read rt/nextage/sim/control";
  nuno_msgs::msg::SimControl reset;
  reset.command(nuno_msgs::msg::SimControl_Constants::RESET_ROBOT);
  writer.write(reset);
  eventually([&] { return std::abs(position_of("RARM_JOINT0") - (-0.010472)) <= 1e-3; }, 3s);
  EXPECT_NEAR(position_of("RARM_JOINT0"), -0.010472, 1e-3);
}

TEST_F(HalServiceTest, SceneResetsArePublishedDoneOrRefusedWithTheirReasonAndTheRobotKeepsServing) {
  namespace SC = nuno_msgs::msg::SimControl_Constants;
  common::Writer<nuno_msgs::msg::SimControl, nuno_msgs::msg::SimControlPubSubType> writer(
      *node_, "rt/nextage/sim/control", "command");
  Latest<nuno_msgs::msg::ClothState, nuno_msgs::msg::ClothStatePubSubType> cloth(*node_, "rt/nextage/sim/cloth_state",
                                                                                "latest");
  ASSERT_TRUE(eventually([&] { return writer.matched_readers() > 0 && cloth.get(); }));
  const auto send = [&](const std::string& scene, std::uint32_t count) {
    nuno_msgs::msg::SimControl reset;
    reset.command(SC::RESET_SCENE);
    reset.scene(scene);
    reset.count(count);
    reset.seed(5);
    writer.write(reset);
  };
  const auto refused_with = [&](const std::string& words) {
    const std::uint32_t before = cloth.get()->scene_reset_failures();
    return eventually([&] { return cloth.get()->scene_reset_failures() > before; }) &&
           cloth.get()->scene_reset_error().find(words) != std::string::npos;
  };
  send("folded", 0);
  EXPECT_TRUE(refused_with("unknown scene 'folded'")) << cloth.get()->scene_reset_error();
  send("crumpled", 51);
  EXPECT_TRUE(refused_with("count 51 is above 50")) << cloth.get()->scene_reset_error();

  // A crumple takes about a second of computation per action; meanwhile the robot's own
  // topics go on: a gripper closes and reports it before the new scene is installed.
  const std::uint32_t resets = cloth.get()->scene_resets();
  send("crumpled", 5);
  client_->sleep(200ms);
  const auto closed = client_->gripper("rhand", true, 10s);
  EXPECT_TRUE(closed.ok) << closed.outcome << " " << closed.reason;
  EXPECT_EQ(cloth.get()->scene_resets(), resets) << "the crumple was done before the gripper closed: not a test of "
                                                    "concurrency any more (make it longer)";
  ASSERT_TRUE(eventually([&] { return cloth.get()->scene_resets() > resets; }, 60s));
  EXPECT_EQ(cloth.get()->scene(), "crumpled");
}

TEST_F(HalServiceTest, IgnoresUnknownLifecycleAndSimCommandsAndKeepsServing) {
  common::Writer<nuno_msgs::msg::HalCommand, nuno_msgs::msg::HalCommandPubSubType> hal_writer(
      *node_, "rt/nextage/hal/command", "command");
  common::Writer<nuno_msgs::msg::SimControl, nuno_msgs::msg::SimControlPubSubType> sim_writer(
      *node_, "rt/nextage/sim/control", "command");
  ASSERT_TRUE(eventually([&] { return hal_writer.matched_readers() > 0 && sim_writer.matched_readers() > 0; }));
  nuno_msgs::msg::HalCommand bad_lifecycle;
  bad_lifecycle.command(42);
  hal_writer.write(bad_lifecycle);
  nuno_msgs::msg::SimControl bad_sim;
  bad_sim.command(99);
  sim_writer.write(bad_sim);
  client_->sleep(300ms);
  ASSERT_TRUE(client_->hal_state());
  EXPECT_EQ(client_->hal_state()->lifecycle_state(), nuno_msgs::msg::HalState_Constants::ACTIVE);
  EXPECT_TRUE(client_->move("larm", {"LARM_JOINT0"}, {0.2}, 1.0, 10s).ok) << "nuno-hal stopped serving";
  // Logged once per topic per 10 s: the emergency-stop and scene-reset tests may have logged a
  // refusal on these topics just before, and then this one is counted without a line.
  EXPECT_NE(hal_->stderr_text().find("refused a message on rt/nextage/hal/command: "), std::string::npos)
      << hal_->stderr_text();
  // Counted, per topic, on rt/diagnostics (ROS 2's /diagnostics) within its 1 s period.
  std::mutex mutex;
  std::map<std::string, std::string> values;
  std::string name, hardware_id;
  common::Reader<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType> diagnostics(
      *node_, "rt/diagnostics", "command", [&](const diagnostic_msgs::msg::DiagnosticArray& msg) {
        std::lock_guard lock(mutex);
        for (const auto& status : msg.status()) {
          name = status.name();
          hardware_id = status.hardware_id();
          for (const auto& kv : status.values()) values[kv.key()] = kv.value();
        }
      });
  const auto count = [&](const std::string& key) {
    std::lock_guard lock(mutex);
    return values.count(key) ? std::stoull(values[key]) : 0ull;
  };
  EXPECT_TRUE(eventually([&] { return count("refused on rt/nextage/hal/command") >= 1; }, 5s));
  EXPECT_GE(count("refused on rt/nextage/sim/control"), 1u);
  EXPECT_GE(count("refused messages"), 2u);
  std::lock_guard lock(mutex);
  EXPECT_EQ(name, "nuno-hal");
  EXPECT_EQ(hardware_id, "nextage");
}

TEST_F(HalServiceTest, AFloodOfBadTrajectoriesIsAnsweredCountedAndLoggedOnce) {
  // 200 trajectories with mismatched arrays: each refused on trajectory_status, one log line.
  const auto log_before = hal_->stderr_text();
  std::size_t refused = 0;
  for (int i = 0; i < 200; ++i) {
    const CommandResult result = client_->execute("rarm", one_point({"RARM_JOINT0", "RARM_JOINT1"}, {0.1}, 1.0), 10s);
    refused += result.outcome == "REJECTED";
  }
  EXPECT_EQ(refused, 200u);
  const std::string log = hal_->stderr_text().substr(log_before.size());
  const std::string line = "refused a message on rt/nextage/rarm/joint_trajectory";
  std::size_t lines = 0;
  for (auto at = log.find(line); at != std::string::npos; at = log.find(line, at + 1)) ++lines;
  EXPECT_LE(lines, 2u) << log;
  EXPECT_TRUE(client_->move("rarm", {"RARM_JOINT0"}, {-0.1}, 1.0, 10s).ok) << "nuno-hal stopped serving";
}

// A publishing loop that stops turning — a driver call that does not return: the fake driver
// hangs one joint-state read for 8 s from 1 s after start — makes nuno-hal say it is
// unhealthy (so that under systemd or `nuno up` the withheld watchdog pings restart it), and
// healthy again once the loop turns; it then stops cleanly.
TEST(HalServiceHealth, AStalledJointStatesLoopIsUnhealthyUntilItTurnsAgain) {
  const auto config = testing::write_temp_file(
      "hal-stall.conf",
      "[hal]\nrobot = nextage\ndriver = fake\njoint_states_rate_hz = 200\n"
      "[fake]\nstall_joint_states_at_s = 1\nstall_joint_states_for_s = 8\n");
  testing::ChildProcess hal(kHalBinary, {"--config", config.string()},
                            {{"ROS_DOMAIN_ID", std::to_string(testing::test_domain(24))}});
  const auto said = [&](const std::string& line) { return hal.stderr_text().find(line) != std::string::npos; };
  ASSERT_TRUE(eventually([&] { return said("unhealthy: the joint_states loop has not turned for"); }, 15s))
      << hal.stderr_text();
  EXPECT_FALSE(said("healthy again")) << "the read still hangs";
  ASSERT_TRUE(eventually([&] { return said("healthy again"); }, 15s)) << hal.stderr_text();
  // Unhealthy for about 3 s, checked every 500 ms with a text that counts the seconds: said
  // once (then every 5 s), not at every check.
  const std::string text = hal.stderr_text();
  std::size_t unhealthy_lines = 0;
  for (auto at = text.find("unhealthy: "); at != std::string::npos; at = text.find("unhealthy: ", at + 1))
    ++unhealthy_lines;
  EXPECT_EQ(unhealthy_lines, 1u) << text;
  EXPECT_EQ(hal.stop(), 0) << hal.stderr_text();
}

// An emergency stop outlives a restart of nuno-hal (systemd's or nuno up's StateDirectory=):
// engaged with `nuno robot estop`, whose process — and latched sample — is gone by then, it is
// still engaged after the restart, the driver inactive, until `nuno robot estop --release`.
TEST(HalServiceEmergencyStop, OutlivesARestartUntilReleased) {
  const auto state_dir = std::filesystem::temp_directory_path() / ("nuno-estop-test-" + std::to_string(getpid()));
  std::filesystem::remove_all(state_dir);
  std::filesystem::create_directories(state_dir);
  const auto config = testing::write_temp_file("hal-estop.conf", "[hal]\nrobot = nextage\ndriver = fake\n");
  const std::map<std::string, std::string> env{{"ROS_DOMAIN_ID", std::to_string(testing::test_domain(25))},
                                               {"STATE_DIRECTORY", state_dir.string()}};
  const auto nuno = [&](const std::vector<std::string>& args) { return testing::run(kNuno, args, env, 60s); };
  const auto file = state_dir / "emergency_stop";
  {
    testing::ChildProcess hal(kHalBinary, {"--config", config.string()}, env);
    const auto engaged = nuno({"robot", "estop", "--timeout", "20"});
    ASSERT_EQ(engaged.exit_code, 0) << engaged.out << engaged.err << hal.stderr_text();
    EXPECT_TRUE(std::filesystem::exists(file));
    EXPECT_EQ(hal.stop(), 0) << hal.stderr_text();
  }
  testing::ChildProcess hal(kHalBinary, {"--config", config.string()}, env);
  const auto after = nuno({"robot", "state", "--timeout", "20"});
  EXPECT_NE(after.out.find("(inactive)"), std::string::npos) << after.out << after.err;
  EXPECT_NE(after.out.find("EMERGENCY STOP ENGAGED"), std::string::npos) << after.out << after.err;
  EXPECT_NE(hal.stderr_text().find("EMERGENCY STOP still engaged from before this start"), std::string::npos)
      << hal.stderr_text();
  const auto refused = nuno({"robot", "activate", "--timeout", "20"});
  EXPECT_NE(refused.exit_code, 0) << refused.out << refused.err;
  const auto released = nuno({"robot", "estop", "--release", "--timeout", "20"});
  EXPECT_EQ(released.exit_code, 0) << released.out << released.err;
  EXPECT_FALSE(std::filesystem::exists(file));
  EXPECT_EQ(nuno({"robot", "activate", "--timeout", "20"}).exit_code, 0);
  EXPECT_EQ(hal.stop(), 0) << hal.stderr_text();
  std::filesystem::remove_all(state_dir);
}

TEST(HalServiceConfig, ExitsWithAClearErrorOnAnUnknownKey) {
  const auto config = testing::write_temp_file("bad.conf", "[hal]\ndriver = sim\njoint_state_rate = 5\n");
  const auto result = testing::run(kHalBinary, {"--config", config.string()}, {}, 30s);
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.err.find("joint_state_rate"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find(":3"), std::string::npos) << "the error should name the line: " << result.err;
}

TEST(HalServiceConfig, TheUnitsInstanceIsTheRobotAndAConfigNamingAnotherIsRefused) {
  // nuno-hal@sim1 runs `nuno-hal --config .../hal.conf --robot sim1`.
  const auto copied = testing::write_temp_file("copied.conf", "[hal]\nrobot = nextage\ndriver = fake\n");
  const auto refused = testing::run(kHalBinary, {"--config", copied.string(), "--robot", "sim1", "--check-config"}, {}, 30s);
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find(":2: key 'robot': 'nextage', but this service runs for robot 'sim1'"), std::string::npos)
      << refused.err;
  const auto unnamed = testing::write_temp_file("unnamed.conf", "[hal]\ndriver = fake\n");
  const auto checked = testing::run(kHalBinary, {"--config", unnamed.string(), "--robot", "sim1", "--check-config"}, {}, 30s);
  EXPECT_EQ(checked.exit_code, 0) << checked.err;
  EXPECT_NE((checked.out + checked.err).find("robot=sim1"), std::string::npos) << checked.out << checked.err;
}

TEST(HalServiceConfig, ExitsWithAClearErrorOnABadValue) {
  const auto config = testing::write_temp_file("bad.conf", "[hal]\ndriver = sim\njoint_states_rate_hz = 5000\n");
  const auto result = testing::run(kHalBinary, {"--config", config.string()}, {}, 30s);
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.err.find("joint_states_rate_hz"), std::string::npos) << result.err;
}

TEST(HalServiceConfig, ExitsWithAClearErrorOnAnUnknownDriver) {
  const auto config = testing::write_temp_file("bad.conf", "[hal]\ndriver = simulator\n");
  const auto result = testing::run(kHalBinary, {"--config", config.string()}, {}, 30s);
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.err.find("simulator"), std::string::npos) << result.err;
}

TEST(HalServiceConfig, ExitsWithAClearErrorOnABrokenUrdf) {
  const auto urdf = testing::write_temp_file("broken.urdf", "<robot name='x'><link name='a'></robot>");
  const auto config = testing::write_temp_file("bad.conf", "[hal]\ndriver = sim\nurdf = " + urdf.string() + "\n");
  const auto result = testing::run(kHalBinary, {"--config", config.string()}, {}, 30s);
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.err.find("broken.urdf"), std::string::npos) << result.err;
}

TEST(HalServiceConfig, ExitsWithAClearErrorOnAMissingConfigFile) {
  const auto result = testing::run(kHalBinary, {"--config", "/nonexistent/hal.conf"}, {}, 30s);
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.err.find("/nonexistent/hal.conf"), std::string::npos) << result.err;
}

}  // namespace
}  // namespace nuno
