#pragma once
// A thin layer over Fast DDS: a node (one DomainParticipant with nuno's XML QoS profiles),
// typed writers and readers. QoS lives in deploy/dds/nuno_qos.xml, not in code; topics
// name their profile in topics.hpp. Readers call back from DDS's listener thread: the
// callback must be short, must not block, and anything it throws is caught and logged.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "nuno/common/message_checks.hpp"
#include "nuno/common/rejections.hpp"

namespace nuno::common {

/// DDS could not be set up (profile file missing, participant refused, ...).
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where the QoS profiles are: $NUNO_DDS_PROFILES, else the installed or source-tree file.
std::filesystem::path default_qos_profiles_path();

/// The domain to use: $ROS_DOMAIN_ID when set (as ROS 2 does), else `configured`.
std::uint32_t effective_domain_id(std::uint32_t configured);

/// $ROS_STATIC_PEERS (ROS 2's name): other machines to announce this participant to by
/// unicast, for networks without multicast, "10.0.0.2;robot-pc" (',' works too), as IPv4
/// addresses. Throws DdsError naming a peer that does not resolve. Every DdsNode adds them to
/// its initial peers (with the multicast group and 127.0.0.1, so that discovery goes on as
/// before where multicast works). docs/interop.md.
std::vector<std::string> static_peers();

/// Logs a caught exception from a DDS callback (rate-limited) instead of letting it escape.
void report_callback_error(const std::string& topic, const char* what) noexcept;

/// One DDS participant on a domain. Owns the topics; writers and readers made from it
/// must be destroyed before it.
class DdsNode {
 public:
  /// `name` shows up in discovery (e.g. "nuno-hal"). Throws DdsError.
  /// `listener`, when given, hears discovery events (nuno topic list); it must outlive the node.
  DdsNode(const std::string& name, std::uint32_t domain_id,
          const std::filesystem::path& qos_profiles = default_qos_profiles_path(),
          eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr);
  ~DdsNode();
  DdsNode(const DdsNode&) = delete;
  DdsNode& operator=(const DdsNode&) = delete;

  std::uint32_t domain_id() const { return domain_id_; }
  eprosima::fastdds::dds::DomainParticipant& participant() { return *participant_; }
  eprosima::fastdds::dds::Publisher& publisher() { return *publisher_; }
  eprosima::fastdds::dds::Subscriber& subscriber() { return *subscriber_; }

  /// The topic `name` of `type` (registered on first use). Throws DdsError.
  eprosima::fastdds::dds::Topic& topic(const std::string& name, eprosima::fastdds::dds::TypeSupport type);

 private:
  std::uint32_t domain_id_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex topics_mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

/// A typed writer. `Msg` is a generated type, `MsgPubSubType` its TopicDataType.
template <typename Msg, typename MsgPubSubType>
class Writer {
 public:
  Writer(DdsNode& node, const std::string& topic_name, const std::string& qos_profile)
      : node_(node), topic_name_(topic_name) {
    auto& topic = node.topic(topic_name, eprosima::fastdds::dds::TypeSupport(new MsgPubSubType()));
    writer_ = node.publisher().create_datawriter_with_profile(&topic, qos_profile);
    if (!writer_)
      throw DdsError("cannot create a writer on " + topic_name + " with QoS profile '" + qos_profile +
                     "' (fix: check the profile exists in the QoS XML)");
  }
  ~Writer() { node_.publisher().delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Sends one sample; false when DDS refused it (e.g. a full reliable history).
  bool write(Msg& msg) { return writer_->write(&msg); }
  /// Waits until every matched reader has acknowledged all that was written (reliable QoS),
  /// at most `max_wait_s`; false when one has not by then. For a writer about to go away with
  /// answers in flight: deleting it drops what its readers have not yet acknowledged.
  bool wait_for_acknowledgments(double max_wait_s) {
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(static_cast<long double>(max_wait_s))) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  /// How many readers are matched right now.
  int matched_readers() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }
  const std::string& topic_name() const { return topic_name_; }

 private:
  DdsNode& node_;
  std::string topic_name_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

/// Which writer sent a sample (DDS's publication handle).
using Sender = eprosima::fastdds::dds::InstanceHandle_t;

/// The participant (process) a sender belongs to.
eprosima::fastrtps::rtps::GuidPrefix_t participant_of(const Sender& sender);

/// A typed reader that calls `on_message` for every valid sample — one that check_message()
/// (message_checks.hpp) passes — from DDS's listener thread.
template <typename Msg, typename MsgPubSubType>
class Reader {
 public:
  using Callback = std::function<void(const Msg&)>;

  Reader(DdsNode& node, const std::string& topic_name, const std::string& qos_profile, Callback on_message)
      : node_(node), listener_(topic_name, std::move(on_message)) {
    auto& topic = node.topic(topic_name, eprosima::fastdds::dds::TypeSupport(new MsgPubSubType()));
    reader_ = node.subscriber().create_datareader_with_profile(
        &topic, qos_profile, &listener_, eprosima::fastdds::dds::StatusMask::data_available());
    if (!reader_)
      throw DdsError("cannot create a reader on " + topic_name + " with QoS profile '" + qos_profile +
                     "' (fix: check the profile exists in the QoS XML)");
  }
  ~Reader() {
    // Detach the listener first: if the reader outlived this object, it must not call into it.
    reader_->set_listener(nullptr);
    node_.subscriber().delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  int matched_writers() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }
  std::uint64_t received() const { return listener_.received.load(); }
  /// The writer of the sample being handled; call it from within the callback only.
  const Sender& sender() const { return listener_.current_sender; }

 private:
  struct Listener : eprosima::fastdds::dds::DataReaderListener {
    Listener(std::string topic, Callback cb) : topic_name(std::move(topic)), callback(std::move(cb)) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
      eprosima::fastdds::dds::SampleInfo info;
      while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        received.fetch_add(1);
        current_sender = info.publication_handle;
        // Whole or not at all: a refused sample never reaches the callback.
        if (std::string problem = check_message(sample); !problem.empty()) {
          Rejections::of_process().reject(topic_name, problem);
          continue;
        }
        try {
          callback(sample);
        } catch (const std::exception& e) {
          report_callback_error(topic_name, e.what());
        } catch (...) {
          report_callback_error(topic_name, "unknown exception");
        }
      }
    }
    std::string topic_name;
    Callback callback;
    Sender current_sender;  // listener thread only
    Msg sample;  // reused: no allocation per sample once sequences have grown
    std::atomic<std::uint64_t> received{0};
  };

  DdsNode& node_;
  Listener listener_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace nuno::common
