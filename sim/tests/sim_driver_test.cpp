// The sim driver on the real NEXTAGE model: settings, trajectory tracking, holding under
// gravity, the two clocks, grippers, reset, the head camera, and the cloth coupled to the
// robot (grasping, releasing, scene resets, ground truth). Time is compared as ratios and
// step counts only; no test asserts a wall-clock duration.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include <Eigen/Dense>

#include <gtest/gtest.h>

#include "nuno/hal/kinematics.hpp"
#include "nuno/hal/registry.hpp"
#include "nuno/sim/sim_driver.hpp"
#include "tool_pose_search.hpp"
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
  EXPECT_DOUBLE_EQ(parse_sim_settings(config_of({{"rest_time_scale", "1"}})).rest_time_scale, 1.0);
  EXPECT_FALSE(parse_sim_settings(config_of({{"put_back_fallen_cloth", "false"}})).put_back_fallen_cloth);
  const SimSettings defaults = parse_sim_settings({});
  EXPECT_EQ(defaults.clock, "realtime");
  EXPECT_TRUE(defaults.put_back_fallen_cloth);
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
                        {"rest_time_scale", "0.5", "not a number in 1..1000"},
                        {"put_back_fallen_cloth", "yes", "not true or false"},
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
  const auto wall_after_t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(150ms);
  const auto wall_before_t1 = std::chrono::steady_clock::now();
  const double t1 = driver->now_s();
  EXPECT_EQ(driver->step_count(), steps);  // nothing integrated, no CPU spent
  // Yet robot time goes on, rest_time_scale times faster than the wall clock (the wall
  // interval measured lies inside the one between the two readings: a lower bound).
  const double wall_s = std::chrono::duration<double>(wall_before_t1 - wall_after_t0).count();
  EXPECT_GE((t1 - t0) / wall_s, 0.999 * SimSettings{}.rest_time_scale);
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

// --- the cloth on the robot ------------------------------------------------------------------

namespace nuno::sim {
namespace {

std::vector<double> group_values(const hal::JointGroup& group, const std::vector<double>& q) {
  std::vector<double> values;
  for (std::size_t index : group.joint_indices) values.push_back(q[index]);
  return values;
}

class SimClothTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = hal::RobotModel::from_urdf_file(NUNO_URDF_PATH);
    SimSettings settings;
    settings.clock = "fast";
    driver_ = std::make_unique<SimDriver>(model_, settings);
    ASSERT_TRUE(driver_->configure().ok);
    ASSERT_TRUE(driver_->activate().ok);
  }

  hal::ClothStateSample cloth_state() {
    hal::ClothStateSample sample;
    EXPECT_TRUE(driver_->read_cloth_state(sample));
    return sample;
  }

  bool wait_until_settled() {
    return wait_for([&] { return driver_->resting() && cloth_state().settled; }, 60s);
  }

  // Moves `group` to joint positions `q` (every model joint) in `duration_s`; true on success.
  bool move_to(const std::string& group_name, const std::vector<double>& q, double duration_s) {
    const hal::JointGroup& group = *model_->group(group_name);
    hal::TrajectoryRequest request;
    request.joint_names = group.joint_names;
    hal::TrajectoryRequest::Point point;
    point.positions = group_values(group, q);
    point.time_from_start_s = duration_s;
    request.points.push_back(point);
    if (!driver_->execute_trajectory(group_name, request, ++trajectory_id_).ok) return false;
    if (!wait_for([&] {
          const auto phase = driver_->trajectory_progress(group_name).phase;
          return phase != hal::TrajectoryPhase::Executing && phase != hal::TrajectoryPhase::Idle;
        }))
      return false;
    return driver_->trajectory_progress(group_name).phase == hal::TrajectoryPhase::Succeeded;
  }

  bool gripper(const std::string& hand, hal::GripperAction action) {
    if (!driver_->command_gripper(hand, action).ok) return false;
    const auto final_phase = action == hal::GripperAction::Open ? hal::GripperPhase::Open : hal::GripperPhase::Closed;
    return wait_for([&] {
      hal::GripperStateSample sample;
      driver_->read_gripper(hand, sample);
      return sample.phase == final_phase;
    });
  }

