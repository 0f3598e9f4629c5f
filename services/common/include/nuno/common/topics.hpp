#pragma once
// The topic contract (docs/topics.md): DDS topic names under a robot namespace, and the
// names of the QoS profiles of deploy/dds/nuno_qos.xml. docs/topics.md says which profile
// each topic uses; writers and readers name it at their call site.

#include <string>

namespace nuno::common::topics {

// QoS profiles (names of <data_writer>/<data_reader> profiles in nuno_qos.xml).
inline constexpr const char* kSensorData = "sensor_data";  // best effort, keep last 5
inline constexpr const char* kCommand = "command";         // reliable, keep last 10
inline constexpr const char* kLatched = "latched";         // reliable, transient local, keep last 1
inline constexpr const char* kLatest = "latest";           // reliable, keep last 1 (status topics, later)

inline std::string ns(const std::string& robot) { return "rt/" + robot + "/"; }

inline std::string joint_states(const std::string& robot) { return ns(robot) + "joint_states"; }
inline std::string robot_description(const std::string& robot) { return ns(robot) + "robot_description"; }
inline std::string joint_trajectory(const std::string& robot, const std::string& group) {
  return ns(robot) + group + "/joint_trajectory";
}
inline std::string trajectory_status(const std::string& robot, const std::string& group) {
  return ns(robot) + group + "/trajectory_status";
}
inline std::string gripper_command(const std::string& robot, const std::string& hand) {
  return ns(robot) + hand + "/gripper/command";
}
inline std::string gripper_state(const std::string& robot, const std::string& hand) {
  return ns(robot) + hand + "/gripper/state";
}
inline std::string image_raw(const std::string& robot, const std::string& camera) {
  return ns(robot) + camera + "/image_raw";
}
inline std::string camera_info(const std::string& robot, const std::string& camera) {
  return ns(robot) + camera + "/camera_info";
}
inline std::string camera_pose(const std::string& robot, const std::string& camera) {
  return ns(robot) + camera + "/pose";
}
inline std::string hal_state(const std::string& robot) { return ns(robot) + "hal/state"; }
inline std::string hal_command(const std::string& robot) { return ns(robot) + "hal/command"; }
inline std::string emergency_stop(const std::string& robot) { return ns(robot) + "emergency_stop"; }
inline std::string grasp_candidates(const std::string& robot) { return ns(robot) + "perception/grasp_candidates"; }
inline std::string fold_lines(const std::string& robot) { return ns(robot) + "perception/fold_lines"; }
inline std::string skill_request(const std::string& robot) { return ns(robot) + "skills/request"; }
inline std::string skill_result(const std::string& robot) { return ns(robot) + "skills/result"; }
// Simulation only (ground truth and scene control): no real-robot driver serves these.
inline std::string sim_control(const std::string& robot) { return ns(robot) + "sim/control"; }
inline std::string sim_cloth_state(const std::string& robot) { return ns(robot) + "sim/cloth_state"; }
inline std::string clock() { return "rt/clock"; }
// The learner's progress (one learner per domain: not under a robot's namespace).
inline std::string learner_status() { return "rt/nuno/learner/status"; }
// Every service's health and refused-message counts, as ROS 2's /diagnostics (each status's
// hardware_id names its robot).
inline std::string diagnostics() { return "rt/diagnostics"; }

}  // namespace nuno::common::topics
