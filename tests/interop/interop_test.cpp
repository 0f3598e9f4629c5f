// Another DDS vendor on nuno's topics: the Cyclone DDS peer (cyclone_peer.c), built from ROS 2's
// message definitions and nuno's published layouts, against the real services on private
// domains: it reads and commands nuno-hal, gets a skill done through perception's candidates,
// and is the camera for nuno-perception.

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "simulated_robot_suite.hpp"

namespace nuno {
namespace {

using namespace std::chrono_literals;

constexpr const char* kPeer = NUNO_BIN_DIR "/nuno_cyclone_peer";

class CycloneInterop : public testing::SimulatedRobotSuite<4> {
 protected:
  static testing::RunResult peer(const std::string& role) {
    return testing::run(kPeer, {role, std::to_string(robot_->domain())}, {}, 90s);
  }
};

// First, while the arms are where the simulation starts them.
TEST_F(CycloneInterop, ReadsGraspCandidatesAndGetsAPickAndPlaceDone) {
  const auto r = peer("skills");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  EXPECT_NE(r.out.find("grasp_candidates: cloth found, 10 picks, 6 drops"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("SkillResult 4242: success, arm "), std::string::npos) << r.out;
}

TEST_F(CycloneInterop, ReadsNunoHalsTopicsAndMovesAnArm) {
  const auto r = peer("hal");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  EXPECT_NE(r.out.find("joint_states: 15 joints: CHEST_JOINT0 HEAD_JOINT0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("image: 640x480 rgb8 step 1920, 921600 bytes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("camera_info: 640x480 plumb_bob fx 554.3 fy 554.3 cx 319.5 cy 239.5, frame head_camera_optical_frame"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("robot_description: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("<robot name=\"NextageOpen\">"), std::string::npos) << r.out;
}

// A subscription another vendor made that cannot match (RELIABLE on a best-effort topic):
// `nuno topic info` names it and its vendor, worked out from both sides' announcements.
TEST_F(CycloneInterop, TopicInfoShowsAnotherVendorsSubscriptionThatCannotMatch) {
  testing::ChildProcess listener(kPeer, {"listen", std::to_string(robot_->domain()), "30"});
  testing::RunResult info;
  for (int attempt = 0; attempt < 10; ++attempt) {  // until the peer's subscriptions are discovered
    info = testing::run(NUNO_BIN_DIR "/nuno", {"topic", "info", "rt/nextage/joint_states", "--verbose"},
                        robot_->environment(), 30s);
    if (info.out.find("Vendor: Eclipse Cyclone DDS") != std::string::npos) break;
  }
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("Participant name: nuno_cyclone_peer\nVendor: Eclipse Cyclone DDS"), std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("nuno_cyclone_peer (Eclipse Cyclone DDS)'s subscription <- nuno-hal (eProsima Fast DDS)'s "
                          "publisher: a RELIABLE subscription does not match a BEST_EFFORT publisher"),
            std::string::npos)
      << info.out;
}

// nuno-perception alone, with the Cyclone program as its camera (921,600-byte images from
// another vendor over UDP: nuno's 4 MiB socket buffers, docs/interop.md).
TEST(CycloneCamera, NunoPerceptionFindsTheClothInAnotherVendorsImages) {
  const auto domain = std::to_string(testing::test_domain(19));
  testing::ChildProcess perception(NUNO_BIN_DIR "/nuno-perception", {}, {{"ROS_DOMAIN_ID", domain}});
  const auto r = testing::run(kPeer, {"camera", domain}, {}, 90s);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err << "\nnuno-perception:\n" << perception.stderr_text();
  EXPECT_NE(r.out.find("cloth found, 10 picks, 6 drops, red share of the cloth 1.00"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace nuno
