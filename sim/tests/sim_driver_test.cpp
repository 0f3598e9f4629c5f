// The sim driver on the real NEXTAGE model: settings, trajectory tracking, holding under
// gravity, the two clocks, grippers, reset and the head camera. Time is compared as
// ratios and step counts only; no test asserts a wall-clock duration.

#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "nuno/hal/kinematics.hpp"
#include "nuno/hal/registry.hpp"
#include "nuno/sim/sim_driver.hpp"
#include "sim_driver_impl.hpp"

namespace nuno::sim {
namespace {

using namespace std::chrono_literals;

hal::DriverConfig config_of(std::vector<std::pair<std::string, std::string>> entries) {
  hal::DriverConfig config;
  int line = 1;
  for (auto& [key, value] : entries) {
    config.entries.push_back({key, {value, "deploy/config/hal-sim.conf:" + std::to_string(line++)}});
  }
  return config;
}

// Waits on the robot's own clock condition, giving up after a generous wall-clock bound
// (only to end a broken test, never as the thing tested).
template <typename Predicate>
bool wait_for(Predicate done, std::chrono::milliseconds limit = 20s) {
  const auto give_up = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > give_up) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

class SimDriverTest : public ::testing::Test {
 protected:
  void SetUp() override { model_ = hal::RobotModel::from_urdf_file(NUNO_URDF_PATH); }

  std::unique_ptr<SimDriver> make(const std::string& clock) {
    SimSettings settings;
    settings.clock = clock;
    auto driver = std::make_unique<SimDriver>(model_, settings);
    EXPECT_TRUE(driver->configure().ok);
    EXPECT_TRUE(driver->activate().ok);
    return driver;
  }

  std::vector<double> positions(hal::Driver& driver) {
    hal::JointStateSample sample;
    EXPECT_TRUE(driver.read_joint_states(sample).ok);
    return sample.position_rad;
  }

  // One-point trajectory for `group` to `goal` (group order) in `duration_s`.
  static hal::TrajectoryRequest request_for(const hal::JointGroup& group, const std::vector<double>& goal,
                                            double duration_s) {
    hal::TrajectoryRequest request;
    request.joint_names = group.joint_names;
    hal::TrajectoryRequest::Point point;
    point.positions = goal;
    point.time_from_start_s = duration_s;
    request.points.push_back(point);
    return request;
  }

  std::vector<double> larm_goal() const {
    // Reach forward over the table: shoulder pitched, elbow opened.
    return {0.3, -0.6, -1.2, -0.2, -0.4, 0.2};
  }

  bool finished(const hal::Driver& driver, const std::string& group) {
    const auto phase = driver.trajectory_progress(group).phase;
    return phase != hal::TrajectoryPhase::Executing && phase != hal::TrajectoryPhase::Idle;
  }

