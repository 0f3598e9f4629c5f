// The robot model: nextage.urdf loads as the HAL expects, and broken descriptions are
// refused with messages that name the file and the fix.

#include "nuno/hal/robot_model.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <urdf_model/model.h>

#include <string>

namespace nuno::hal {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<const RobotModel> nextage() { return RobotModel::from_urdf_file(NUNO_URDF_PATH); }

TEST(NextageUrdf, LoadsFifteenJointsInHrpsysOrder) {
  const auto model = nextage();
  const std::vector<std::string> expected = {
      "CHEST_JOINT0", "HEAD_JOINT0", "HEAD_JOINT1", "RARM_JOINT0", "RARM_JOINT1",
      "RARM_JOINT2",  "RARM_JOINT3", "RARM_JOINT4", "RARM_JOINT5", "LARM_JOINT0",
      "LARM_JOINT1",  "LARM_JOINT2", "LARM_JOINT3", "LARM_JOINT4", "LARM_JOINT5"};
  ASSERT_EQ(model->joints().size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(model->joints()[i].name, expected[i]);
    EXPECT_EQ(model->joint_index(expected[i]), i);
  }
  EXPECT_FALSE(model->joint_index("LHAND_FINGER_L"));
}

TEST(NextageUrdf, HasFourGroupsTwoGrippersOneCamera) {
  const auto model = nextage();
  ASSERT_EQ(model->groups().size(), 4u);
  EXPECT_EQ(model->groups()[0].name, "torso");
  EXPECT_EQ(model->groups()[1].name, "head");
  EXPECT_EQ(model->groups()[2].name, "rarm");
  EXPECT_EQ(model->groups()[3].name, "larm");
  ASSERT_NE(model->group("larm"), nullptr);
  EXPECT_EQ(model->group("larm")->joint_indices.front(), 9u);
  EXPECT_EQ(model->group("nope"), nullptr);

  ASSERT_EQ(model->grippers().size(), 2u);
  const Gripper* lhand = model->gripper("lhand");
  ASSERT_NE(lhand, nullptr);
  EXPECT_EQ(lhand->group, "larm");
  EXPECT_EQ(lhand->finger_joints.size(), 2u);
  EXPECT_GT(lhand->open_width_m, lhand->closed_width_m);
  EXPECT_GT(lhand->motion_time_s, 0);
  ASSERT_NE(model->gripper("rhand"), nullptr);

  ASSERT_EQ(model->cameras().size(), 1u);
  const CameraSpec* camera = model->camera("head_camera");
  ASSERT_NE(camera, nullptr);
  EXPECT_EQ(camera->optical_frame, "head_camera_optical_frame");
  EXPECT_EQ(camera->width_px, 640);
  EXPECT_EQ(camera->height_px, 480);
  EXPECT_NEAR(camera->horizontal_fov_rad, 1.0472, 1e-9);
}

TEST(NextageUrdf, CarriesRealLimitsAndTheInitialPose) {
  const auto model = nextage();
  const Joint& larm3 = model->joints()[*model->joint_index("LARM_JOINT3")];
  EXPECT_NEAR(larm3.limits.lower_rad, -1.8326, 1e-9);
  EXPECT_NEAR(larm3.limits.upper_rad, 2.87979, 1e-9);
  EXPECT_NEAR(larm3.limits.velocity_rad_s, 4.6076692, 1e-9);
  EXPECT_NEAR(larm3.initial_position_rad, -0.26529, 1e-9);
  EXPECT_NEAR(model->joints()[*model->joint_index("RARM_JOINT2")].limits.velocity_rad_s, 3.7524579, 1e-9);
  EXPECT_NEAR(model->joints()[*model->joint_index("LARM_JOINT2")].limits.velocity_rad_s, 3.9968040, 1e-9);
  const auto initial = model->initial_positions_rad();
  ASSERT_EQ(initial.size(), 15u);
  EXPECT_NEAR(initial[*model->joint_index("RARM_JOINT2")], -1.74533, 1e-9);
  EXPECT_EQ(initial[0], 0.0);
}

TEST(NextageUrdf, HasWorldRootTableAndMirroredInertias) {
  const auto model = nextage();
  EXPECT_EQ(model->urdf().getRoot()->name, "world");
  ASSERT_TRUE(model->urdf().getLink("table"));
  const auto l1 = model->urdf().getLink("LARM_JOINT1_Link");
  const auto r1 = model->urdf().getLink("RARM_JOINT1_Link");
  ASSERT_TRUE(l1->inertial && r1->inertial);
  EXPECT_DOUBLE_EQ(l1->inertial->origin.position.y, -r1->inertial->origin.position.y);
  EXPECT_DOUBLE_EQ(l1->inertial->iyz, -r1->inertial->iyz);
  EXPECT_DOUBLE_EQ(l1->inertial->ixx, r1->inertial->ixx);
  // every link but the bare frames has something to draw
  for (const auto& [name, link] : model->urdf().links_) {
    const bool frame = name == "world" || name.find("TOOL_FRAME") != std::string::npos ||
                       name == "head_camera_optical_frame";
    EXPECT_EQ(link->visual != nullptr, !frame) << name;
  }
}

// --- broken descriptions ------------------------------------------------------------------

const char* const kArm = R"(
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="finger"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/></joint>
  <joint name="f" type="prismatic"><parent link="l2"/><child link="finger"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/></joint>
)";