  // The left tool pointing straight down (fingers along -z), as in the URDF's reach example
  // (larm 0.02 -0.56 -0.82 -0.27 -0.18 -0.06 rad puts it at 0.45 0.15 0.80).
  std::vector<double> larm_tool_at(const Eigen::Vector3d& target_m) {
    const hal::JointGroup& larm = *model_->group("larm");
    std::vector<double> q = model_->initial_positions_rad();
    const std::vector<double> example = {0.02, -0.56, -0.82, -0.27, -0.18, -0.06};
    for (std::size_t k = 0; k < larm.joint_indices.size(); ++k) q[larm.joint_indices[k]] = example[k];
    const Eigen::Matrix3d down = hal::link_pose(*model_, "LHAND_TOOL_FRAME", q, 0.04).linear();
    q = testing::solve_tool_pose(*model_, larm, "LHAND_TOOL_FRAME", target_m, down, q);
    const Eigen::Vector3d reached = hal::link_pose(*model_, "LHAND_TOOL_FRAME", q, 0.04).translation();
    EXPECT_LT((reached - target_m).norm(), 1e-4) << "no joint solution for " << target_m.transpose();
    return q;
  }

  static ::testing::AssertionResult finite_and_on_the_table(const hal::ClothStateSample& s, const ClothSettings& c) {
    for (std::size_t p = 0; p * 3 < s.positions_m.size(); ++p) {
      const Eigen::Vector3d x(s.positions_m[3 * p], s.positions_m[3 * p + 1], s.positions_m[3 * p + 2]);
      if (!x.allFinite()) return ::testing::AssertionFailure() << "particle " << p << " is not finite";
      const bool on_table = x.x() >= c.table_min_xy_m.x() && x.x() <= c.table_max_xy_m.x() &&
                            x.y() >= c.table_min_xy_m.y() && x.y() <= c.table_max_xy_m.y();
      if (!on_table || x.z() < c.table_height_m || x.z() > c.table_height_m + 0.1)
        return ::testing::AssertionFailure() << "particle " << p << " is off the table top at " << x.transpose();
    }
    return ::testing::AssertionSuccess();
  }

  std::shared_ptr<const hal::RobotModel> model_;
  std::unique_ptr<SimDriver> driver_;
  std::uint64_t trajectory_id_ = 0;
};

TEST_F(SimClothTest, ReadsTheTableFromTheUrdf) {
  const ClothSettings& c = driver_->cloth_settings();
  EXPECT_NEAR(c.table_height_m, 0.80, 1e-9);
  EXPECT_NEAR(c.table_min_xy_m.x(), 0.25, 1e-9);
  EXPECT_NEAR(c.table_max_xy_m.x(), 0.85, 1e-9);
  EXPECT_NEAR(c.table_min_xy_m.y(), -0.60, 1e-9);
  EXPECT_NEAR(c.table_max_xy_m.y(), 0.60, 1e-9);
}

TEST_F(SimClothTest, ClosingAtTheClothsEdgeGraspsItAndLiftingLiftsIt) {
  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::FlatGreen, 0, 0}).ok);
  ASSERT_TRUE(wait_until_settled());
  // 1 cm inside the cloth's left edge (y = +0.175), 2 mm above it.
  const Eigen::Vector3d edge(0.45, 0.165, driver_->cloth_settings().table_height_m + 0.005);
  const std::vector<double> at_edge = larm_tool_at(edge);
  const std::vector<double> lifted = larm_tool_at(edge + Eigen::Vector3d(0, 0, 0.15));
  ASSERT_TRUE(move_to("larm", at_edge, 2.0));
  EXPECT_FALSE(cloth_state().grasped);  // an open hand at the cloth holds nothing
  ASSERT_TRUE(gripper("lhand", hal::GripperAction::Close));
  const std::vector<std::uint32_t> held = driver_->grasped_particles("lhand");
  ASSERT_FALSE(held.empty());
  hal::ClothStateSample s = cloth_state();
  EXPECT_TRUE(s.grasped);
  EXPECT_FALSE(s.settled);
  EXPECT_EQ(s.grasped_by, std::vector<std::string>{"lhand"});
  const Eigen::Vector3d tool = driver_->link_pose("LHAND_TOOL_FRAME")->translation();
  for (std::uint32_t p : held) {
    const Eigen::Vector3d x(s.positions_m[3 * p], s.positions_m[3 * p + 1], s.positions_m[3 * p + 2]);
    EXPECT_LE((x - tool).norm(), 0.02 + 1e-9) << "particle " << p;
  }

  ASSERT_TRUE(move_to("larm", lifted, 2.0));
  const Eigen::Isometry3d lifted_tool = *driver_->link_pose("LHAND_TOOL_FRAME");
  s = cloth_state();
  EXPECT_TRUE(s.grasped);
  for (std::uint32_t p : held) {
    const Eigen::Vector3d x(s.positions_m[3 * p], s.positions_m[3 * p + 1], s.positions_m[3 * p + 2]);
    EXPECT_LE((x - lifted_tool.translation()).norm(), 0.021) << "particle " << p << " did not follow the hand";
    EXPECT_GT(x.z(), edge.z() + 0.12) << "particle " << p;
  }
  // The rest hangs below the hand, and part of it still lies on the table.
  double highest = 0, lowest = 1e9;
  for (std::size_t p = 0; p * 3 < s.positions_m.size(); ++p) {
    highest = std::max(highest, s.positions_m[3 * p + 2]);
    lowest = std::min(lowest, s.positions_m[3 * p + 2]);
  }
  EXPECT_GT(highest, edge.z() + 0.12);
  EXPECT_LT(lowest, driver_->cloth_settings().table_height_m + 0.01);

  ASSERT_TRUE(gripper("lhand", hal::GripperAction::Open));
  EXPECT_TRUE(driver_->grasped_particles("lhand").empty());
  EXPECT_FALSE(cloth_state().grasped);
  ASSERT_TRUE(wait_until_settled());
  s = cloth_state();
  EXPECT_FALSE(s.grasped);
  EXPECT_LT(s.max_speed_mps, 0.05);
  EXPECT_TRUE(finite_and_on_the_table(s, driver_->cloth_settings()));
}

