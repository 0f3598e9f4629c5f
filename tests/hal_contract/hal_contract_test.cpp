// The HAL contract: what every driver promises, run against each registered driver.
// Tolerances suit a physical simulation (a tracking controller, gravity, contacts); timing
// is only ever a generous wall-clock timeout, never an assertion on durations.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <thread>

#include "nuno/hal/kinematics.hpp"
#include "nuno/hal/registry.hpp"
#include "nuno/sim/sim_driver.hpp"
#ifdef NUNO_HAVE_NEXTAGE_ROS1
#include "child_process.hpp"
#include "nuno/nextage_ros1/driver.hpp"
#endif

namespace nuno::hal {
namespace {

using ::testing::HasSubstr;

// ==== drivers under test ================================================================
// To add a driver: one line here (its register function and its config), and link its
// library in CMakeLists.txt. "fake" is in every registry already.
struct DriverUnderTest {
  std::string name;
  std::function<void(DriverRegistry&)> register_driver;  // empty for drivers built in
  DriverConfig config;
  /// Starts what the driver talks to for one test (a robot), kept while the handle lives.
  std::function<std::shared_ptr<void>()> start_robot;
};

#ifdef NUNO_HAVE_NEXTAGE_ROS1
// nextage-ros1 talks to a robot: the emulator, fresh for every test (each starts at the
// initial pose), on a rosmaster that this test process starts once (when a nextage-ros1 case
// first needs it), on a port of its own.
const std::uint16_t ros_master_port = nuno::testing::free_loopback_port();
const std::string ros_master_uri = "http://127.0.0.1:" + std::to_string(ros_master_port);

std::shared_ptr<void> start_emulator() {
  static const std::map<std::string, std::string> env = {
      {"ROS_LOG_DIR", (std::filesystem::temp_directory_path() / "nuno-hal-contract-ros").string()}};
  static nuno::testing::ChildProcess master("/usr/bin/rosmaster", {"--core", "-p", std::to_string(ros_master_port)}, env);
  const std::string& uri = ros_master_uri;
  return std::make_shared<nuno::testing::ChildProcess>(std::string(NUNO_BIN_DIR) + "/nuno-nextage-emulator",
                                                       std::vector<std::string>{"--robot", "fake", "--master-uri", uri,
                                                                                "--urdf", NUNO_URDF_PATH});
}
#endif

const std::vector<DriverUnderTest>& drivers_under_test() {
  static const std::vector<DriverUnderTest> drivers = {
      {"fake", {}, {}, {}},
      {"sim", &nuno::sim::register_sim_driver, {{{"clock", {"fast", "hal_contract_test"}}}}, {}},
#ifdef NUNO_HAVE_NEXTAGE_ROS1
      {"nextage-ros1", &nuno::nextage_ros1::register_nextage_ros1_driver,
       {{{"master_uri", {ros_master_uri, "hal_contract_test"}}}}, &start_emulator},
#endif
  };
  return drivers;
}
// ========================================================================================

const DriverUnderTest& driver_under_test(const std::string& name) {
  for (const auto& d : drivers_under_test()) {
    if (d.name == name) return d;
  }
  throw std::logic_error("no driver under test named " + name);
}

DriverRegistry make_registry() {
  DriverRegistry registry;
  for (const auto& d : drivers_under_test()) {
    if (d.register_driver) d.register_driver(registry);
  }
  return registry;
}

std::vector<std::string> driver_names() {
  std::vector<std::string> names;
  for (const auto& d : drivers_under_test()) names.push_back(d.name);
  return names;
}

constexpr double kJointTolRad = 0.02;     // tracking error a simulation may leave
constexpr double kWidthTolM = 0.005;      // gripper width error
constexpr auto kTimeout = std::chrono::seconds(60);  // wall clock, generous for slow machines

class HalContract : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    model_ = RobotModel::from_urdf_file(NUNO_URDF_PATH);
    const DriverUnderTest& d = driver_under_test(GetParam());
    if (d.start_robot) robot_ = d.start_robot();
    driver_ = make_registry().create(d.name, model_, d.config);
    ASSERT_NE(driver_, nullptr);
  }

