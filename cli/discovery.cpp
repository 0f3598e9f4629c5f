#include "discovery.hpp"

#include <cstdio>
#include <utility>

#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>

#include "nuno/common/dds.hpp"

namespace nuno::cli {

namespace rtps = eprosima::fastrtps::rtps;

std::string ros_type_name(const std::string& dds_type_name) {
  // <pkg>::msg::dds_::<Name>_ (or ::srv::) -> <pkg>/msg/<Name>; see ecosystem.md 3.2.
  const std::string marker = "::dds_::";
  const auto at = dds_type_name.rfind(marker);
  if (at == std::string::npos || dds_type_name.size() <= at + marker.size() + 1 || dds_type_name.back() != '_')
    return dds_type_name;
  std::string name = dds_type_name.substr(0, at) + "::" +
                     dds_type_name.substr(at + marker.size(), dds_type_name.size() - at - marker.size() - 1);
  std::string out;
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (name.compare(i, 2, "::") == 0) {
      out += '/';
      ++i;
    } else {
      out += name[i];
    }
  }
  return out;
}

namespace {
template <typename Qos>
void fill_qos(const Qos& qos, EndpointInfo& info) {
  info.reliable = qos.m_reliability.kind == eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS;
  info.transient_local = qos.m_durability.kind != eprosima::fastdds::dds::VOLATILE_DURABILITY_QOS;
}

// As ros2 topic info -v prints a GID: the 16 bytes, hex, dot-separated.
std::string to_string(const rtps::GUID_t& guid) {
  std::string out;
  char byte[4];
  const auto append = [&](const rtps::octet* bytes, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) {
      std::snprintf(byte, sizeof byte, "%02x", bytes[i]);
      out += out.empty() ? "" : ".";
      out += byte;
    }
  };
  append(guid.guidPrefix.value, rtps::GuidPrefix_t::size);
  append(guid.entityId.value, rtps::EntityId_t::size);
  return out;
}
}  // namespace

void Discovery::ignore_participant(const rtps::GuidPrefix_t& participant) {
  std::lock_guard lock(mutex_);
  ignored_ = participant;
}

std::string vendor_name(std::uint8_t high, std::uint8_t low) {
  if (high == 0x01) {
    switch (low) {
      case 0x01: return "RTI Connext DDS";
      case 0x02: return "ADLINK OpenSplice";
      case 0x03: return "OCI OpenDDS";
      case 0x06: return "Twin Oaks CoreDX";
      case 0x0F: return "eProsima Fast DDS";
      case 0x10: return "Eclipse Cyclone DDS";
      case 0x11: return "GurumNetworks GurumDDS";
      case 0x12: return "Atostek RustDDS";
      default: break;
    }
  }
  char text[24];
  std::snprintf(text, sizeof text, "vendor %02x.%02x", high, low);
  return text;
}

std::vector<std::string> incompatibilities(const EndpointInfo& writer, const EndpointInfo& reader) {
  std::vector<std::string> why;
  if (writer.type_name != reader.type_name)
    why.push_back("types differ (" + ros_type_name(writer.type_name) + " written, " + ros_type_name(reader.type_name) +
                  " read)");
  if (reader.reliable && !writer.reliable) why.push_back("a RELIABLE subscription does not match a BEST_EFFORT publisher");
  if (reader.transient_local && !writer.transient_local)
    why.push_back("a TRANSIENT_LOCAL subscription does not match a VOLATILE publisher");
  return why;
}

EndpointInfo Discovery::resolved(const Endpoint& endpoint) const {
  EndpointInfo info = endpoint.info;
  if (auto it = participant_names_.find(endpoint.participant); it != participant_names_.end())
    info.participant_name = it->second;
  if (auto it = participant_vendors_.find(endpoint.participant); it != participant_vendors_.end())
    info.vendor = it->second;
  return info;
}

std::vector<EndpointInfo> Discovery::endpoints() const {
  std::lock_guard lock(mutex_);
  std::vector<EndpointInfo> out;
  for (const auto& [guid, endpoint] : endpoints_)
    if (endpoint.participant != ignored_) out.push_back(resolved(endpoint));
  return out;
}

std::vector<EndpointInfo> Discovery::endpoints_on(const std::string& topic_name) const {
  std::lock_guard lock(mutex_);
  std::vector<EndpointInfo> out;
  for (const auto& [guid, endpoint] : endpoints_)
    if (endpoint.participant != ignored_ && endpoint.info.topic_name == topic_name) out.push_back(resolved(endpoint));
  return out;
}

bool Discovery::has_writer(const std::string& topic_name) const {
  for (const auto& endpoint : endpoints_on(topic_name))
    if (endpoint.is_writer) return true;
  return false;
}

bool Discovery::has_topic(const std::string& topic_name) const { return !endpoints_on(topic_name).empty(); }

void Discovery::update(const rtps::GUID_t& guid, bool removed, Endpoint endpoint) {
  std::lock_guard lock(mutex_);
  if (removed)
    endpoints_.erase(guid);
  else
    endpoints_[guid] = std::move(endpoint);
}

// The callbacks run on DDS's discovery thread: record, never print, never throw.
void Discovery::on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                         rtps::ParticipantDiscoveryInfo&& info) {
  try {
    const auto prefix = info.info.m_guid.guidPrefix;
    std::lock_guard lock(mutex_);
    switch (info.status) {
      case rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT:
      case rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT:
        participant_names_[prefix] = info.info.m_participantName.to_string();
        participant_vendors_[prefix] = vendor_name(info.info.m_VendorId[0], info.info.m_VendorId[1]);
        break;
      case rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT:
      case rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT:
        // A participant that went away takes its endpoints with it.
        participant_names_.erase(prefix);
        participant_vendors_.erase(prefix);
        for (auto it = endpoints_.begin(); it != endpoints_.end();)
          it = it->second.participant == prefix ? endpoints_.erase(it) : std::next(it);
        break;
      default:
        break;
    }
  } catch (const std::exception& e) {
    common::report_callback_error("participant discovery", e.what());
  } catch (...) {
    common::report_callback_error("participant discovery", "unknown exception");
  }
}

void Discovery::on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) {
  try {
    Endpoint endpoint;
    endpoint.participant = info.info.guid().guidPrefix;
    endpoint.info.is_writer = false;
    endpoint.info.topic_name = info.info.topicName().to_string();
    endpoint.info.type_name = info.info.typeName().to_string();
    endpoint.info.guid = to_string(info.info.guid());
    fill_qos(info.info.m_qos, endpoint.info);
    update(info.info.guid(), info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER, std::move(endpoint));
  } catch (const std::exception& e) {
    common::report_callback_error("reader discovery", e.what());
  } catch (...) {
    common::report_callback_error("reader discovery", "unknown exception");
  }
}

void Discovery::on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) {
  try {
    Endpoint endpoint;
    endpoint.participant = info.info.guid().guidPrefix;
    endpoint.info.is_writer = true;
    endpoint.info.topic_name = info.info.topicName().to_string();
    endpoint.info.type_name = info.info.typeName().to_string();
    endpoint.info.guid = to_string(info.info.guid());
    fill_qos(info.info.m_qos, endpoint.info);
    update(info.info.guid(), info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER, std::move(endpoint));
  } catch (const std::exception& e) {
    common::report_callback_error("writer discovery", e.what());
  } catch (...) {
    common::report_callback_error("writer discovery", "unknown exception");
  }
}

}  // namespace nuno::cli