TEST_F(SimClothTest, ClosingAwayFromTheClothGraspsNothing) {
  ASSERT_TRUE(driver_->place_cloth_flat({0.65, -0.35}, 0.0, false).ok);
  ASSERT_TRUE(wait_until_settled());
  const Eigen::Vector3d away(0.40, 0.20, driver_->cloth_settings().table_height_m + 0.005);
  ASSERT_TRUE(move_to("larm", larm_tool_at(away), 2.0));
  ASSERT_TRUE(gripper("lhand", hal::GripperAction::Close));
  EXPECT_TRUE(driver_->grasped_particles("lhand").empty());
  const hal::ClothStateSample s = cloth_state();
  EXPECT_FALSE(s.grasped);
  EXPECT_TRUE(s.grasped_by.empty());
  hal::GripperStateSample hand;
  ASSERT_TRUE(driver_->read_gripper("lhand", hand).ok);
  EXPECT_NEAR(hand.width_m, model_->gripper("lhand")->closed_width_m, 0.001);  // closed on nothing
}

TEST_F(SimClothTest, FlatResetsShowTheBackOrTheFrontAndLieInView) {
  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::FlatGreen, 0, 0}).ok);
  ASSERT_TRUE(wait_until_settled());
  hal::ClothStateSample green = cloth_state();
  EXPECT_LT(green.red_share_of_cloth, 0.01);
  EXPECT_LT(green.red_share_of_image, 0.001);
  EXPECT_LT(green.front_up_share, 0.01);
  EXPECT_NEAR(green.covered_area_m2, 0.35 * 0.35, 0.03 * 0.35 * 0.35);
  EXPECT_TRUE(finite_and_on_the_table(green, driver_->cloth_settings()));
  EXPECT_EQ(green.particles_per_side, 25);
  EXPECT_EQ(green.positions_m.size(), 25u * 25u * 3u);

  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::FlatRed, 0, 0}).ok);
  ASSERT_TRUE(wait_until_settled());
  const hal::ClothStateSample red = cloth_state();
  EXPECT_GT(red.red_share_of_cloth, 0.99);
  EXPECT_GT(red.front_up_share, 0.99);
  EXPECT_GT(red.red_share_of_image, 0.05);
  EXPECT_LT(red.red_share_of_image, 0.5);
  EXPECT_TRUE(finite_and_on_the_table(red, driver_->cloth_settings()));

  // Every particle projects into the head camera's image, away from its border.
  hal::CameraIntrinsics k;
  ASSERT_TRUE(driver_->camera_intrinsics("head_camera", k).ok);
  hal::CameraImage image;
  ASSERT_TRUE(driver_->capture_image("head_camera", image).ok);
  for (std::size_t p = 0; p * 3 < red.positions_m.size(); ++p) {
    int x = 0, y = 0;
    const Eigen::Vector3d world(red.positions_m[3 * p], red.positions_m[3 * p + 1], red.positions_m[3 * p + 2]);
    ASSERT_TRUE(project(k, image, world, x, y)) << "particle " << p << " is out of view";
    EXPECT_TRUE(x >= 5 && y >= 5 && x < k.width_px - 5 && y < k.height_px - 5) << "particle " << p << " at " << x << "," << y;
  }
  // And the image shows it red where it is not hidden by a hand.
  int x = 0, y = 0;
  const Eigen::Vector3d centre(0.43, 0.0, 0.803);
  ASSERT_TRUE(project(k, image, centre, x, y));
  const std::uint8_t* rgb = &image.rgb[(static_cast<std::size_t>(y) * k.width_px + x) * 3];
  EXPECT_GT(static_cast<int>(rgb[0]), 2 * static_cast<int>(rgb[1]));
}