  void TearDown() override {
    if (driver_) driver_->shutdown();
  }

  void bring_up() {
    ASSERT_TRUE(driver_->configure().ok);
    ASSERT_TRUE(driver_->activate().ok);
  }

  std::vector<double> positions() {
    JointStateSample s;
    const Status status = driver_->read_joint_states(s);
    EXPECT_TRUE(status.ok) << status.reason;
    return s.position_rad;
  }

  std::size_t index(const std::string& joint) const { return *model_->joint_index(joint); }

  // Waits until `done` holds or the wall timeout passes; returns whether it held.
  static bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds timeout = kTimeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return done();
  }

  bool wait_for_phase(const std::string& group, TrajectoryPhase phase, std::uint64_t id) {
    return wait_for([&] {
      const TrajectoryProgress p = driver_->trajectory_progress(group);
      return p.trajectory_id == id && p.phase == phase;
    });
  }

  // Robot time passing: at least `robot_s` of robot time or `wall` of wall time,
  // whichever is later to come of the two, capped by the wall timeout (an idle
  // fast-mode simulation may not advance its clock).
  void let_time_pass(double robot_s, std::chrono::milliseconds wall = std::chrono::milliseconds(300)) {
    const double until = driver_->now_s() + robot_s;
    const auto wall_until = std::chrono::steady_clock::now() + wall;
    wait_for([&] { return std::chrono::steady_clock::now() >= wall_until && driver_->now_s() >= until; },
             std::chrono::milliseconds(3000));
  }

  // larm: lift the arm (shoulder pitch up, elbow a little) away from the table.
  TrajectoryRequest larm_lift(double j1_rad, double j2_rad, double at_s) const {
    TrajectoryRequest r;
    r.joint_names = {"LARM_JOINT1", "LARM_JOINT2"};
    r.points.push_back({{j1_rad, j2_rad}, {}, {}, {}, at_s});
    return r;
  }

  void expect_near(const std::vector<double>& a, const std::vector<double>& b, double tol,
                   const std::string& what) const {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_NEAR(a[i], b[i], tol) << what << ": " << model_->joints()[i].name;
    }
  }

  std::shared_ptr<void> robot_;  // before driver_: the robot outlives the driver
  std::shared_ptr<const RobotModel> model_;
  std::unique_ptr<Driver> driver_;
};

// --- lifecycle --------------------------------------------------------------------------

TEST_P(HalContract, StartsUnconfiguredAndRefusesEverything) {
  EXPECT_EQ(driver_->state(), LifecycleState::Unconfigured);
  EXPECT_EQ(driver_->name(), GetParam());
  JointStateSample s;
  EXPECT_FALSE(driver_->read_joint_states(s).ok);
  GripperStateSample g;
  EXPECT_FALSE(driver_->read_gripper("lhand", g).ok);
  CameraImage image;
  EXPECT_FALSE(driver_->capture_image("head_camera", image).ok);
  const Status exec = driver_->execute_trajectory("larm", larm_lift(-0.2, -1.7, 1.0), 1);
  EXPECT_FALSE(exec.ok);
  EXPECT_THAT(exec.reason, HasSubstr("unconfigured"));
  EXPECT_FALSE(driver_->command_gripper("lhand", GripperAction::Close).ok);
  EXPECT_FALSE(driver_->activate().ok);
}

TEST_P(HalContract, InactiveReadsStateButRefusesCommands) {
  ASSERT_TRUE(driver_->configure().ok);
  EXPECT_EQ(driver_->state(), LifecycleState::Inactive);
  JointStateSample s;
  ASSERT_TRUE(driver_->read_joint_states(s).ok);
  ASSERT_EQ(s.position_rad.size(), model_->joints().size());
  EXPECT_EQ(s.velocity_rad_s.size(), model_->joints().size());
  EXPECT_EQ(s.effort_nm.size(), model_->joints().size());
  expect_near(s.position_rad, model_->initial_positions_rad(), kJointTolRad, "initial pose");
  GripperStateSample g;
  EXPECT_TRUE(driver_->read_gripper("lhand", g).ok);
  const Status exec = driver_->execute_trajectory("larm", larm_lift(-0.2, -1.7, 1.0), 1);
  EXPECT_FALSE(exec.ok);
  EXPECT_THAT(exec.reason, HasSubstr("larm: driver is inactive; activate it first"));
  const Status grip = driver_->command_gripper("lhand", GripperAction::Close);
  EXPECT_FALSE(grip.ok);
  EXPECT_THAT(grip.reason, HasSubstr("inactive"));
}

