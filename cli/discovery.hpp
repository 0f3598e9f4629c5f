#pragma once
// What DDS discovery has told us about the domain: participants and the writers and
// readers they announce. Filled from DDS's discovery thread, read by the main thread.

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/common/Guid.h>

namespace nuno::cli {

/// One writer or reader some other participant announced.
struct EndpointInfo {
  bool is_writer = false;
  std::string topic_name;        // DDS name, "rt/nextage/joint_states"
  std::string type_name;         // DDS type name, "sensor_msgs::msg::dds_::JointState_"
  std::string guid;              // as Fast DDS prints a GUID
  std::string participant_name;  // "nuno-hal"; empty when its participant is not (yet) known
  std::string vendor;            // "eProsima Fast DDS", "Eclipse Cyclone DDS", ... (its participant's vendor id)
  bool reliable = false;         // RELIABLE, else BEST_EFFORT
  bool transient_local = false;  // TRANSIENT_LOCAL or stronger, else VOLATILE
};

/// "sensor_msgs::msg::dds_::JointState_" -> "sensor_msgs/msg/JointState", as ROS 2 spells
/// it; a name not in ROS 2's form comes back unchanged.
std::string ros_type_name(const std::string& dds_type_name);

/// The DDS vendor of an RTPS vendor id (OMG's list), or "vendor 01.xx".
std::string vendor_name(std::uint8_t high, std::uint8_t low);

/// Why `reader` does not match `writer` by DDS's requested-offered rules on what discovery
/// announces (type name, reliability, durability); empty when they match. Fast DDS says
/// "matched" even where another vendor refused the match (docs/interop.md): this is worked
/// out from both sides' announcements instead.
std::vector<std::string> incompatibilities(const EndpointInfo& writer, const EndpointInfo& reader);

/// A DomainParticipantListener that records discovery. Give it to common::DdsNode's
/// constructor, then call ignore_participant() with that node's own participant so that
/// our own endpoints never show up. Callbacks only update the store under a mutex.
class Discovery : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  /// Endpoints of `participant` are left out of every answer (our own CLI participant).
  void ignore_participant(const eprosima::fastrtps::rtps::GuidPrefix_t& participant);

  /// Every endpoint seen and not since removed, in GUID order.
  std::vector<EndpointInfo> endpoints() const;
  /// The endpoints on one DDS topic.
  std::vector<EndpointInfo> endpoints_on(const std::string& topic_name) const;
  /// True when some writer on `topic_name` is known.
  bool has_writer(const std::string& topic_name) const;
  /// True when any endpoint on `topic_name` is known.
  bool has_topic(const std::string& topic_name) const;

  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;

 private:
  struct Endpoint {
    EndpointInfo info;
    eprosima::fastrtps::rtps::GuidPrefix_t participant;
  };
  void update(const eprosima::fastrtps::rtps::GUID_t& guid, bool removed, Endpoint endpoint);
  EndpointInfo resolved(const Endpoint& endpoint) const;  // with participant name; caller holds mutex_

  mutable std::mutex mutex_;
  eprosima::fastrtps::rtps::GuidPrefix_t ignored_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, std::string> participant_names_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, std::string> participant_vendors_;
  std::map<eprosima::fastrtps::rtps::GUID_t, Endpoint> endpoints_;
};

}  // namespace nuno::cli