TEST_F(SimClothTest, AnUnchangedSceneIsTheSamePictureTakenLaterAndAChangeShows) {
  // At rest the camera's last frame stands (it is not drawn again): the same pixels with a
  // later stamp; once the cloth moves, the picture is new.
  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::FlatGreen, 0, 0}).ok);
  ASSERT_TRUE(wait_until_settled());
  hal::CameraImage first, second, after;
  ASSERT_TRUE(driver_->capture_image("head_camera", first).ok);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(driver_->capture_image("head_camera", second).ok);
  EXPECT_EQ(second.rgb, first.rgb);
  EXPECT_GT(second.stamp_s, first.stamp_s);
  EXPECT_TRUE(second.world_from_optical.isApprox(first.world_from_optical));
  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::FlatRed, 0, 0}).ok);
  ASSERT_TRUE(wait_until_settled());
  ASSERT_TRUE(driver_->capture_image("head_camera", after).ok);
  EXPECT_NE(after.rgb, first.rgb);
  EXPECT_GT(cloth_state().red_share_of_cloth, 0.99);  // the red shares follow the new frame
}

TEST_F(SimClothTest, TheRobotInFrontHidesTheCloth) {
  // A hand over the cloth, between it and the camera, takes cloth pixels away.
  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::FlatRed, 0, 0}).ok);
  ASSERT_TRUE(wait_until_settled());
  const double before = cloth_state().red_share_of_image;
  ASSERT_TRUE(move_to("larm", larm_tool_at({0.45, 0.05, 0.85}), 2.0));
  const hal::ClothStateSample after = cloth_state();
  EXPECT_LT(after.red_share_of_image, before - 0.002);
  EXPECT_GT(after.red_share_of_cloth, 0.99);  // what shows is still all front
}

TEST_F(SimClothTest, CrumpledSceneIsDeterministicForASeed) {
  // Compared once at rest: the driver lets a placed cloth settle (deterministically too).
  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::Crumpled, 7, 2}).ok);
  ASSERT_TRUE(wait_until_settled());
  const hal::ClothStateSample first = cloth_state();
  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::FlatRed, 0, 0}).ok);
  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::Crumpled, 7, 2}).ok);
  ASSERT_TRUE(wait_until_settled());
  const hal::ClothStateSample again = cloth_state();
  EXPECT_EQ(first.positions_m, again.positions_m);
  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::Crumpled, 8, 2}).ok);
  ASSERT_TRUE(wait_until_settled());
  EXPECT_NE(cloth_state().positions_m, first.positions_m);
  // Crumpled: neither flat side up, and smaller than flat.
  EXPECT_GT(first.front_up_share, 0.05);
  EXPECT_LT(first.front_up_share, 0.95);
  EXPECT_LT(first.covered_area_m2, 0.9 * 0.35 * 0.35);
  EXPECT_TRUE(finite_and_on_the_table(first, driver_->cloth_settings()));
}

TEST_F(SimClothTest, RefusesACrumpleCountOutOfRange) {
  const std::vector<double> before = cloth_state().positions_m;
  const hal::Status status = driver_->reset_scene({hal::SceneKind::Crumpled, 1, 51});
  EXPECT_FALSE(status.ok);
  EXPECT_NE(status.reason.find("count 51"), std::string::npos) << status.reason;
  EXPECT_EQ(cloth_state().positions_m, before);
}

