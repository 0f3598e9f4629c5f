#include "tool_paths.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "nuno/hal/trajectory.hpp"

namespace nuno::skills::detail {

ToolPath solve_tool_path(const ArmKinematics& arm, std::span<const double> q0, const Eigen::Isometry3d& start,
                         const std::vector<double>& start_arm, std::span<const Eigen::Isometry3d> poses) {
  ToolPath path;
  path.arm_rad.push_back(start_arm);
  Eigen::Vector3d previous = start.translation();
  for (const Eigen::Isometry3d& pose : poses) {
    const IkSolution solution = arm.solve(pose, arm.with_arm_joints(q0, path.arm_rad.back()));
    if (!solution.ok) {
      path.reason = solution.reason;
      return path;
    }
    if (arm.joint_distance_s(solution.joints_rad, path.arm_rad.back()) > 0.25) {
      path.reason = "the " + arm.group() + " joints jump between waypoints near " + format_point(pose.translation()) +
                    " (an IK branch change)";
      return path;
    }
    path.arm_rad.push_back(solution.joints_rad);
    path.step_m.push_back((pose.translation() - previous).norm());
    previous = pose.translation();
  }
  path.ok = true;
  return path;
}

ToolPath solve_tool_line(const ArmKinematics& arm, std::span<const double> q0, const Eigen::Isometry3d& from,
                         const std::vector<double>& start_arm, const Eigen::Isometry3d& to, double spacing_m) {
  const double length = (to.translation() - from.translation()).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(length / spacing_m - 1e-9)));
  const Eigen::Quaterniond r0(from.linear()), r1(to.linear());
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 1; k <= steps; ++k) {
    const double f = static_cast<double>(k) / steps;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = r0.slerp(f, r1).toRotationMatrix();
    pose.translation() = from.translation() + f * (to.translation() - from.translation());
    poses.push_back(pose);
  }
  return solve_tool_path(arm, q0, from, start_arm, poses);
}

bool joint_segment_dips(const ArmKinematics& arm, std::span<const double> q0, const std::vector<double>& a,
                        const std::vector<double>& b, double clearance_z_m) {
  const auto tool_z = [&](const std::vector<double>& arm_joints) {
    return arm.tool_pose(arm.with_arm_joints(q0, arm_joints)).translation().z();
  };
  constexpr int kSamples = 16;
  const double floor = std::min({tool_z(a), tool_z(b), clearance_z_m}) - 0.005;
  std::vector<double> mid(a.size());
  for (int k = 1; k < kSamples; ++k) {
    for (std::size_t j = 0; j < a.size(); ++j) mid[j] = a[j] + (b[j] - a[j]) * k / kSamples;
    if (tool_z(mid) < floor) return true;
  }
  return false;
}

void append_path(Waypoints& out, const ToolPath& path, bool reversed, bool stop_at_end) {
  const std::size_t n = path.arm_rad.size();
  for (std::size_t k = 1; k < n; ++k) {
    const std::size_t index = reversed ? n - 1 - k : k;
    const double step = reversed ? path.step_m[n - 1 - k] : path.step_m[k - 1];
    out.push_back({path.arm_rad[index], step, stop_at_end && k + 1 == n});
  }
}

std::vector<double> segment_durations(const hal::RobotModel& model, const ArmKinematics& arm, const PlannerSettings& s,
                                      const Waypoints& points, std::span<const double> at) {
  const hal::JointGroup& group = arm.joint_group();
  const auto& joints = model.joints();
  std::vector<double> previous = arm.arm_joints(at);
  bool previous_stop = true;
  std::vector<double> durations;
  for (const Waypoint& w : points) {
    double dt = s.min_segment_s;
    const double factor = (previous_stop || w.stop) ? 1.5 : 1.0;  // rest-to-rest peaks at 1.5x the mean
    for (std::size_t k = 0; k < w.arm_rad.size(); ++k) {
      const double limit = joints[group.joint_indices[k]].limits.velocity_rad_s * s.velocity_scale;
      dt = std::max(dt, factor * std::abs(w.arm_rad[k] - previous[k]) / limit);
    }
    dt = std::max(dt, factor * w.path_m / s.tool_speed_m_s);
    durations.push_back(dt);
    previous = w.arm_rad;
    previous_stop = w.stop;
  }
  return durations;
}

std::string build_trajectories(const hal::RobotModel& model, const std::string& name, std::span<ArmTrajectory> arms,
                               std::vector<double> durations_s) {
  for (const ArmTrajectory& arm : arms)
    if (arm.points->size() != durations_s.size())
      throw std::logic_error("build_trajectories(" + name + "): " + std::to_string(arm.points->size()) +
                             " waypoints for " + std::to_string(durations_s.size()) + " segment durations");
  std::vector<hal::TrajectoryRequest> requests(arms.size());
  for (int attempt = 0;; ++attempt) {
    std::string error;
    for (std::size_t a = 0; a < arms.size(); ++a) {
      const ArmTrajectory& arm = arms[a];
      hal::TrajectoryRequest& request = requests[a];
      request = {};
      request.joint_names = arm.arm->joint_group().joint_names;
      double t = 0;
      for (std::size_t k = 0; k < arm.points->size(); ++k) {
        const Waypoint& w = (*arm.points)[k];
        t += durations_s[k];
        hal::TrajectoryRequest::Point p;
        p.positions = w.arm_rad;
        if (w.stop) p.velocities.assign(w.arm_rad.size(), 0.0);
        p.time_from_start_s = t;
        request.points.push_back(std::move(p));
      }
      const hal::TrajectoryValidation validation = hal::validate_trajectory(model, arm.arm->group(), request, *arm.at);
      if (!validation.ok()) error = validation.error;
    }
    if (error.empty()) break;
    if (attempt == 20) return "the " + name + " trajectory does not pass validation: " + error;
    for (double& dt : durations_s) dt *= 1.15;
  }
  for (std::size_t a = 0; a < arms.size(); ++a) {
    const ArmTrajectory& arm = arms[a];
    PlanStep& step = *arm.step;
    step.kind = PlanStep::Kind::Trajectory;
    step.name = name;
    step.duration_s = requests[a].points.back().time_from_start_s;
    step.trajectory = std::move(requests[a]);
    *arm.at = arm.arm->with_arm_joints(*arm.at, arm.points->back().arm_rad);
    step.end_joints_rad = *arm.at;
  }
  return "";
}

}  // namespace nuno::skills::detail
