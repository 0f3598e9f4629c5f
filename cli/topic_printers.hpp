#pragma once
// Decoders for `nuno topic echo`: each turns one serialized sample of a type of idl/ into
// YAML laid out as `ros2 topic echo` prints it. A table from DDS type name to decoder, so
// that echo can say which types it reads.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace nuno::cli {

/// How echo prints a sample.
struct PrintOptions {
  bool no_arr = false;         // --no-arr: arrays and sequences as '<sequence type: T, length: N>'
  std::size_t max_items = 32;  // --max-items: longer arrays are cut, with "... (N more)"
  bool full = false;           // --full: multi-line strings (the URDF) in full, not their first lines
  std::size_t max_lines = 20;  // lines of a multi-line string shown without --full
};

/// Turns a serialized sample (CDR with its 4-byte encapsulation header) into YAML lines,
/// each ending in '\n'. Returns false when the bytes do not decode as the type.
using Decoder = bool (*)(const std::vector<std::uint8_t>& payload, const PrintOptions& options, std::string& yaml);

/// The decoder of a DDS type name ("sensor_msgs::msg::dds_::JointState_"), or nullptr.
Decoder find_decoder(const std::string& dds_type_name);

/// Every DDS type name nuno can decode, sorted.
std::vector<std::string> decodable_types();

}  // namespace nuno::cli