TEST_F(SimClothTest, SceneResetAlsoResetsTheRobotAndLetsGo) {
  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::FlatGreen, 0, 0}).ok);
  const Eigen::Vector3d edge(0.45, 0.165, driver_->cloth_settings().table_height_m + 0.005);
  ASSERT_TRUE(move_to("larm", larm_tool_at(edge), 2.0));
  ASSERT_TRUE(gripper("lhand", hal::GripperAction::Close));
  ASSERT_TRUE(cloth_state().grasped);
  ASSERT_TRUE(driver_->reset_scene({hal::SceneKind::FlatRed, 0, 0}).ok);
  EXPECT_FALSE(cloth_state().grasped);
  EXPECT_TRUE(driver_->grasped_particles("lhand").empty());
  hal::GripperStateSample hand;
  ASSERT_TRUE(driver_->read_gripper("lhand", hand).ok);
  EXPECT_EQ(hand.phase, hal::GripperPhase::Open);
  hal::JointStateSample joints;
  ASSERT_TRUE(driver_->read_joint_states(joints).ok);
  const std::vector<double> initial = model_->initial_positions_rad();
  for (std::size_t j = 0; j < initial.size(); ++j) EXPECT_NEAR(joints.position_rad[j], initial[j], 1e-9);
}

TEST_F(SimClothTest, FastClockRunsUntilTheDroppedClothSettlesThenRests) {
  ASSERT_TRUE(wait_for([&] { return driver_->resting(); }));
  const double t0 = driver_->now_s();
  // Dropped from 10 cm: it falls for about 0.14 s and then settles; the robot stands still.
  ASSERT_TRUE(driver_->place_cloth_flat({0.5, 0.0}, 0.3, true, 0.10).ok);
  // (Not "not settled yet" here: the fast clock may settle it within the render that
  // cloth_state() makes first; the simulated time below shows it did not rest at once.)
  ASSERT_TRUE(wait_for([&] { return driver_->resting(); }));
  const hal::ClothStateSample s = cloth_state();
  EXPECT_TRUE(s.settled);
  EXPECT_LT(s.max_speed_mps, 0.05);
  EXPECT_GT(driver_->now_s() - t0, 0.3);  // it did not rest while the cloth fell
  EXPECT_TRUE(finite_and_on_the_table(s, driver_->cloth_settings()));
  const std::uint64_t steps = driver_->step_count(), cloth_steps = driver_->cloth_step_count();
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(driver_->step_count(), steps);
  EXPECT_EQ(driver_->cloth_step_count(), cloth_steps);
}

TEST_F(SimClothTest, AClothThatFellOffTheTableIsPutBackGreenUp) {
  ASSERT_TRUE(wait_for([&] { return driver_->resting(); }));
  EXPECT_EQ(cloth_state().fallen_cloth_put_back, 0u);
  // Laid out in front of the table's near edge (x = 0.25): it falls to the floor.
  ASSERT_TRUE(driver_->place_cloth_flat({0.0, 0.0}, 0.0, true, 0.10).ok);
  ASSERT_TRUE(wait_for([&] { return driver_->resting() && cloth_state().fallen_cloth_put_back == 1; }, 60s));
  ASSERT_TRUE(wait_until_settled());
  const hal::ClothStateSample s = cloth_state();
  EXPECT_EQ(s.fallen_cloth_put_back, 1u);
  EXPECT_TRUE(finite_and_on_the_table(s, driver_->cloth_settings()));
  EXPECT_LT(s.front_up_share, 0.05) << "put back green side up";
}

TEST(SimClothSettingsTest, AFallenClothStaysWhereItFellWhenPuttingBackIsOff) {
  const auto model = hal::RobotModel::from_urdf_file(NUNO_URDF_PATH);
  SimSettings settings;
  settings.clock = "fast";
  settings.put_back_fallen_cloth = false;
  SimDriver driver(model, settings);
  ASSERT_TRUE(driver.configure().ok);
  ASSERT_TRUE(driver.activate().ok);
  ASSERT_TRUE(driver.place_cloth_flat({0.0, 0.0}, 0.0, true, 0.10).ok);
  hal::ClothStateSample s;
  ASSERT_TRUE(wait_for([&] { return driver.resting() && driver.read_cloth_state(s) && s.settled; }, 60s));
  EXPECT_EQ(s.fallen_cloth_put_back, 0u);
  double mean_z = 0;
  for (std::size_t k = 2; k < s.positions_m.size(); k += 3) mean_z += s.positions_m[k];
  EXPECT_LT(mean_z / static_cast<double>(s.positions_m.size() / 3), 0.1) << "on the floor";
}

}  // namespace
}  // namespace nuno::sim
