// Pick-and-place planning: IK waypoints on straight tool paths, joint-space segments
// between them, durations from the joint velocity limits, checked by hal's own validator.

#include "nuno/skills/pick_place_planner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace nuno::skills {
namespace {

// One waypoint of a trajectory under construction.
struct Waypoint {
  std::vector<double> arm_rad;  // group order
  double path_m = 0;            // tool path length from the previous waypoint (0: joint-space segment)
  bool stop = false;            // the arm comes to rest here
};

// A straight tool path solved by IK: arm joints at each waypoint from `from` to `to` (both
// included), the orientation interpolated from `from_rotation` to `to_rotation`.
struct Line {
  bool ok = false;
  std::string reason;
  std::vector<std::vector<double>> arm_rad;  // first = the solution at `from`
  std::vector<double> step_m;                // tool path length of each step (size = arm_rad.size() - 1)
};

}  // namespace

SettingsProblem check_settings(const PlannerSettings& s) {
  const auto problem = [](std::string key, std::string what) { return SettingsProblem{std::move(key), std::move(what)}; };
  if (s.left_group.empty() || s.right_group.empty() || s.left_group == s.right_group)
    return problem(s.left_group.empty() ? "left_group" : "right_group",
                   "left_group and right_group must name two different arm groups (fix: e.g. larm and rarm)");
  if (!(s.velocity_scale > 0 && s.velocity_scale <= 1))
    return problem("velocity_scale", "velocity_scale must be in (0, 1] (fix: e.g. 0.5)");
  if (!(s.tool_speed_m_s > 0)) return problem("tool_speed_m_s", "tool_speed_m_s must be > 0 (fix: e.g. 0.25)");
  if (!(s.min_segment_s > 0)) return problem("min_segment_s", "min_segment_s must be > 0 (fix: e.g. 0.1)");
  if (!(s.waypoint_spacing_m > 0))
    return problem("waypoint_spacing_m", "waypoint_spacing_m must be > 0 (fix: e.g. 0.02)");
  if (!(s.grasp_height_m >= 0)) return problem("grasp_height_m", "grasp_height_m must be >= 0");
  if (!(s.release_height_m >= 0)) return problem("release_height_m", "release_height_m must be >= 0");
  if (!(s.approach_height_m > s.grasp_height_m && s.approach_height_m > s.release_height_m))
    return problem("approach_height_m",
                   "approach_height_m must be above grasp_height_m and release_height_m (fix: raise it)");
  if (!(s.lift_height_m > s.grasp_height_m && s.lift_height_m > s.release_height_m))
    return problem("lift_height_m", "lift_height_m must be above grasp_height_m and release_height_m (fix: raise it)");
  if (s.ik.max_iterations < 1) return problem("ik_max_iterations", "ik_max_iterations must be >= 1");
  if (s.ik.restarts < 0) return problem("ik_restarts", "ik_restarts must be >= 0");
  if (s.ik.yaw_samples < 1) return problem("yaw_samples", "yaw_samples must be >= 1");
  if (!(s.ik.max_tilt_rad >= 0)) return problem("max_tilt_deg", "max_tilt_deg must be >= 0");
  if (!(s.ik.tilt_step_rad > 0)) return problem("tilt_step_deg", "tilt_step_deg must be > 0");
  return {};
}

double PickPlacePlan::motion_s() const {
  double total = 0;
  for (const auto& step : steps) total += step.duration_s;
  return total;
}

PickPlacePlanner::PickPlacePlanner(std::shared_ptr<const hal::RobotModel> model, PlannerSettings settings)
    : model_(std::move(model)), settings_(std::move(settings)) {
  if (const SettingsProblem problem = check_settings(settings_); !problem.ok())
    throw std::invalid_argument("planner setting " + problem.key + ": " + problem.problem);
  const PlannerSettings& s = settings_;
  left_ = std::make_unique<ArmKinematics>(model_, s.left_group, s.ik);
  right_ = std::make_unique<ArmKinematics>(model_, s.right_group, s.ik);
}

