#pragma once
// Which arm a SkillRequest asks for and a SkillResult names, shared by the planner, the
// service and the CLI: one spelling of the arms and one check of the request's value.

#include <cstdint>
#include <string>

namespace nuno::skills {

/// Which arm: the values of nuno_msgs/SkillRequest ARM_AUTO (0), ARM_LEFT (1), ARM_RIGHT (2).
enum class ArmChoice : std::uint8_t { Auto = 0, Left = 1, Right = 2 };

/// "auto", "left", "right"; "unknown" for any other value.
inline const char* to_string(ArmChoice arm) {
  switch (arm) {
    case ArmChoice::Auto: return "auto";
    case ArmChoice::Left: return "left";
    case ArmChoice::Right: return "right";
  }
  return "unknown";
}

/// "" when `value` is one of the ArmChoice values, else the reason, naming it and what to send.
inline std::string check_arm(int value) {
  if (value >= 0 && value <= static_cast<int>(ArmChoice::Right)) return "";
  return "arm " + std::to_string(value) + " is unknown; send ARM_AUTO (0), ARM_LEFT (1) or ARM_RIGHT (2)";
}

}  // namespace nuno::skills
