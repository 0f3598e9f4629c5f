// Trajectory validation against the robot model, and cubic Hermite sampling.

#include "nuno/hal/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <tuple>

#include "nuno/hal/text.hpp"

namespace nuno::hal {
namespace {

using text::join;

// How far a t = 0 first point may be from the current position and still count as "here".
constexpr double kStartPointTolerance_rad = 0.02;

struct SegmentExtremes {
  double peak_speed_rad_s = 0;
  double min_position_rad = 0;
  double max_position_rad = 0;
};

// Extremes of the cubic Hermite segment Trajectory::sample() follows from (q0, v0) to
// (q1, v1) over h seconds. With s = t/h: dq/ds = a s^2 + b s + c.
SegmentExtremes segment_extremes(double q0, double v0, double q1, double v1, double h) {
  const double a = 6 * q0 + 3 * h * v0 - 6 * q1 + 3 * h * v1;
  const double b = -6 * q0 - 4 * h * v0 + 6 * q1 - 2 * h * v1;
  const double c = h * v0;
  const auto position = [&](double s) {
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * q0 + (s3 - 2 * s2 + s) * h * v0 + (-2 * s3 + 3 * s2) * q1 + (s3 - s2) * h * v1;
  };
  SegmentExtremes e;
  e.min_position_rad = std::min(q0, q1);
  e.max_position_rad = std::max(q0, q1);
  e.peak_speed_rad_s = std::max(std::abs(v0), std::abs(v1));
  if (a != 0) {
    const double s_vertex = -b / (2 * a);  // where the speed peaks
    if (s_vertex > 0 && s_vertex < 1)
      e.peak_speed_rad_s = std::max(e.peak_speed_rad_s, std::abs((a * s_vertex + b) * s_vertex + c) / h);
  }
  // Where the velocity is zero inside the segment, the position turns.
  double roots[2];
  int n_roots = 0;
  if (a == 0) {
    if (b != 0) roots[n_roots++] = -c / b;
  } else if (const double disc = b * b - 4 * a * c; disc >= 0) {
    roots[n_roots++] = (-b - std::sqrt(disc)) / (2 * a);
    roots[n_roots++] = (-b + std::sqrt(disc)) / (2 * a);
  }
  for (int r = 0; r < n_roots; ++r) {
    if (!(roots[r] > 0 && roots[r] < 1)) continue;
    const double q = position(roots[r]);
    e.min_position_rad = std::min(e.min_position_rad, q);
    e.max_position_rad = std::max(e.max_position_rad, q);
  }
  return e;
}

std::string num(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

TrajectoryValidation refuse(std::string why) {
  TrajectoryValidation result;
  result.error = std::move(why);
  return result;
}

std::string point_field(std::size_t point, const char* field) {
  return "points[" + std::to_string(point) + "]." + field;
}

// Checks one optional per-joint array of a point: empty or one finite value per joint.
std::string check_array(const std::vector<double>& values, std::size_t point, const char* field,
                        const std::vector<std::string>& joint_names, bool required) {
  if (values.empty() && !required) return {};
  if (values.size() != joint_names.size()) {
    return point_field(point, field) + " has " + std::to_string(values.size()) + " values but joint_names has " +
           std::to_string(joint_names.size()) + (required ? "; give one value per joint"
                                                          : "; give one value per joint or leave it empty");
  }
  for (std::size_t j = 0; j < values.size(); ++j) {
    if (!std::isfinite(values[j])) {
      return point_field(point, field) + "[" + std::to_string(j) + "] (" + joint_names[j] + ") is " +
             num(values[j]) + "; send finite numbers";
    }
  }
  return {};
}

// Velocity at an interior point for a smooth, non-overshooting cubic Hermite curve: zero
// where the motion stops or turns, else the mean of the neighbouring slopes, clamped to
// three times either slope (Fritsch-Carlson monotonicity) and to the joint's limit.
double interior_velocity(double slope_before, double slope_after, double limit) {
  if (slope_before == 0 || slope_after == 0 || (slope_before > 0) != (slope_after > 0)) return 0;
  const double magnitude = std::min({0.5 * std::abs(slope_before + slope_after), 3 * std::abs(slope_before),
                                     3 * std::abs(slope_after), limit});
  return slope_before > 0 ? magnitude : -magnitude;
}

}  // namespace

TrajectoryValidation validate_trajectory(const RobotModel& model, const std::string& group_name,
                                         const TrajectoryRequest& request,
                                         std::span<const double> current_position_rad,
                                         const TrajectoryRules& rules) {
  if (current_position_rad.size() != model.joints().size()) {
    throw std::invalid_argument("validate_trajectory: current_position_rad has " +
                                std::to_string(current_position_rad.size()) + " values, the model has " +
                                std::to_string(model.joints().size()) + " joints");
  }
  const JointGroup* group = model.group(group_name);
  if (group == nullptr) {
    std::vector<std::string> names;
    for (const auto& g : model.groups()) names.push_back(g.name);
    return refuse("unknown group '" + group_name + "'; known groups: " + join(names));
  }
  const std::string& g = group->name;

  // --- joint names ---------------------------------------------------------------------
  if (request.joint_names.empty()) {
    return refuse(g + ": joint_names is empty; name the joints to move (" + join(group->joint_names) + ")");
  }
  // column_of[k] = index into request.joint_names of group joint k, or npos when not named
  constexpr std::size_t npos = static_cast<std::size_t>(-1);
  std::vector<std::size_t> column_of(group->joint_names.size(), npos);
  for (std::size_t c = 0; c < request.joint_names.size(); ++c) {
    const std::string& name = request.joint_names[c];
    const auto in_group = std::find(group->joint_names.begin(), group->joint_names.end(), name);
    if (in_group == group->joint_names.end()) {
      if (model.joint_index(name)) {
        for (const auto& other : model.groups()) {
          if (std::find(other.joint_names.begin(), other.joint_names.end(), name) != other.joint_names.end()) {
            return refuse(g + ": joint_names[" + std::to_string(c) + "] '" + name + "' belongs to group " +
                          other.name + ", not " + g + "; send it in a trajectory for " + other.name);
          }
        }
      }
      return refuse(g + ": joint_names[" + std::to_string(c) + "] '" + name + "' is not a joint of group " + g +
                    "; its joints are " + join(group->joint_names));
    }
    const auto k = static_cast<std::size_t>(in_group - group->joint_names.begin());
    if (column_of[k] != npos) {
      return refuse(g + ": joint_names lists '" + name + "' twice (at " + std::to_string(column_of[k]) +
                    " and " + std::to_string(c) + "); name each joint once");
    }
    column_of[k] = c;
  }

  // MoveIt and other ROS clients start with a point at t = 0 that repeats the current
  // position; accept and drop it when it does, as joint_trajectory_controller does.
  if (request.points.size() > 1 && request.points.front().time_from_start_s == 0 &&
      request.points.front().positions.size() == request.joint_names.size()) {
    bool at_current = true;
    for (std::size_t c = 0; c < request.joint_names.size(); ++c) {
      const double q = request.points.front().positions[c];
      at_current = at_current && std::abs(q - current_position_rad[*model.joint_index(request.joint_names[c])]) <=
                                     kStartPointTolerance_rad;
    }
    if (at_current) {
      TrajectoryRequest rest = request;
      rest.points.erase(rest.points.begin());
      return validate_trajectory(model, group_name, rest, current_position_rad, rules);
    }
  }

  // --- points: count, shapes, finiteness, time ---------------------------------------
  if (request.points.empty()) {
    return refuse(g + ": the trajectory has no points; send at least one point");
  }
  if (request.points.size() > rules.max_points) {
    return refuse(g + ": the trajectory has " + std::to_string(request.points.size()) +
                  " points, more than the limit of " + std::to_string(rules.max_points) +
                  "; send fewer points (thin them out or split the motion)");
  }
  double previous_time_s = 0;
  for (std::size_t i = 0; i < request.points.size(); ++i) {
    const auto& p = request.points[i];
    for (const auto& [values, field, required] :
         {std::tuple{&p.positions, "positions", true}, std::tuple{&p.velocities, "velocities", false},
          std::tuple{&p.accelerations, "accelerations", false}, std::tuple{&p.effort, "effort", false}}) {
      std::string why = check_array(*values, i, field, request.joint_names, required);
      if (!why.empty()) return refuse(g + ": " + why);
    }
    const double t = p.time_from_start_s;
    if (!std::isfinite(t)) {
      return refuse(g + ": " + point_field(i, "time_from_start") + " is " + num(t) + "; send finite times");
    }
    if (i == 0 && t <= 0) {
      return refuse(g + ": points[0].time_from_start is " + num(t) +
                    " s; the trajectory starts at the current position at time 0, so the first point "
                    "must come later (> 0 s)");
    }
    if (i > 0 && t <= previous_time_s) {
      return refuse(g + ": " + point_field(i, "time_from_start") + " is " + num(t) + " s, not after points[" +
                    std::to_string(i - 1) + "] at " + num(previous_time_s) +
                    " s; time_from_start must increase strictly");
    }
    previous_time_s = t;
  }
  if (previous_time_s > rules.max_duration_s) {
    return refuse(g + ": the trajectory lasts " + num(previous_time_s) + " s, longer than the limit of " +
                  num(rules.max_duration_s) + " s; split it into shorter trajectories");
  }

  // --- limits: positions, given velocities, implied segment velocities -----------------
  const auto& joints = model.joints();
  for (std::size_t i = 0; i < request.points.size(); ++i) {
    const auto& p = request.points[i];
    for (std::size_t c = 0; c < request.joint_names.size(); ++c) {
      const std::size_t model_index = *model.joint_index(request.joint_names[c]);
      const JointLimits& limits = joints[model_index].limits;
      const double q = p.positions[c];
      if (q < limits.lower_rad || q > limits.upper_rad) {
        return refuse(g + ": " + point_field(i, "positions") + "[" + std::to_string(c) + "] = " + num(q) +
                      " rad for " + request.joint_names[c] + " is outside its limits [" + num(limits.lower_rad) +
                      ", " + num(limits.upper_rad) + "] rad; keep it within them");
      }
      const double allowed_rad_s = limits.velocity_rad_s * rules.velocity_tolerance;
      if (!p.velocities.empty() && std::abs(p.velocities[c]) > allowed_rad_s) {
        return refuse(g + ": " + point_field(i, "velocities") + "[" + std::to_string(c) + "] = " +
                      num(p.velocities[c]) + " rad/s for " + request.joint_names[c] + " is above its limit " +
                      num(limits.velocity_rad_s) + " rad/s; send a slower velocity");
      }
      const double q_before = i == 0 ? current_position_rad[model_index] : request.points[i - 1].positions[c];
      const double t_before = i == 0 ? 0.0 : request.points[i - 1].time_from_start_s;
      const double dt = p.time_from_start_s - t_before;
      const double implied_rad_s = std::abs(q - q_before) / dt;
      if (implied_rad_s > allowed_rad_s) {
        const std::string from = i == 0 ? std::string("the current position") : "points[" + std::to_string(i - 1) + "]";
        return refuse(g + ": " + request.joint_names[c] + " moves " + num(std::abs(q - q_before)) + " rad from " +
                      from + " to points[" + std::to_string(i) + "] in " + num(dt) + " s (" + num(implied_rad_s) +
                      " rad/s), above its velocity limit " + num(limits.velocity_rad_s) +
                      " rad/s; give points[" + std::to_string(i) + "] a time_from_start at least " +
                      num(t_before + std::abs(q - q_before) / limits.velocity_rad_s) + " s");
      }
    }
  }

  // --- build the trajectory in group order ---------------------------------------------
  Trajectory trajectory;
  trajectory.group = g;
  trajectory.joint_indices = group->joint_indices;
  const std::size_t n_joints = group->joint_indices.size();
  trajectory.start_position_rad.resize(n_joints);
  for (std::size_t k = 0; k < n_joints; ++k) {
    trajectory.start_position_rad[k] = current_position_rad[group->joint_indices[k]];
  }
  const std::size_t n_points = request.points.size();
  trajectory.points.resize(n_points);
  for (std::size_t i = 0; i < n_points; ++i) {
    auto& out = trajectory.points[i];
    const auto& in = request.points[i];
    out.time_from_start_s = in.time_from_start_s;
    out.position_rad.resize(n_joints);
    out.velocity_rad_s.assign(n_joints, 0.0);
    for (std::size_t k = 0; k < n_joints; ++k) {
      out.position_rad[k] = column_of[k] == npos ? trajectory.start_position_rad[k] : in.positions[column_of[k]];
    }
  }
  for (std::size_t i = 0; i < n_points; ++i) {
    const auto& in = request.points[i];
    auto& out = trajectory.points[i];
    for (std::size_t k = 0; k < n_joints; ++k) {
      if (column_of[k] == npos) continue;  // held joints stay at velocity 0
      if (!in.velocities.empty()) {
        out.velocity_rad_s[k] = in.velocities[column_of[k]];
      } else if (i + 1 < n_points) {
        const double q_before = i == 0 ? trajectory.start_position_rad[k] : trajectory.points[i - 1].position_rad[k];
        const double t_before = i == 0 ? 0.0 : trajectory.points[i - 1].time_from_start_s;
        const auto& next = trajectory.points[i + 1];
        const double slope_before = (out.position_rad[k] - q_before) / (out.time_from_start_s - t_before);
        const double slope_after = (next.position_rad[k] - out.position_rad[k]) /
                                   (next.time_from_start_s - out.time_from_start_s);
        out.velocity_rad_s[k] =
            interior_velocity(slope_before, slope_after, joints[group->joint_indices[k]].limits.velocity_rad_s);
      }  // the last point of a request without velocities ends at rest
    }
  }
  // What the robot will really do is the interpolated curve, not the straight segments: a
  // segment from rest to rest peaks at 1.5x its mean speed, and given velocities can
  // overshoot a position between the points. Check the curve's extremes.
  for (std::size_t i = 0; i < n_points; ++i) {
    const auto& p1 = trajectory.points[i];
    const double t0 = i == 0 ? 0.0 : trajectory.points[i - 1].time_from_start_s;
    const double h = p1.time_from_start_s - t0;
    for (std::size_t k = 0; k < n_joints; ++k) {
      if (column_of[k] == npos) continue;
      const double q0 = i == 0 ? trajectory.start_position_rad[k] : trajectory.points[i - 1].position_rad[k];
      const double v0 = i == 0 ? 0.0 : trajectory.points[i - 1].velocity_rad_s[k];
      const SegmentExtremes e = segment_extremes(q0, v0, p1.position_rad[k], p1.velocity_rad_s[k], h);
      const JointLimits& limits = joints[group->joint_indices[k]].limits;
      const std::string& name = group->joint_names[k];
      if (e.peak_speed_rad_s > limits.velocity_rad_s * rules.velocity_tolerance) {
        return refuse(g + ": " + name + " would reach " + num(e.peak_speed_rad_s) + " rad/s on its way to points[" +
                      std::to_string(i) + "] (a segment that starts and ends at rest peaks at 1.5x its mean speed), "
                      "above its velocity limit " + num(limits.velocity_rad_s) + " rad/s; give points[" +
                      std::to_string(i) + "] a time_from_start of at least " +
                      num(t0 + h * e.peak_speed_rad_s / limits.velocity_rad_s) + " s");
      }
      if (e.min_position_rad < limits.lower_rad || e.max_position_rad > limits.upper_rad) {
        return refuse(g + ": " + name + " would overshoot its limits [" + num(limits.lower_rad) + ", " +
                      num(limits.upper_rad) + "] rad between points (reaching " +
                      num(e.min_position_rad < limits.lower_rad ? e.min_position_rad : e.max_position_rad) +
                      " rad on the way to points[" + std::to_string(i) + "]); send smaller velocities or more points");
      }
    }
  }
  TrajectoryValidation result;
  result.trajectory = std::move(trajectory);
  return result;
}

void Trajectory::sample(double t_s, std::span<double> position_rad, std::span<double> velocity_rad_s) const {
  const std::size_t n = start_position_rad.size();
  if (position_rad.size() != n || velocity_rad_s.size() != n) {
    throw std::invalid_argument("Trajectory::sample: buffers must have one value per group joint");
  }
  if (points.empty() || !(t_s > 0)) {  // also catches NaN
    std::copy(start_position_rad.begin(), start_position_rad.end(), position_rad.begin());
    std::fill(velocity_rad_s.begin(), velocity_rad_s.end(), 0.0);
    return;
  }
  const double t = std::min(t_s, duration_s());
  // First point at or after t: the end of the segment t lies in.
  const auto end = std::lower_bound(points.begin(), points.end(), t,
                                    [](const Point& p, double time) { return p.time_from_start_s < time; });
  const Point& p1 = *end;
  const bool from_start = end == points.begin();
  const double t0 = from_start ? 0.0 : (end - 1)->time_from_start_s;
  const double h = p1.time_from_start_s - t0;
  const double s = (t - t0) / h;
  const double s2 = s * s, s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  const double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1, d01 = -6 * s2 + 6 * s, d11 = 3 * s2 - 2 * s;
  for (std::size_t k = 0; k < n; ++k) {
    const double q0 = from_start ? start_position_rad[k] : (end - 1)->position_rad[k];
    const double v0 = from_start ? 0.0 : (end - 1)->velocity_rad_s[k];
    const double q1 = p1.position_rad[k];
    const double v1 = p1.velocity_rad_s[k];
    position_rad[k] = h00 * q0 + h10 * h * v0 + h01 * q1 + h11 * h * v1;
    velocity_rad_s[k] = (d00 * q0 + d10 * h * v0 + d01 * q1 + d11 * h * v1) / h;
  }
}

}  // namespace nuno::hal