const ArmKinematics& PickPlacePlanner::arm(ArmChoice which) const {
  if (which == ArmChoice::Right) return *right_;
  if (which == ArmChoice::Left) return *left_;
  throw std::invalid_argument("PickPlacePlanner::arm: ask for Left or Right");
}

PickPlacePlan PickPlacePlanner::plan(const PickPlaceRequest& request, std::span<const double> current) const {
  PickPlacePlan refused;
  if (current.size() != model_->joints().size())
    throw std::invalid_argument("PickPlacePlanner::plan: got " + std::to_string(current.size()) +
                                " joint positions, the model has " + std::to_string(model_->joints().size()));
  for (const auto& [point, name] : {std::pair{&request.pick, "pick"}, std::pair{&request.drop, "drop"}}) {
    for (int axis = 0; axis < 3; ++axis) {
      if (!std::isfinite((*point)[axis])) {
        refused.reason = std::string(name) + "." + "xyz"[axis] + " is " +
                         (std::isnan((*point)[axis]) ? "NaN" : "infinite") +
                         "; send finite coordinates (world frame, metres)";
        return refused;
      }
    }
  }
  for (std::size_t i = 0; i < current.size(); ++i) {
    if (!std::isfinite(current[i])) {
      refused.reason = "the joint state of " + model_->joints()[i].name + " is not finite; check nuno-hal";
      return refused;
    }
  }
  if (std::string unknown = check_arm(static_cast<int>(request.arm)); !unknown.empty()) {
    refused.reason = std::move(unknown);
    return refused;
  }
  if (request.arm != ArmChoice::Auto) return plan_for_arm(request, request.arm, current);
  // The nearer arm (by y, shoulder to the points' mean) when it can; the other one otherwise.
  const double mean_y = 0.5 * (request.pick.y() + request.drop.y());
  const bool left_nearer = std::abs(mean_y - left_->shoulder_world(current).y()) <=
                           std::abs(mean_y - right_->shoulder_world(current).y());
  const ArmChoice first = left_nearer ? ArmChoice::Left : ArmChoice::Right;
  const ArmChoice second = left_nearer ? ArmChoice::Right : ArmChoice::Left;
  PickPlacePlan nearer = plan_for_arm(request, first, current);
  if (nearer.ok) return nearer;
  PickPlacePlan other = plan_for_arm(request, second, current);
  if (other.ok) return other;
  const PickPlacePlan& left = left_nearer ? nearer : other;
  const PickPlacePlan& right = left_nearer ? other : nearer;
  refused.reason = "neither arm can do it: left: " + left.reason + "; right: " + right.reason;
  return refused;
}

