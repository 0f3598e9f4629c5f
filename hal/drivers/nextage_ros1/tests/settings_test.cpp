// The [nextage-ros1] settings, the check made before a goal goes to the robot, and the
// generated messages' MD5 sums against the robot's (ROS Noetic's control_msgs 1.5).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <map>

#include "nuno/hal/trajectory.hpp"
#include "nuno/nextage_ros1/driver.hpp"

std::map<std::string, std::string> nuno_ros1_md5_sums();

namespace nuno::nextage_ros1 {
namespace {

using ::testing::HasSubstr;

class Ros1Settings_ : public ::testing::Test {
 protected:
  std::shared_ptr<const hal::RobotModel> model_ = hal::RobotModel::from_urdf_file(NUNO_URDF_PATH);

  static hal::DriverConfig config(std::vector<std::pair<std::string, std::string>> lines) {
    hal::DriverConfig c;
    int line = 20;
    for (auto& [k, v] : lines) c.entries.push_back({k, {v, "hal-robot.conf:" + std::to_string(line++)}});
    return c;
  }
  std::string error_of(std::vector<std::pair<std::string, std::string>> lines) {
    try {
      parse_ros1_settings(config(std::move(lines)), *model_);
    } catch (const hal::DriverConfigError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(Ros1Settings_, DefaultsNameTheBridgesTopicsAndTheHandsCommands) {
  const Ros1Settings s = parse_ros1_settings({}, *model_);
  EXPECT_EQ(s.joint_states_topic, "/joint_states");
  EXPECT_EQ(s.motor_states_topic, "/motor_states");
  EXPECT_EQ(s.trajectory_action, "/{group}_controller/follow_joint_trajectory_action");
  ASSERT_EQ(s.hands.size(), 2u);
  for (const auto& h : s.hands) {
    EXPECT_EQ(h.close.kind, HandCommandRoute::Kind::Service);
    EXPECT_EQ(h.close.name, h.hand == "lhand" ? "/nextage/gripper_l_close" : "/nextage/gripper_r_close");
  }
  ASSERT_EQ(s.image_topics.size(), 1u);
  EXPECT_EQ(s.image_topics[0].second, "/head_camera/image_raw");
}

TEST_F(Ros1Settings_, ReadsEveryKey) {
  const Ros1Settings s = parse_ros1_settings(
      config({{"master_uri", "http://nextage:11311"},
              {"ros_ip", "192.168.128.20"},
              {"motor_states_topic", ""},
              {"lhand_close", "topic /nextage/hand_command gripper_l_close"},
              {"head_camera_image_topic", "/camera/rgb/image_raw"},
              {"state_timeout_s", "0.25"}}),
      *model_);
  EXPECT_EQ(s.master_uri, "http://nextage:11311");
  EXPECT_EQ(s.ros_ip, "192.168.128.20");
  EXPECT_EQ(s.motor_states_topic, "");
  EXPECT_DOUBLE_EQ(s.state_timeout_s, 0.25);
  EXPECT_EQ(s.image_topics[0].second, "/camera/rgb/image_raw");
  const auto& l = s.hands[0].hand == "lhand" ? s.hands[0] : s.hands[1];
  EXPECT_EQ(l.close.kind, HandCommandRoute::Kind::Topic);
  EXPECT_EQ(l.close.name, "/nextage/hand_command");
  EXPECT_EQ(l.close.word, "gripper_l_close");
}

TEST_F(Ros1Settings_, BadLinesNameFileLineKeyAndFix) {
  EXPECT_THAT(error_of({{"master_uri", "nextage:11311"}}),
              AllOf(HasSubstr("hal-robot.conf:20"), HasSubstr("master_uri"), HasSubstr("http://nextage:11311")));
  EXPECT_THAT(error_of({{"master_uri", "http://nextage"}}), HasSubstr("http://HOST:PORT"));
  EXPECT_THAT(error_of({{"master_uri", "http://nextage:0"}}), HasSubstr("http://HOST:PORT"));
  EXPECT_THAT(error_of({{"trajectory_action", "/larm_controller/follow"}}), HasSubstr("{group}"));
  EXPECT_THAT(error_of({{"joint_states_topic", "/joint-states"}}), HasSubstr("absolute ROS name"));
  EXPECT_THAT(error_of({{"joint_states_topic", "//joint_states"}}), HasSubstr("absolute ROS name"));
  EXPECT_THAT(error_of({{"joint_states_topic", "/joint_states/"}}), HasSubstr("absolute ROS name"));
  EXPECT_THAT(error_of({{"joint_states_topic", "joint_states"}}), HasSubstr("absolute ROS name"));
  EXPECT_THAT(error_of({{"state_timeout_s", "0"}}), HasSubstr("0.05..10"));
  EXPECT_THAT(error_of({{"lhand_open", "dio 23"}}), HasSubstr("service /nextage/gripper_l_close"));
  EXPECT_THAT(error_of({{"rhand_open", "topic /nextage/hand_command"}}), HasSubstr("not a hand command route"));
  EXPECT_THAT(error_of({{"servo", "on"}}), AllOf(HasSubstr("unknown setting"), HasSubstr("lhand_close")));
}

// --- the check before forwarding --------------------------------------------------------

class CheckBeforeForwarding : public Ros1Settings_ {
 protected:
  hal::Trajectory larm(double j0_rad, double at_s) const {
    const hal::JointGroup& g = *model_->group("larm");
    hal::Trajectory t;
    t.group = "larm";
    t.joint_indices = g.joint_indices;
    std::vector<double> q;
    for (std::size_t i : g.joint_indices) q.push_back(model_->joints()[i].initial_position_rad);
    t.start_position_rad = q;
    q[0] = j0_rad;
    t.points.push_back({q, std::vector<double>(q.size(), 0.0), at_s});
    return t;
  }
  std::vector<double> initial_ = model_->initial_positions_rad();
};

TEST_F(CheckBeforeForwarding, PassesAValidTrajectory) {
  EXPECT_EQ(check_before_forwarding(*model_, larm(0.3, 2.0), initial_), "");
}

TEST_F(CheckBeforeForwarding, RefusesAPointOutsideTheLimits) {
  EXPECT_THAT(check_before_forwarding(*model_, larm(5.0, 20.0), initial_),
              AllOf(HasSubstr("LARM_JOINT0"), HasSubstr("outside")));
}

TEST_F(CheckBeforeForwarding, RefusesASegmentTooFastFromWhereTheRobotReallyIs) {
  // The same trajectory, but the robot is measured elsewhere than it was validated from.
  std::vector<double> elsewhere = initial_;
  elsewhere[*model_->joint_index("LARM_JOINT0")] = -1.2;
  EXPECT_EQ(check_before_forwarding(*model_, larm(0.3, 0.4), initial_), "");
  EXPECT_THAT(check_before_forwarding(*model_, larm(0.3, 0.4), elsewhere),
              AllOf(HasSubstr("LARM_JOINT0"), HasSubstr("above its limit"), HasSubstr("from where the robot is now")));
}

TEST_F(CheckBeforeForwarding, RefusesVelocitiesAboveTheLimitsOrNotFinite) {
  auto t = larm(0.3, 2.0);
  t.points[0].velocity_rad_s[0] = 4.0;  // LARM_JOINT0's limit: 3.0 rad/s
  EXPECT_THAT(check_before_forwarding(*model_, t, initial_), AllOf(HasSubstr("LARM_JOINT0"), HasSubstr("velocity")));
  t.points[0].velocity_rad_s[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(check_before_forwarding(*model_, t, initial_), HasSubstr("velocity"));
}

// --- the generated messages --------------------------------------------------------------

TEST(GeneratedMessages, Md5SumsMatchTheRobots) {
  // ROS Melodic/Noetic's control_msgs 1.5 (and what any client of hrpsys_ros_bridge checks).
  const std::map<std::string, std::string> expected = {
      {"control_msgs/FollowJointTrajectoryActionGoal", "cff5c1d533bf2f82dd0138d57f4304bb"},
      {"control_msgs/FollowJointTrajectoryActionResult", "c4fb3b000dc9da4fd99699380efcc5d9"},
      {"control_msgs/FollowJointTrajectoryActionFeedback", "d8920dc4eae9fc107e00999cce4be641"},
      {"control_msgs/FollowJointTrajectoryGoal", "69636787b6ecbde4d61d711979bc7ecb"},
      {"control_msgs/FollowJointTrajectoryResult", "493383b18409bfb604b4e26c676401d2"},
      {"control_msgs/FollowJointTrajectoryFeedback", "10817c60c2486ef6b33e97dcd87f4474"},
  };
  const auto actual = nuno_ros1_md5_sums();
  for (const auto& [type, md5] : expected) EXPECT_EQ(actual.at(type), md5) << type;
}

}  // namespace
}  // namespace nuno::nextage_ros1
