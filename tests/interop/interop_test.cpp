// Another DDS vendor reads and commands nuno-hal: the Cyclone DDS peer (cyclone_peer.c),
// built from ROS 2's message definitions, against a real nuno-hal on a private domain.

#include <gtest/gtest.h>

#include "child_process.hpp"

namespace nuno {
namespace {

using namespace std::chrono_literals;

TEST(CycloneInterop, ReadsJointStatesAndImagesAndMovesAnArm) {
  const auto domain = std::to_string(testing::test_domain(4));
  const auto config =
      testing::write_temp_file("hal.conf", "[hal]\ndriver = sim\ncamera_rate_hz = 10\n[sim]\nclock = fast\n");
  testing::ChildProcess hal(NUNO_BIN_DIR "/nuno-hal", {"--config", config.string()}, {{"ROS_DOMAIN_ID", domain}});
  const auto peer = testing::run(NUNO_BIN_DIR "/nuno_cyclone_peer", {domain}, {}, 60s);
  EXPECT_EQ(peer.exit_code, 0) << peer.out << peer.err << "\nnuno-hal:\n" << hal.stderr_text();
  EXPECT_NE(peer.out.find("joint_states: 15 joints: CHEST_JOINT0 HEAD_JOINT0"), std::string::npos) << peer.out;
  EXPECT_NE(peer.out.find("image: 640x480 rgb8 step 1920, 921600 bytes"), std::string::npos) << peer.out;
}

}  // namespace
}  // namespace nuno
