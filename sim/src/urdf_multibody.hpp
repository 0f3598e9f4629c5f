#pragma once
// The Simbody multibody of a URDF: every moving joint a mobilizer (revolute: Pin,
// prismatic: Slider) carrying its child link as a body; links on fixed joints are merged
// into their parent's body (the root and what is fixed to it are Ground). Nothing about
// the robot is hand-coded here; it all comes from the URDF.
// Internal to the sim module (Simbody types must not leak into public headers).

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include "simbody.hpp"

#include "nuno/hal/robot_model.hpp"

namespace nuno::sim {

/// One non-fixed URDF joint as a one-mobility Simbody mobilizer.
struct ActuatedJoint {
  std::string name;
  SimTK::MobilizedBodyIndex mobod;
  int u_index = 0;            // into State::getU() (and the mobility force vector)
  int q_index = 0;            // into State::getQ()
  bool prismatic = false;     // Slider (metres) rather than Pin (radians)
  double lower = 0;           // URDF position limits, rad or m (0, 0 when unlimited)
  double upper = 0;
  double effort_limit = 0;    // N m or N; 0 means unlimited
  double damping = 0;         // URDF <dynamics damping>, N m s/rad or N s/m
  int model_joint = -1;       // RobotModel::joints() index, or -1 (finger, passive)
  int mimic_of = -1;          // index into joints() of the joint it mimics, or -1
  double mimic_multiplier = 1;
  double mimic_offset = 0;
  Eigen::Vector3d axis_body = Eigen::Vector3d::UnitZ();  // unit joint axis in the child body frame
};

/// One URDF link: the body it belongs to (Ground for the root and everything fixed to it)
/// and where it sits on that body. Links on fixed joints are merged into their parent's
/// body, so that only moving parts cost anything in the dynamics.
struct LinkBody {
  std::string name;
  SimTK::MobilizedBodyIndex mobod;
  SimTK::Transform body_from_link;  // identity for the link that owns the body
};

/// The Simbody system built from a RobotModel's URDF, with gravity, URDF joint damping
/// (MobilityLinearDamper) and a DiscreteForces element through which the controller
/// applies joint efforts.
/// Realize the state before asking for poses; all accessors are const and allocate nothing.
class UrdfMultibody {
 public:
  /// Builds the system and realizes its topology. Throws hal::ModelError for joints Simbody
  /// cannot represent here (floating, planar) or a URDF without a root link.
  explicit UrdfMultibody(const hal::RobotModel& model, double gravity_m_s2 = 9.80665);
  UrdfMultibody(const UrdfMultibody&) = delete;
  UrdfMultibody& operator=(const UrdfMultibody&) = delete;

  SimTK::MultibodySystem& system() { return system_; }
  const SimTK::MultibodySystem& system() const { return system_; }
  const SimTK::SimbodyMatterSubsystem& matter() const { return matter_; }
  const SimTK::Force::Gravity& gravity() const { return gravity_; }
  const SimTK::Force::DiscreteForces& efforts() const { return efforts_; }

  /// Every non-fixed joint: the model's joints first in RobotModel::joints() order, then
  /// the others (finger sliders, any passive joint) in URDF tree order.
  const std::vector<ActuatedJoint>& joints() const { return joints_; }
  std::size_t model_joint_count() const { return model_joint_count_; }
  /// Index into joints() of a URDF joint name, or -1.
  int joint_index(const std::string& name) const;

  /// Every URDF link, in URDF tree order (root first).
  const std::vector<LinkBody>& links() const { return links_; }
  /// Index into links() of a link name, or -1.
  int link_index(const std::string& name) const;
  /// Number of mobilized bodies, Ground included (fixed links do not add any).
  int body_count() const { return matter_.getNumBodies(); }

  /// A default state (all joint positions 0, at rest, time 0) realized to Model stage.
  const SimTK::State& default_state() const { return default_state_; }

  /// Pose in the root frame of links()[link] in a state realized to Position stage.
  Eigen::Isometry3d link_pose(const SimTK::State& state, int link) const;

 private:
  // The link and its fixed descendants, with their poses in its frame.
  void collect_fixed(const hal::RobotModel& model, const std::string& link_name,
                     const SimTK::Transform& body_from_link, std::vector<LinkBody>& out) const;
  // Adds the body of `link_name` (already created as `body`) and, recursively, its children.
  void add_children(const hal::RobotModel& model, const std::vector<LinkBody>& merged, SimTK::MobilizedBody& body);

  SimTK::MultibodySystem system_;
  SimTK::SimbodyMatterSubsystem matter_;
  SimTK::GeneralForceSubsystem forces_;
  SimTK::Force::Gravity gravity_;
  SimTK::Force::DiscreteForces efforts_;
  std::vector<ActuatedJoint> joints_;
  std::size_t model_joint_count_ = 0;
  std::vector<LinkBody> links_;
  SimTK::State default_state_;
};

/// Converts a Simbody transform to Eigen.
Eigen::Isometry3d to_eigen(const SimTK::Transform& transform);

}  // namespace nuno::sim
