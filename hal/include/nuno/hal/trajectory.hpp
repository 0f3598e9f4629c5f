#pragma once
// Joint trajectories: the request as it arrives from outside, its validation against the
// robot model, and the validated form that drivers execute.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "nuno/hal/robot_model.hpp"

namespace nuno::hal {

/// A trajectory as a client sent it (trajectory_msgs/JointTrajectory without the header).
struct TrajectoryRequest {
  struct Point {
    std::vector<double> positions;      // rad, in joint_names order
    std::vector<double> velocities;     // rad/s, empty or one per joint
    std::vector<double> accelerations;  // rad/s^2, empty or one per joint (ignored)
    std::vector<double> effort;         // N m, empty or one per joint (ignored)
    double time_from_start_s = 0;
  };
  std::vector<std::string> joint_names;
  std::vector<Point> points;
};

/// A trajectory that passed validation, in the group's own joint order, for every joint
/// of the group (joints the request did not name hold their current position).
struct Trajectory {
  struct Point {
    std::vector<double> position_rad;    // group order (size = group joint count)
    std::vector<double> velocity_rad_s;  // group order; filled in when the request had none
    double time_from_start_s = 0;        // strictly increasing, first > 0
  };
  std::string group;
  std::vector<std::size_t> joint_indices;  // RobotModel::joints() index of each column
  std::vector<double> start_position_rad;  // where the group was when the trajectory was accepted
  std::vector<Point> points;

  double duration_s() const { return points.empty() ? 0.0 : points.back().time_from_start_s; }

  /// Position and velocity at time t_s after the start (clamped to [0, duration]), by cubic
  /// Hermite interpolation between the start and the points. Writes into the caller's
  /// buffers (group size) and does not allocate, so a 1 kHz control loop can call it.
  void sample(double t_s, std::span<double> position_rad, std::span<double> velocity_rad_s) const;
};

/// Limits the HAL enforces on every trajectory, beyond the model's joint limits.
struct TrajectoryRules {
  std::size_t max_points = 10000;       // longer requests are refused (huge sequences)
  double max_duration_s = 600;          // ten minutes
  double velocity_tolerance = 1.01;     // allowed ratio over the velocity limit (rounding)
};

/// The result of validating one request: a trajectory, or why it was refused.
struct TrajectoryValidation {
  std::optional<Trajectory> trajectory;
  std::string error;  // empty on success; otherwise names the field, the joint and the fix
  bool ok() const { return trajectory.has_value(); }
};

/// Checks a request for `group` against the model: unknown or foreign joint names,
/// duplicates, empty trajectories, mismatched array lengths, NaN/inf, positions outside
/// the joint limits, non-increasing time_from_start, and velocities (given, or implied
/// between consecutive points starting from `current_position_rad`) above the limits.
/// `current_position_rad` holds every model joint (RobotModel::joints() order).
TrajectoryValidation validate_trajectory(const RobotModel& model, const std::string& group,
                                         const TrajectoryRequest& request,
                                         std::span<const double> current_position_rad,
                                         const TrajectoryRules& rules = {});

}  // namespace nuno::hal
