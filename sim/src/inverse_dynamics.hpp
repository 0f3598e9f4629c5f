#pragma once
// Recursive Newton-Euler inverse dynamics of a UrdfMultibody, on the positions and
// velocities of a Simbody state. It is what the joint controller needs (the efforts for
// wanted accelerations under gravity), without the allocations Simbody's own inverse
// dynamics makes on every call: all scratch is sized once, here.

#include <vector>

#include <Eigen/Geometry>

#include "urdf_multibody.hpp"

namespace nuno::sim {

/// Inverse dynamics for one UrdfMultibody. Not thread-safe (holds scratch); one per user.
class InverseDynamics {
 public:
  InverseDynamics(const UrdfMultibody& mb, double gravity_m_s2 = 9.80665);

  /// Efforts (N m or N, one per mobility, by u index) that give the mobilities the
  /// accelerations `udot` (by u index) at the state's positions and velocities, with
  /// gravity, minus `applied` (known mobility forces such as damping, by u index):
  /// tau = M udot + C(q, u) + g(q) - applied. The state must be realized to Velocity.
  /// Does not allocate.
  void calc(const SimTK::State& state, const SimTK::Vector& udot, const SimTK::Vector& applied,
            SimTK::Vector& tau);

 private:
  struct Body {
    int parent = 0;         // mobilized body index of the parent
    int joint = -1;         // index into UrdfMultibody::joints()
    double mass = 0;
    Eigen::Vector3d com_body = Eigen::Vector3d::Zero();      // m, body frame
    Eigen::Matrix3d central_body = Eigen::Matrix3d::Zero();  // kg m^2 about the COM, body frame
  };

  const UrdfMultibody& mb_;
  Eigen::Vector3d gravity_;
  std::vector<Body> bodies_;  // by mobilized body index (0 = Ground)
  // Per body, ground frame: origin, angular velocity and acceleration, origin acceleration,
  // and the moment (about the origin) and force the body and its subtree need.
  std::vector<Eigen::Vector3d> p_, w_, alpha_, a_, moment_, force_;
  std::vector<Eigen::Matrix3d> R_;
  std::vector<Eigen::Vector3d> axis_;
};

}  // namespace nuno::sim