TEST_P(HalContract, WalksTheLifecycleBackAndForth) {
  bring_up();
  EXPECT_EQ(driver_->state(), LifecycleState::Active);
  EXPECT_FALSE(driver_->configure().ok);
  EXPECT_FALSE(driver_->cleanup().ok);
  ASSERT_TRUE(driver_->deactivate().ok);
  ASSERT_TRUE(driver_->activate().ok);
  ASSERT_TRUE(driver_->deactivate().ok);
  ASSERT_TRUE(driver_->cleanup().ok);
  EXPECT_EQ(driver_->state(), LifecycleState::Unconfigured);
  JointStateSample s;
  EXPECT_FALSE(driver_->read_joint_states(s).ok);
  ASSERT_TRUE(driver_->configure().ok);
  EXPECT_TRUE(driver_->read_joint_states(s).ok);
  driver_->shutdown();
  EXPECT_EQ(driver_->state(), LifecycleState::Finalized);
  EXPECT_FALSE(driver_->configure().ok);
}

// --- trajectories -----------------------------------------------------------------------

TEST_P(HalContract, TrajectoryReachesItsGoal) {
  bring_up();
  const std::vector<double> before = positions();
  ASSERT_TRUE(driver_->execute_trajectory("larm", larm_lift(-0.3, -1.6, 1.0), 11).ok);
  EXPECT_EQ(driver_->trajectory_progress("larm").trajectory_id, 11u);
  ASSERT_TRUE(wait_for_phase("larm", TrajectoryPhase::Succeeded, 11))
      << "phase: " << to_string(driver_->trajectory_progress("larm").phase);
  EXPECT_NEAR(driver_->trajectory_progress("larm").progress, 1.0, 1e-9);
  let_time_pass(0.2);  // settle
  std::vector<double> expected = before;
  expected[index("LARM_JOINT1")] = -0.3;
  expected[index("LARM_JOINT2")] = -1.6;
  expect_near(positions(), expected, kJointTolRad, "after the trajectory");
}

TEST_P(HalContract, MultiPointTrajectoryReachesItsGoal) {
  bring_up();
  TrajectoryRequest r;
  r.joint_names = {"HEAD_JOINT0", "HEAD_JOINT1"};
  r.points.push_back({{0.2, 0.1}, {}, {}, {}, 0.4});
  r.points.push_back({{0.4, 0.2}, {}, {}, {}, 0.8});
  r.points.push_back({{0.3, 0.3}, {}, {}, {}, 1.2});
  ASSERT_TRUE(driver_->execute_trajectory("head", r, 12).ok);
  ASSERT_TRUE(wait_for_phase("head", TrajectoryPhase::Succeeded, 12));
  let_time_pass(0.2);
  const auto q = positions();
  EXPECT_NEAR(q[index("HEAD_JOINT0")], 0.3, kJointTolRad);
  EXPECT_NEAR(q[index("HEAD_JOINT1")], 0.3, kJointTolRad);
}