std::string urdf_with(const std::string& extensions) {
  return std::string("<robot name=\"mini\">") + kArm + extensions + "</robot>";
}

std::string load_error(const std::string& xml) {
  try {
    RobotModel::from_urdf_string(xml, "mini.urdf");
  } catch (const ModelError& e) {
    return e.what();
  }
  ADD_FAILURE() << "the model loaded but should not have";
  return {};
}

TEST(RobotModelErrors, LoadsAMinimalValidDescription) {
  const auto model = RobotModel::from_urdf_string(
      urdf_with(R"(<group name="arm"><joint name="j1" initial="0.5"/></group>
                   <gripper hand="h" group="arm" link="l2" open_width="0.08" closed_width="0" motion_time="0.5">
                     <joint name="f"/></gripper>
                   <camera name="c" frame="l2" width="64" height="48" horizontal_fov="1"/>)"),
      "mini.urdf");
  EXPECT_EQ(model->name(), "mini");
  EXPECT_EQ(model->joints().size(), 1u);
  EXPECT_DOUBLE_EQ(model->joints()[0].initial_position_rad, 0.5);
}

TEST(RobotModelErrors, RefusesMissingFile) {
  try {
    RobotModel::from_urdf_file("/nonexistent/robot.urdf");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/robot.urdf"));
    EXPECT_THAT(e.what(), HasSubstr("check the path"));
  }
}

TEST(RobotModelErrors, RefusesMalformedXml) {
  const std::string error = load_error("<robot name=\"x\"><link name=\"a\"></robot>");
  EXPECT_THAT(error, HasSubstr("mini.urdf"));
  EXPECT_THAT(error, HasSubstr("malformed XML"));
}

TEST(RobotModelErrors, RefusesNonUrdfRoot) {
  EXPECT_THAT(load_error("<robots/>"), HasSubstr("not <robot>"));
}

TEST(RobotModelErrors, RefusesUrdfThatUrdfdomRejects) {
  // a joint whose child link does not exist
  const std::string error = load_error(R"(<robot name="x"><link name="a"/>
    <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>)");
  EXPECT_THAT(error, HasSubstr("urdfdom refused"));
}

TEST(RobotModelErrors, RefusesDescriptionWithoutGroups) {
  EXPECT_THAT(load_error(urdf_with("")), HasSubstr("no <group> elements"));
}

TEST(RobotModelErrors, RefusesUnknownJointInGroup) {
  const std::string error = load_error(urdf_with(R"(<group name="arm"><joint name="j9"/></group>)"));
  EXPECT_THAT(error, HasSubstr("'j9'"));
  EXPECT_THAT(error, HasSubstr("does not have"));
  EXPECT_THAT(error, HasSubstr("line"));
}