PickPlacePlan PickPlacePlanner::plan_for_arm(const PickPlaceRequest& request, ArmChoice which,
                                             std::span<const double> current) const {
  const PlannerSettings& s = settings_;
  const ArmKinematics& arm = this->arm(which);
  const hal::JointGroup& group = arm.joint_group();
  const auto& joints = model_->joints();
  PickPlacePlan plan;
  plan.arm = which;
  plan.group = arm.group();
  plan.hand = arm.hand();
  const std::vector<double> q0(current.begin(), current.end());
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();

  // Solves a straight tool path from `from` (already solved: `start_arm`) to `to`.
  const auto solve_line = [&](const Eigen::Isometry3d& from, const std::vector<double>& start_arm,
                              const Eigen::Isometry3d& to) {
    Line line;
    const double length = (to.translation() - from.translation()).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(length / s.waypoint_spacing_m - 1e-9)));
    const Eigen::Quaterniond r0(from.linear()), r1(to.linear());
    line.arm_rad.push_back(start_arm);
    for (int k = 1; k <= steps; ++k) {
      const double f = static_cast<double>(k) / steps;
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = r0.slerp(f, r1).toRotationMatrix();
      pose.translation() = from.translation() + f * (to.translation() - from.translation());
      const IkSolution solution = arm.solve(pose, arm.with_arm_joints(q0, line.arm_rad.back()));
      if (!solution.ok) {
        line.reason = solution.reason;
        return line;
      }
      // A jump to another IK branch between neighbouring waypoints would swing the arm
      // through anything; refuse it rather than follow it.
      if (arm.joint_distance_s(solution.joints_rad, line.arm_rad.back()) > 0.25) {
        line.reason = "the " + arm.group() + " joints jump between waypoints near " +
                      format_point(pose.translation()) + " (an IK branch change)";
        return line;
      }
      line.arm_rad.push_back(solution.joints_rad);
      line.step_m.push_back(length / steps);
    }
    line.ok = true;
    return line;
  };

  // A vertical column above a point: the key pose (grasp or release) and lines up to two
  // heights, all with one orientation, the first of the key pose's IK candidates for which
  // every line solves.
  struct Column {
    bool ok = false;
    std::string reason;
    Eigen::Isometry3d key;
    Line to_first, to_second;
  };
  const auto solve_column = [&](const Eigen::Vector3d& key_position, double first_up_m, double second_up_m,
                                const std::vector<double>& reference_model, const char* what) {
    Column column;
    const auto candidates = arm.grasp_candidates(key_position, reference_model);
    if (candidates.empty()) {
      column.reason = arm.no_grasp_reason(key_position);
      return column;
    }
    for (const IkSolution& candidate : candidates) {
      Eigen::Isometry3d top1 = candidate.tool_world, top2 = candidate.tool_world;
      top1.translation() += first_up_m * up;
      top2.translation() += second_up_m * up;
      Line a = solve_line(candidate.tool_world, candidate.joints_rad, top1);
      if (!a.ok) {
        column.reason = a.reason + " (above the " + std::string(what) + ")";
        continue;
      }
      Line b = solve_line(candidate.tool_world, candidate.joints_rad, top2);
      if (!b.ok) {
        column.reason = b.reason + " (above the " + std::string(what) + ")";
        continue;
      }
      column.ok = true;
      column.key = candidate.tool_world;
      column.to_first = std::move(a);
      column.to_second = std::move(b);
      return column;
    }
    return column;
  };

  // --- IK ------------------------------------------------------------------------------
  const Eigen::Vector3d grasp_position = request.pick + s.grasp_height_m * up;
  Column pick = solve_column(grasp_position, s.approach_height_m - s.grasp_height_m,
                             s.lift_height_m - s.grasp_height_m, q0, "pick");
  if (!pick.ok) {
    plan.reason = "pick " + format_point(request.pick) + ": " + pick.reason;
    return plan;
  }
  const std::vector<double> lifted_model = arm.with_arm_joints(q0, pick.to_second.arm_rad.back());
  const Eigen::Vector3d release_position = request.drop + s.release_height_m * up;
  Column drop = solve_column(release_position, s.lift_height_m - s.release_height_m,
                             s.approach_height_m - s.release_height_m, lifted_model, "drop");
  if (!drop.ok) {
    plan.reason = "drop " + format_point(request.drop) + ": " + drop.reason;
    return plan;
  }
  plan.grasp_tool = pick.key;
  plan.release_tool = drop.key;
  // Carry: a straight line at lift height; when it cannot be solved, a joint-space move.
  Eigen::Isometry3d lift_pose = pick.key, above_drop_pose = drop.key;
  lift_pose.translation() += (s.lift_height_m - s.grasp_height_m) * up;
  above_drop_pose.translation() += (s.lift_height_m - s.release_height_m) * up;
  Line carry = solve_line(lift_pose, pick.to_second.arm_rad.back(), above_drop_pose);
  // Its end must be the very joints the lowering starts from (another IK branch would jump).
  if (!carry.ok || arm.joint_distance_s(carry.arm_rad.back(), drop.to_first.arm_rad.back()) > 0.05) {
    carry.arm_rad = {pick.to_second.arm_rad.back(), drop.to_first.arm_rad.back()};
    carry.step_m = {0.0};
  }
  carry.arm_rad.back() = drop.to_first.arm_rad.back();

  // A joint-space segment follows no tool path (it is straight in joint space: it starts and
  // ends at rest). Forward kinematics along it; where the tool would dip below both its ends
  // and the clearance height (the higher surface + approach_height_m), the segment gets a
  // straight vertical detour up to that height at its low end.
  const double clearance_z = std::max(request.pick.z(), request.drop.z()) + s.approach_height_m;
  const auto tool_z = [&](const std::vector<double>& arm_joints) {
    return arm.tool_pose(arm.with_arm_joints(q0, arm_joints)).translation().z();
  };
  const auto dips = [&](const std::vector<double>& a, const std::vector<double>& b) {
    constexpr int kSamples = 16;
    const double floor = std::min({tool_z(a), tool_z(b), clearance_z}) - 0.005;
    std::vector<double> mid(a.size());
    for (int k = 1; k < kSamples; ++k) {
      for (std::size_t j = 0; j < a.size(); ++j) mid[j] = a[j] + (b[j] - a[j]) * k / kSamples;
      if (tool_z(mid) < floor) return true;
    }
    return false;
  };
  const auto raise = [&](const std::vector<double>& arm_joints) {
    const Eigen::Isometry3d from = arm.tool_pose(arm.with_arm_joints(q0, arm_joints));
    Eigen::Isometry3d to = from;
    to.translation().z() = std::max(clearance_z, from.translation().z());
    return solve_line(from, arm_joints, to);
  };
  const auto sweep_reason = [&](const char* segment) {
    char z[32];
    std::snprintf(z, sizeof z, "%.3f", clearance_z);
    return std::string("the joint-space ") + segment + " would sweep the " + arm.group() +
           " tool below both its ends and z = " + z + " m, even with a vertical detour";
  };
  const bool joint_space_carry = carry.step_m.size() == 1 && carry.step_m[0] == 0.0;
  if (joint_space_carry && dips(pick.to_second.arm_rad.back(), drop.to_first.arm_rad.back())) {
    plan.reason = sweep_reason("carry");
    return plan;
  }

  // --- waypoints of the three trajectories ---------------------------------------------
  using Waypoints = std::vector<Waypoint>;
  const auto append_line = [](Waypoints& out, const Line& line, bool reversed, bool stop_at_end) {
    const std::size_t n = line.arm_rad.size();
    for (std::size_t k = 1; k < n; ++k) {
      const std::size_t index = reversed ? n - 1 - k : k;
      const double step = reversed ? line.step_m[n - 1 - k] : line.step_m[k - 1];
      out.push_back({line.arm_rad[index], step, stop_at_end && k + 1 == n});
    }
  };
  Waypoints descend;  // current (-> straight up) -> above the pick (joint space) -> down to the grasp
  const std::vector<double> start_arm = arm.arm_joints(q0);
  const std::vector<double>& above_pick = pick.to_first.arm_rad.back();
  if (dips(start_arm, above_pick)) {
    const Line up = raise(start_arm);
    if (!up.ok || dips(up.arm_rad.back(), above_pick)) {
      plan.reason = sweep_reason("approach") + (up.ok ? "" : " (" + up.reason + ")");
      return plan;
    }
    append_line(descend, up, false, true);
  }
  descend.push_back({above_pick, 0.0, true});
  append_line(descend, pick.to_first, true, true);
  Waypoints carry_points;  // grasp -> lift -> carry -> above the drop -> down to the release
  append_line(carry_points, pick.to_second, false, true);
  append_line(carry_points, carry, false, true);
  append_line(carry_points, drop.to_first, true, true);
  Waypoints retreat;  // release -> up -> home
  append_line(retreat, drop.to_second, false, true);
  if (s.return_home) {
    std::vector<double> home;
    const auto initial = model_->initial_positions_rad();
    for (auto i : group.joint_indices) home.push_back(initial[i]);
    const std::vector<double>& above_drop = drop.to_second.arm_rad.back();
    if (dips(above_drop, home)) {  // joint space to above home, then straight down
      const Line up = raise(home);
      if (!up.ok || dips(above_drop, up.arm_rad.back())) {
        plan.reason = sweep_reason("return home") + (up.ok ? "" : " (" + up.reason + ")");
        return plan;
      }
      retreat.push_back({up.arm_rad.back(), 0.0, true});
      append_line(retreat, up, true, true);
    } else {
      retreat.push_back({home, 0.0, true});
    }
  }

  // --- timing and validation -------------------------------------------------------------
  std::vector<double> at = q0;  // every model joint where the previous step ends
  const auto add_trajectory = [&](const std::string& name, const Waypoints& points) -> bool {
    hal::TrajectoryRequest request;
    request.joint_names = group.joint_names;
    std::vector<double> previous = arm.arm_joints(at);
    bool previous_stop = true;
    double t = 0;
    for (const Waypoint& w : points) {
      double dt = s.min_segment_s;
      const double factor = (previous_stop || w.stop) ? 1.5 : 1.0;  // rest-to-rest peaks at 1.5x the mean
      for (std::size_t k = 0; k < w.arm_rad.size(); ++k) {
        const double limit = joints[group.joint_indices[k]].limits.velocity_rad_s * s.velocity_scale;
        dt = std::max(dt, factor * std::abs(w.arm_rad[k] - previous[k]) / limit);
      }
      dt = std::max(dt, factor * w.path_m / s.tool_speed_m_s);
      t += dt;
      hal::TrajectoryRequest::Point p;
      p.positions = w.arm_rad;
      if (w.stop) p.velocities.assign(w.arm_rad.size(), 0.0);
      p.time_from_start_s = t;
      request.points.push_back(std::move(p));
      previous = w.arm_rad;
      previous_stop = w.stop;
    }
    // Fritsch-Carlson velocities at the interior points can peak above the mean: stretch the
    // timing until hal's own validator (the one nuno-hal runs) accepts it.
    hal::TrajectoryValidation validation = hal::validate_trajectory(*model_, group.name, request, at);
    for (int attempt = 0; !validation.ok() && attempt < 20; ++attempt) {
      for (auto& p : request.points) p.time_from_start_s *= 1.15;
      validation = hal::validate_trajectory(*model_, group.name, request, at);
    }
    if (!validation.ok()) {
      plan.reason = "the " + name + " trajectory does not pass validation: " + validation.error;
      return false;
    }
    PlanStep step;
    step.kind = PlanStep::Kind::Trajectory;
    step.name = name;
    step.duration_s = request.points.back().time_from_start_s;
    step.trajectory = std::move(request);
    at = arm.with_arm_joints(at, points.back().arm_rad);
    step.end_joints_rad = at;
    plan.steps.push_back(std::move(step));
    return true;
  };
  const hal::Gripper* gripper = model_->gripper(arm.hand());
  const auto add_gripper = [&](PlanStep::Kind kind, const std::string& name) {
    PlanStep step;
    step.kind = kind;
    step.name = name;
    step.duration_s = gripper ? gripper->motion_time_s : 0.0;
    step.end_joints_rad = at;
    plan.steps.push_back(std::move(step));
  };
  if (!add_trajectory("approach and descend", descend)) return plan;
  add_gripper(PlanStep::Kind::CloseGripper, "close");
  if (!add_trajectory("lift, carry and lower", carry_points)) return plan;
  add_gripper(PlanStep::Kind::OpenGripper, "open");
  if (!add_trajectory(s.return_home ? "retreat and return home" : "retreat", retreat)) return plan;
  plan.ok = true;
  return plan;
}

}  // namespace nuno::skills
