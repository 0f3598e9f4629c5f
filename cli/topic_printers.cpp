#include "topic_printers.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <map>
#include <string_view>
#include <type_traits>
#include <utility>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "builtin_interfaces/msg/Duration.h"
#include "builtin_interfaces/msg/DurationPubSubTypes.h"
#include "builtin_interfaces/msg/Time.h"
#include "builtin_interfaces/msg/TimePubSubTypes.h"
#include "diagnostic_msgs/msg/DiagnosticArray.h"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "diagnostic_msgs/msg/DiagnosticStatusPubSubTypes.h"
#include "diagnostic_msgs/msg/KeyValuePubSubTypes.h"
#include "geometry_msgs/msg/Point.h"
#include "geometry_msgs/msg/PointPubSubTypes.h"
#include "geometry_msgs/msg/Pose.h"
#include "geometry_msgs/msg/PosePubSubTypes.h"
#include "geometry_msgs/msg/PoseStamped.h"
#include "geometry_msgs/msg/PoseStampedPubSubTypes.h"
#include "geometry_msgs/msg/Quaternion.h"
#include "geometry_msgs/msg/QuaternionPubSubTypes.h"
#include "geometry_msgs/msg/Vector3.h"
#include "geometry_msgs/msg/Vector3PubSubTypes.h"
#include "nuno_msgs/msg/GripperCommand.h"
#include "nuno_msgs/msg/GripperCommandPubSubTypes.h"
#include "nuno_msgs/msg/GripperState.h"
#include "nuno_msgs/msg/GripperStatePubSubTypes.h"
#include "nuno_msgs/msg/HalCommand.h"
#include "nuno_msgs/msg/HalCommandPubSubTypes.h"
#include "nuno_msgs/msg/HalState.h"
#include "nuno_msgs/msg/HalStatePubSubTypes.h"
#include "nuno_msgs/msg/SimControl.h"
#include "nuno_msgs/msg/SimControlPubSubTypes.h"
#include "nuno_msgs/msg/ClothState.h"
#include "nuno_msgs/msg/ClothStatePubSubTypes.h"
#include "nuno_msgs/msg/FoldLine.h"
#include "nuno_msgs/msg/FoldLinePubSubTypes.h"
#include "nuno_msgs/msg/FoldLines.h"
#include "nuno_msgs/msg/FoldLinesPubSubTypes.h"
#include "nuno_msgs/msg/GraspCandidates.h"
#include "nuno_msgs/msg/GraspCandidatesPubSubTypes.h"
#include "nuno_msgs/msg/GraspPoint.h"
#include "nuno_msgs/msg/GraspPointPubSubTypes.h"
#include "nuno_msgs/msg/SkillRequest.h"
#include "nuno_msgs/msg/SkillRequestPubSubTypes.h"
#include "nuno_msgs/msg/LearnerStatus.h"
#include "nuno_msgs/msg/LearnerStatusPubSubTypes.h"
#include "nuno_msgs/msg/SkillResult.h"
#include "nuno_msgs/msg/SkillResultPubSubTypes.h"
#include "nuno_msgs/msg/TrajectoryStatus.h"
#include "nuno_msgs/msg/TrajectoryStatusPubSubTypes.h"
#include "rosgraph_msgs/msg/Clock.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/CameraInfoPubSubTypes.h"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"
#include "sensor_msgs/msg/JointState.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "sensor_msgs/msg/RegionOfInterest.h"
#include "sensor_msgs/msg/RegionOfInterestPubSubTypes.h"
#include "std_msgs/msg/Header.h"
#include "std_msgs/msg/HeaderPubSubTypes.h"
#include "std_msgs/msg/String.h"
#include "std_msgs/msg/StringPubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectory.h"
#include "trajectory_msgs/msg/JointTrajectoryPoint.h"
#include "trajectory_msgs/msg/JointTrajectoryPointPubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

