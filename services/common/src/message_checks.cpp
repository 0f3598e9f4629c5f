#include "nuno/common/message_checks.hpp"

#include <cmath>
#include <map>
#include <set>
#include <string_view>
#include <vector>

namespace nuno::common {
namespace {

using L = MessageLimits;

/// The first problem found, or "" — checks run in order and stop at the first.
struct Problems {
  std::string first;
  bool bad() const { return !first.empty(); }
  Problems& add(bool wrong, const std::string& problem) {
    if (wrong && first.empty()) first = problem;
    return *this;
  }
};

bool finite(double v) { return std::isfinite(v); }

template <typename Sequence>
bool all_finite(const Sequence& values) {
  for (double v : values)
    if (!std::isfinite(v)) return false;
  return true;
}

std::string n(std::size_t v) { return std::to_string(v); }

void text(Problems& p, const std::string& field, const std::string& value, std::size_t max = L::kMaxText) {
  p.add(value.size() > max, field + " is " + n(value.size()) + " bytes long (at most " + n(max) + ")");
}

void time(Problems& p, const std::string& field, const builtin_interfaces::msg::Time& t) {
  p.add(t.nanosec() >= 1000000000u, field + ".nanosec is " + n(t.nanosec()) + " (must be below 1e9)");
}

void header(Problems& p, const std_msgs::msg::Header& h) {
  time(p, "header.stamp", h.stamp());
  text(p, "header.frame_id", h.frame_id());
}

template <typename Enum>
void one_of(Problems& p, const std::string& field, unsigned value, std::initializer_list<Enum> allowed) {
  for (auto a : allowed)
    if (value == static_cast<unsigned>(a)) return;
  std::string known;
  for (auto a : allowed) known += (known.empty() ? "" : ", ") + n(static_cast<unsigned>(a));
  p.add(true, field + " is " + n(value) + ", not one of the known values (" + known + ")");
}

void point(Problems& p, const std::string& field, const geometry_msgs::msg::Point& v) {
  p.add(!finite(v.x()) || !finite(v.y()) || !finite(v.z()), field + " is not finite (NaN or inf)");
}

void names(Problems& p, const std::string& field, const std::vector<std::string>& values) {
  p.add(values.size() > L::kMaxJoints, field + " has " + n(values.size()) + " names (at most " + n(L::kMaxJoints) + ")");
  if (p.bad()) return;
  std::set<std::string_view> seen;
  for (const std::string& name : values) {
    p.add(name.empty(), field + " has an empty name");
    text(p, field + " name", name);
    p.add(!seen.insert(name).second, field + " names '" + name + "' twice");
    if (p.bad()) return;
  }
}

/// One of `values` per name, or none.
void per_name(Problems& p, const std::string& field, const std::vector<double>& values, std::size_t count) {
  p.add(!values.empty() && values.size() != count,
        field + " has " + n(values.size()) + " values for " + n(count) + " names (one per name, or none)");
  p.add(!all_finite(values), field + " holds a NaN or inf");
}

}  // namespace

std::size_t bytes_per_pixel(const std::string& encoding) {
  static const std::map<std::string, std::size_t, std::less<>> kBytes{
      {"rgb8", 3}, {"bgr8", 3}, {"8UC3", 3}, {"rgba8", 4}, {"bgra8", 4}, {"mono8", 1},
      {"8UC1", 1}, {"mono16", 2}, {"16UC1", 2}, {"32FC1", 4}};
  const auto it = kBytes.find(encoding);
  return it == kBytes.end() ? 0 : it->second;
}

std::string check_message(const sensor_msgs::msg::Image& msg) {
  Problems p;
  header(p, msg.header());
  const std::size_t bpp = bytes_per_pixel(msg.encoding());
  p.add(bpp == 0, "encoding '" + msg.encoding().substr(0, 64) + "' is not one nuno knows (rgb8, bgr8, mono8, ...)");
  p.add(msg.width() == 0 || msg.height() == 0 || msg.width() > L::kMaxImageSide_px || msg.height() > L::kMaxImageSide_px,
        "the image is " + n(msg.width()) + " x " + n(msg.height()) + " pixels (each side 1 to " + n(L::kMaxImageSide_px) + ")");
  if (p.bad()) return p.first;
  p.add(std::size_t{msg.step()} < bpp * msg.width(),
        "step " + n(msg.step()) + " is less than width x " + n(bpp) + " bytes = " + n(bpp * msg.width()));
  p.add(msg.data().size() != std::size_t{msg.step()} * msg.height(),
        "data holds " + n(msg.data().size()) + " bytes, not step x height = " + n(std::size_t{msg.step()} * msg.height()));
  p.add(msg.is_bigendian() > 1, "is_bigendian is " + n(msg.is_bigendian()) + " (0 or 1)");
  return p.first;
}

std::string check_message(const sensor_msgs::msg::CameraInfo& msg) {
  Problems p;
  header(p, msg.header());
  p.add(msg.width() == 0 || msg.height() == 0 || msg.width() > L::kMaxImageSide_px || msg.height() > L::kMaxImageSide_px,
        "the camera is " + n(msg.width()) + " x " + n(msg.height()) + " pixels (each side 1 to " + n(L::kMaxImageSide_px) + ")");
  text(p, "distortion_model", msg.distortion_model(), 64);
  p.add(msg.d().size() > 16, "d has " + n(msg.d().size()) + " coefficients (at most 16)");
  p.add(!all_finite(msg.d()) || !all_finite(msg.k()) || !all_finite(msg.r()) || !all_finite(msg.p()),
        "d, k, r or p holds a NaN or inf");
  p.add(!(msg.k()[0] > 0) || !(msg.k()[4] > 0), "k's focal lengths fx = k[0] and fy = k[4] must be positive");
  p.add(msg.binning_x() > 1024 || msg.binning_y() > 1024, "binning above 1024");
  const auto& roi = msg.roi();
  p.add(std::size_t{roi.x_offset()} + roi.width() > msg.width() || std::size_t{roi.y_offset()} + roi.height() > msg.height(),
        "roi reaches outside the image");
  return p.first;
}

std::string check_message(const sensor_msgs::msg::JointState& msg) {
  Problems p;
  header(p, msg.header());
  names(p, "name", msg.name());
  if (p.bad()) return p.first;
  per_name(p, "position", msg.position(), msg.name().size());
  per_name(p, "velocity", msg.velocity(), msg.name().size());
  per_name(p, "effort", msg.effort(), msg.name().size());
  return p.first;
}

std::string check_message(const trajectory_msgs::msg::JointTrajectory& msg) {
  // The rest is hal::validate_trajectory's, which answers on trajectory_status.
  Problems p;
  header(p, msg.header());
  return p.first;
}

std::string check_message(const std_msgs::msg::String& msg) {
  Problems p;
  text(p, "data", msg.data(), L::kMaxDocument);
  return p.first;
}

std::string check_message(const std_msgs::msg::Bool&) { return ""; }

std::string check_message(const rosgraph_msgs::msg::Clock& msg) {
  Problems p;
  time(p, "clock", msg.clock());
  p.add(msg.clock().sec() < 0, "clock.sec is negative");
  return p.first;
}

std::string check_message(const geometry_msgs::msg::PoseStamped& msg) {
  Problems p;
  header(p, msg.header());
  const auto& q = msg.pose().orientation();
  point(p, "pose.position", msg.pose().position());
  p.add(!finite(q.x()) || !finite(q.y()) || !finite(q.z()) || !finite(q.w()), "pose.orientation is not finite");
  if (p.bad()) return p.first;
  const double norm = std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
  p.add(std::abs(norm - 1) > 1e-3, "pose.orientation is not a unit quaternion (norm " + std::to_string(norm) + ")");
  return p.first;
}

std::string check_message(const nuno_msgs::msg::GripperCommand& msg) {
  Problems p;  // the action is the HAL's to refuse, in GripperState.last_rejection
  header(p, msg.header());
  return p.first;
}

std::string check_message(const nuno_msgs::msg::GripperState& msg) {
  namespace C = nuno_msgs::msg::GripperState_Constants;
  Problems p;
  header(p, msg.header());
  text(p, "hand", msg.hand(), 64);
  one_of(p, "state", msg.state(), {C::OPEN, C::CLOSED, C::OPENING, C::CLOSING});
  p.add(!finite(msg.width_m()) || msg.width_m() < 0, "width_m is negative or not finite");
  time(p, "command_stamp", msg.command_stamp());
  text(p, "last_rejection", msg.last_rejection());
  return p.first;
}

std::string check_message(const nuno_msgs::msg::HalCommand& msg) {
  namespace C = nuno_msgs::msg::HalCommand_Constants;
  Problems p;
  header(p, msg.header());
  one_of(p, "command", msg.command(), {C::ACTIVATE, C::DEACTIVATE});
  return p.first;
}

std::string check_message(const nuno_msgs::msg::HalState& msg) {
  namespace C = nuno_msgs::msg::HalState_Constants;
  Problems p;
  header(p, msg.header());
  text(p, "driver", msg.driver(), 64);
  one_of(p, "lifecycle_state", msg.lifecycle_state(), {C::UNCONFIGURED, C::INACTIVE, C::ACTIVE, C::FINALIZED});
  text(p, "clock_mode", msg.clock_mode(), 64);
  p.add(!finite(msg.real_time_factor()), "real_time_factor is not finite");
  return p.first;
}

std::string check_message(const nuno_msgs::msg::SimControl& msg) {
  namespace C = nuno_msgs::msg::SimControl_Constants;
  Problems p;  // the scene and count are the HAL's to refuse, in ClothState.scene_reset_error
  header(p, msg.header());
  one_of(p, "command", msg.command(), {C::RESET_ROBOT, C::RESET_SCENE});
  text(p, "scene", msg.scene(), 64);
  return p.first;
}

std::string check_message(const nuno_msgs::msg::ClothState& msg) {
  Problems p;
  header(p, msg.header());
  text(p, "scene", msg.scene(), 64);
  text(p, "scene_reset_error", msg.scene_reset_error());
  p.add(!finite(msg.red_share_of_cloth()) || !finite(msg.red_share_of_image()) || !finite(msg.front_up_share()) ||
            !finite(msg.covered_area_m2()) || !finite(msg.max_speed_mps()),
        "a red share, the covered area or the speed is not finite");
  p.add(msg.grasped_by().size() > 2, "grasped_by names " + n(msg.grasped_by().size()) + " hands (at most 2)");
  const std::size_t side = msg.particles_per_side();
  p.add(side * side > L::kMaxParticles, "particles_per_side " + n(side) + " is above 200");
  const std::size_t count = msg.particle_count();
  p.add(count > L::kMaxParticles, "particle_count " + n(count) + " is above " + n(L::kMaxParticles));
  p.add(side != 0 && count != side * side,
        "particle_count " + n(count) + " is not particles_per_side^2 = " + n(side * side) + " (0 particles_per_side for a garment)");
  if (p.bad()) return p.first;
  p.add(!msg.positions_m().empty() && msg.positions_m().size() != count * 3,
        "positions_m holds " + n(msg.positions_m().size()) + " values, not particle_count x 3 = " + n(count * 3));
  p.add(!all_finite(msg.positions_m()), "positions_m holds a NaN or inf");
  p.add(msg.fold_names().size() > 8 || msg.fold_distances_m().size() != msg.fold_names().size(),
        "fold_distances_m holds " + n(msg.fold_distances_m().size()) + " values for " + n(msg.fold_names().size()) +
            " fold_names (one each, at most 8)");
  for (const std::string& name : msg.fold_names()) text(p, "fold_names", name, 64);
  p.add(!all_finite(msg.fold_distances_m()) || !finite(msg.goal_silhouette_iou()),
        "a fold distance or goal_silhouette_iou is not finite");
  return p.first;
}

std::string check_message(const nuno_msgs::msg::GraspCandidates& msg) {
  Problems p;
  header(p, msg.header());
  p.add(msg.picks().size() > L::kMaxPoints || msg.drops().size() > L::kMaxPoints,
        "picks or drops hold more than " + n(L::kMaxPoints) + " points");
  if (p.bad()) return p.first;
  for (const auto* points : {&msg.picks(), &msg.drops()})
    for (const auto& g : *points) {
      p.add(!finite(g.u_px()) || !finite(g.v_px()), "a point's pixel is not finite");
      point(p, "a point's position", g.position());
    }
  p.add(!finite(msg.red_share_of_cloth()) || !finite(msg.red_share_of_image()) || !finite(msg.square_u_px()) ||
            !finite(msg.square_v_px()) || !finite(msg.square_side_px()),
        "a red share or the enclosing square is not finite");
  p.add(!msg.cloth_found() && !msg.picks().empty(), "cloth_found is false but picks are given");
  return p.first;
}

std::string check_message(const nuno_msgs::msg::FoldLines& msg) {
  Problems p;
  header(p, msg.header());
  p.add(msg.lines().size() > L::kMaxPoints, "lines holds more than " + n(L::kMaxPoints) + " fold lines");
  p.add(!finite(msg.length_m()) || !finite(msg.width_m()) || !finite(msg.yaw_rad()), "length_m, width_m or yaw_rad is not finite");
  p.add(!msg.garment_found() && !msg.lines().empty(), "garment_found is false but lines are given");
  if (p.bad()) return p.first;
  for (const auto& line : msg.lines()) {
    text(p, "a fold line's name", line.name(), 64);
    p.add(line.picks().size() != line.drops().size(), "a fold line has " + n(line.picks().size()) + " picks but " +
                                                           n(line.drops().size()) + " drops (one drop per pick)");
    for (const auto* g : {&line.start(), &line.end()}) {
      p.add(!finite(g->u_px()) || !finite(g->v_px()), "a fold line's end pixel is not finite");
      point(p, "a fold line's end", g->position());
    }
    for (const auto* points : {&line.picks(), &line.drops()})
      for (const auto& g : *points) {
        p.add(!finite(g.u_px()) || !finite(g.v_px()), "a fold point's pixel is not finite");
        point(p, "a fold point's position", g.position());
      }
    p.add(!finite(line.direction().x()) || !finite(line.direction().y()) || !finite(line.direction().z()),
          "a fold line's direction is not finite");
  }
  return p.first;
}

std::string check_message(const nuno_msgs::msg::SkillRequest& msg) {
  Problems p;  // skill, arm and points are nuno-skills' to refuse, in SkillResult.reason
  header(p, msg.header());
  return p.first;
}

std::string check_message(const nuno_msgs::msg::SkillResult& msg) {
  namespace C = nuno_msgs::msg::SkillRequest_Constants;
  Problems p;
  header(p, msg.header());
  text(p, "reason", msg.reason());
  one_of(p, "arm", msg.arm(), {C::ARM_AUTO, C::ARM_LEFT, C::ARM_RIGHT});
  p.add(!finite(msg.planning_s()) || !finite(msg.execution_s()), "planning_s or execution_s is not finite");
  return p.first;
}

std::string check_message(const nuno_msgs::msg::TrajectoryStatus& msg) {
  namespace C = nuno_msgs::msg::TrajectoryStatus_Constants;
  Problems p;
  header(p, msg.header());
  text(p, "group", msg.group(), 64);
  time(p, "trajectory_stamp", msg.trajectory_stamp());
  one_of(p, "status", msg.status(), {C::ACCEPTED, C::EXECUTING, C::SUCCEEDED, C::REJECTED, C::ABORTED, C::PREEMPTED});
  text(p, "reason", msg.reason());
  p.add(!(msg.progress() >= 0 && msg.progress() <= 1 + 1e-6), "progress is not in [0, 1]");
  return p.first;
}

std::string check_message(const nuno_msgs::msg::LearnerStatus& msg) {
  Problems p;
  header(p, msg.header());
  for (const std::string* s : {&msg.run(), &msg.task(), &msg.method(), &msg.state(), &msg.message()}) text(p, "a text field", *s);
  p.add(!finite(msg.elapsed_s()) || !finite(msg.remaining_s()), "elapsed_s or remaining_s is not finite");
  return p.first;
}

std::string check_message(const diagnostic_msgs::msg::DiagnosticArray& msg) {
  namespace DS = diagnostic_msgs::msg::DiagnosticStatus_Constants;
  Problems p;
  header(p, msg.header());
  p.add(msg.status().size() > L::kMaxDiagnostics,
        "status holds " + n(msg.status().size()) + " entries (at most " + n(L::kMaxDiagnostics) + ")");
  for (std::size_t i = 0; i < msg.status().size() && !p.bad(); ++i) {
    const auto& status = msg.status()[i];
    const std::string field = "status[" + n(i) + "]";
    one_of(p, field + ".level", status.level(), {DS::OK, DS::WARN, DS::ERROR, DS::STALE});
    for (const std::string* s : {&status.name(), &status.message(), &status.hardware_id()}) text(p, field + " text", *s);
    p.add(status.values().size() > L::kMaxDiagnostics,
          field + ".values holds " + n(status.values().size()) + " entries (at most " + n(L::kMaxDiagnostics) + ")");
    for (const auto& kv : status.values()) {
      text(p, field + ".values key", kv.key());
      text(p, field + ".values value", kv.value());
    }
  }
  return p.first;
}

}  // namespace nuno::common
