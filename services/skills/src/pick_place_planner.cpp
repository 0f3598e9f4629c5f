// Pick-and-place planning: IK waypoints on straight tool paths, joint-space segments
// between them, durations from the joint velocity limits, checked by hal's own validator.

#include "nuno/skills/pick_place_planner.hpp"

#include "tool_paths.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace nuno::skills {

using detail::ToolPath;
using detail::Waypoints;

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

double PlanPhase::duration_s() const {
  double longest = 0;
  for (const ArmStep& s : steps) longest = std::max(longest, s.step.duration_s);
  return longest;
}

std::vector<PlanPhase> phases_of(const PickPlacePlan& plan) {
  std::vector<PlanPhase> phases;
  for (const PlanStep& step : plan.steps) phases.push_back({step.name, {{plan.arm, plan.group, plan.hand, step}}});
  return phases;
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
  PickPlacePlan plan;
  plan.arm = which;
  plan.group = arm.group();
  plan.hand = arm.hand();
  const std::vector<double> q0(current.begin(), current.end());
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();

  // Solves a straight tool path from `from` (already solved: `start_arm`) to `to`.
  const auto solve_line = [&](const Eigen::Isometry3d& from, const std::vector<double>& start_arm,
                              const Eigen::Isometry3d& to) {
    return detail::solve_tool_line(arm, q0, from, start_arm, to, s.waypoint_spacing_m);
  };

  // A vertical column above a point: the key pose (grasp or release) and lines up to two
  // heights, all with one orientation, the first of the key pose's IK candidates for which
  // every line solves.
  struct Column {
    bool ok = false;
    std::string reason;
    Eigen::Isometry3d key;
    ToolPath to_first, to_second;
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
      ToolPath a = solve_line(candidate.tool_world, candidate.joints_rad, top1);
      if (!a.ok) {
        column.reason = a.reason + " (above the " + std::string(what) + ")";
        continue;
      }
      ToolPath b = solve_line(candidate.tool_world, candidate.joints_rad, top2);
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
  ToolPath carry = solve_line(lift_pose, pick.to_second.arm_rad.back(), above_drop_pose);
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
  const auto dips = [&](const std::vector<double>& a, const std::vector<double>& b) {
    return detail::joint_segment_dips(arm, q0, a, b, clearance_z);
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
  const auto append_line = detail::append_path;
  Waypoints descend;  // current (-> straight up) -> above the pick (joint space) -> down to the grasp
  const std::vector<double> start_arm = arm.arm_joints(q0);
  const std::vector<double>& above_pick = pick.to_first.arm_rad.back();
  if (dips(start_arm, above_pick)) {
    const ToolPath up = raise(start_arm);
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
      const ToolPath up = raise(home);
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
    PlanStep step;
    detail::ArmTrajectory one{&arm, &points, &at, &step};
    const std::string error =
        detail::build_trajectories(*model_, name, {&one, 1}, detail::segment_durations(*model_, arm, s, points, at));
    if (!error.empty()) {
      plan.reason = error;
      return false;
    }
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
