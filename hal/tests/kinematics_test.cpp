// Forward kinematics against hand computations.

#include "nuno/hal/kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace nuno::hal {
namespace {

std::shared_ptr<const RobotModel> nextage() { return RobotModel::from_urdf_file(NUNO_URDF_PATH); }

TEST(Kinematics, ShoulderSitsAtItsJointOriginWhateverTheArmDoes) {
  const auto model = nextage();
  auto q = model->initial_positions_rad();
  const Eigen::Vector3d expected(0, 0.145, 0.97 + 0.370296);
  EXPECT_TRUE(link_pose(*model, "LARM_JOINT0_Link", q).translation().isApprox(expected, 1e-9));
  q[*model->joint_index("LARM_JOINT0")] = 1.0;
  q[*model->joint_index("LARM_JOINT1")] = -0.5;
  EXPECT_TRUE(link_pose(*model, "LARM_JOINT1_Link", q).translation().isApprox(expected, 1e-9));
  // ... unless the chest turns: a yaw of pi/2 swings the shoulder to -x
  q[0] = M_PI / 2;
  EXPECT_TRUE(link_pose(*model, "LARM_JOINT0_Link", q).translation().isApprox(
      Eigen::Vector3d(-0.145, 0, 0.97 + 0.370296), 1e-9));
}

TEST(Kinematics, ToolFramePointsDownAboveTheTableInTheInitialPose) {
  const auto model = nextage();
  const auto q = model->initial_positions_rad();
  // values from an independent (pure-Python) chain computation of the same URDF numbers
  const Eigen::Isometry3d left = link_pose(*model, "LHAND_TOOL_FRAME", q);
  EXPECT_NEAR(left.translation().x(), 0.3259, 1e-3);
  EXPECT_NEAR(left.translation().y(), 0.1823, 1e-3);
  EXPECT_NEAR(left.translation().z(), 0.8426, 1e-3);
  EXPECT_LT(left.linear().col(0).z(), -0.99);  // tool axis (x) points down
  const Eigen::Isometry3d right = link_pose(*model, "RHAND_TOOL_FRAME", q);
  EXPECT_NEAR(right.translation().y(), -0.1823, 1e-3);
  EXPECT_NEAR(right.translation().x(), left.translation().x(), 1e-9);
}

TEST(Kinematics, HeadCameraLooksDownAtTheTable) {
  const auto model = nextage();
  const auto q = model->initial_positions_rad();
  const Eigen::Isometry3d camera = link_pose(*model, "head_camera_optical_frame", q);
  EXPECT_TRUE(camera.translation().isApprox(Eigen::Vector3d(0.06, 0, 0.97 + 0.5695 + 0.095), 1e-9));
  const Eigen::Vector3d forward = camera.linear().col(2);  // optical z
  EXPECT_NEAR(forward.x(), std::cos(1.1), 1e-9);
  EXPECT_NEAR(forward.z(), -std::sin(1.1), 1e-9);
  EXPECT_NEAR(camera.linear().col(0).y(), -1.0, 1e-9);  // image x = robot's right
  // the optical axis meets the table top (z = 0.80) in front of the robot
  const double s = (0.80 - camera.translation().z()) / forward.z();
  EXPECT_NEAR(camera.translation().x() + s * forward.x(), 0.485, 0.01);
}

TEST(Kinematics, UsesFixedAxisRollPitchYaw) {
  const std::string xml = R"(<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
    <joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1 2 3" rpy="0.3 0.2 0.1"/>
      <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    <joint name="f" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/>
      <limit lower="0" upper="1" effort="1" velocity="1"/></joint>
    <group name="g"><joint name="j"/></group></robot>)";
  const auto model = RobotModel::from_urdf_string(xml, "rpy.urdf");
  const double q = 0.7;
  const Eigen::Matrix3d r_origin = (Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  const Eigen::Matrix3d expected = r_origin * Eigen::AngleAxisd(q, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double positions[] = {q};
  const Eigen::Isometry3d b = link_pose(*model, "b", positions);
  EXPECT_TRUE(b.linear().isApprox(expected, 1e-12));
  EXPECT_TRUE(b.translation().isApprox(Eigen::Vector3d(1, 2, 3), 1e-12));
  const Eigen::Isometry3d c = link_pose(*model, "c", positions, 0.25);
  EXPECT_TRUE(c.translation().isApprox(Eigen::Vector3d(1, 2, 3) + expected.col(1) * 0.25, 1e-12));
}

TEST(Kinematics, RefusesUnknownLinkAndWrongSize) {
  const auto model = nextage();
  const auto q = model->initial_positions_rad();
  EXPECT_THROW(link_pose(*model, "NO_SUCH_LINK", q), std::invalid_argument);
  const std::vector<double> short_q(3, 0.0);
  EXPECT_THROW(link_pose(*model, "WAIST", short_q), std::invalid_argument);
}

}  // namespace
}  // namespace nuno::hal
