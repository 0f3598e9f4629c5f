// nuno_fuzz_corpus DIR: writes the message fuzzer's seed inputs (one valid sample of each type
// the services read, as on the wire) into DIR. Run once; its output is checked in under
// tests/fuzz/corpus/messages/.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "message_types.hpp"

namespace {

template <typename Msg, typename PubSubType>
void write(const std::filesystem::path& dir, unsigned index, const std::string& name, Msg msg) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&msg)());
  if (!type.serialize(&msg, &payload)) {
    std::fprintf(stderr, "cannot serialise %s\n", name.c_str());
    return;
  }
  std::ofstream out(dir / name, std::ios::binary);
  const char selector = static_cast<char>(index);
  out.write(&selector, 1);
  out.write(reinterpret_cast<const char*>(payload.data), payload.length);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: nuno_fuzz_corpus DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
#define NUNO_DEFAULT_SAMPLE(index, ns, Type) write<ns::Type, ns::Type##PubSubType>(dir, index, #Type "-default", ns::Type());
  NUNO_FUZZ_MESSAGE_TYPES(NUNO_DEFAULT_SAMPLE)
#undef NUNO_DEFAULT_SAMPLE

  sensor_msgs::msg::Image image;
  image.header().frame_id("head_camera_optical");
  image.width(4);
  image.height(2);
  image.encoding("rgb8");
  image.step(12);
  image.data(std::vector<std::uint8_t>(24, 200));
  write<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>(dir, 0, "Image-rgb8", image);

  sensor_msgs::msg::CameraInfo info;
  info.width(640);
  info.height(480);
  info.distortion_model("plumb_bob");
  info.d({0, 0, 0, 0, 0});
  info.k({525, 0, 320, 0, 525, 240, 0, 0, 1});
  write<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType>(dir, 1, "CameraInfo-640x480", info);

  sensor_msgs::msg::JointState joints;
  joints.name({"LARM_JOINT0", "LARM_JOINT1"});
  joints.position({0.1, -0.2});
  joints.velocity({0, 0});
  write<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>(dir, 2, "JointState-two", joints);

  trajectory_msgs::msg::JointTrajectory trajectory;
  trajectory.joint_names({"LARM_JOINT0", "LARM_JOINT1", "LARM_JOINT2"});
  for (int k = 1; k <= 2; ++k) {
    trajectory_msgs::msg::JointTrajectoryPoint point;
    point.positions({0.1 * k, -0.1 * k, -1.0});
    point.time_from_start().sec(k);
    trajectory.points().push_back(point);
  }
  write<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType>(dir, 3, "JointTrajectory-larm",
                                                                                               trajectory);

  nuno_msgs::msg::GraspCandidates candidates;
  candidates.cloth_found(true);
  candidates.picks(std::vector<nuno_msgs::msg::GraspPoint>(10));
  candidates.drops(std::vector<nuno_msgs::msg::GraspPoint>(6));
  write<nuno_msgs::msg::GraspCandidates, nuno_msgs::msg::GraspCandidatesPubSubType>(dir, 13, "GraspCandidates-ten",
                                                                                   candidates);

  nuno_msgs::msg::ClothState cloth;
  cloth.particles_per_side(3);
  cloth.particle_count(9);
  cloth.positions_m(std::vector<float>(27, 0.5f));
  cloth.grasped_by({"lhand"});
  write<nuno_msgs::msg::ClothState, nuno_msgs::msg::ClothStatePubSubType>(dir, 12, "ClothState-3x3", cloth);

  nuno_msgs::msg::FoldLines folds;
  folds.garment_found(true);
  folds.lines(std::vector<nuno_msgs::msg::FoldLine>(6));
  for (auto& line : folds.lines()) {
    line.name("left-side");
    line.valid(true);
    line.picks(std::vector<nuno_msgs::msg::GraspPoint>(2));
    line.drops(std::vector<nuno_msgs::msg::GraspPoint>(2));
  }
  write<nuno_msgs::msg::FoldLines, nuno_msgs::msg::FoldLinesPubSubType>(dir, 19, "FoldLines-six", folds);
  diagnostic_msgs::msg::DiagnosticArray diagnostics;
  diagnostics.status(std::vector<diagnostic_msgs::msg::DiagnosticStatus>(1));
  diagnostics.status()[0].name("nuno-hal");
  diagnostics.status()[0].hardware_id("nextage");
  diagnostics.status()[0].values(std::vector<diagnostic_msgs::msg::KeyValue>(2));
  write<diagnostic_msgs::msg::DiagnosticArray, diagnostic_msgs::msg::DiagnosticArrayPubSubType>(
      dir, 20, "DiagnosticArray-one", diagnostics);
  std::printf("wrote the message corpus to %s\n", dir.c_str());
  return 0;
}