TEST_P(HalContract, NewerTrajectoryPreemptsTheRunningOne) {
  bring_up();
  ASSERT_TRUE(driver_->execute_trajectory("larm", larm_lift(-0.8, -1.2, 8.0), 21).ok);
  ASSERT_TRUE(wait_for([&] { return driver_->trajectory_progress("larm").progress > 0.02; }));
  ASSERT_TRUE(driver_->execute_trajectory("larm", larm_lift(-0.2, -1.7, 1.5), 22).ok);
  const TrajectoryProgress now = driver_->trajectory_progress("larm");
  EXPECT_EQ(now.trajectory_id, 22u);
  ASSERT_TRUE(wait_for_phase("larm", TrajectoryPhase::Succeeded, 22));
  let_time_pass(0.2);
  const auto q = positions();
  EXPECT_NEAR(q[index("LARM_JOINT1")], -0.2, kJointTolRad);
  EXPECT_NEAR(q[index("LARM_JOINT2")], -1.7, kJointTolRad);
  // the first one never comes back
  let_time_pass(0.5);
  EXPECT_NEAR(positions()[index("LARM_JOINT1")], -0.2, kJointTolRad);
}

TEST_P(HalContract, DeactivateMidTrajectoryAbortsAndHolds) {
  bring_up();
  ASSERT_TRUE(driver_->execute_trajectory("larm", larm_lift(-1.0, -1.0, 6.0), 31).ok);
  ASSERT_TRUE(wait_for([&] { return driver_->trajectory_progress("larm").progress > 0.1; }));
  ASSERT_TRUE(driver_->deactivate().ok);
  const TrajectoryProgress p = driver_->trajectory_progress("larm");
  EXPECT_EQ(p.trajectory_id, 31u);
  EXPECT_EQ(p.phase, TrajectoryPhase::Aborted);
  EXPECT_FALSE(p.reason.empty());
  let_time_pass(0.2);  // a physical arm comes to rest
  const auto held = positions();
  EXPECT_GT(std::abs(held[index("LARM_JOINT1")] - (-1.0)), 0.05) << "stopped short of the goal";
  let_time_pass(0.5);
  expect_near(positions(), held, kJointTolRad, "held after deactivate");
  EXPECT_EQ(driver_->trajectory_progress("larm").phase, TrajectoryPhase::Aborted);
}

TEST_P(HalContract, StopTrajectoryAbortsOneGroupAndHoldsItWhileTheOthersGoOn) {
  bring_up();
  ASSERT_TRUE(driver_->execute_trajectory("larm", larm_lift(-1.0, -1.0, 6.0), 41).ok);
  TrajectoryRequest head;
  head.joint_names = {"HEAD_JOINT0"};
  head.points.push_back({{0.3}, {}, {}, {}, 1.5});
  ASSERT_TRUE(driver_->execute_trajectory("head", head, 42).ok);
  ASSERT_TRUE(wait_for([&] { return driver_->trajectory_progress("larm").progress > 0.1; }));
  ASSERT_TRUE(driver_->stop_trajectory("larm", "its client is gone").ok);
  const TrajectoryProgress p = driver_->trajectory_progress("larm");
  EXPECT_EQ(p.trajectory_id, 41u);
  EXPECT_EQ(p.phase, TrajectoryPhase::Aborted);
  EXPECT_EQ(p.reason, "its client is gone");
  let_time_pass(0.2);  // a physical arm comes to rest
  const auto held = positions();
  EXPECT_GT(std::abs(held[index("LARM_JOINT1")] - (-1.0)), 0.05) << "stopped short of the goal";
  ASSERT_TRUE(wait_for_phase("head", TrajectoryPhase::Succeeded, 42)) << "the head's trajectory was stopped too";
  let_time_pass(0.5);
  EXPECT_NEAR(positions()[index("LARM_JOINT1")], held[index("LARM_JOINT1")], kJointTolRad) << "larm held";
  EXPECT_EQ(driver_->state(), LifecycleState::Active) << "stopping one group keeps the driver active";
  EXPECT_TRUE(driver_->stop_trajectory("larm", "again").ok) << "stopping a group at rest is no error";
  EXPECT_FALSE(driver_->stop_trajectory("tail", "x").ok);
  EXPECT_TRUE(driver_->execute_trajectory("larm", larm_lift(-0.3, -1.6, 1.0), 43).ok) << "the group takes new ones";
}

