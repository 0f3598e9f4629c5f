#pragma once
// The requester's side of nuno-skills (for the CLI, the learner, tests and benchmarks):
// send one SkillRequest, wait for the SkillResult with its request_id.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "nuno_msgs/msg/FoldLine.h"
#include "nuno_msgs/msg/SkillRequestPubSubTypes.h"
#include "nuno_msgs/msg/SkillResultPubSubTypes.h"

#include "nuno/common/dds.hpp"
#include "nuno/common/signals.hpp"

namespace nuno::skills {

/// The SkillRequest FOLD of a fold line: its grasps and put-downs, one hand each (request_id
/// left 0: SkillClient::call gives it one).
nuno_msgs::msg::SkillRequest fold_request(const nuno_msgs::msg::FoldLine& line);

/// What became of one request.
struct SkillCall {
  bool answered = false;            // a result arrived (it may still say success = false)
  nuno_msgs::msg::SkillResult result;
  std::string error;                // when !answered: what did not happen (no service, timeout, interrupted)
  double wall_s = 0;                // request written -> result received, wall seconds
};

class SkillClient {
 public:
  /// Subscribes to rt/<robot>/skills/result and makes the request writer.
  SkillClient(common::DdsNode& node, std::string robot, common::ShutdownSignal* shutdown = nullptr);
  ~SkillClient();

  /// Sends `request` (request_id 0 is replaced by a fresh one) once nuno-skills is matched,
  /// and waits up to `timeout` in all for its result.
  SkillCall call(nuno_msgs::msg::SkillRequest request, std::chrono::milliseconds timeout);

  /// A request_id unlikely to collide with another requester's: wall nanoseconds xor pid, never 0.
  static std::uint64_t fresh_request_id();

 private:
  common::DdsNode& node_;
  std::string robot_;
  common::ShutdownSignal* shutdown_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<nuno_msgs::msg::SkillResult> results_;  // received, not yet claimed (bounded)
  std::unique_ptr<common::Writer<nuno_msgs::msg::SkillRequest, nuno_msgs::msg::SkillRequestPubSubType>> requests_;
  std::unique_ptr<common::Reader<nuno_msgs::msg::SkillResult, nuno_msgs::msg::SkillResultPubSubType>> reader_;
};

}  // namespace nuno::skills
