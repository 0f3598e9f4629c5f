#include "urdf_multibody.hpp"

#include <algorithm>
#include <exception>

#include <urdf_model/model.h>

namespace nuno::sim {
namespace {

// Links with no <inertial> (frames, the root's fixed children) still need a body; a
// gram-sized bead keeps the mass matrix regular without changing the dynamics measurably.
constexpr double kTinyMass_kg = 1e-3;
constexpr double kTinyInertia_kg_m2 = 1e-7;

SimTK::Transform to_simbody(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  SimTK::Quaternion q(r.w, r.x, r.y, r.z);  // normalises
  return SimTK::Transform(SimTK::Rotation(q),
                          SimTK::Vec3(pose.position.x, pose.position.y, pose.position.z));
}

// Mass properties of a set of links merged into one body: each link's URDF <inertial>
// (inertia about its COM, in the <inertial> frame) moved into the body frame, then summed
// about the body origin, which is Simbody's convention.
SimTK::MassProperties merged_mass_properties(const urdf::ModelInterface& urdf, const std::vector<LinkBody>& links) {
  double mass = 0;
  SimTK::Vec3 moment(0);
  SimTK::SymMat33 about_origin(0);
  for (const LinkBody& part : links) {
    const urdf::LinkConstSharedPtr link = urdf.getLink(part.name);
    if (!link->inertial || link->inertial->mass <= 0) continue;
    const urdf::Inertial& in = *link->inertial;
    const SimTK::Transform X_BC = part.body_from_link * to_simbody(in.origin);
    SimTK::Inertia central_C;
    try {
      central_C = SimTK::Inertia(SimTK::Vec3(in.ixx, in.iyy, in.izz), SimTK::Vec3(in.ixy, in.ixz, in.iyz));
    } catch (const std::exception& e) {
      throw hal::ModelError("link '" + link->name + "': <inertia> is not a physical inertia (" + e.what() +
                            ") (fix: make it positive definite, e.g. ixx + iyy >= izz)");
    }
    const SimTK::Inertia central_B = central_C.reexpress(~X_BC.R());
    const SimTK::Vec3 com_B = X_BC.p();
    about_origin += central_B.shiftFromMassCenter(-com_B, in.mass).asSymMat33();
    moment += in.mass * com_B;
    mass += in.mass;
  }
  if (mass <= 0) {
    return SimTK::MassProperties(kTinyMass_kg, SimTK::Vec3(0), SimTK::Inertia(kTinyInertia_kg_m2));
  }
  return SimTK::MassProperties(mass, moment / mass, SimTK::Inertia(about_origin));
}

// A rotation whose `axis` (CoordinateAxis of the mobilizer: z for Pin, x for Slider) is the
// URDF joint axis.
SimTK::Rotation axis_frame(const urdf::Vector3& axis, SimTK::CoordinateAxis which) {
  const SimTK::Vec3 a(axis.x, axis.y, axis.z);
  if (a.norm() < 1e-12) return SimTK::Rotation();  // urdfdom defaults the axis to x; guard anyway
  return SimTK::Rotation(SimTK::UnitVec3(a), which);
}

}  // namespace

Eigen::Isometry3d to_eigen(const SimTK::Transform& X) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.linear()(i, j) = X.R().asMat33()(i, j);
    out.translation()(i) = X.p()[i];
  }
  return out;
}

UrdfMultibody::UrdfMultibody(const hal::RobotModel& model, double gravity_m_s2)
    : matter_(system_),
      forces_(system_),
      gravity_(forces_, matter_, SimTK::UnitVec3(0, 0, -1), gravity_m_s2),
      efforts_(forces_, matter_) {
  const urdf::ModelInterface& urdf = model.urdf();
  const urdf::LinkConstSharedPtr root = urdf.getRoot();
  if (!root) throw hal::ModelError("URDF '" + urdf.getName() + "' has no root link (fix: add one)");

  // Ground is the root link with everything fixed to it (the waist, the stand, the table).
  std::vector<LinkBody> ground;
  collect_fixed(model, root->name, SimTK::Transform(), ground);
  add_children(model, ground, matter_.updGround());

  // Model joints first, in RobotModel order, so that joints()[i] is model joint i.
  std::stable_sort(joints_.begin(), joints_.end(), [](const ActuatedJoint& a, const ActuatedJoint& b) {
    const int ka = a.model_joint < 0 ? 1 << 30 : a.model_joint;
    const int kb = b.model_joint < 0 ? 1 << 30 : b.model_joint;
    return ka < kb;
  });
  model_joint_count_ = static_cast<std::size_t>(
      std::count_if(joints_.begin(), joints_.end(), [](const ActuatedJoint& j) { return j.model_joint >= 0; }));
  for (std::size_t i = 0; i < model.joints().size(); ++i) {
    if (i >= model_joint_count_ || joints_[i].model_joint != static_cast<int>(i)) {
      throw hal::ModelError("URDF '" + urdf.getName() + "': model joint '" + model.joints()[i].name +
                            "' is not a movable joint of the URDF tree (fix: make it revolute)");
    }
  }
  for (ActuatedJoint& j : joints_) {
    const urdf::JointConstSharedPtr uj = urdf.getJoint(j.name);
    if (uj->mimic) {
      j.mimic_of = joint_index(uj->mimic->joint_name);
      j.mimic_multiplier = uj->mimic->multiplier;
      j.mimic_offset = uj->mimic->offset;
    }
  }

  default_state_ = system_.realizeTopology();
  system_.realizeModel(default_state_);
  for (ActuatedJoint& j : joints_) {
    const SimTK::MobilizedBody& mb = matter_.getMobilizedBody(j.mobod);
    j.u_index = mb.getFirstUIndex(default_state_);
    j.q_index = mb.getFirstQIndex(default_state_);
  }
}

