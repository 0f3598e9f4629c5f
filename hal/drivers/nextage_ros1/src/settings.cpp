// Parsing of the [nextage-ros1] section of the HAL config, and the check made once more
// before a trajectory goes to the robot.

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "nuno/hal/text.hpp"
#include "nuno/nextage_ros1/driver.hpp"

namespace nuno::nextage_ros1 {
namespace {

[[noreturn]] void fail(const hal::DriverConfig::Entry& entry, const std::string& key, const std::string& what,
                       const std::string& fix) {
  const std::string where = entry.source.empty() ? std::string("nextage-ros1 config") : entry.source;
  throw hal::DriverConfigError(where + ": key '" + key + "': " + what + " (fix: " + fix + ")");
}

double seconds(const hal::DriverConfig::Entry& entry, const std::string& key, double low, double high) {
  const std::string& value = entry.value;
  double s = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), s);
  if (ec != std::errc() || end != value.data() + value.size() || !std::isfinite(s) || s < low || s > high) {
    std::ostringstream range;
    range << low << ".." << high;
    fail(entry, key, "'" + value + "' is not a number of seconds in " + range.str(),
         "write e.g. " + key + " = " + std::to_string(static_cast<int>(std::ceil(low))));
  }
  return s;
}

// ROS 1's graph names: /segment/segment, each a letter then letters, digits and _ ({group}
// stands for a group's name, which is one).
bool is_absolute_ros_name(std::string name) {
  for (auto at = name.find("{group}"); at != std::string::npos; at = name.find("{group}")) name.replace(at, 7, "g");
  if (name.size() < 2 || name.front() != '/' || name.back() == '/') return false;
  bool segment_start = true;
  for (std::size_t i = 1; i < name.size(); ++i) {
    const char c = name[i];
    if (c == '/') {
      if (segment_start) return false;  // "//"
      segment_start = true;
    } else if (segment_start) {
      if (!std::isalpha(static_cast<unsigned char>(c))) return false;
      segment_start = false;
    } else if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') {
      return false;
    }
  }
  return true;
}

std::string ros_name(const hal::DriverConfig::Entry& entry, const std::string& key, bool may_be_empty) {
  const std::string& v = entry.value;
  if (v.empty() && may_be_empty) return v;
  if (!is_absolute_ros_name(v)) {
    fail(entry, key, "'" + v + "' is not an absolute ROS name",
         std::string("write /segment/segment, each a letter then letters, digits or _, e.g. /joint_states") +
             (may_be_empty ? ", or leave it empty" : ""));
  }
  return v;
}

// http://HOST:PORT, as ROS_MASTER_URI; `where` names the setting in the error.
std::string master_uri(const hal::DriverConfig::Entry& entry, const std::string& key) {
  const std::string& v = entry.value;
  const auto colon = v.rfind(':');
  int port = 0;
  const bool port_ok = colon != std::string::npos && colon > 7 &&
                       std::from_chars(v.data() + colon + 1, v.data() + v.size(), port).ptr == v.data() + v.size() &&
                       port >= 1 && port <= 65535;
  if (v.rfind("http://", 0) != 0 || !port_ok || v.find_first_of(" /", 7) < colon) {
    fail(entry, key, "'" + v + "' is not a ROS master URI (http://HOST:PORT)", "write e.g. master_uri = http://nextage:11311");
  }
  return v;
}

// hands_05's command words for the two NEXTAGE hands: gripper_l_close and so on.
std::string hands05_side(const std::string& hand) {
  if (hand == "lhand") return "l";
  if (hand == "rhand") return "r";
  return hand;
}

HandCommandRoute default_route(const std::string& hand, const char* action) {
  return {HandCommandRoute::Kind::Service, "/nextage/gripper_" + hands05_side(hand) + "_" + action, ""};
}

HandCommandRoute parse_route(const hal::DriverConfig::Entry& entry, const std::string& key) {
  std::istringstream in(entry.value);
  std::string kind, name, word, extra;
  in >> kind >> name >> word >> extra;
  const std::string fix = "write '" + key + " = service /nextage/gripper_l_close' (a std_srvs/Trigger) or '" + key +
                          " = topic /nextage/hand_command gripper_l_close' (a std_msgs/String word)";
  if (kind == "service" && !name.empty() && word.empty()) {
    ros_name({name, entry.source}, key, false);
    return {HandCommandRoute::Kind::Service, name, ""};
  }
  if (kind == "topic" && !name.empty() && !word.empty() && extra.empty()) {
    ros_name({name, entry.source}, key, false);
    return {HandCommandRoute::Kind::Topic, name, word};
  }
  fail(entry, key, "'" + entry.value + "' is not a hand command route", fix);
}

}  // namespace

