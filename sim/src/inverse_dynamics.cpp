#include "inverse_dynamics.hpp"

#include <stdexcept>
#include <string>

namespace nuno::sim {
namespace {

Eigen::Vector3d to_eigen(const SimTK::Vec3& v) { return {v[0], v[1], v[2]}; }

}  // namespace

InverseDynamics::InverseDynamics(const UrdfMultibody& mb, double gravity_m_s2)
    : mb_(mb), gravity_(0, 0, -gravity_m_s2) {
  const int nb = mb.body_count();
  bodies_.resize(static_cast<std::size_t>(nb));
  for (int b = 1; b < nb; ++b) {
    const SimTK::MobilizedBody& mobod = mb.matter().getMobilizedBody(SimTK::MobilizedBodyIndex(b));
    Body& body = bodies_[static_cast<std::size_t>(b)];
    body.parent = mobod.getParentMobilizedBody().getMobilizedBodyIndex();
    const SimTK::MassProperties& mp = mobod.getDefaultMassProperties();
    body.mass = mp.getMass();
    body.com_body = to_eigen(mp.getMassCenter());
    const SimTK::Mat33 central = mp.calcCentralInertia().toMat33();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) body.central_body(i, j) = central(i, j);
    }
  }
  for (std::size_t j = 0; j < mb.joints().size(); ++j) {
    bodies_[static_cast<std::size_t>(static_cast<int>(mb.joints()[j].mobod))].joint = static_cast<int>(j);
  }
  for (int b = 1; b < nb; ++b) {
    if (bodies_[static_cast<std::size_t>(b)].joint < 0) {
      throw std::logic_error("InverseDynamics: body " + std::to_string(b) + " has no joint");
    }
    // Simbody numbers bodies outward, so parents come first in every pass below.
    if (bodies_[static_cast<std::size_t>(b)].parent >= b) throw std::logic_error("InverseDynamics: body order");
  }
  const auto n = static_cast<std::size_t>(nb);
  p_.assign(n, Eigen::Vector3d::Zero());
  w_ = alpha_ = a_ = moment_ = force_ = axis_ = p_;
  R_.assign(n, Eigen::Matrix3d::Identity());
}

void InverseDynamics::calc(const SimTK::State& state, const SimTK::Vector& udot, const SimTK::Vector& applied,
                           SimTK::Vector& tau) {
  const int nb = mb_.body_count();
  const std::vector<ActuatedJoint>& joints = mb_.joints();
  // Ground accelerates upwards at g: that puts gravity on every body at once.
  w_[0].setZero();
  alpha_[0].setZero();
  a_[0] = -gravity_;
  p_[0].setZero();
  // Outward: kinematics from the state, accelerations from the wanted udot.
  for (int b = 1; b < nb; ++b) {
    const auto i = static_cast<std::size_t>(b);
    const Body& body = bodies_[i];
    const auto parent = static_cast<std::size_t>(body.parent);
    const ActuatedJoint& joint = joints[static_cast<std::size_t>(body.joint)];
    const SimTK::MobilizedBody& mobod = mb_.matter().getMobilizedBody(joint.mobod);
    const SimTK::Transform& X_GB = mobod.getBodyTransform(state);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R_[i](r, c) = X_GB.R().asMat33()(r, c);
    }
    p_[i] = to_eigen(X_GB.p());
    w_[i] = to_eigen(mobod.getBodyAngularVelocity(state));
    axis_[i] = R_[i] * joint.axis_body;
    const double qd = state.getU()[joint.u_index];
    const double qdd = udot[joint.u_index];
    const Eigen::Vector3d r = p_[i] - p_[parent];
    const Eigen::Vector3d& wp = w_[parent];
    const Eigen::Vector3d base = a_[parent] + alpha_[parent].cross(r) + wp.cross(wp.cross(r));
    if (joint.prismatic) {
      alpha_[i] = alpha_[parent];
      a_[i] = base + 2.0 * wp.cross(axis_[i] * qd) + axis_[i] * qdd;
    } else {
      // The hinge passes through the child's origin (the builder puts it there).
      alpha_[i] = alpha_[parent] + axis_[i] * qdd + wp.cross(axis_[i] * qd);
      a_[i] = base;
    }
    // What this body alone needs, as a moment about its origin and a force.
    const Eigen::Vector3d c = R_[i] * body.com_body;
    const Eigen::Matrix3d I = R_[i] * body.central_body * R_[i].transpose();
    const Eigen::Vector3d& w = w_[i];
    const Eigen::Vector3d a_com = a_[i] + alpha_[i].cross(c) + w.cross(w.cross(c));
    force_[i] = body.mass * a_com;
    moment_[i] = I * alpha_[i] + w.cross(I * w) + c.cross(force_[i]);
  }
  // Inward: each subtree's needs, and the joint's share along its axis.
  for (int b = nb - 1; b >= 1; --b) {
    const auto i = static_cast<std::size_t>(b);
    const Body& body = bodies_[i];
    const ActuatedJoint& joint = joints[static_cast<std::size_t>(body.joint)];
    const double need = joint.prismatic ? axis_[i].dot(force_[i]) : axis_[i].dot(moment_[i]);
    tau[joint.u_index] = need - applied[joint.u_index];
    const auto parent = static_cast<std::size_t>(body.parent);
    if (parent == 0) continue;
    force_[parent] += force_[i];
    moment_[parent] += moment_[i] + (p_[i] - p_[parent]).cross(force_[i]);
  }
}

}  // namespace nuno::sim