  std::shared_ptr<const hal::RobotModel> model_;
};

TEST_F(SimDriverTest, ParsesItsSettings) {
  const SimSettings s =
      parse_sim_settings(config_of({{"clock", "fast"}, {"physics_rate_hz", "2000"}, {"random_seed", "42"}}));
  EXPECT_EQ(s.clock, "fast");
  EXPECT_DOUBLE_EQ(s.physics_rate_hz, 2000);
  EXPECT_EQ(s.random_seed, 42u);
  const SimSettings defaults = parse_sim_settings({});
  EXPECT_EQ(defaults.clock, "realtime");
  EXPECT_DOUBLE_EQ(defaults.physics_rate_hz, 1000);
}

TEST_F(SimDriverTest, BadSettingsNameFileLineKeyAndFix) {
  struct Case {
    std::string key, value, expected;
  };
  const Case cases[] = {{"clock", "slow", "'slow' is not a clock mode"},
                        {"physics_rate_hz", "50", "outside 100..10000"},
                        {"physics_rate_hz", "1e5", "outside 100..10000"},
                        {"physics_rate_hz", "fast", "not a number"},
                        {"random_seed", "-3", "not a non-negative integer"},
                        {"gravity", "9.81", "unknown setting"}};
  for (const Case& c : cases) {
    try {
      parse_sim_settings(config_of({{"clock", "fast"}, {c.key, c.value}}));
      ADD_FAILURE() << c.key << " = " << c.value << " was accepted";
    } catch (const hal::DriverConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("deploy/config/hal-sim.conf:2: key '" + c.key + "'"), std::string::npos) << what;
      EXPECT_NE(what.find(c.expected), std::string::npos) << what;
      EXPECT_NE(what.find("(fix: "), std::string::npos) << what;
    }
  }
}

TEST_F(SimDriverTest, RegistersAsSimAndParsesItsConfig) {
  hal::DriverRegistry registry;
  register_sim_driver(registry);
  auto driver = registry.create("sim", model_, config_of({{"clock", "fast"}}));
  ASSERT_NE(driver, nullptr);
  EXPECT_EQ(driver->name(), "sim");
  EXPECT_EQ(driver->clock_mode(), "fast");
  EXPECT_NE(dynamic_cast<hal::SimulationControl*>(driver.get()), nullptr);
  EXPECT_THROW(registry.create("sim", model_, config_of({{"clok", "fast"}})), hal::DriverConfigError);
}

TEST_F(SimDriverTest, StartsInTheInitialPoseAndIsReadableWhenInactive) {
  SimSettings settings;
  settings.clock = "fast";
  SimDriver driver(model_, settings);
  ASSERT_TRUE(driver.configure().ok);
  const std::vector<double> q = positions(driver);
  const std::vector<double> initial = model_->initial_positions_rad();
  ASSERT_EQ(q.size(), initial.size());
  for (std::size_t j = 0; j < q.size(); ++j) EXPECT_NEAR(q[j], initial[j], 1e-6) << model_->joints()[j].name;
  hal::GripperStateSample hand;
  ASSERT_TRUE(driver.read_gripper("lhand", hand).ok);
  EXPECT_EQ(hand.phase, hal::GripperPhase::Open);
  EXPECT_NEAR(hand.width_m, model_->gripper("lhand")->open_width_m, 1e-6);
}

TEST_F(SimDriverTest, TrajectoryReachesItsTargetWithinTolerance) {
  auto driver = make("fast");
  const hal::JointGroup& larm = *model_->group("larm");
  ASSERT_TRUE(driver->execute_trajectory("larm", request_for(larm, larm_goal(), 2.0), 7).ok);
  EXPECT_EQ(driver->trajectory_progress("larm").trajectory_id, 7u);
  ASSERT_TRUE(wait_for([&] { return finished(*driver, "larm"); }));
  const hal::TrajectoryProgress progress = driver->trajectory_progress("larm");
  EXPECT_EQ(progress.phase, hal::TrajectoryPhase::Succeeded) << progress.reason;
  EXPECT_DOUBLE_EQ(progress.progress, 1.0);
  const std::vector<double> q = positions(*driver);
  for (std::size_t k = 0; k < larm.joint_indices.size(); ++k) {
    EXPECT_NEAR(q[larm.joint_indices[k]], larm_goal()[k], 0.005) << larm.joint_names[k];
  }
  // The tool frame is where the URDF kinematics put it for these joint positions.
  const Eigen::Isometry3d expected = hal::link_pose(*model_, "LHAND_TOOL_FRAME", q, 0.04);
  EXPECT_LT((driver->link_pose("LHAND_TOOL_FRAME")->translation() - expected.translation()).norm(), 1e-6);
}

TEST_F(SimDriverTest, ArmsHoldStillUnderGravityWhileIntegrating) {
  // Realtime integrates all the time, at rest too: the hold is the controller's doing.
  auto driver = make("realtime");
  const std::vector<double> before = positions(*driver);
  const std::uint64_t steps_before = driver->step_count();
  ASSERT_TRUE(wait_for([&] { return driver->step_count() > steps_before + 300; }));
  const std::vector<double> after = positions(*driver);
  for (std::size_t j = 0; j < before.size(); ++j) {
    EXPECT_NEAR(after[j], before[j], 1e-5) << model_->joints()[j].name;
  }
  hal::JointStateSample sample;
  ASSERT_TRUE(driver->read_joint_states(sample).ok);
  // Gravity is really there: the shoulder pitch joints carry their arms.
  const std::size_t shoulder = *model_->joint_index("LARM_JOINT1");
  EXPECT_GT(std::abs(sample.effort_nm[shoulder]), 0.5);
}

TEST_F(SimDriverTest, FastClockRunsAheadOfTheWallClockWhileMoving) {
  auto driver = make("fast");
  const hal::JointGroup& larm = *model_->group("larm");
  const double sim_start = driver->now_s();
  const auto wall_start = std::chrono::steady_clock::now();
  ASSERT_TRUE(driver->execute_trajectory("larm", request_for(larm, larm_goal(), 3.0), 1).ok);
  ASSERT_TRUE(wait_for([&] { return finished(*driver, "larm"); }));
  const double sim_elapsed = driver->now_s() - sim_start;
  const double wall_elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  EXPECT_GE(sim_elapsed, 3.0);
  EXPECT_GT(sim_elapsed / wall_elapsed, 1.0);
}

TEST_F(SimDriverTest, FastClockRestsWhenNothingMoves) {
  auto driver = make("fast");
  ASSERT_TRUE(wait_for([&] { return driver->resting(); }));
  const std::uint64_t steps = driver->step_count();
  const double t0 = driver->now_s();
  std::this_thread::sleep_for(150ms);
  EXPECT_EQ(driver->step_count(), steps);  // nothing integrated, no CPU spent
  EXPECT_GT(driver->now_s(), t0);           // yet robot time goes on
  // A command wakes it, and it rests again once the motion is over.
  ASSERT_TRUE(driver->command_gripper("rhand", hal::GripperAction::Close).ok);
  ASSERT_TRUE(wait_for([&] { return driver->step_count() > steps; }));
  ASSERT_TRUE(wait_for([&] { return driver->resting(); }));
  hal::GripperStateSample hand;
  ASSERT_TRUE(driver->read_gripper("rhand", hand).ok);
  EXPECT_EQ(hand.phase, hal::GripperPhase::Closed);
}

TEST_F(SimDriverTest, GrippersOpenAndCloseOverTheirMotionTime) {
  auto driver = make("fast");
  const hal::Gripper& gripper = *model_->gripper("lhand");
  const double t0 = driver->now_s();
  ASSERT_TRUE(driver->command_gripper("lhand", hal::GripperAction::Close).ok);
  hal::GripperStateSample hand;
  ASSERT_TRUE(driver->read_gripper("lhand", hand).ok);
  EXPECT_EQ(hand.phase, hal::GripperPhase::Closing);
  ASSERT_TRUE(wait_for([&] {
    driver->read_gripper("lhand", hand);
    return hand.phase == hal::GripperPhase::Closed;
  }));
  EXPECT_NEAR(hand.width_m, gripper.closed_width_m, 0.001);
  EXPECT_GE(hand.stamp_s - t0, gripper.motion_time_s * 0.99);
  ASSERT_TRUE(driver->command_gripper("lhand", hal::GripperAction::Open).ok);
  ASSERT_TRUE(wait_for([&] {
    driver->read_gripper("lhand", hand);
    return hand.phase == hal::GripperPhase::Open;
  }));
  EXPECT_NEAR(hand.width_m, gripper.open_width_m, 0.001);
}

TEST_F(SimDriverTest, NewTrajectoryPreemptsTheRunningOne) {
  auto driver = make("fast");
  const hal::JointGroup& larm = *model_->group("larm");
  ASSERT_TRUE(driver->execute_trajectory("larm", request_for(larm, larm_goal(), 4.0), 1).ok);
  std::vector<double> back;
  for (std::size_t idx : larm.joint_indices) back.push_back(model_->joints()[idx].initial_position_rad);
  ASSERT_TRUE(driver->execute_trajectory("larm", request_for(larm, back, 3.0), 2).ok);
  ASSERT_TRUE(wait_for([&] { return finished(*driver, "larm"); }));
  const hal::TrajectoryProgress progress = driver->trajectory_progress("larm");
  EXPECT_EQ(progress.trajectory_id, 2u);
  EXPECT_EQ(progress.phase, hal::TrajectoryPhase::Succeeded) << progress.reason;
  const std::vector<double> q = positions(*driver);
  for (std::size_t k = 0; k < larm.joint_indices.size(); ++k) EXPECT_NEAR(q[larm.joint_indices[k]], back[k], 0.005);
}

TEST_F(SimDriverTest, DeactivateAbortsAndHoldsWhereTheArmWas) {
  auto driver = make("fast");
  const hal::JointGroup& larm = *model_->group("larm");
  ASSERT_TRUE(driver->execute_trajectory("larm", request_for(larm, larm_goal(), 20.0), 3).ok);
  const double t0 = driver->now_s();
  ASSERT_TRUE(wait_for([&] { return driver->now_s() > t0 + 1.0; }));
  ASSERT_TRUE(driver->deactivate().ok);
  const hal::TrajectoryProgress progress = driver->trajectory_progress("larm");
  EXPECT_EQ(progress.phase, hal::TrajectoryPhase::Aborted);
  EXPECT_FALSE(progress.reason.empty());
  const std::vector<double> at_abort = positions(*driver);
  ASSERT_TRUE(wait_for([&] { return driver->resting(); }));  // physics runs while Inactive
  const std::vector<double> later = positions(*driver);
  for (std::size_t k : larm.joint_indices) EXPECT_NEAR(later[k], at_abort[k], 0.01);
  EXPECT_FALSE(driver->execute_trajectory("larm", request_for(larm, larm_goal(), 2.0), 4).ok);
}

TEST_F(SimDriverTest, ResetPutsTheRobotBackAtRestWithGrippersOpen) {
  auto driver = make("fast");
  const hal::JointGroup& larm = *model_->group("larm");
  ASSERT_TRUE(driver->command_gripper("lhand", hal::GripperAction::Close).ok);
  ASSERT_TRUE(driver->execute_trajectory("larm", request_for(larm, larm_goal(), 10.0), 5).ok);
  const double t0 = driver->now_s();
  ASSERT_TRUE(wait_for([&] { return driver->now_s() > t0 + 1.0; }));
  ASSERT_TRUE(driver->reset_robot().ok);
  EXPECT_EQ(driver->trajectory_progress("larm").phase, hal::TrajectoryPhase::Aborted);
  hal::JointStateSample sample;
  ASSERT_TRUE(driver->read_joint_states(sample).ok);
  const std::vector<double> initial = model_->initial_positions_rad();
  for (std::size_t j = 0; j < initial.size(); ++j) {
    EXPECT_NEAR(sample.position_rad[j], initial[j], 1e-9);
    EXPECT_EQ(sample.velocity_rad_s[j], 0.0);
  }
  hal::GripperStateSample hand;
  ASSERT_TRUE(driver->read_gripper("lhand", hand).ok);
  EXPECT_EQ(hand.phase, hal::GripperPhase::Open);
  EXPECT_NEAR(hand.width_m, model_->gripper("lhand")->open_width_m, 1e-9);
}

// Projects a world point with the camera of `image`; false when behind it or off the image.
bool project(const hal::CameraIntrinsics& k, const hal::CameraImage& image, const Eigen::Vector3d& world, int& x,
             int& y) {
  const Eigen::Vector3d p = image.world_from_optical.inverse() * world;
  if (p.z() <= 0) return false;
  x = static_cast<int>(std::floor(k.fx_px * p.x() / p.z() + k.cx_px + 0.5));
  y = static_cast<int>(std::floor(k.fy_px * p.y() / p.z() + k.cy_px + 0.5));
  return x >= 0 && y >= 0 && x < k.width_px && y < k.height_px;
}

TEST_F(SimDriverTest, HeadCameraSeesTheTableAndTheArmMove) {
  auto driver = make("fast");
  hal::CameraIntrinsics k;
  ASSERT_TRUE(driver->camera_intrinsics("head_camera", k).ok);
  hal::CameraImage before;
  ASSERT_TRUE(driver->capture_image("head_camera", before).ok);
  ASSERT_EQ(before.width_px, 640);
  ASSERT_EQ(before.height_px, 480);
  ASSERT_EQ(before.rgb.size(), 640u * 480u * 3u);
  // The camera pose is the optical frame's pose from the URDF kinematics.
  const Eigen::Isometry3d expected_pose =
      hal::link_pose(*model_, k.optical_frame, model_->initial_positions_rad(), 0.04);
  EXPECT_LT((before.world_from_optical.translation() - expected_pose.translation()).norm(), 1e-6);

  // The table (bluish grey, unlike the neutral background and floor) at a free spot of its top.
  int x = 0, y = 0;
  ASSERT_TRUE(project(k, before, Eigen::Vector3d(0.75, 0.0, 0.8), x, y));
  const std::uint8_t* table = &before.rgb[(static_cast<std::size_t>(y) * 640 + x) * 3];
  EXPECT_GT(static_cast<int>(table[2]) - static_cast<int>(table[0]), 15) << "at " << x << "," << y;

  // Move the left arm; the image changes around where its hand was and is.
  const Eigen::Vector3d hand_before = driver->link_pose("LHAND_LINK")->translation();
  const hal::JointGroup& larm = *model_->group("larm");
  ASSERT_TRUE(driver->execute_trajectory("larm", request_for(larm, larm_goal(), 2.0), 1).ok);
  ASSERT_TRUE(wait_for([&] { return finished(*driver, "larm"); }));
  const Eigen::Vector3d hand_after = driver->link_pose("LHAND_LINK")->translation();
  hal::CameraImage after;
  ASSERT_TRUE(driver->capture_image("head_camera", after).ok);
  for (const Eigen::Vector3d& hand : {hand_before, hand_after}) {
    ASSERT_TRUE(project(k, before, hand, x, y)) << hand.transpose();
    int changed = 0;
    for (int dy = -10; dy <= 10; ++dy) {
      for (int dx = -10; dx <= 10; ++dx) {
        const int px = std::clamp(x + dx, 0, 639), py = std::clamp(y + dy, 0, 479);
        const std::size_t i = (static_cast<std::size_t>(py) * 640 + px) * 3;
        if (std::abs(before.rgb[i] - after.rgb[i]) + std::abs(before.rgb[i + 1] - after.rgb[i + 1]) > 20) ++changed;
      }
    }
    EXPECT_GT(changed, 100) << "around " << x << "," << y;
  }
  // The image's right side (optical +x is the robot's right, -y: the untouched right arm) stays the same.
  int changed_right = 0;
  for (int py = 0; py < 480; ++py) {
    for (int px = 440; px < 640; ++px) {
      const std::size_t i = (static_cast<std::size_t>(py) * 640 + px) * 3;
      if (before.rgb[i] != after.rgb[i]) ++changed_right;
    }
  }
  EXPECT_EQ(changed_right, 0);
}

}  // namespace
}  // namespace nuno::sim