namespace nuno::cli {
namespace {

// ---- scalars -------------------------------------------------------------------------

std::string render(bool value) { return value ? "true" : "false"; }

std::string render(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  std::array<char, 32> buffer{};
  const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  std::string text(buffer.data(), end);
  // As Python (and so ros2 topic echo) prints floats: 1.0, not 1.
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

// float32 fields print their shortest float form (0.8, not 0.800000011920929).
std::string render(float value) {
  if (!std::isfinite(value)) return render(static_cast<double>(value));
  std::array<char, 32> buffer{};
  const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  std::string text(buffer.data(), end);
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

template <typename Int, std::enable_if_t<std::is_integral_v<Int> && !std::is_same_v<Int, bool>, int> = 0>
std::string render(Int value) {
  return std::to_string(+value);  // + makes uint8_t print as a number, not a character
}

bool looks_like_number_or_keyword(const std::string& text) {
  static const char* const keywords[] = {"true", "false", "yes", "no", "on", "off", "null", "~",
                                         "True", "False", "Yes", "No", "On", "Off", "Null", "NULL",
                                         "TRUE", "FALSE", "YES", "NO", "ON", "OFF"};
  for (const char* keyword : keywords)
    if (text == keyword) return true;
  double number = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), number);
  return ec == std::errc() && end == text.data() + text.size();
}

// A single-line string as YAML: plain when that reads back as the same string, else quoted.
std::string render(const std::string& text) {
  bool control = false;
  for (const unsigned char c : text) control = control || c < 0x20 || c == 0x7f;
  if (control) {
    std::string out = "\"";
    for (const unsigned char c : text) {
      if (c == '"' || c == '\\') {
        out += '\\';
        out += static_cast<char>(c);
      } else if (c == '\n') {
        out += "\\n";
      } else if (c == '\t') {
        out += "\\t";
      } else if (c < 0x20 || c == 0x7f) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "\\x%02x", c);
        out += hex;
      } else {
        out += static_cast<char>(c);
      }
    }
    return out + "\"";
  }
  const bool plain = !text.empty() && std::strchr("-?:,[]{}#&*!|>'\"%@` ", text.front()) == nullptr &&
                     text.back() != ' ' && text.back() != ':' && text.find(": ") == std::string::npos &&
                     text.find(" #") == std::string::npos && !looks_like_number_or_keyword(text);
  if (plain) return text;
  std::string out = "'";
  for (const char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// ---- the YAML emitter -----------------------------------------------------------------

// Writes a message as ros2 topic echo does: "key: value", nested maps indented by two,
// list items "- " at their key's indentation.
class Yaml {
 public:
  explicit Yaml(const PrintOptions& options) : options_(options) {}
  std::string take() { return std::move(out_); }

  template <typename T>
  void field(std::string_view key, const T& value, const char* note = nullptr) {
    begin_line();
    out_.append(key).append(": ").append(render(value));
    if (note) out_.append("  # ").append(note);
    out_ += '\n';
  }

  /// A string field; one with line breaks (a URDF) becomes a block scalar, cut short unless --full.
  void text(std::string_view key, const std::string& value) {
    if (value.find('\n') == std::string::npos) return field(key, value);
    begin_line();
    out_.append(key).append(value.back() == '\n' ? ": |\n" : ": |-\n");
    std::size_t shown = 0, total = 0, start = 0;
    while (start < value.size()) {
      const auto end = std::min(value.find('\n', start), value.size());
      if (options_.full || shown < options_.max_lines) {
        if (end > start) out_.append(indent_ + 2, ' ').append(value, start, end - start);
        out_ += '\n';
        ++shown;
      }
      ++total;
      start = end + 1;
    }
    if (total > shown) {
      begin_line();
      out_.append("# ... (" + std::to_string(total - shown) + " more lines; --full prints them)\n");
    }
  }

  template <typename Body>
  void map(std::string_view key, Body&& body) {
    begin_line();
    out_.append(key).append(":\n");
    indent_ += 2;
    body();
    indent_ -= 2;
  }

  /// A sequence (or, with `fixed`, an array) of scalars.
  template <typename Container>
  void list(std::string_view key, const Container& items, std::string_view element_type, bool fixed = false) {
    if (!begin_list(key, items.size(), element_type, fixed)) return;
    std::size_t shown = 0;
    for (const auto& item : items) {
      if (cut(shown++, items.size())) break;
      begin_line();
      out_.append("- ").append(render(item)).append("\n");
    }
  }

  /// A sequence of messages, each printed by `body(item)`.
  template <typename Container, typename Body>
  void list_of_maps(std::string_view key, const Container& items, std::string_view element_type, Body&& body) {
    if (!begin_list(key, items.size(), element_type, false)) return;
    std::size_t shown = 0;
    for (const auto& item : items) {
      if (cut(shown++, items.size())) break;
      indent_ += 2;
      item_start_ = true;
      body(item);
      item_start_ = false;
      indent_ -= 2;
    }
  }

  /// Bulk bytes (image data): their count, never their values.
  void byte_summary(std::string_view key, std::size_t count) {
    begin_line();
    out_.append(key).append(": <" + std::to_string(count) + " bytes>\n");
  }

 private:
  // Indentation, or "- " in its last two columns on the first line of a list item.
  void begin_line() {
    if (item_start_) {
      out_.append(indent_ - 2, ' ').append("- ");
      item_start_ = false;
    } else {
      out_.append(indent_, ' ');
    }
  }

  // Writes the key line; false when nothing more is to be written for this list.
  bool begin_list(std::string_view key, std::size_t size, std::string_view element_type, bool fixed) {
    begin_line();
    out_.append(key);
    if (options_.no_arr) {
      out_.append(fixed ? ": '<array type: " + std::string(element_type) + "[" + std::to_string(size) + "]>'\n"
                        : ": '<sequence type: " + std::string(element_type) + ", length: " + std::to_string(size) +
                              ">'\n");
      return false;
    }
    if (size == 0) {
      out_.append(": []\n");
      return false;
    }
    out_.append(":\n");
    return true;
  }

  // True (after writing the "... (N more)" line) when item `index` is past --max-items.
  bool cut(std::size_t index, std::size_t size) {
    if (options_.max_items == 0 || index < options_.max_items) return false;
    out_.append(indent_, ' ').append("- ... (" + std::to_string(size - index) + " more)\n");
    return true;
  }

  const PrintOptions& options_;
  std::string out_;
  std::size_t indent_ = 0;
  bool item_start_ = false;
};

const char* name_of(unsigned value, std::initializer_list<std::pair<unsigned, const char*>> names) {
  for (const auto& [v, name] : names)
    if (v == value) return name;
  return "unknown";
}

// ---- one function per type, fields in IDL order ----------------------------------------

void print(Yaml& y, const builtin_interfaces::msg::Time& m) {
  y.field("sec", m.sec());
  y.field("nanosec", m.nanosec());
}
void print(Yaml& y, const builtin_interfaces::msg::Duration& m) {
  y.field("sec", m.sec());
  y.field("nanosec", m.nanosec());
}
void print(Yaml& y, const std_msgs::msg::Header& m) {
  y.map("stamp", [&] { print(y, m.stamp()); });
  y.field("frame_id", m.frame_id());
}
void print(Yaml& y, const std_msgs::msg::String& m) { y.text("data", m.data()); }
void print(Yaml& y, const rosgraph_msgs::msg::Clock& m) { y.map("clock", [&] { print(y, m.clock()); }); }

void print(Yaml& y, const geometry_msgs::msg::Point& m) {
  y.field("x", m.x());
  y.field("y", m.y());
  y.field("z", m.z());
}
void print(Yaml& y, const geometry_msgs::msg::Vector3& m) {
  y.field("x", m.x());
  y.field("y", m.y());
  y.field("z", m.z());
}
void print(Yaml& y, const geometry_msgs::msg::Quaternion& m) {
  y.field("x", m.x());
  y.field("y", m.y());
  y.field("z", m.z());
  y.field("w", m.w());
}
void print(Yaml& y, const geometry_msgs::msg::Pose& m) {
  y.map("position", [&] { print(y, m.position()); });
  y.map("orientation", [&] { print(y, m.orientation()); });
}
void print(Yaml& y, const geometry_msgs::msg::PoseStamped& m) {
  y.map("header", [&] { print(y, m.header()); });
  y.map("pose", [&] { print(y, m.pose()); });
}

void print(Yaml& y, const sensor_msgs::msg::JointState& m) {
  y.map("header", [&] { print(y, m.header()); });
  y.list("name", m.name(), "string");
  y.list("position", m.position(), "double");
  y.list("velocity", m.velocity(), "double");
  y.list("effort", m.effort(), "double");
}
void print(Yaml& y, const sensor_msgs::msg::Image& m) {
  y.map("header", [&] { print(y, m.header()); });
  y.field("height", m.height());
  y.field("width", m.width());
  y.field("encoding", m.encoding());
  y.field("is_bigendian", m.is_bigendian());
  y.field("step", m.step());
  y.byte_summary("data", m.data().size());
}
void print(Yaml& y, const sensor_msgs::msg::RegionOfInterest& m) {
  y.field("x_offset", m.x_offset());
  y.field("y_offset", m.y_offset());
  y.field("height", m.height());
  y.field("width", m.width());
  y.field("do_rectify", m.do_rectify());
}
void print(Yaml& y, const sensor_msgs::msg::CameraInfo& m) {
  y.map("header", [&] { print(y, m.header()); });
  y.field("height", m.height());
  y.field("width", m.width());
  y.field("distortion_model", m.distortion_model());
  y.list("d", m.d(), "double");
  y.list("k", m.k(), "double", true);
  y.list("r", m.r(), "double", true);
  y.list("p", m.p(), "double", true);
  y.field("binning_x", m.binning_x());
  y.field("binning_y", m.binning_y());
  y.map("roi", [&] { print(y, m.roi()); });
}

void print(Yaml& y, const trajectory_msgs::msg::JointTrajectoryPoint& m) {
  y.list("positions", m.positions(), "double");
  y.list("velocities", m.velocities(), "double");
  y.list("accelerations", m.accelerations(), "double");
  y.list("effort", m.effort(), "double");
  y.map("time_from_start", [&] { print(y, m.time_from_start()); });
}
void print(Yaml& y, const trajectory_msgs::msg::JointTrajectory& m) {
  y.map("header", [&] { print(y, m.header()); });
  y.list("joint_names", m.joint_names(), "string");
  y.list_of_maps("points", m.points(), "trajectory_msgs/msg/JointTrajectoryPoint",
                 [&](const auto& point) { print(y, point); });
}

void print(Yaml& y, const nuno_msgs::msg::TrajectoryStatus& m) {
  namespace c = nuno_msgs::msg::TrajectoryStatus_Constants;
  y.map("header", [&] { print(y, m.header()); });
  y.field("group", m.group());
  y.map("trajectory_stamp", [&] { print(y, m.trajectory_stamp()); });
  y.field("status", m.status(),
          name_of(m.status(), {{c::ACCEPTED, "ACCEPTED"}, {c::EXECUTING, "EXECUTING"}, {c::SUCCEEDED, "SUCCEEDED"},
                               {c::REJECTED, "REJECTED"}, {c::ABORTED, "ABORTED"}, {c::PREEMPTED, "PREEMPTED"}}));
  y.field("reason", m.reason());
  y.field("progress", m.progress());
}
void print(Yaml& y, const nuno_msgs::msg::GripperCommand& m) {
  namespace c = nuno_msgs::msg::GripperCommand_Constants;
  y.map("header", [&] { print(y, m.header()); });
  y.field("action", m.action(), name_of(m.action(), {{c::OPEN, "OPEN"}, {c::CLOSE, "CLOSE"}}));
}
void print(Yaml& y, const nuno_msgs::msg::GripperState& m) {
  namespace c = nuno_msgs::msg::GripperState_Constants;
  y.map("header", [&] { print(y, m.header()); });
  y.field("hand", m.hand());
  y.field("state", m.state(),
          name_of(m.state(), {{c::OPEN, "OPEN"}, {c::CLOSED, "CLOSED"}, {c::OPENING, "OPENING"}, {c::CLOSING, "CLOSING"}}));
  y.field("width_m", m.width_m());
  y.map("command_stamp", [&] { print(y, m.command_stamp()); });
  y.field("rejected_commands", m.rejected_commands());
  y.field("last_rejection", m.last_rejection());
}
void print(Yaml& y, const nuno_msgs::msg::HalState& m) {
  namespace c = nuno_msgs::msg::HalState_Constants;
  y.map("header", [&] { print(y, m.header()); });
  y.field("driver", m.driver());
  y.field("lifecycle_state", m.lifecycle_state(),
          name_of(m.lifecycle_state(), {{c::UNCONFIGURED, "UNCONFIGURED"}, {c::INACTIVE, "INACTIVE"},
                                        {c::ACTIVE, "ACTIVE"}, {c::FINALIZED, "FINALIZED"}}));
  y.field("clock_mode", m.clock_mode());
  y.field("real_time_factor", m.real_time_factor());
  y.field("emergency_stop", m.emergency_stop());
  y.field("fault", m.fault());
}
void print(Yaml& y, const diagnostic_msgs::msg::KeyValue& m) {
  y.field("key", m.key());
  y.field("value", m.value());
}
void print(Yaml& y, const diagnostic_msgs::msg::DiagnosticStatus& m) {
  namespace c = diagnostic_msgs::msg::DiagnosticStatus_Constants;
  y.field("level", m.level(), name_of(m.level(), {{c::OK, "OK"}, {c::WARN, "WARN"}, {c::ERROR, "ERROR"}, {c::STALE, "STALE"}}));
  y.field("name", m.name());
  y.field("message", m.message());
  y.field("hardware_id", m.hardware_id());
  y.list_of_maps("values", m.values(), "diagnostic_msgs/msg/KeyValue", [&](const auto& kv) { print(y, kv); });
}
void print(Yaml& y, const diagnostic_msgs::msg::DiagnosticArray& m) {
  y.map("header", [&] { print(y, m.header()); });
  y.list_of_maps("status", m.status(), "diagnostic_msgs/msg/DiagnosticStatus", [&](const auto& st) { print(y, st); });
}
void print(Yaml& y, const nuno_msgs::msg::HalCommand& m) {
  namespace c = nuno_msgs::msg::HalCommand_Constants;
  y.map("header", [&] { print(y, m.header()); });
  y.field("command", m.command(), name_of(m.command(), {{c::ACTIVATE, "ACTIVATE"}, {c::DEACTIVATE, "DEACTIVATE"}}));
}
void print(Yaml& y, const nuno_msgs::msg::SimControl& m) {
  namespace c = nuno_msgs::msg::SimControl_Constants;
  y.map("header", [&] { print(y, m.header()); });
  y.field("command", m.command(), name_of(m.command(), {{c::RESET_ROBOT, "RESET_ROBOT"}, {c::RESET_SCENE, "RESET_SCENE"}}));
  y.field("seed", m.seed());
  y.field("scene", m.scene());
  y.field("count", m.count());
}
void print(Yaml& y, const nuno_msgs::msg::GraspPoint& m) {
  y.field("u_px", m.u_px());
  y.field("v_px", m.v_px());
  y.map("position", [&] { print(y, m.position()); });
}
void print(Yaml& y, const nuno_msgs::msg::GraspCandidates& m) {
  y.map("header", [&] { print(y, m.header()); });
  y.field("cloth_found", m.cloth_found());
  y.list_of_maps("picks", m.picks(), "nuno_msgs/msg/GraspPoint", [&](const auto& point) { print(y, point); });
  y.list_of_maps("drops", m.drops(), "nuno_msgs/msg/GraspPoint", [&](const auto& point) { print(y, point); });
  y.field("red_share_of_cloth", m.red_share_of_cloth());
  y.field("red_share_of_image", m.red_share_of_image());
  y.field("cloth_pixels", m.cloth_pixels());
  y.field("square_u_px", m.square_u_px());
  y.field("square_v_px", m.square_v_px());
  y.field("square_side_px", m.square_side_px());
}
void print(Yaml& y, const nuno_msgs::msg::FoldLine& m) {
  y.field("name", m.name());
  y.field("valid", m.valid());
  y.map("start", [&] { print(y, m.start()); });
  y.map("end", [&] { print(y, m.end()); });
  y.map("direction", [&] {
    y.field("x", m.direction().x());
    y.field("y", m.direction().y());
    y.field("z", m.direction().z());
  });
  y.list_of_maps("picks", m.picks(), "nuno_msgs/msg/GraspPoint", [&](const auto& point) { print(y, point); });
  y.list_of_maps("drops", m.drops(), "nuno_msgs/msg/GraspPoint", [&](const auto& point) { print(y, point); });
}
void print(Yaml& y, const nuno_msgs::msg::FoldLines& m) {
  y.map("header", [&] { print(y, m.header()); });
  y.field("garment_found", m.garment_found());
  y.field("garment_pixels", m.garment_pixels());
  y.field("length_m", m.length_m());
  y.field("width_m", m.width_m());
  y.field("yaw_rad", m.yaw_rad());
  y.list_of_maps("lines", m.lines(), "nuno_msgs/msg/FoldLine", [&](const auto& line) { print(y, line); });
}
void print(Yaml& y, const nuno_msgs::msg::SkillRequest& m) {
  namespace c = nuno_msgs::msg::SkillRequest_Constants;
  y.map("header", [&] { print(y, m.header()); });
  y.field("request_id", m.request_id());
  y.field("skill", m.skill(),
          name_of(m.skill(), {{c::PICK_PLACE, "PICK_PLACE"}, {c::RANDOM_PICK_PLACE, "RANDOM_PICK_PLACE"}, {c::FOLD, "FOLD"}}));
  y.field("arm", m.arm(), name_of(m.arm(), {{c::ARM_AUTO, "ARM_AUTO"}, {c::ARM_LEFT, "ARM_LEFT"}, {c::ARM_RIGHT, "ARM_RIGHT"}}));
  y.map("pick", [&] { print(y, m.pick()); });
  y.map("drop", [&] { print(y, m.drop()); });
  y.field("count", m.count());
  y.field("seed", m.seed());
  y.list_of_maps("fold_picks", m.fold_picks(), "geometry_msgs/msg/Point", [&](const auto& point) { print(y, point); });
  y.list_of_maps("fold_drops", m.fold_drops(), "geometry_msgs/msg/Point", [&](const auto& point) { print(y, point); });
}
void print(Yaml& y, const nuno_msgs::msg::SkillResult& m) {
  namespace c = nuno_msgs::msg::SkillRequest_Constants;
  y.map("header", [&] { print(y, m.header()); });
  y.field("request_id", m.request_id());
  y.field("success", m.success());
  y.field("reason", m.reason());
  y.field("arm", m.arm(), name_of(m.arm(), {{c::ARM_AUTO, "ARM_AUTO"}, {c::ARM_LEFT, "ARM_LEFT"}, {c::ARM_RIGHT, "ARM_RIGHT"}}));
  y.field("actions_done", m.actions_done());
  y.field("planning_s", m.planning_s());
  y.field("execution_s", m.execution_s());
}
void print(Yaml& y, const nuno_msgs::msg::LearnerStatus& m) {
  y.map("header", [&] { print(y, m.header()); });
  y.field("run", m.run());
  y.field("task", m.task());
  y.field("method", m.method());
  y.field("state", m.state());
  y.field("message", m.message());
  y.field("iteration", m.iteration());
  y.field("iterations", m.iterations());
  y.field("episode", m.episode());
  y.field("episodes_per_iteration", m.episodes_per_iteration());
  y.field("samples", m.samples());
  y.field("samples_planned", m.samples_planned());
  y.field("aborted_episodes", m.aborted_episodes());
  y.field("success_rate", m.success_rate());
  y.field("mean_final_red_share_of_cloth", m.mean_final_red_share_of_cloth());
  y.field("goal_reached_rate", m.goal_reached_rate());
  y.field("test_success_rate", m.test_success_rate());
  y.field("policy_entropy", m.policy_entropy());
  y.field("demonstration_loss", m.demonstration_loss());
  y.field("goal_loss", m.goal_loss());
  y.field("generator_loss", m.generator_loss());
  y.field("demonstration_accuracy", m.demonstration_accuracy());
  y.field("demonstration_generated_accuracy", m.demonstration_generated_accuracy());
  y.field("goal_accuracy", m.goal_accuracy());
  y.field("goal_generated_accuracy", m.goal_generated_accuracy());
  y.field("elapsed_s", m.elapsed_s());
  y.field("remaining_s", m.remaining_s());
}
void print(Yaml& y, const nuno_msgs::msg::ClothState& m) {
  y.map("header", [&] { print(y, m.header()); });
  y.field("scene", m.scene());
  y.field("scene_resets", m.scene_resets());
  y.field("scene_reset_failures", m.scene_reset_failures());
  y.field("scene_reset_error", m.scene_reset_error());
  y.field("red_share_of_cloth", m.red_share_of_cloth());
  y.field("red_share_of_image", m.red_share_of_image());
  y.field("front_up_share", m.front_up_share());
  y.field("covered_area_m2", m.covered_area_m2());
  y.field("max_speed_mps", m.max_speed_mps());
  y.field("settled", m.settled());
  y.field("grasped", m.grasped());
  y.list("grasped_by", m.grasped_by(), "string");
  y.field("fallen_cloth_put_back", m.fallen_cloth_put_back());
  y.field("particles_per_side", m.particles_per_side());
  y.field("particle_count", m.particle_count());
  y.list("positions_m", m.positions_m(), "float");
  y.list("fold_names", m.fold_names(), "string");
  y.list("fold_distances_m", m.fold_distances_m(), "float");
  y.field("goal_silhouette_iou", m.goal_silhouette_iou());
  y.field("folded", m.folded());
}

// ---- the table -------------------------------------------------------------------------

template <typename Msg, typename MsgPubSubType>
bool decode(const std::vector<std::uint8_t>& payload, const PrintOptions& options, std::string& yaml) {
  if (payload.size() < 4) return false;
  eprosima::fastrtps::rtps::SerializedPayload_t serialized(static_cast<std::uint32_t>(payload.size()));
  std::memcpy(serialized.data, payload.data(), payload.size());
  serialized.length = static_cast<std::uint32_t>(payload.size());
  Msg msg;
  try {
    // Bytes from the wire may be anything: fastcdr throws on some (bad lengths, bad
    // encapsulation), and a huge sequence length can throw bad_alloc.
    MsgPubSubType type;
    if (!type.deserialize(&serialized, &msg)) return false;
  } catch (...) {
    return false;
  }
  Yaml y(options);
  print(y, msg);
  yaml = y.take();
  return true;
}

template <typename Msg, typename MsgPubSubType>
std::pair<const std::string, Decoder> entry() {
  return {MsgPubSubType().getName(), &decode<Msg, MsgPubSubType>};
}

const std::map<std::string, Decoder>& decoders() {
  static const std::map<std::string, Decoder> table = {
      entry<builtin_interfaces::msg::Time, builtin_interfaces::msg::TimePubSubType>(),
      entry<builtin_interfaces::msg::Duration, builtin_interfaces::msg::DurationPubSubType>(),
      entry<std_msgs::msg::Header, std_msgs::msg::HeaderPubSubType>(),
      entry<std_msgs::msg::String, std_msgs::msg::StringPubSubType>(),
      entry<rosgraph_msgs::msg::Clock, rosgraph_msgs::msg::ClockPubSubType>(),
      entry<geometry_msgs::msg::Point, geometry_msgs::msg::PointPubSubType>(),
      entry<geometry_msgs::msg::Vector3, geometry_msgs::msg::Vector3PubSubType>(),
      entry<geometry_msgs::msg::Quaternion, geometry_msgs::msg::QuaternionPubSubType>(),
      entry<geometry_msgs::msg::Pose, geometry_msgs::msg::PosePubSubType>(),
      entry<geometry_msgs::msg::PoseStamped, geometry_msgs::msg::PoseStampedPubSubType>(),
      entry<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>(),
      entry<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>(),
      entry<sensor_msgs::msg::RegionOfInterest, sensor_msgs::msg::RegionOfInterestPubSubType>(),
      entry<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType>(),
      entry<trajectory_msgs::msg::JointTrajectoryPoint, trajectory_msgs::msg::JointTrajectoryPointPubSubType>(),
      entry<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType>(),
      entry<diagnostic_msgs::msg::KeyValue, diagnostic_msgs::msg::KeyValuePubSubType>(),
      entry<diagnostic_msgs::msg::DiagnosticStatus, diagnostic_msgs::msg::DiagnosticStatusPubSubType>(),
      entry<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType>(),
      entry<nuno_msgs::msg::TrajectoryStatus, nuno_msgs::msg::TrajectoryStatusPubSubType>(),
      entry<nuno_msgs::msg::GripperCommand, nuno_msgs::msg::GripperCommandPubSubType>(),
      entry<nuno_msgs::msg::GripperState, nuno_msgs::msg::GripperStatePubSubType>(),
      entry<nuno_msgs::msg::HalState, nuno_msgs::msg::HalStatePubSubType>(),
      entry<nuno_msgs::msg::HalCommand, nuno_msgs::msg::HalCommandPubSubType>(),
      entry<nuno_msgs::msg::SimControl, nuno_msgs::msg::SimControlPubSubType>(),
      entry<nuno_msgs::msg::GraspPoint, nuno_msgs::msg::GraspPointPubSubType>(),
      entry<nuno_msgs::msg::GraspCandidates, nuno_msgs::msg::GraspCandidatesPubSubType>(),
      entry<nuno_msgs::msg::FoldLine, nuno_msgs::msg::FoldLinePubSubType>(),
      entry<nuno_msgs::msg::FoldLines, nuno_msgs::msg::FoldLinesPubSubType>(),
      entry<nuno_msgs::msg::SkillRequest, nuno_msgs::msg::SkillRequestPubSubType>(),
      entry<nuno_msgs::msg::SkillResult, nuno_msgs::msg::SkillResultPubSubType>(),
      entry<nuno_msgs::msg::ClothState, nuno_msgs::msg::ClothStatePubSubType>(),
      entry<nuno_msgs::msg::LearnerStatus, nuno_msgs::msg::LearnerStatusPubSubType>(),
  };
  return table;
}

}  // namespace

Decoder find_decoder(const std::string& dds_type_name) {
  const auto& table = decoders();
  const auto it = table.find(dds_type_name);
  return it == table.end() ? nullptr : it->second;
}

std::vector<std::string> decodable_types() {
  std::vector<std::string> names;
  for (const auto& [name, decoder] : decoders()) names.push_back(name);
  return names;
}

}  // namespace nuno::cli
