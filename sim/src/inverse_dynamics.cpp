#include "inverse_dynamics.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace nuno::sim {
namespace {

Eigen::Vector3d to_eigen(const SimTK::Vec3& v) { return {v[0], v[1], v[2]}; }

Eigen::Matrix3d to_eigen(const SimTK::Rotation& r) {
  Eigen::Matrix3d out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = r.asMat33()(i, j);
  return out;
}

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
    const SimTK::Transform& X_PF = mobod.getDefaultInboardFrame();
    const SimTK::Transform X_MB = ~mobod.getDefaultOutboardFrame();
    body.R_PF = to_eigen(X_PF.R());
    body.p_PF = to_eigen(X_PF.p());
    body.R_MB = to_eigen(X_MB.R());
    body.p_MB = to_eigen(X_MB.p());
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

void InverseDynamics::update_kinematics(const SimTK::State& state) {
  const int nb = mb_.body_count();
  const std::vector<ActuatedJoint>& joints = mb_.joints();
  const double* const q = elements(state.getQ());
  const double* const u = elements(state.getU());
  w_[0].setZero();
  p_[0].setZero();
  R_[0].setIdentity();
  for (int b = 1; b < nb; ++b) {
    const auto i = static_cast<std::size_t>(b);
    const Body& body = bodies_[i];
    const auto parent = static_cast<std::size_t>(body.parent);
    const ActuatedJoint& joint = joints[static_cast<std::size_t>(body.joint)];
    const double qi = q[joint.q_index];
    // X_GM = X_GP X_PF X_FM(q); X_GB = X_GM X_MB.
    const Eigen::Matrix3d R_GF = R_[parent] * body.R_PF;
    const Eigen::Vector3d p_GF = p_[parent] + R_[parent] * body.p_PF;
    Eigen::Matrix3d R_GM;
    Eigen::Vector3d p_GM;
    if (joint.prismatic) {
      R_GM = R_GF;
      p_GM = p_GF + R_GF.col(0) * qi;
      w_[i] = w_[parent];
    } else {
      const double c = std::cos(qi), s = std::sin(qi);
      R_GM.col(0) = c * R_GF.col(0) + s * R_GF.col(1);
      R_GM.col(1) = c * R_GF.col(1) - s * R_GF.col(0);
      R_GM.col(2) = R_GF.col(2);
      p_GM = p_GF;
      w_[i] = w_[parent] + R_GF.col(2) * u[joint.u_index];
    }
    R_[i] = R_GM * body.R_MB;
    p_[i] = p_GM + R_GM * body.p_MB;
  }
}

void InverseDynamics::calc(const SimTK::State& state, const SimTK::Vector& udot, const SimTK::Vector& applied,
                           SimTK::Vector& tau) {
  update_kinematics(state);
  const int nb = mb_.body_count();
  const std::vector<ActuatedJoint>& joints = mb_.joints();
  const double *const u = elements(state.getU()), *const udot_wanted = elements(udot);
  const double* const applied_mobility = elements(applied);
  double* const tau_out = elements(tau);
  // Ground accelerates upwards at g: that puts gravity on every body at once.
  alpha_[0].setZero();
  a_[0] = -gravity_;
  // Outward: kinematics from the state, accelerations from the wanted udot.
  for (int b = 1; b < nb; ++b) {
    const auto i = static_cast<std::size_t>(b);
    const Body& body = bodies_[i];
    const auto parent = static_cast<std::size_t>(body.parent);
    const ActuatedJoint& joint = joints[static_cast<std::size_t>(body.joint)];
    axis_[i] = R_[i] * joint.axis_body;
    const double qd = u[joint.u_index];
    const double qdd = udot_wanted[joint.u_index];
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
    tau_out[joint.u_index] = need - applied_mobility[joint.u_index];
    const auto parent = static_cast<std::size_t>(body.parent);
    if (parent == 0) continue;
    force_[parent] += force_[i];
    moment_[parent] += moment_[i] + (p_[i] - p_[parent]).cross(force_[i]);
  }
}

}  // namespace nuno::sim
