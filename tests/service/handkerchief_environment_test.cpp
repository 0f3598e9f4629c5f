// The learner's handkerchief Environment over DDS against running services: nuno-hal
// (simulation, fast clock), nuno-perception and nuno-skills as separate processes on a
// private domain. reset() is the paper's three random pick-and-drops; step() one of the 60
// candidate actions; a step that cannot finish in time is aborted, and the environment goes on.

#include <chrono>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "simulated_robot_suite.hpp"
#include "nuno/learner_service/handkerchief_environment.hpp"

namespace nuno {
namespace {

using namespace std::chrono_literals;

// The candidate nearest the robot dropped at the far middle point (row 1, column 1): an
// action the arms can do. (Some of the 60 are out of reach: those answer "failed" at once
// and leave the cloth as it was.)
int reachable_action(const learner_service::HandkerchiefEnvironment& env) {
  const auto& picks = env.scene().candidates.picks();
  int nearest = 0;
  for (int k = 1; k < static_cast<int>(picks.size()); ++k)
    if (picks[k].position().x() < picks[nearest].position().x()) nearest = k;
  return env.settings().actions.action(nearest, 4);
}

class HandkerchiefEnvironmentTest : public testing::SimulatedRobotSuite<10> {
 protected:
  static std::string logs() { return robot_->logs(); }

};

TEST_F(HandkerchiefEnvironmentTest, ResetThenStepsMoveTheClothAndEachObservationIsOfItsOwnImage) {
  common::DdsNode node("environment-test", robot_->domain());
  learner_service::HandkerchiefEnvironment env(node, {});
  ASSERT_EQ(env.action_count(), 60);
  ASSERT_NO_THROW(env.reset(7)) << logs();
  EXPECT_EQ(env.last_result().actions_done(), 3u) << env.last_result().reason();
  ASSERT_TRUE(env.scene().candidates.cloth_found());
  const auto first_stamp = env.scene().stamp_ns();
  const learner::Observation before = env.observation();
  EXPECT_GT(env.scene().image.width(), 84u);
  // The observation is the scene's own image, resized.
  const cv::Mat rgb = perception::rgb8_view(env.scene().image);
  EXPECT_EQ(std::memcmp(learner::observation_from_image(rgb).data, before.data(), learner::kObservationBytes), 0);
  EXPECT_GE(env.evaluation_reward(), 0.0);
  EXPECT_LE(env.evaluation_reward(), 1.0);

  const learner::StepResult r = env.step(reachable_action(env));
  ASSERT_FALSE(r.aborted) << r.abort_reason << logs();
  EXPECT_TRUE(env.last_result().success()) << env.last_result().reason();
  EXPECT_GT(env.scene().stamp_ns(), first_stamp);
  EXPECT_NE(std::memcmp(env.observation().data(), before.data(), learner::kObservationBytes), 0)
      << "the cloth did not move in the image";
}

TEST_F(HandkerchiefEnvironmentTest, AStepWhoseResultIsLateIsAbortedAndTheNextStepWorks) {
  common::DdsNode node("environment-test", robot_->domain());
  learner_service::HandkerchiefSettings settings;
  learner_service::HandkerchiefEnvironment env(node, settings);
  ASSERT_NO_THROW(env.reset(11)) << logs();

  learner_service::HandkerchiefSettings hurried = settings;
  hurried.step_timeout = 50ms;  // a pick-and-drop takes seconds of robot time
  learner_service::HandkerchiefEnvironment late(node, hurried);
  ASSERT_NO_THROW(late.reset(12));
  const learner::StepResult r = late.step(reachable_action(late));
  EXPECT_TRUE(r.aborted);
  EXPECT_NE(r.abort_reason.find("no result for request"), std::string::npos) << r.abort_reason;

  // The skill the late step asked for still runs; the next request waits its turn and answers.
  const learner::StepResult next = env.step(reachable_action(env));
  EXPECT_FALSE(next.aborted) << next.abort_reason << logs();
}

TEST(HandkerchiefEnvironmentAlone, ResetWithoutTheServicesSaysWhatToStart) {
  common::DdsNode node("environment-test", testing::test_domain(11));
  learner_service::HandkerchiefSettings settings;
  settings.reset_timeout = 1500ms;
  learner_service::HandkerchiefEnvironment env(node, settings);
  try {
    env.reset(1);
    FAIL() << "reset without nuno-skills returned";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nuno-skills does not serve"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace nuno