TEST(RobotModelErrors, RefusesGroupJointThatIsNotRevolute) {
  EXPECT_THAT(load_error(urdf_with(R"(<group name="arm"><joint name="j2"/></group>)")),
              HasSubstr("'j2' is continuous"));
  EXPECT_THAT(load_error(urdf_with(R"(<group name="arm"><joint name="f"/></group>)")),
              HasSubstr("'f' is prismatic"));
}

TEST(RobotModelErrors, RefusesGroupJointWithoutUsableLimits) {
  const std::string xml = R"(<robot name="x"><link name="a"/><link name="b"/>
    <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
      <limit lower="1" upper="-1" effort="1" velocity="1"/></joint>
    <group name="g"><joint name="j"/></group></robot>)";
  EXPECT_THAT(load_error(xml), HasSubstr("no usable <limit>"));
}

TEST(RobotModelErrors, RefusesJointInTwoGroups) {
  const std::string error = load_error(
      urdf_with(R"(<group name="a"><joint name="j1"/></group><group name="b"><joint name="j1"/></group>)"));
  EXPECT_THAT(error, HasSubstr("in group 'a' and again in group 'b'"));
}

TEST(RobotModelErrors, RefusesBadNumbers) {
  EXPECT_THAT(load_error(urdf_with(R"(<group name="arm"><joint name="j1" initial="abc"/></group>)")),
              HasSubstr("initial=\"abc\" is not a finite number"));
  EXPECT_THAT(load_error(urdf_with(R"(<group name="arm"><joint name="j1" initial="2"/></group>)")),
              HasSubstr("outside its limits"));
  EXPECT_THAT(load_error(urdf_with(R"(<group name="arm"><joint name="j1"/></group>
      <camera name="c" frame="l2" width="64.5" height="48" horizontal_fov="1"/>)")),
              HasSubstr("whole number"));
}

TEST(RobotModelErrors, RefusesFingerJointThatIsNotPrismatic) {
  const std::string error = load_error(urdf_with(R"(<group name="arm"><joint name="j1"/></group>
      <gripper hand="h" group="arm" link="l2" open_width="0.08" closed_width="0" motion_time="0.5">
        <joint name="j2"/></gripper>)"));
  EXPECT_THAT(error, HasSubstr("finger joint 'j2' is continuous"));
}

TEST(RobotModelErrors, RefusesAFingerJointInTwoGrippers) {
  const std::string error = load_error(urdf_with(R"(<group name="arm"><joint name="j1"/></group>
      <gripper hand="h" group="arm" link="l2" open_width="0.08" closed_width="0" motion_time="0.5">
        <joint name="f"/></gripper>
      <gripper hand="g" group="arm" link="l2" open_width="0.08" closed_width="0" motion_time="0.5">
        <joint name="f"/></gripper>)"));
  EXPECT_THAT(error, HasSubstr("already a finger of gripper 'h'"));
}

TEST(RobotModelErrors, RefusesGripperOfUnknownGroup) {
  const std::string error = load_error(urdf_with(R"(<group name="arm"><joint name="j1"/></group>
      <gripper hand="h" group="leg" link="l2" open_width="0.08" closed_width="0" motion_time="0.5">
        <joint name="f"/></gripper>)"));
  EXPECT_THAT(error, HasSubstr("'leg'"));
  EXPECT_THAT(error, HasSubstr("arm"));
}

TEST(RobotModelErrors, RefusesCameraFrameThatIsNotALink) {
  const std::string error = load_error(urdf_with(R"(<group name="arm"><joint name="j1"/></group>
      <camera name="c" frame="nowhere" width="64" height="48" horizontal_fov="1"/>)"));
  EXPECT_THAT(error, HasSubstr("frame 'nowhere' is not a link"));
}

TEST(RobotModelErrors, RefusesMissingAttribute) {
  EXPECT_THAT(load_error(urdf_with(R"(<group><joint name="j1"/></group>)")), HasSubstr("no name="));
}

}  // namespace
}  // namespace nuno::hal
