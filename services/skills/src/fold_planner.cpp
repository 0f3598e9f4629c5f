// Fold planning: per hand a column down to the grasp, a half-ellipse arc over the fold line
// to the put-down, a column up and the way home; the arcs of both hands timed together.

#include "nuno/skills/fold_planner.hpp"

#include <algorithm>
#include <cmath>

#include "tool_paths.hpp"

namespace nuno::skills {

using detail::ToolPath;
using detail::Waypoints;

double FoldPlan::motion_s() const {
  double total = 0;
  for (const PlanPhase& phase : phases) total += phase.duration_s();
  return total;
}

FoldPlanner::FoldPlanner(const PickPlacePlanner& arms, FoldMotionSettings settings) : arms_(arms), settings_(settings) {}

FoldPlan FoldPlanner::plan(const FoldRequest& request, std::span<const double> current) const {
  FoldPlan refused;
  const hal::RobotModel& model = arms_.model();
  if (current.size() != model.joints().size()) {
    refused.reason = "got " + std::to_string(current.size()) + " joint positions, the model has " +
                     std::to_string(model.joints().size());
    return refused;
  }
  if (request.picks.empty() || request.picks.size() > 2 || request.picks.size() != request.drops.size()) {
    refused.reason = "a fold takes 1 or 2 picks and as many drops, got " + std::to_string(request.picks.size()) +
                     " picks and " + std::to_string(request.drops.size()) + " drops (fix: send a FoldLine's picks and drops)";
    return refused;
  }
  for (std::size_t k = 0; k < request.picks.size(); ++k) {
    if (!request.picks[k].allFinite() || !request.drops[k].allFinite()) {
      refused.reason = std::string("fold ") + (request.picks[k].allFinite() ? "drop " : "pick ") + std::to_string(k) +
                       " is not finite; send finite coordinates (world frame, metres)";
      return refused;
    }
    if ((request.picks[k] - request.drops[k]).head<2>().norm() < 0.01) {
      refused.reason = "fold pick " + format_point(request.picks[k]) + " and its drop are less than 1 cm apart: nothing to fold";
      return refused;
    }
  }
  for (std::size_t i = 0; i < current.size(); ++i)
    if (!std::isfinite(current[i])) {
      refused.reason = "the joint state of " + model.joints()[i].name + " is not finite; check nuno-hal";
      return refused;
    }

  std::vector<std::vector<ArmChoice>> tries;
  if (request.picks.size() == 2) {
    const bool first_left = request.picks[0].y() >= request.picks[1].y();
    tries.push_back(first_left ? std::vector{ArmChoice::Left, ArmChoice::Right} : std::vector{ArmChoice::Right, ArmChoice::Left});
    tries.push_back(first_left ? std::vector{ArmChoice::Right, ArmChoice::Left} : std::vector{ArmChoice::Left, ArmChoice::Right});
  } else {
    const double mean_y = 0.5 * (request.picks[0].y() + request.drops[0].y());
    const bool left_nearer = std::abs(mean_y - arms_.arm(ArmChoice::Left).shoulder_world(current).y()) <=
                             std::abs(mean_y - arms_.arm(ArmChoice::Right).shoulder_world(current).y());
    tries.push_back({left_nearer ? ArmChoice::Left : ArmChoice::Right});
    tries.push_back({left_nearer ? ArmChoice::Right : ArmChoice::Left});
  }
  std::string reasons;
  for (const auto& arms : tries) {
    FoldPlan plan = plan_with(request, arms, current);
    if (plan.ok) return plan;
    std::string who;
    for (const ArmChoice a : arms) who += std::string(who.empty() ? "" : "+") + to_string(a);
    reasons += (reasons.empty() ? "" : "; ") + who + ": " + plan.reason;
  }
  if (request.picks.size() == 2) {
    // Neither hand reaches its side (a garment lying to one side of the robot): one hand
    // folds at the middle of the two grasps, onto the middle of the two put-downs.
    FoldRequest one;
    one.picks = {0.5 * (request.picks[0] + request.picks[1])};
    one.drops = {0.5 * (request.drops[0] + request.drops[1])};
    FoldPlan plan = this->plan(one, current);
    if (plan.ok) return plan;
    reasons += "; one hand at the middle: " + plan.reason;
  }
  refused.reason = "no hand assignment folds it: " + reasons;
  return refused;
}

FoldPlan FoldPlanner::plan_with(const FoldRequest& request, std::span<const ArmChoice> arms,
                                std::span<const double> current) const {
  const PlannerSettings& s = arms_.settings();
  const hal::RobotModel& model = arms_.model();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const std::vector<double> q0(current.begin(), current.end());
  FoldPlan plan;
  plan.arms.assign(arms.begin(), arms.end());

  // Both arcs get as many waypoints, so that the hands move in step.
  double longest_arc_m = 0;
  for (std::size_t k = 0; k < arms.size(); ++k)
    longest_arc_m = std::max(longest_arc_m, M_PI * 0.5 * (request.picks[k] - request.drops[k]).head<2>().norm());
  const int arc_steps = std::max(8, static_cast<int>(std::ceil(longest_arc_m / s.waypoint_spacing_m)));

  struct ArmPlan {
    const ArmKinematics* arm = nullptr;
    Waypoints descend, fold, retreat;
    std::vector<double> at;
  };
  std::vector<ArmPlan> per_arm(arms.size());
  for (std::size_t k = 0; k < arms.size(); ++k) {
    const ArmKinematics& arm = arms_.arm(arms[k]);
    ArmPlan& out = per_arm[k];
    out.arm = &arm;
    out.at = q0;
    const Eigen::Vector3d pick = request.picks[k], drop = request.drops[k];
    const Eigen::Vector3d grasp_position = pick + s.grasp_height_m * up;
    const auto candidates = arm.grasp_candidates(grasp_position, q0);
    if (candidates.empty()) {
      plan.reason = "pick " + format_point(pick) + ": " + arm.no_grasp_reason(grasp_position);
      return plan;
    }
    // The arc: about the fold line (the perpendicular bisector of pick and drop), rising to
    // arc_height_share of the circle, ending release_above_m higher than it began.
    const Eigen::Vector2d foot = 0.5 * (pick + drop).head<2>();
    const Eigen::Vector2d normal = (pick - drop).head<2>().normalized();
    const double r = 0.5 * (pick - drop).head<2>().norm();
    // The put-down's orientation: straight down where the arm reaches so, tilted (as a
    // grasp there would be) where it does not; the arc turns the tool from one to the other.
    const Eigen::Vector3d release_position = drop + (s.grasp_height_m + settings_.release_above_m) * up;
    const auto release_candidates = arm.grasp_candidates(release_position, q0);
    if (release_candidates.empty()) {
      plan.reason = "drop " + format_point(drop) + ": " + arm.no_grasp_reason(release_position);
      return plan;
    }
    std::string reason;
    bool planned = false;
    for (const IkSolution& key : candidates) {
      const Eigen::Quaterniond from_rotation(key.tool_world.linear());
      const Eigen::Quaterniond to_rotation(release_candidates.front().tool_world.linear());
      Eigen::Isometry3d top = key.tool_world;
      top.translation() += (s.approach_height_m - s.grasp_height_m) * up;
      const ToolPath column = detail::solve_tool_line(arm, q0, key.tool_world, key.joints_rad, top, s.waypoint_spacing_m);
      if (!column.ok) {
        reason = column.reason + " (above the pick)";
        continue;
      }
      std::vector<Eigen::Isometry3d> arc;
      for (int i = 1; i <= arc_steps; ++i) {
        const double theta = M_PI * i / arc_steps;
        Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
        pose.linear() = from_rotation.slerp(static_cast<double>(i) / arc_steps, to_rotation).toRotationMatrix();
        const Eigen::Vector2d xy = foot + r * std::cos(theta) * normal;
        pose.translation() = Eigen::Vector3d(xy.x(), xy.y(),
                                             grasp_position.z() + settings_.arc_height_share * r * std::sin(theta) +
                                                 (drop.z() - pick.z() + settings_.release_above_m) * theta / M_PI);
        arc.push_back(pose);
      }
      const ToolPath over = detail::solve_tool_path(arm, q0, key.tool_world, key.joints_rad, arc);
      if (!over.ok) {
        reason = over.reason + " (on the arc over the fold line)";
        continue;
      }
      Eigen::Isometry3d release_top = arc.back();
      release_top.translation() += (s.approach_height_m - s.grasp_height_m) * up;
      const ToolPath rise = detail::solve_tool_line(arm, q0, arc.back(), over.arm_rad.back(), release_top, s.waypoint_spacing_m);
      if (!rise.ok) {
        reason = rise.reason + " (above the drop)";
        continue;
      }
      // The joint-space moves (to above the pick, from above the drop home) must not sweep
      // the tool below the approach height (the pick-and-place's rule).
      const double clearance_z = std::max(pick.z(), drop.z()) + s.approach_height_m;
      std::vector<double> home;
      const auto initial = model.initial_positions_rad();
      for (auto i : arm.joint_group().joint_indices) home.push_back(initial[i]);
      if (detail::joint_segment_dips(arm, q0, arm.arm_joints(q0), column.arm_rad.back(), clearance_z)) {
        reason = "the joint-space approach would sweep the " + arm.group() + " tool below its ends and the approach height";
        continue;
      }
      if (s.return_home && detail::joint_segment_dips(arm, q0, rise.arm_rad.back(), home, clearance_z)) {
        reason = "the joint-space return home would sweep the " + arm.group() + " tool below its ends and the approach height";
        continue;
      }
      out.descend.push_back({column.arm_rad.back(), 0.0, true});  // joint space to above the pick
      detail::append_path(out.descend, column, true, true);
      detail::append_path(out.fold, over, false, true);
      detail::append_path(out.retreat, rise, false, true);
      if (s.return_home) out.retreat.push_back({home, 0.0, true});
      planned = true;
      break;
    }
    if (!planned) {
      plan.reason = std::string(to_string(arms[k])) + " hand at pick " + format_point(pick) + ": " + reason;
      return plan;
    }
  }

  // Phases: each arm's own timing, except the fold, where they share the slower one's.
  const auto add_phase = [&](const std::string& name, Waypoints ArmPlan::*points, bool together) -> bool {
    PlanPhase phase;
    phase.name = name;
    phase.steps.resize(per_arm.size());
    std::vector<detail::ArmTrajectory> trajectories;
    std::vector<double> shared;
    for (std::size_t k = 0; k < per_arm.size(); ++k) {
      ArmPlan& a = per_arm[k];
      phase.steps[k].arm = arms[k];
      phase.steps[k].group = a.arm->group();
      phase.steps[k].hand = a.arm->hand();
      const detail::ArmTrajectory one{a.arm, &(a.*points), &a.at, &phase.steps[k].step};
      const std::vector<double> own = detail::segment_durations(model, *a.arm, s, a.*points, a.at);
      if (!together) {
        detail::ArmTrajectory single = one;
        if (std::string error = detail::build_trajectories(model, name, {&single, 1}, own); !error.empty()) {
          plan.reason = error;
          return false;
        }
        continue;
      }
      trajectories.push_back(one);
      if (shared.empty()) shared = own;
      for (std::size_t i = 0; i < shared.size() && i < own.size(); ++i) shared[i] = std::max(shared[i], own[i]);
    }
    if (together) {
      if (std::string error = detail::build_trajectories(model, name, trajectories, shared); !error.empty()) {
        plan.reason = error;
        return false;
      }
    }
    plan.phases.push_back(std::move(phase));
    return true;
  };
  const auto add_grippers = [&](PlanStep::Kind kind, const std::string& name) {
    PlanPhase phase;
    phase.name = name;
    for (std::size_t k = 0; k < per_arm.size(); ++k) {
      PlanPhase::ArmStep step;
      step.arm = arms[k];
      step.group = per_arm[k].arm->group();
      step.hand = per_arm[k].arm->hand();
      step.step.kind = kind;
      step.step.name = name;
      const hal::Gripper* gripper = model.gripper(step.hand);
      step.step.duration_s = gripper ? gripper->motion_time_s : 0.0;
      step.step.end_joints_rad = per_arm[k].at;
      phase.steps.push_back(std::move(step));
    }
    plan.phases.push_back(std::move(phase));
  };
  if (!add_phase("approach and descend", &ArmPlan::descend, false)) return plan;
  add_grippers(PlanStep::Kind::CloseGripper, "close");
  if (!add_phase("fold over", &ArmPlan::fold, true)) return plan;
  add_grippers(PlanStep::Kind::OpenGripper, "open");
  if (!add_phase(s.return_home ? "retreat and return home" : "retreat", &ArmPlan::retreat, false)) return plan;
  plan.ok = true;
  return plan;
}

}  // namespace nuno::skills
