// The Driver base (lifecycle, permission checks), the registry and the fake driver's
// own promises. The behaviour every driver shares is in tests/hal_contract.

#include "nuno/hal/driver.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "nuno/hal/fake_driver.hpp"
#include "nuno/hal/registry.hpp"

namespace nuno::hal {
namespace {

using ::testing::HasSubstr;

class FakeDriverTest : public ::testing::Test {
 protected:
  std::shared_ptr<const RobotModel> model_ = RobotModel::from_urdf_file(NUNO_URDF_PATH);
  std::unique_ptr<Driver> driver_ = make_fake_driver(model_, {});

  TrajectoryRequest head_request(double to_rad, double at_s) const {
    TrajectoryRequest r;
    r.joint_names = {"HEAD_JOINT0"};
    r.points.push_back({{to_rad}, {}, {}, {}, at_s});
    return r;
  }
};

TEST_F(FakeDriverTest, WalksTheLifecycle) {
  EXPECT_EQ(driver_->name(), "fake");
  EXPECT_EQ(driver_->state(), LifecycleState::Unconfigured);
  EXPECT_TRUE(driver_->configure().ok);
  EXPECT_EQ(driver_->state(), LifecycleState::Inactive);
  EXPECT_TRUE(driver_->activate().ok);
  EXPECT_EQ(driver_->state(), LifecycleState::Active);
  EXPECT_TRUE(driver_->deactivate().ok);
  EXPECT_EQ(driver_->state(), LifecycleState::Inactive);
  EXPECT_TRUE(driver_->cleanup().ok);
  EXPECT_EQ(driver_->state(), LifecycleState::Unconfigured);
  EXPECT_TRUE(driver_->configure().ok);
  driver_->shutdown();
  EXPECT_EQ(driver_->state(), LifecycleState::Finalized);
  driver_->shutdown();  // idempotent
  EXPECT_EQ(driver_->state(), LifecycleState::Finalized);
}

TEST_F(FakeDriverTest, RefusesInvalidTransitionsNamingStateAndNextStep) {
  Status s = driver_->activate();
  EXPECT_FALSE(s.ok);
  EXPECT_THAT(s.reason, HasSubstr("driver is unconfigured"));
  EXPECT_THAT(s.reason, HasSubstr("configure it first"));
  EXPECT_FALSE(driver_->deactivate().ok);
  EXPECT_FALSE(driver_->cleanup().ok);
  ASSERT_TRUE(driver_->configure().ok);
  s = driver_->configure();
  EXPECT_FALSE(s.ok);
  EXPECT_THAT(s.reason, HasSubstr("driver is inactive"));
  ASSERT_TRUE(driver_->activate().ok);
  s = driver_->cleanup();
  EXPECT_FALSE(s.ok);
  EXPECT_THAT(s.reason, HasSubstr("deactivate it first"));
  driver_->shutdown();
  s = driver_->configure();
  EXPECT_FALSE(s.ok);
  EXPECT_THAT(s.reason, HasSubstr("finalized"));
}

TEST_F(FakeDriverTest, RefusesCommandsUnlessActive) {
  ASSERT_TRUE(driver_->configure().ok);
  const Status s = driver_->execute_trajectory("larm", head_request(0.1, 1.0), 1);
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.reason, "larm: driver is inactive; activate it first (nuno robot activate)");
  EXPECT_THAT(driver_->command_gripper("lhand", GripperAction::Close).reason, HasSubstr("lhand: driver is inactive"));
}

TEST_F(FakeDriverTest, ShutdownOfAnActiveDriverWithATrajectoryRunningFinalizesIt) {
  ASSERT_TRUE(driver_->configure().ok);
  ASSERT_TRUE(driver_->activate().ok);
  ASSERT_TRUE(driver_->execute_trajectory("head", head_request(0.5, 100.0), 3).ok);
  driver_->shutdown();
  EXPECT_EQ(driver_->state(), LifecycleState::Finalized);
}

TEST_F(FakeDriverTest, JointsFollowTheTrajectorySampleExactly) {
  ASSERT_TRUE(driver_->configure().ok);
  ASSERT_TRUE(driver_->activate().ok);
  ASSERT_TRUE(driver_->execute_trajectory("head", head_request(0.5, 0.3), 7).ok);
  JointStateSample state;
  // midway the joint is strictly between start and goal, and never outside
  for (;;) {
    ASSERT_TRUE(driver_->read_joint_states(state).ok);
    EXPECT_GE(state.position_rad[1], 0.0);
    EXPECT_LE(state.position_rad[1], 0.5 + 1e-12);
    if (driver_->trajectory_progress("head").phase == TrajectoryPhase::Succeeded) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(driver_->read_joint_states(state).ok);
  EXPECT_DOUBLE_EQ(state.position_rad[1], 0.5);
  EXPECT_EQ(state.velocity_rad_s[1], 0.0);
  const TrajectoryProgress p = driver_->trajectory_progress("head");
  EXPECT_EQ(p.trajectory_id, 7u);
  EXPECT_EQ(p.progress, 1.0);
}

TEST_F(FakeDriverTest, ReadsInitialPoseAfterConfigure) {
  ASSERT_TRUE(driver_->configure().ok);
  JointStateSample state;
  ASSERT_TRUE(driver_->read_joint_states(state).ok);
  EXPECT_EQ(state.position_rad, model_->initial_positions_rad());
  EXPECT_EQ(state.effort_nm.size(), 15u);
}

// Readers, commanders and lifecycle calls from several threads at once: no crash, no
// deadlock, and every call gets an answer (run under -fsanitize=thread to check races).
TEST_F(FakeDriverTest, IsSafeToCallFromManyThreads) {
  ASSERT_TRUE(driver_->configure().ok);
  ASSERT_TRUE(driver_->activate().ok);
  std::atomic<bool> stop{false};
  std::atomic<int> reads{0};
  std::vector<std::thread> threads;
  threads.emplace_back([&] {
    JointStateSample s;
    GripperStateSample g;
    CameraImage image;
    while (!stop) {
      (void)driver_->read_joint_states(s);
      (void)driver_->read_gripper("rhand", g);
      (void)driver_->trajectory_progress("head");
      if (reads++ % 50 == 0) (void)driver_->capture_image("head_camera", image);
    }
  });
  threads.emplace_back([&] {
    for (std::uint64_t id = 1; !stop; ++id) {
      (void)driver_->execute_trajectory("head", head_request(0.01 * static_cast<double>(id % 20), 0.05), id);
      (void)driver_->command_gripper("rhand", id % 2 ? GripperAction::Close : GripperAction::Open);
    }
  });
  for (int i = 0; i < 50; ++i) {
    (void)driver_->deactivate();
    (void)driver_->activate();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  stop = true;
  for (auto& t : threads) t.join();
  EXPECT_GT(reads.load(), 0);
  EXPECT_EQ(driver_->state(), LifecycleState::Active);
}

TEST(FakeDriverConfig, RefusesAnUnknownKeyOrABadStallNamingItsSource) {
  const auto model = RobotModel::from_urdf_file(NUNO_URDF_PATH);
  DriverConfig config;
  config.entries.push_back({"rate_hz", {"100", "deploy/config/hal-fake.conf:7"}});
  try {
    make_fake_driver(model, config);
    FAIL();
  } catch (const DriverConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("deploy/config/hal-fake.conf:7"));
    EXPECT_THAT(e.what(), HasSubstr("'rate_hz'"));
  }
  DriverConfig stall;
  stall.entries.push_back({"stall_joint_states_for_s", {"soon", "hal.conf:9"}});
  try {
    make_fake_driver(model, stall);
    FAIL();
  } catch (const DriverConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("hal.conf:9: stall_joint_states_for_s = 'soon': give seconds from 0 to 3600"));
  }
  stall.entries.front().second.value = "0.5";
  EXPECT_NO_THROW(make_fake_driver(model, stall));
}

TEST(DriverRegistry, HoldsFakeAndRefusesUnknownNames) {
  DriverRegistry registry;
  EXPECT_EQ(registry.names(), std::vector<std::string>{"fake"});
  const auto model = RobotModel::from_urdf_file(NUNO_URDF_PATH);
  EXPECT_EQ(registry.create("fake", model, {})->name(), "fake");
  try {
    registry.create("gazebo", model, {});
    FAIL();
  } catch (const DriverConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown driver 'gazebo'; known drivers: fake"));
  }
  EXPECT_THROW(registry.add("fake", &make_fake_driver), std::invalid_argument);
  registry.add("fake2", &make_fake_driver);
  EXPECT_EQ(registry.names().size(), 2u);
}

TEST(CameraIntrinsics, FollowThePinholeModelOfTheSpec) {
  CameraSpec spec{"c", "frame", 640, 480, 1.0472};
  const CameraIntrinsics k = intrinsics_of(spec);
  EXPECT_NEAR(k.fx_px, 320.0 / std::tan(0.5236), 1e-9);
  EXPECT_EQ(k.fy_px, k.fx_px);
  EXPECT_EQ(k.cx_px, 319.5);
  EXPECT_EQ(k.cy_px, 239.5);
  EXPECT_EQ(k.optical_frame, "frame");
}

TEST(ToString, NamesEveryState) {
  EXPECT_STREQ(to_string(LifecycleState::Inactive), "inactive");
  EXPECT_STREQ(to_string(TrajectoryPhase::Preempted), "preempted");
  EXPECT_STREQ(to_string(GripperPhase::Closing), "closing");
}

}  // namespace
}  // namespace nuno::hal
