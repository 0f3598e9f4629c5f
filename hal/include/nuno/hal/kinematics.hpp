#pragma once
// Forward kinematics straight from the URDF tree with Eigen: the independent computation
// the simulation is checked against, and how a real-robot driver finds its camera pose.

#include <span>
#include <string>

#include <Eigen/Geometry>

#include "nuno/hal/robot_model.hpp"

namespace nuno::hal {

/// Pose of `link` in the URDF root frame ("world" for nextage.urdf), metres, for the given
/// positions of every model joint (RobotModel::joints() order). Joints that are not model
/// joints (fixed joints, fingers) are taken at 0 unless `finger_position_m` is given for
/// prismatic ones. Throws std::invalid_argument for an unknown link or a wrong-size span.
Eigen::Isometry3d link_pose(const RobotModel& model, const std::string& link,
                            std::span<const double> joint_position_rad,
                            double finger_position_m = 0.0);

}  // namespace nuno::hal