void UrdfMultibody::collect_fixed(const hal::RobotModel& model, const std::string& link_name,
                                  const SimTK::Transform& body_from_link, std::vector<LinkBody>& out) const {
  out.push_back({link_name, SimTK::MobilizedBodyIndex(), body_from_link});
  const urdf::LinkConstSharedPtr link = model.urdf().getLink(link_name);
  for (const urdf::JointSharedPtr& joint : link->child_joints) {
    if (joint->type != urdf::Joint::FIXED) continue;
    collect_fixed(model, joint->child_link_name, body_from_link * to_simbody(joint->parent_to_joint_origin_transform),
                  out);
  }
}

void UrdfMultibody::add_children(const hal::RobotModel& model, const std::vector<LinkBody>& merged,
                                 SimTK::MobilizedBody& body) {
  const urdf::ModelInterface& urdf = model.urdf();
  for (const LinkBody& part : merged) {
    links_.push_back({part.name, body.getMobilizedBodyIndex(), part.body_from_link});
  }
  for (const LinkBody& part : merged) {
    const urdf::LinkConstSharedPtr link = urdf.getLink(part.name);
    for (const urdf::JointSharedPtr& joint : link->child_joints) {
      if (joint->type == urdf::Joint::FIXED) continue;  // merged above
      std::vector<LinkBody> child_merged;
      collect_fixed(model, joint->child_link_name, SimTK::Transform(), child_merged);
      const SimTK::Body::Rigid child_body(merged_mass_properties(urdf, child_merged));
      // The joint frame J in the parent body's frame B.
      const SimTK::Transform X_BJ = part.body_from_link * to_simbody(joint->parent_to_joint_origin_transform);

      ActuatedJoint actuated;
      actuated.name = joint->name;
      if (joint->limits) {
        actuated.lower = joint->limits->lower;
        actuated.upper = joint->limits->upper;
        actuated.effort_limit = joint->limits->effort;
      }
      if (joint->dynamics) actuated.damping = joint->dynamics->damping;
      if (const auto index = model.joint_index(joint->name)) actuated.model_joint = static_cast<int>(*index);

      const Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
      if (axis.norm() > 1e-12) actuated.axis_body = axis.normalized();
      SimTK::MobilizedBodyIndex index;
      switch (joint->type) {
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS: {
          // Pin turns about its F/M z axis: put z on the URDF axis in both frames, so that
          // X_BC = X_BJ * Rot(axis, q), which is what URDF means.
          const SimTK::Rotation R = axis_frame(joint->axis, SimTK::ZAxis);
          SimTK::MobilizedBody::Pin pin(body, X_BJ * SimTK::Transform(R), child_body, SimTK::Transform(R));
          index = pin.getMobilizedBodyIndex();
          break;
        }
        case urdf::Joint::PRISMATIC: {
          const SimTK::Rotation R = axis_frame(joint->axis, SimTK::XAxis);  // Slider moves along x
          SimTK::MobilizedBody::Slider slider(body, X_BJ * SimTK::Transform(R), child_body, SimTK::Transform(R));
          index = slider.getMobilizedBodyIndex();
          actuated.prismatic = true;
          break;
        }
        default:
          throw hal::ModelError("URDF joint '" + joint->name +
                                "': only revolute, continuous, prismatic and fixed joints are simulated "
                                "(fix: change its type)");
      }
      actuated.mobod = index;
      if (actuated.damping > 0) {
        SimTK::Force::MobilityLinearDamper(forces_, matter_.updMobilizedBody(index), SimTK::MobilizerUIndex(0),
                                           actuated.damping);
      }
      joints_.push_back(actuated);
      add_children(model, child_merged, matter_.updMobilizedBody(index));
    }
  }
}

int UrdfMultibody::joint_index(const std::string& name) const {
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    if (joints_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int UrdfMultibody::link_index(const std::string& name) const {
  for (std::size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

Eigen::Isometry3d UrdfMultibody::link_pose(const SimTK::State& state, int link) const {
  const LinkBody& l = links_[static_cast<std::size_t>(link)];
  return to_eigen(matter_.getMobilizedBody(l.mobod).getBodyTransform(state) * l.body_from_link);
}

}  // namespace nuno::sim
