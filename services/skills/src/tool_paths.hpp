#pragma once
// What the pick-and-place and the fold planners share: tool paths solved by IK waypoint by
// waypoint, and joint trajectories timed from the velocity limits and checked by hal's own
// validator (the one nuno-hal runs). Internal to nuno_skills.

#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "nuno/hal/robot_model.hpp"
#include "nuno/skills/arm_kinematics.hpp"
#include "nuno/skills/pick_place_planner.hpp"

namespace nuno::skills::detail {

/// One waypoint of a trajectory under construction.
struct Waypoint {
  std::vector<double> arm_rad;  // group order
  double path_m = 0;            // tool path length from the previous waypoint (0: joint-space segment)
  bool stop = false;            // the arm comes to rest here
};
using Waypoints = std::vector<Waypoint>;

/// A tool path solved by IK: the arm's joints at each pose, the first being the path's start.
struct ToolPath {
  bool ok = false;
  std::string reason;
  std::vector<std::vector<double>> arm_rad;  // first = the solution at the start
  std::vector<double> step_m;                // tool path length of each step (size = arm_rad.size() - 1)
};

/// Solves `poses` in order, each seeded with the previous solution, from `start_arm` (the
/// joints at `start`, already solved); `q0` gives the other model joints. Refuses a jump to
/// another IK branch between neighbouring poses (it would swing the arm through anything).
ToolPath solve_tool_path(const ArmKinematics& arm, std::span<const double> q0, const Eigen::Isometry3d& start,
                         const std::vector<double>& start_arm, std::span<const Eigen::Isometry3d> poses);

/// A straight tool path from `from` (solved: `start_arm`) to `to`, waypoints at most
/// `spacing_m` apart, the orientation interpolated.
ToolPath solve_tool_line(const ArmKinematics& arm, std::span<const double> q0, const Eigen::Isometry3d& from,
                         const std::vector<double>& start_arm, const Eigen::Isometry3d& to, double spacing_m);

/// Whether the straight joint-space segment from `a` to `b` (arm joints, group order; `q0`
/// the other model joints) takes the tool below both its ends and `clearance_z_m` (world),
/// by forward kinematics at 15 points along it: such a segment would sweep the tool through
/// whatever lies on the table.
bool joint_segment_dips(const ArmKinematics& arm, std::span<const double> q0, const std::vector<double>& a,
                        const std::vector<double>& b, double clearance_z_m);

/// Appends `path`'s waypoints after its start (from its end back when `reversed`).
void append_path(Waypoints& out, const ToolPath& path, bool reversed, bool stop_at_end);

/// Each segment's duration: the slowest joint at velocity_scale of its limit (1.5x for a
/// segment that starts or ends at rest), the tool at tool_speed_m_s, at least min_segment_s.
std::vector<double> segment_durations(const hal::RobotModel& model, const ArmKinematics& arm, const PlannerSettings& s,
                                      const Waypoints& points, std::span<const double> at);

/// One arm's trajectory to build: its kinematics, waypoints, and every model joint where it starts.
struct ArmTrajectory {
  const ArmKinematics* arm = nullptr;
  const Waypoints* points = nullptr;
  std::vector<double>* at = nullptr;  // updated to the trajectory's end
  PlanStep* step = nullptr;           // filled
};

/// Builds the trajectories of `arms` with the shared segment durations `durations_s`
/// (every arm has that many waypoints: they move in step), stretched together until hal's
/// validator accepts each (Fritsch-Carlson velocities can peak above the mean). "" when
/// built, else why not.
std::string build_trajectories(const hal::RobotModel& model, const std::string& name, std::span<ArmTrajectory> arms,
                               std::vector<double> durations_s);

}  // namespace nuno::skills::detail
