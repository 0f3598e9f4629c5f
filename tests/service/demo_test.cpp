// `nuno demo`, the README's main job, end to end: it starts its own simulated nuno-hal,
// moves the robot, saves a camera frame and stops the HAL again.

#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "child_process.hpp"

namespace nuno {
namespace {

using namespace std::chrono_literals;

TEST(DemoTest, MovesTheRobotSavesAFrameAndStopsItsHal) {
  const auto out = std::filesystem::temp_directory_path() / ("nuno-demo-test-" + std::to_string(getpid()) + ".png");
  const auto result = testing::run(NUNO_BIN_DIR "/nuno", {"demo", "--out", out.string()},
                                   {{"ROS_DOMAIN_ID", std::to_string(testing::test_domain(3))}}, 300s);
  ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
  EXPECT_NE(result.out.find("starting"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("LARM_JOINT0="), std::string::npos) << "no live joint states printed:\n" << result.out;
  EXPECT_NE(result.out.find("done"), std::string::npos) << result.out;
  const cv::Mat frame = cv::imread(out.string());
  ASSERT_FALSE(frame.empty()) << "no frame saved at " << out;
  EXPECT_EQ(frame.cols, 640);
  EXPECT_EQ(frame.rows, 480);
  std::filesystem::remove(out);
}

}  // namespace
}  // namespace nuno
