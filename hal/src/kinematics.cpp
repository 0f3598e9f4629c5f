// Forward kinematics by walking the urdfdom tree from a link up to the root.

#include "nuno/hal/kinematics.hpp"

#include <stdexcept>

#include <urdf_model/model.h>

namespace nuno::hal {
namespace {

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  // urdfdom stores the origin's rpy as a quaternion built the URDF way (fixed axes:
  // R = Rz(yaw) Ry(pitch) Rx(roll)), so the quaternion is the rotation as is.
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return t;
}

}  // namespace

Eigen::Isometry3d link_pose(const RobotModel& model, const std::string& link,
                            std::span<const double> joint_position_rad, double finger_position_m) {
  if (joint_position_rad.size() != model.joints().size()) {
    throw std::invalid_argument("link_pose: got " + std::to_string(joint_position_rad.size()) +
                                " joint positions, the model has " +
                                std::to_string(model.joints().size()) + " joints");
  }
  const urdf::ModelInterface& urdf = model.urdf();
  auto current = urdf.getLink(link);
  if (!current) throw std::invalid_argument("link_pose: the URDF has no link '" + link + "'");

  Eigen::Isometry3d root_from_link = Eigen::Isometry3d::Identity();
  while (current->parent_joint) {
    const urdf::Joint& joint = *current->parent_joint;
    const Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    switch (joint.type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS: {
        const auto index = model.joint_index(joint.name);
        const double q = index ? joint_position_rad[*index] : 0.0;
        motion.linear() = Eigen::AngleAxisd(q, axis.normalized()).toRotationMatrix();
        break;
      }
      case urdf::Joint::PRISMATIC:
        motion.translation() = finger_position_m * axis.normalized();
        break;
      default:  // fixed; floating and planar joints are taken at their origin
        break;
    }
    root_from_link = to_isometry(joint.parent_to_joint_origin_transform) * motion * root_from_link;
    current = urdf.getLink(joint.parent_link_name);
    if (!current) {
      throw std::logic_error("link_pose: joint '" + joint.name + "' has no parent link '" +
                             joint.parent_link_name + "' (urdfdom accepted a broken tree)");
    }
  }
  return root_from_link;
}

}  // namespace nuno::hal
