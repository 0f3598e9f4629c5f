#include "nuno/common/diagnostics.hpp"

#include "diagnostic_msgs/msg/DiagnosticArray.h"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"

#include "nuno/common/rejections.hpp"
#include "nuno/common/time.hpp"
#include "nuno/common/topics.hpp"

namespace nuno::common {

namespace DS = diagnostic_msgs::msg::DiagnosticStatus_Constants;

struct DiagnosticsPublisher::Impl {
  Writer<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType> writer;
  std::string name, hardware_id;
  std::chrono::steady_clock::time_point last_sent{};
  bool sent = false, was_healthy = true;
  std::uint64_t refused_before = 0;
};

DiagnosticsPublisher::DiagnosticsPublisher(DdsNode& node, std::string name, std::string hardware_id)
    : impl_(new Impl{{node, topics::diagnostics(), topics::kCommand}, std::move(name), std::move(hardware_id)}) {}

DiagnosticsPublisher::~DiagnosticsPublisher() = default;

void DiagnosticsPublisher::update(const std::string& problem) {
  Impl& d = *impl_;
  const auto now = std::chrono::steady_clock::now();
  const bool healthy = problem.empty();
  if (d.sent && healthy == d.was_healthy && now - d.last_sent < std::chrono::seconds(1)) return;

  const Rejections& rejections = Rejections::of_process();
  const std::uint64_t refused = rejections.total();
  diagnostic_msgs::msg::DiagnosticStatus status;
  status.name(d.name);
  status.hardware_id(d.hardware_id);
  const auto value = [&](std::string key, std::string text) {
    diagnostic_msgs::msg::KeyValue kv;
    kv.key(std::move(key));
    kv.value(std::move(text));
    status.values().push_back(std::move(kv));
  };
  if (!healthy) {
    status.level(DS::ERROR);
    status.message("unhealthy: " + problem);
  } else if (refused > d.refused_before) {
    status.level(DS::WARN);
    status.message("serving; " + std::to_string(refused - d.refused_before) + " messages refused since the last report");
  } else {
    status.level(DS::OK);
    status.message("serving");
  }
  value("refused messages", std::to_string(refused));
  for (const auto& [topic, count] : rejections.per_topic()) value("refused on " + topic, std::to_string(count));
  if (refused > 0) value("last refusal", rejections.summary());

  diagnostic_msgs::msg::DiagnosticArray msg;
  msg.header().stamp(to_time_msg(wall_time_s()));
  msg.status().push_back(std::move(status));
  d.writer.write(msg);
  d.sent = true;
  d.was_healthy = healthy;
  d.last_sent = now;
  d.refused_before = refused;
}

}  // namespace nuno::common