// Every kind of bad trajectory is refused, with a reason, and nothing moves.
TEST_P(HalContract, RefusesBadTrajectoriesAndDoesNotMove) {
  bring_up();
  const std::vector<double> before = positions();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    const char* what;
    std::string group;
    TrajectoryRequest request;
  };
  std::vector<Case> cases;
  auto good = larm_lift(-0.3, -1.6, 1.0);
  auto add = [&](const char* what, const std::function<void(TrajectoryRequest&)>& spoil,
                 std::string group = "larm") {
    TrajectoryRequest r = good;
    spoil(r);
    cases.push_back({what, std::move(group), std::move(r)});
  };
  add("unknown joint", [](auto& r) { r.joint_names[0] = "LARM_JOINT7"; });
  add("joint of another group", [](auto& r) { r.joint_names[0] = "RARM_JOINT1"; });
  add("duplicate joint", [](auto& r) { r.joint_names[1] = r.joint_names[0]; });
  add("no joint names", [](auto& r) { r.joint_names.clear(); });
  add("no points", [](auto& r) { r.points.clear(); });
  add("mismatched positions", [](auto& r) { r.points[0].positions.pop_back(); });
  add("mismatched velocities", [](auto& r) { r.points[0].velocities = {0.0}; });
  add("NaN position", [nan](auto& r) { r.points[0].positions[0] = nan; });
  add("infinite time", [](auto& r) { r.points[0].time_from_start_s = std::numeric_limits<double>::infinity(); });
  add("outside limits", [](auto& r) { r.points[0].positions[0] = 1.5; });
  add("too fast", [](auto& r) { r.points[0].time_from_start_s = 0.01; });
  add("too fast velocity", [](auto& r) { r.points[0].velocities = {50.0, 0.0}; });
  add("time zero", [](auto& r) { r.points[0].time_from_start_s = 0.0; });
  add("non-increasing time", [](auto& r) { r.points.push_back(r.points[0]); });
  add("too long", [](auto& r) { r.points[0].time_from_start_s = 1e6; });
  add("unknown group", [](auto&) {}, "leftarm");
  for (const Case& c : cases) {
    const Status s = driver_->execute_trajectory(c.group, c.request, 41);
    EXPECT_FALSE(s.ok) << c.what;
    EXPECT_FALSE(s.reason.empty()) << c.what;
  }
  EXPECT_NE(driver_->trajectory_progress("larm").trajectory_id, 41u);
  let_time_pass(0.3);
  expect_near(positions(), before, kJointTolRad, "after refusals");
}

TEST_P(HalContract, RefusesUnknownGroupHandAndCameraNamingTheKnownOnes) {
  bring_up();
  const Status exec = driver_->execute_trajectory("leftarm", larm_lift(-0.3, -1.6, 1.0), 1);
  EXPECT_FALSE(exec.ok);
  EXPECT_THAT(exec.reason, HasSubstr("larm"));
  const Status grip = driver_->command_gripper("lefthand", GripperAction::Open);
  EXPECT_FALSE(grip.ok);
  EXPECT_THAT(grip.reason, HasSubstr("lhand"));
  GripperStateSample g;
  EXPECT_FALSE(driver_->read_gripper("lefthand", g).ok);
  CameraImage image;
  const Status cam = driver_->capture_image("chest_camera", image);
  EXPECT_FALSE(cam.ok);
  EXPECT_THAT(cam.reason, HasSubstr("head_camera"));
  CameraIntrinsics k;
  EXPECT_FALSE(driver_->camera_intrinsics("chest_camera", k).ok);
  EXPECT_THAT(driver_->trajectory_progress("leftarm").reason, HasSubstr("larm"));
}

// --- grippers ---------------------------------------------------------------------------

