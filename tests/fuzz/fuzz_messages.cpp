// libFuzzer target: bytes off the wire -> Fast CDR deserialisation -> common::check_message,
// and a deserialised JointTrajectory on through hal::validate_trajectory against the NEXTAGE
// model, which is what nuno-hal does with every trajectory it receives. Any crash, hang,
// sanitizer report or an accepted trajectory outside the joint limits is a finding.
// Built and run by tests/fuzz/run_fuzzers.sh (clang, -DNUNO_FUZZ=ON).

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "message_types.hpp"
#include "nuno/common/message_checks.hpp"
#include "nuno/common/trajectory_request.hpp"
#include "nuno/hal/robot_model.hpp"

namespace {

template <typename Msg, typename PubSubType>
bool deserialize(const std::uint8_t* data, std::size_t size, Msg& msg) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  try {
    return type.deserialize(&payload, &msg);
  } catch (...) {  // Fast CDR reports a short buffer by throwing; the reader drops the sample
    return false;
  }
}

const nuno::hal::RobotModel& model() {
  static const auto m = nuno::hal::RobotModel::from_urdf_file(NUNO_URDF_PATH);
  return *m;
}

void validate(const trajectory_msgs::msg::JointTrajectory& msg) {
  const nuno::hal::TrajectoryRequest request = nuno::common::to_trajectory_request(msg);
  const auto& m = model();
  std::vector<double> current;  // where the robot starts, within every limit
  for (const auto& joint : m.joints()) current.push_back(joint.initial_position_rad);
  for (const char* group : {"larm", "rarm", "head", "torso"}) {
    const auto result = nuno::hal::validate_trajectory(m, group, request, current);
    if (!result.ok()) continue;
    for (const auto& point : result.trajectory->points)
      for (std::size_t k = 0; k < point.position_rad.size(); ++k) {
        const auto& limits = m.joints()[result.trajectory->joint_indices[k]].limits;
        if (!(point.position_rad[k] >= limits.lower_rad && point.position_rad[k] <= limits.upper_rad)) std::abort();
      }
  }
}

/// What a service does next with a message that passed: only trajectories go on, to the HAL's validator.
template <typename Msg>
void after_check(const Msg&) {}
void after_check(const trajectory_msgs::msg::JointTrajectory& msg) { validate(msg); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const unsigned which = data[0] % kFuzzMessageTypeCount;
  ++data;
  --size;
  switch (which) {
#define NUNO_FUZZ_CASE(index, ns, Type)                                     \
  case index: {                                                            \
    ns::Type msg;                                                          \
    if (!deserialize<ns::Type, ns::Type##PubSubType>(data, size, msg)) break; \
    if (nuno::common::check_message(msg).empty()) after_check(msg);        \
    break;                                                                 \
  }
    NUNO_FUZZ_MESSAGE_TYPES(NUNO_FUZZ_CASE)
#undef NUNO_FUZZ_CASE
  }
  return 0;
}
