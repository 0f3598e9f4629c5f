// What the nextage-ros1 driver does when the robot goes away or its servos go off, against
// the robot emulator on a rosmaster started here: it goes inactive with a fault that says
// why, refuses commands, and when the robot is back it clears the fault by itself and can
// be activated again. A frozen robot (SIGSTOP), a restarted robot, a restarted master.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <functional>
#include <thread>

#include "child_process.hpp"
#include "nuno/hal/registry.hpp"
#include "nuno/nextage_ros1/driver.hpp"

namespace nuno::nextage_ros1 {
namespace {

using ::testing::HasSubstr;
using std::chrono::milliseconds;
using std::chrono::seconds;

bool wait_for(const std::function<bool()>& done, milliseconds timeout = milliseconds(20000)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(milliseconds(20));
  }
  return done();
}

class RobotFaults : public ::testing::Test {
 protected:
  static inline const std::uint16_t port_ = testing::free_loopback_port();
  static inline const std::string master_uri_ = "http://127.0.0.1:" + std::to_string(port_);

  void SetUp() override {
    start_master();
    start_robot();
    model_ = hal::RobotModel::from_urdf_file(NUNO_URDF_PATH);
    hal::DriverRegistry registry;
    register_nextage_ros1_driver(registry);
    hal::DriverConfig config;
    config.entries = {{"master_uri", {master_uri_, "test"}}};
    driver_ = registry.create("nextage-ros1", model_, config);
    const auto configured = driver_->configure();
    ASSERT_TRUE(configured.ok) << configured.reason;
    const auto activated = driver_->activate();
    ASSERT_TRUE(activated.ok) << activated.reason;
  }
  void TearDown() override {
    if (driver_) driver_->shutdown();
    if (robot_) (void)kill(robot_->pid(), SIGCONT);
  }

  void start_master() {
    const std::map<std::string, std::string> env = {
        {"ROS_LOG_DIR", (std::filesystem::temp_directory_path() / "nuno-robot-faults-ros").string()}};
    master_.emplace("/usr/bin/rosmaster", std::vector<std::string>{"--core", "-p", std::to_string(port_)}, env);
  }
  void start_robot() {
    robot_.emplace(std::string(NUNO_BIN_DIR) + "/nuno-nextage-emulator",
                   std::vector<std::string>{"--robot", "fake", "--master-uri", master_uri_, "--urdf", NUNO_URDF_PATH});
  }

  // A head trajectory that the robot must carry out: commands work again.
  void expect_commands_work(std::uint64_t id) {
    hal::TrajectoryRequest r;
    r.joint_names = {"HEAD_JOINT0"};
    r.points.push_back({{0.1 * static_cast<double>(id % 5)}, {}, {}, {}, 0.5});
    const auto sent = driver_->execute_trajectory("head", r, id);
    ASSERT_TRUE(sent.ok) << sent.reason;
    EXPECT_TRUE(wait_for([&] { return driver_->trajectory_progress("head").phase == hal::TrajectoryPhase::Succeeded; }))
        << driver_->trajectory_progress("head").reason;
  }

  hal::TrajectoryRequest long_larm() const {
    hal::TrajectoryRequest r;
    r.joint_names = {"LARM_JOINT1"};
    r.points.push_back({{-0.8}, {}, {}, {}, 6.0});
    return r;
  }

  std::optional<testing::ChildProcess> master_;
  std::optional<testing::ChildProcess> robot_;
  std::shared_ptr<const hal::RobotModel> model_;
  std::unique_ptr<hal::Driver> driver_;
};

TEST_F(RobotFaults, AFrozenRobotPutsTheDriverInactiveAndItRecoversByItself) {
  ASSERT_TRUE(driver_->execute_trajectory("larm", long_larm(), 1).ok);
  ASSERT_EQ(kill(robot_->pid(), SIGSTOP), 0);  // the robot goes silent mid-trajectory
  ASSERT_TRUE(wait_for([&] { return driver_->state() == hal::LifecycleState::Inactive; }));
  EXPECT_THAT(driver_->fault(), AllOf(HasSubstr("no joint_states"), HasSubstr("nuno robot activate")));
  EXPECT_EQ(driver_->trajectory_progress("larm").phase, hal::TrajectoryPhase::Aborted);
  const auto refused = driver_->activate();
  EXPECT_FALSE(refused.ok);
  EXPECT_THAT(refused.reason, HasSubstr("no joint_states"));

  ASSERT_EQ(kill(robot_->pid(), SIGCONT), 0);
  ASSERT_TRUE(wait_for([&] { return driver_->fault().empty(); })) << driver_->fault();
  EXPECT_EQ(driver_->state(), hal::LifecycleState::Inactive) << "a cleared fault does not activate by itself";
  ASSERT_TRUE(driver_->activate().ok);
  expect_commands_work(2);
}

TEST_F(RobotFaults, ServosOffPutTheDriverInactiveUntilTheyAreOnAgain) {
  ASSERT_EQ(kill(robot_->pid(), SIGUSR1), 0);  // servo off at the robot
  ASSERT_TRUE(wait_for([&] { return driver_->state() == hal::LifecycleState::Inactive; }));
  EXPECT_THAT(driver_->fault(), AllOf(HasSubstr("servos are off"), HasSubstr("15 of 15")));
  hal::JointStateSample s;
  EXPECT_TRUE(driver_->read_joint_states(s).ok) << "the state stays readable with the servos off";
  hal::TrajectoryRequest head;
  head.joint_names = {"HEAD_JOINT0"};
  head.points.push_back({{0.2}, {}, {}, {}, 1.0});
  const auto refused = driver_->execute_trajectory("head", head, 3);
  EXPECT_FALSE(refused.ok);
  EXPECT_THAT(refused.reason, HasSubstr("inactive"));

  ASSERT_EQ(kill(robot_->pid(), SIGUSR2), 0);
  ASSERT_TRUE(wait_for([&] { return driver_->fault().empty(); })) << driver_->fault();
  ASSERT_TRUE(driver_->activate().ok);
  expect_commands_work(4);
}

TEST_F(RobotFaults, ARestartedRobotIsFoundAgain) {
  robot_.reset();  // the bridge stops (SIGTERM)
  ASSERT_TRUE(wait_for([&] { return !driver_->fault().empty(); }));
  EXPECT_EQ(driver_->state(), hal::LifecycleState::Inactive);
  start_robot();
  ASSERT_TRUE(wait_for([&] { return driver_->fault().empty(); })) << driver_->fault();
  ASSERT_TRUE(driver_->activate().ok);
  expect_commands_work(5);
}

TEST_F(RobotFaults, ARestartedMasterIsRegisteredWithAgain) {
  robot_.reset();
  master_.reset();
  ASSERT_TRUE(wait_for([&] { return driver_->state() == hal::LifecycleState::Inactive && !driver_->fault().empty(); }));
  start_master();
  start_robot();
  ASSERT_TRUE(wait_for([&] { return driver_->fault().empty(); }, milliseconds(30000))) << driver_->fault();
  ASSERT_TRUE(driver_->activate().ok);
  expect_commands_work(6);
}

}  // namespace
}  // namespace nuno::nextage_ros1