Ros1Settings parse_ros1_settings(const hal::DriverConfig& config, const hal::RobotModel& model) {
  Ros1Settings s;
  const char* env_master = std::getenv("ROS_MASTER_URI");
  s.master_uri = env_master && *env_master ? master_uri({env_master, "the environment's ROS_MASTER_URI"}, "ROS_MASTER_URI")
                                           : "http://localhost:11311";
  for (const auto& camera : model.cameras()) s.image_topics.emplace_back(camera.name, "/" + camera.name + "/image_raw");
  for (const auto& gripper : model.grippers()) {
    s.hands.push_back({gripper.hand, default_route(gripper.hand, "open"), default_route(gripper.hand, "close")});
  }
  std::vector<std::string> keys = {"master_uri", "ros_ip", "node_name", "joint_states_topic", "motor_states_topic",
                                   "trajectory_action", "state_timeout_s", "connect_timeout_s",
                                   "result_timeout_s", "image_timeout_s"};
  for (const auto& [camera, topic] : s.image_topics) keys.push_back(camera + "_image_topic");
  for (const auto& h : s.hands) {
    keys.push_back(h.hand + "_open");
    keys.push_back(h.hand + "_close");
  }

  for (const auto& [key, entry] : config.entries) {
    const std::string& value = entry.value;
    if (key == "master_uri") {
      s.master_uri = master_uri(entry, key);
    } else if (key == "ros_ip") {
      if (value.find_first_of(" \t/:") != std::string::npos) {
        fail(entry, key, "'" + value + "' is not an address", "write this machine's address, e.g. ros_ip = 192.168.128.20");
      }
      s.ros_ip = value;
    } else if (key == "node_name") {
      if (value.empty() || value.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") !=
                               std::string::npos) {
        fail(entry, key, "'" + value + "' is not a ROS node name", "use letters, digits and _, e.g. node_name = nuno_hal");
      }
      s.node_name = value;
    } else if (key == "joint_states_topic") {
      s.joint_states_topic = ros_name(entry, key, false);
    } else if (key == "motor_states_topic") {
      s.motor_states_topic = ros_name(entry, key, true);
    } else if (key == "trajectory_action") {
      if (value.find("{group}") == std::string::npos) {
        fail(entry, key, "'" + value + "' does not contain {group}",
             "write e.g. trajectory_action = /{group}_controller/follow_joint_trajectory_action");
      }
      s.trajectory_action = ros_name(entry, key, false);
    } else if (key == "state_timeout_s") {
      s.state_timeout_s = seconds(entry, key, 0.05, 10);
    } else if (key == "connect_timeout_s") {
      s.connect_timeout_s = seconds(entry, key, 0.1, 600);
    } else if (key == "result_timeout_s") {
      s.result_timeout_s = seconds(entry, key, 0.1, 600);
    } else if (key == "image_timeout_s") {
      s.image_timeout_s = seconds(entry, key, 0.1, 60);
    } else {
      bool known = false;
      for (auto& [camera, topic] : s.image_topics) {
        if (key == camera + "_image_topic") {
          topic = ros_name(entry, key, true);
          known = true;
        }
      }
      for (auto& h : s.hands) {
        if (key == h.hand + "_open") {
          h.open = parse_route(entry, key);
          known = true;
        } else if (key == h.hand + "_close") {
          h.close = parse_route(entry, key);
          known = true;
        }
      }
      if (!known) fail(entry, key, "unknown setting of the nextage-ros1 driver", "remove it, or use one of " + hal::text::join(keys));
    }
  }
  return s;
}

std::string trajectory_action_of(const Ros1Settings& settings, const std::string& group) {
  std::string action = settings.trajectory_action;
  for (auto at = action.find("{group}"); at != std::string::npos; at = action.find("{group}")) action.replace(at, 7, group);
  return action;
}

std::string check_before_forwarding(const hal::RobotModel& model, const hal::Trajectory& trajectory,
                                    const std::vector<double>& measured_position_rad) {
  const auto& joints = model.joints();
  if (measured_position_rad.size() != joints.size()) return "no measured position of every joint";
  constexpr double kSpeedSlack = 1.02;  // validate_trajectory allows 1 %; rounding of the start on top
  double previous_time_s = 0;
  for (std::size_t p = 0; p < trajectory.points.size(); ++p) {
    const auto& point = trajectory.points[p];
    const double dt = point.time_from_start_s - previous_time_s;
    if (point.position_rad.size() != trajectory.joint_indices.size() || !(dt > 0)) {
      return "point " + std::to_string(p) + " is malformed";
    }
    for (std::size_t k = 0; k < trajectory.joint_indices.size(); ++k) {
      const hal::Joint& joint = joints[trajectory.joint_indices[k]];
      const double q = point.position_rad[k];
      if (!(q >= joint.limits.lower_rad && q <= joint.limits.upper_rad)) {
        return joint.name + " at point " + std::to_string(p) + ": " + std::to_string(q) + " rad is outside [" +
               std::to_string(joint.limits.lower_rad) + ", " + std::to_string(joint.limits.upper_rad) + "]";
      }
      // The robot interpolates with the velocities sent, too.
      const double v = k < point.velocity_rad_s.size() ? point.velocity_rad_s[k] : 0.0;
      if (!std::isfinite(v) || std::abs(v) > joint.limits.velocity_rad_s * kSpeedSlack) {
        return joint.name + " at point " + std::to_string(p) + ": velocity " + std::to_string(v) +
               " rad/s is above its limit " + std::to_string(joint.limits.velocity_rad_s) + " rad/s";
      }
      const double from = p == 0 ? measured_position_rad[trajectory.joint_indices[k]] : trajectory.points[p - 1].position_rad[k];
      const double speed = std::abs(q - from) / dt;
      if (speed > joint.limits.velocity_rad_s * kSpeedSlack) {
        return joint.name + " into point " + std::to_string(p) + ": " + std::to_string(speed) + " rad/s is above its limit " +
               std::to_string(joint.limits.velocity_rad_s) + " rad/s" +
               (p == 0 ? " (from where the robot is now)" : "");
      }
    }
    previous_time_s = point.time_from_start_s;
  }
  return {};
}

}  // namespace nuno::nextage_ros1
