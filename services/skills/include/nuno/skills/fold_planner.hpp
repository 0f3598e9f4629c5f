#pragma once
// A fold as the robot executes it (GA-GAIL's folding task, the paper's figure "Overview of
// folding action"): one or two grasp points on the moving side of a fold line, one hand
// each; both hands descend and close, turn over the line together on half-ellipse arcs onto
// their put-down points, open, rise and go home. No DDS here: nuno-skills sends the phases
// to nuno-hal, both arms' steps of a phase at once. docs/skills.md, "Folds".

#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "nuno/hal/robot_model.hpp"
#include "nuno/skills/arm_choice.hpp"
#include "nuno/skills/arm_kinematics.hpp"
#include "nuno/skills/pick_place_planner.hpp"

namespace nuno::skills {

/// The fold's own settings (the [planner] keys it shares: heights, speeds, IK). The cloth
/// solver's fold by hand (sim::fold_by_hand) uses the same 0.9 and 1 cm: change both together.
struct FoldMotionSettings {
  double arc_height_share = 0.9;  // the arc rises to this share of the grasp's distance from the line
  double release_above_m = 0.01;  // the put-down is this much higher than the grasp (the layer it lands on)
};

/// A fold as asked: points in the world frame, metres (z: the table top there).
struct FoldRequest {
  std::vector<Eigen::Vector3d> picks;  // 1 or 2, one hand each
  std::vector<Eigen::Vector3d> drops;  // where each pick is put down
};

/// The plan of one fold, or why there is none (then the robot must not move).
struct FoldPlan {
  bool ok = false;
  std::string reason;
  std::vector<ArmChoice> arms;  // the hand of each pick, in the request's order
  std::vector<PlanPhase> phases;
  double motion_s() const;  // sum of the phases' durations
};

/// Plans folds for one robot model: the arms of a PickPlacePlanner. Immutable after construction.
class FoldPlanner {
 public:
  FoldPlanner(const PickPlacePlanner& arms, FoldMotionSettings settings = {});

  /// Checks the request (1 or 2 finite picks, as many drops, each drop at least 1 cm from its
  /// pick), gives each pick a hand (two picks: the left hand the one further left, else the
  /// other way round if that plans, else one hand at the middle of the two; one pick: the
  /// nearer arm, else the other), plans from
  /// `current_joints_rad` (every model joint): descend, close, fold over, open, retreat home.
  /// Every trajectory passes hal::validate_trajectory. The two arms are planned each on its
  /// own: nothing checks that they keep clear of each other (docs/skills.md).
  FoldPlan plan(const FoldRequest& request, std::span<const double> current_joints_rad) const;

 private:
  FoldPlan plan_with(const FoldRequest& request, std::span<const ArmChoice> arms, std::span<const double> current) const;

  const PickPlacePlanner& arms_;
  FoldMotionSettings settings_;
};

}  // namespace nuno::skills
