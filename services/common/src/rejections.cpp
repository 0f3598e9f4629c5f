#include "nuno/common/rejections.hpp"

#include "nuno/common/logging.hpp"

namespace nuno::common {

Rejections& Rejections::of_process() {
  static Rejections rejections;
  return rejections;
}

void Rejections::reject(const std::string& topic, const std::string& reason) noexcept {
  try {
    std::uint64_t more = 0;
    {
      std::lock_guard lock(mutex_);
      ++total_;
      last_topic_ = topic;
      last_reason_ = reason;
      Topic& t = topics_[topic];
      ++t.count;
      const auto now = std::chrono::steady_clock::now();
      if (t.count > 1 && now - t.logged < std::chrono::seconds(10)) {
        ++t.since_logged;
        return;
      }
      more = t.since_logged;
      t.since_logged = 0;
      t.logged = now;
    }
    if (more > 0)
      logger("input")->warn("refused a message on {}: {} ({} more refused there in the last 10 s)", topic, reason, more);
    else
      logger("input")->warn("refused a message on {}: {}", topic, reason);
  } catch (...) {  // counting must never take a service down
  }
}

std::uint64_t Rejections::total() const {
  std::lock_guard lock(mutex_);
  return total_;
}

std::uint64_t Rejections::on(const std::string& topic) const {
  std::lock_guard lock(mutex_);
  const auto it = topics_.find(topic);
  return it == topics_.end() ? 0 : it->second.count;
}

std::string Rejections::summary() const {
  std::lock_guard lock(mutex_);
  if (total_ == 0) return "";
  return std::to_string(total_) + (total_ == 1 ? " message" : " messages") + " refused, the last on " + last_topic_ +
         ": " + last_reason_;
}

std::map<std::string, std::uint64_t> Rejections::per_topic() const {
  std::lock_guard lock(mutex_);
  std::map<std::string, std::uint64_t> counts;
  for (const auto& [topic, t] : topics_) counts[topic] = t.count;
  return counts;
}

}  // namespace nuno::common
