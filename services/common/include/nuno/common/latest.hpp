#pragma once
// The newest sample of a topic, kept by its reader's callback: for state that is read when
// needed (joint states to record, a latched camera_info) rather than waited for.

#include <mutex>
#include <optional>
#include <string>

#include "nuno/common/dds.hpp"

namespace nuno::common {

template <typename Msg, typename MsgPubSubType>
class Latest {
 public:
  Latest(DdsNode& node, const std::string& topic, const std::string& qos_profile)
      : reader_(node, topic, qos_profile, [this](const Msg& msg) {
          std::lock_guard lock(mutex_);
          latest_ = msg;
        }) {}
  std::optional<Msg> get() const {
    std::lock_guard lock(mutex_);
    return latest_;
  }

 private:
  mutable std::mutex mutex_;
  std::optional<Msg> latest_;
  Reader<Msg, MsgPubSubType> reader_;  // last: its callback uses the members above
};

}  // namespace nuno::common
