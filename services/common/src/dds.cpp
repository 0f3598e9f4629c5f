#include "nuno/common/dds.hpp"

#include <chrono>
#include <cstdlib>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastrtps/utils/IPLocator.h>

#include <arpa/inet.h>
#include <netdb.h>

#include "nuno/common/logging.hpp"
#include "nuno/common/rejections.hpp"
#include "nuno/common/paths.hpp"

namespace nuno::common {

using eprosima::fastdds::dds::DomainParticipantFactory;

std::filesystem::path default_qos_profiles_path() {
  if (const char* env = std::getenv("NUNO_DDS_PROFILES"); env && *env) return env;
  return deploy_path("dds/nuno_qos.xml");
}

std::uint32_t effective_domain_id(std::uint32_t configured) {
  const char* env = std::getenv("ROS_DOMAIN_ID");
  if (!env || !*env) return configured;
  char* end = nullptr;
  const long id = std::strtol(env, &end, 10);
  if (*end != '\0' || id < 0 || id > 232)
    throw DdsError(std::string("ROS_DOMAIN_ID='") + env + "' is not a domain id (fix: 0..232, or unset it)");
  return static_cast<std::uint32_t>(id);
}

eprosima::fastrtps::rtps::GuidPrefix_t participant_of(const Sender& sender) {
  return eprosima::fastrtps::rtps::iHandle2GUID(sender).guidPrefix;
}

void report_callback_error(const std::string& topic, const char* what) noexcept {
  Rejections::of_process().reject(topic, std::string("its callback threw: ") + what);
}

namespace {

// Profiles are process-wide in Fast DDS: load each file once.
void load_profiles_once(const std::filesystem::path& path) {
  static std::mutex mutex;
  static std::string loaded;
  std::lock_guard lock(mutex);
  if (loaded == path.string()) return;
  if (!std::filesystem::exists(path))
    throw DdsError(path.string() + ": QoS profile file not found (fix: set NUNO_DDS_PROFILES or reinstall deploy/dds/)");
  if (DomainParticipantFactory::get_instance()->load_XML_profiles_file(path.string()) != ReturnCode_t::RETCODE_OK)
    throw DdsError(path.string() + ": Fast DDS could not load these QoS profiles (fix: check the XML)");
  loaded = path.string();
}

// "10.0.0.2" or a host name, as one IPv4 address; empty when it is neither.
std::string ipv4_of(const std::string& peer) {
  in_addr address{};
  if (inet_pton(AF_INET, peer.c_str(), &address) == 1) return peer;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  addrinfo* found = nullptr;
  if (getaddrinfo(peer.c_str(), nullptr, &hints, &found) != 0 || !found) return "";
  char text[INET_ADDRSTRLEN] = "";
  inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr, text, sizeof text);
  freeaddrinfo(found);
  return text;
}

}  // namespace

std::vector<std::string> static_peers() {
  const char* env = std::getenv("ROS_STATIC_PEERS");
  std::vector<std::string> peers;
  if (!env) return peers;
  std::string rest = env;
  for (char& c : rest)
    if (c == ',') c = ';';
  while (!rest.empty()) {
    const auto end = rest.find(';');
    std::string peer = rest.substr(0, end);
    rest = end == std::string::npos ? "" : rest.substr(end + 1);
    peer.erase(0, peer.find_first_not_of(" \t"));
    peer.erase(peer.find_last_not_of(" \t") + 1);
    if (peer.empty()) continue;
    const std::string ip = ipv4_of(peer);
    if (ip.empty())
      throw DdsError("ROS_STATIC_PEERS: '" + peer + "' is neither an IPv4 address nor a host name that resolves (fix: " +
                     "list the other machines as 10.0.0.2;robot-pc, or unset it)");
    peers.push_back(ip);
  }
  return peers;
}

namespace {

void add_static_peers(eprosima::fastdds::dds::DomainParticipantQos& qos, std::uint32_t domain_id,
                      const std::vector<std::string>& peers) {
  using eprosima::fastrtps::rtps::IPLocator;
  using eprosima::fastrtps::rtps::Locator_t;
  if (peers.empty()) return;
  auto& initial = qos.wire_protocol().builtin.initialPeersList;
  // Set, the list replaces Fast DDS's default (the multicast group): keep that, and this
  // machine, so that discovery goes on as before where multicast works.
  Locator_t multicast;
  multicast.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(multicast, "239.255.0.1");
  multicast.port = qos.wire_protocol().port.getMulticastPort(domain_id);
  initial.push_back(multicast);
  std::vector<std::string> unicast{"127.0.0.1"};
  unicast.insert(unicast.end(), peers.begin(), peers.end());
  for (const std::string& ip : unicast) {
    Locator_t peer;  // port 0: Fast DDS tries the ports of participants 0 .. maxInitialPeersRange - 1
    peer.kind = LOCATOR_KIND_UDPv4;
    IPLocator::setIPv4(peer, ip);
    peer.port = 0;
    initial.push_back(peer);
  }
}

}  // namespace

DdsNode::DdsNode(const std::string& name, std::uint32_t domain_id, const std::filesystem::path& qos_profiles,
                 eprosima::fastdds::dds::DomainParticipantListener* listener)
    : domain_id_(domain_id) {
  load_profiles_once(qos_profiles);
  auto* factory = DomainParticipantFactory::get_instance();
  eprosima::fastdds::dds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile("nuno_participant", qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError(qos_profiles.string() + ": no participant profile 'nuno_participant'");
  qos.name(name);
  add_static_peers(qos, domain_id, static_peers());
  // A participant listener that also takes data_on_readers would receive every sample in place
  // of the readers' own listeners: hand it everything else (discovery does not need the mask).
  auto mask = eprosima::fastdds::dds::StatusMask::all();
  mask >> eprosima::fastdds::dds::StatusMask::data_on_readers();
  participant_ = listener ? factory->create_participant(domain_id, qos, listener, mask)
                          : factory->create_participant(domain_id, qos);
  if (!participant_) throw DdsError("cannot create a DDS participant on domain " + std::to_string(domain_id));
  publisher_ = participant_->create_publisher(eprosima::fastdds::dds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(eprosima::fastdds::dds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    participant_ = nullptr;
    throw DdsError("cannot create a DDS publisher/subscriber");
  }
}

DdsNode::~DdsNode() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

eprosima::fastdds::dds::Topic& DdsNode::topic(const std::string& name, eprosima::fastdds::dds::TypeSupport type) {
  std::lock_guard lock(topics_mutex_);
  if (auto it = topics_.find(name); it != topics_.end()) {
    if (it->second->get_type_name() != type.get_type_name())
      throw DdsError("topic " + name + " is already used with type " + it->second->get_type_name());
    return *it->second;
  }
  if (participant_->find_type(type.get_type_name()).empty() &&
      type.register_type(participant_) != ReturnCode_t::RETCODE_OK)
    throw DdsError("cannot register type " + type.get_type_name());
  auto* topic = participant_->create_topic(name, type.get_type_name(), eprosima::fastdds::dds::TOPIC_QOS_DEFAULT);
  if (!topic) throw DdsError("cannot create topic " + name + " of type " + type.get_type_name());
  topics_[name] = topic;
  return *topic;
}

}  // namespace nuno::common
