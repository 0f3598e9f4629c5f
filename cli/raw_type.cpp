#include "raw_type.hpp"

#include <cstring>
#include <utility>

#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

namespace nuno::cli {

namespace {
// Preallocated per history slot; the readers' PREALLOCATED_WITH_REALLOC profiles grow a
// slot when a bigger sample (an image) arrives.
constexpr std::uint32_t kPreallocatedBytes = 64 * 1024;
}  // namespace

RawPubSubType::RawPubSubType(const std::string& dds_type_name) {
  setName(dds_type_name.c_str());
  m_typeSize = kPreallocatedBytes;
  m_isGetKeyDefined = false;
  // Without type information the match is by name, as with fastddsgen's output without
  // -typeobject (idl/CMakeLists.txt) and with other vendors' writers.
  auto_fill_type_object(false);
  auto_fill_type_information(false);
}

bool RawPubSubType::serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) {
  const auto& bytes = static_cast<RawSample*>(data)->bytes;
  if (bytes.size() < 4 || bytes.size() > payload->max_size) return false;
  std::memcpy(payload->data, bytes.data(), bytes.size());
  payload->length = static_cast<std::uint32_t>(bytes.size());
  // Byte 1 of the encapsulation header: 0x01 little endian, 0x00 big endian (CDR / PL_CDR).
  payload->encapsulation = (bytes[1] & 0x01) ? CDR_LE : CDR_BE;
  return true;
}

bool RawPubSubType::deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) {
  auto& bytes = static_cast<RawSample*>(data)->bytes;
  bytes.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<std::uint32_t()> RawPubSubType::getSerializedSizeProvider(void* data) {
  return [data]() { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
}

void* RawPubSubType::createData() { return new RawSample(); }

void RawPubSubType::deleteData(void* data) { delete static_cast<RawSample*>(data); }

bool RawPubSubType::getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) { return false; }

RawReader::RawReader(common::DdsNode& node, const std::string& topic_name, const std::string& dds_type_name,
                     const std::string& qos_profile, bool keep_payload, std::size_t queue_capacity)
    : node_(node) {
  listener_.keep_payload = keep_payload;
  listener_.capacity = queue_capacity > 0 ? queue_capacity : 1;
  listener_.topic_name = topic_name;
  auto& topic = node.topic(topic_name, eprosima::fastdds::dds::TypeSupport(new RawPubSubType(dds_type_name)));
  reader_ = node.subscriber().create_datareader_with_profile(&topic, qos_profile, &listener_,
                                                             eprosima::fastdds::dds::StatusMask::data_available());
  if (!reader_)
    throw common::DdsError("cannot create a reader on " + topic_name + " with QoS profile '" + qos_profile +
                           "' (fix: check the profile exists in the QoS XML)");
}

RawReader::~RawReader() { node_.subscriber().delete_datareader(reader_); }

std::vector<ReceivedSample> RawReader::drain() {
  std::lock_guard lock(listener_.mutex);
  std::vector<ReceivedSample> out(std::make_move_iterator(listener_.queue.begin()),
                                  std::make_move_iterator(listener_.queue.end()));
  listener_.queue.clear();
  return out;
}

int RawReader::matched_writers() const {
  eprosima::fastdds::dds::SubscriptionMatchedStatus status;
  reader_->get_subscription_matched_status(status);
  return status.current_count;
}

void RawReader::Listener::on_data_available(eprosima::fastdds::dds::DataReader* reader) {
  try {
    eprosima::fastdds::dds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ReceivedSample received;
      received.arrival = std::chrono::steady_clock::now();
      received.size_bytes = sample.bytes.size();
      if (keep_payload) received.bytes = std::move(sample.bytes);
      std::lock_guard lock(mutex);
      if (queue.size() >= capacity) {
        queue.pop_front();
        dropped.fetch_add(1);
      }
      queue.push_back(std::move(received));
    }
  } catch (const std::exception& e) {
    common::report_callback_error(topic_name, e.what());
  } catch (...) {
    common::report_callback_error(topic_name, "unknown exception");
  }
}

}  // namespace nuno::cli
