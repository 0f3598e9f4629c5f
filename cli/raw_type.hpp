#pragma once
// A DDS type that keeps samples as their serialized bytes, so that `nuno topic echo|hz`
// read any topic, whether nuno has a decoder for its type or not, and a reader that
// hands those bytes to the main thread through a bounded queue.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include "nuno/common/dds.hpp"

namespace nuno::cli {

/// One sample as it travelled: the CDR payload including its 4-byte encapsulation header.
struct RawSample {
  std::vector<std::uint8_t> bytes;
};

/// A TopicDataType named after any DDS type (e.g. "sensor_msgs::msg::dds_::JointState_")
/// that neither encodes nor decodes: serialize and deserialize copy bytes. Keyless, with
/// no type object or type information, so it matches writers by type name alone.
class RawPubSubType : public eprosima::fastdds::dds::TopicDataType {
 public:
  explicit RawPubSubType(const std::string& dds_type_name);

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5 = false) override;
};

/// A sample as the main thread sees it: when it arrived and how big it was.
struct ReceivedSample {
  std::chrono::steady_clock::time_point arrival;
  std::size_t size_bytes = 0;        // serialized size, encapsulation included
  std::vector<std::uint8_t> bytes;   // empty unless the reader keeps payloads
};

/// A reader of raw samples on `topic_name` with the QoS profile `qos_profile`. The DDS
/// listener thread only takes samples and queues them; the owner drains the queue. When
/// the queue is full the oldest sample is dropped (and counted): a slow terminal must not
/// grow memory without bound while a camera sends a megabyte 30 times a second.
class RawReader {
 public:
  /// Throws common::DdsError when the reader cannot be made.
  RawReader(common::DdsNode& node, const std::string& topic_name, const std::string& dds_type_name,
            const std::string& qos_profile, bool keep_payload, std::size_t queue_capacity);
  ~RawReader();
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;

  /// Everything queued since the last call, oldest first.
  std::vector<ReceivedSample> drain();
  /// Samples dropped because the queue was full.
  std::uint64_t dropped() const { return listener_.dropped.load(); }
  int matched_writers() const;

 private:
  struct Listener : eprosima::fastdds::dds::DataReaderListener {
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;
    bool keep_payload = true;
    std::size_t capacity = 1;
    std::string topic_name;
    RawSample sample;  // taken into, then moved out (or reused when payloads are not kept)
    std::mutex mutex;
    std::deque<ReceivedSample> queue;
    std::atomic<std::uint64_t> dropped{0};
  };

  common::DdsNode& node_;
  Listener listener_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace nuno::cli