TEST_P(HalContract, GripperClosesAndOpens) {
  bring_up();
  for (const Gripper& gripper : model_->grippers()) {
    GripperStateSample g;
    ASSERT_TRUE(driver_->read_gripper(gripper.hand, g).ok);
    EXPECT_EQ(g.phase, GripperPhase::Open) << gripper.hand;
    EXPECT_NEAR(g.width_m, gripper.open_width_m, kWidthTolM);

    ASSERT_TRUE(driver_->command_gripper(gripper.hand, GripperAction::Close).ok);
    ASSERT_TRUE(wait_for([&] {
      return driver_->read_gripper(gripper.hand, g).ok && g.phase == GripperPhase::Closed;
    })) << gripper.hand << " is " << to_string(g.phase);
    let_time_pass(0.1);
    ASSERT_TRUE(driver_->read_gripper(gripper.hand, g).ok);
    EXPECT_NEAR(g.width_m, gripper.closed_width_m, kWidthTolM) << gripper.hand;

    ASSERT_TRUE(driver_->command_gripper(gripper.hand, GripperAction::Open).ok);
    ASSERT_TRUE(wait_for([&] {
      return driver_->read_gripper(gripper.hand, g).ok && g.phase == GripperPhase::Open;
    })) << gripper.hand << " is " << to_string(g.phase);
    let_time_pass(0.1);
    ASSERT_TRUE(driver_->read_gripper(gripper.hand, g).ok);
    EXPECT_NEAR(g.width_m, gripper.open_width_m, kWidthTolM) << gripper.hand;
  }
}

// --- cameras ----------------------------------------------------------------------------

TEST_P(HalContract, CameraImageHasTheSpecSizeAndPose) {
  ASSERT_TRUE(driver_->configure().ok);  // images are state: readable while inactive
  for (const CameraSpec& spec : model_->cameras()) {
    CameraImage image;
    const Status s = driver_->capture_image(spec.name, image);
    ASSERT_TRUE(s.ok) << s.reason;
    EXPECT_EQ(image.width_px, spec.width_px);
    EXPECT_EQ(image.height_px, spec.height_px);
    EXPECT_EQ(image.rgb.size(), static_cast<std::size_t>(3 * spec.width_px * spec.height_px));
    const Eigen::Isometry3d expected = link_pose(*model_, spec.optical_frame, positions());
    EXPECT_LT((image.world_from_optical.translation() - expected.translation()).norm(), 0.01);
    EXPECT_GT(image.world_from_optical.linear().col(2).dot(expected.linear().col(2)), std::cos(0.02));

    CameraIntrinsics k;
    ASSERT_TRUE(driver_->camera_intrinsics(spec.name, k).ok);
    // A pinhole whose width spans the field of view, square pixels, centred (ROS: pixel
    // centres at integer coordinates).
    EXPECT_EQ(k.width_px, spec.width_px);
    EXPECT_EQ(k.height_px, spec.height_px);
    EXPECT_NEAR(k.fx_px, 0.5 * spec.width_px / std::tan(0.5 * spec.horizontal_fov_rad), 1e-9);
    EXPECT_DOUBLE_EQ(k.fy_px, k.fx_px);
    EXPECT_DOUBLE_EQ(k.cx_px, 0.5 * (spec.width_px - 1));
    EXPECT_DOUBLE_EQ(k.cy_px, 0.5 * (spec.height_px - 1));
    EXPECT_EQ(k.optical_frame, spec.optical_frame);
  }
}

// --- clock ------------------------------------------------------------------------------

TEST_P(HalContract, RobotClockIsMonotonic) {
  bring_up();
  // keep something moving so that a fast-mode simulation advances its clock
  ASSERT_TRUE(driver_->execute_trajectory("head", [] {
    TrajectoryRequest r;
    r.joint_names = {"HEAD_JOINT0"};
    r.points.push_back({{0.3}, {}, {}, {}, 0.5});
    return r;
  }(), 51).ok);
  double previous = driver_->now_s();
  double previous_stamp = -std::numeric_limits<double>::infinity();
  JointStateSample s;
  for (int i = 0; i < 200; ++i) {
    const double now = driver_->now_s();
    EXPECT_GE(now, previous);
    previous = now;
    ASSERT_TRUE(driver_->read_joint_states(s).ok);
    EXPECT_GE(s.stamp_s, previous_stamp);
    previous_stamp = s.stamp_s;
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  EXPECT_FALSE(driver_->clock_mode().empty());
}

INSTANTIATE_TEST_SUITE_P(Drivers, HalContract, ::testing::ValuesIn(driver_names()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string name = info.param;
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace nuno::hal
