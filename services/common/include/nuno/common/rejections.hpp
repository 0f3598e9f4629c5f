#pragma once
// The messages this process refused: counted per topic and logged rate-limited — the first
// on a topic at once, then at most one line per topic every 10 s, with how many more came —
// so a flood of bad messages never floods the log or slows the service. common::Reader
// reports what check_message() refuses; services report what they refuse themselves (a
// trajectory outside the limits, a gripper command while inactive). run_service_main puts
// the summary in the service's sd_notify STATUS=, which `nuno status` and systemctl show, and
// the counts on rt/diagnostics (diagnostics.hpp).

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>

namespace nuno::common {

class Rejections {
 public:
  /// The process's one instance.
  static Rejections& of_process();

  /// Counts one refused message on `topic` and logs it unless the topic logged within 10 s.
  void reject(const std::string& topic, const std::string& reason) noexcept;
  std::uint64_t total() const;
  std::uint64_t on(const std::string& topic) const;
  /// "12 messages refused, the last on rt/x: reason"; "" while none.
  std::string summary() const;
  /// Each topic with a refusal, and how many, by topic name.
  std::map<std::string, std::uint64_t> per_topic() const;

 private:
  struct Topic {
    std::uint64_t count = 0;
    std::uint64_t since_logged = 0;  // refused since its last log line
    std::chrono::steady_clock::time_point logged{};
  };
  mutable std::mutex mutex_;
  std::map<std::string, Topic> topics_;
  std::uint64_t total_ = 0;
  std::string last_topic_, last_reason_;
};

}  // namespace nuno::common
