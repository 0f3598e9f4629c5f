#pragma once
// The robot as the URDF describes it: controlled joints with their limits, joint groups,
// grippers and cameras. Immutable once loaded; shared by the HAL, its drivers and tests.

#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace urdf {
class ModelInterface;
}

namespace nuno::hal {

/// A URDF that cannot serve as a robot model. what() names the file and what to fix.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Limits of one revolute joint, as the URDF's <limit> gives them.
struct JointLimits {
  double lower_rad = 0;
  double upper_rad = 0;
  double velocity_rad_s = 0;  // the real controller's limit (hrpsys uvlimit), not URDF's placeholder
  double effort_nm = 0;
};

/// One controlled joint (published in joint_states, commanded by trajectories).
struct Joint {
  std::string name;                 // e.g. LARM_JOINT0
  JointLimits limits;
  double initial_position_rad = 0;  // the pose the robot starts in (hrpsys initial pose)
};

/// A named set of joints commanded together by one JointTrajectory (torso, head, larm, rarm).
struct JointGroup {
  std::string name;
  std::vector<std::string> joint_names;  // group order
  std::vector<std::size_t> joint_indices;  // into RobotModel::joints(), same order
};

/// A two-finger gripper at the end of an arm group. The real robot drives it by digital
/// I/O (open/closed only); the simulation moves its prismatic finger joints.
struct Gripper {
  std::string hand;                        // lhand, rhand
  std::string group;                       // the arm it hangs from: larm, rarm
  std::string link;                        // the hand link (tool frame) in the URDF
  std::vector<std::string> finger_joints;  // prismatic joints in the URDF, not in joint_states
  double open_width_m = 0;                 // distance between the fingers when open
  double closed_width_m = 0;               // ... when closed on nothing
  double motion_time_s = 0;                // time to open or close fully
};

/// A camera mounted on a URDF frame, looking along +z of that (optical) frame,
/// +x right and +y down in the image, as ROS's optical frames do.
struct CameraSpec {
  std::string name;                // head_camera
  std::string optical_frame;       // a URDF link name
  int width_px = 0;
  int height_px = 0;
  double horizontal_fov_rad = 0;   // full angle across the image width
};

/// The robot model loaded from a URDF plus nuno's extension elements in the same file:
///   <group name="larm"><joint name="LARM_JOINT0" initial="0.01"/>...</group>
///   <gripper hand="lhand" group="larm" link="LHAND_LINK" open_width="0.08"
///            closed_width="0.0" motion_time="0.5"><joint name="LHAND_FINGER_L"/>...</gripper>
///   <camera name="head_camera" frame="head_camera_optical_frame" width="640"
///           height="480" horizontal_fov="1.0472"/>
/// (urdfdom ignores elements it does not know.) Every group joint must be a revolute
/// joint of the URDF with limits; every finger joint prismatic; every frame a link.
class RobotModel {
 public:
  /// Loads and checks `path`. Throws ModelError naming the file and the fix.
  static std::shared_ptr<const RobotModel> from_urdf_file(const std::filesystem::path& path);
  /// Same, from the URDF text; `source` names it in errors (a path or a topic).
  static std::shared_ptr<const RobotModel> from_urdf_string(const std::string& urdf_xml,
                                                            const std::string& source);

  const std::string& name() const { return name_; }
  const std::string& urdf_xml() const { return urdf_xml_; }
  /// The parsed URDF, for kinematics and for building a simulation from it.
  const urdf::ModelInterface& urdf() const { return *urdf_; }

  /// Controlled joints, in group order (torso, head, rarm, larm for NEXTAGE: hrpsys order).
  const std::vector<Joint>& joints() const { return joints_; }
  std::optional<std::size_t> joint_index(std::string_view joint_name) const;
  std::vector<double> initial_positions_rad() const;

  const std::vector<JointGroup>& groups() const { return groups_; }
  /// nullptr when there is no such group.
  const JointGroup* group(std::string_view group_name) const;

  const std::vector<Gripper>& grippers() const { return grippers_; }
  const Gripper* gripper(std::string_view hand) const;

  const std::vector<CameraSpec>& cameras() const { return cameras_; }
  const CameraSpec* camera(std::string_view camera_name) const;

 private:
  RobotModel() = default;

  std::string name_;
  std::string urdf_xml_;
  std::shared_ptr<urdf::ModelInterface> urdf_;
  std::vector<Joint> joints_;
  std::vector<JointGroup> groups_;
  std::vector<Gripper> grippers_;
  std::vector<CameraSpec> cameras_;
};

}  // namespace nuno::hal
