// The learner's folding Environment over DDS against running services: nuno-hal (simulation,
// fast clock), nuno-perception and nuno-skills as separate processes on a private domain.
// reset() lays the shirt out (here through rt/<robot>/sim/control, as nuno sim reset does);
// step() folds along one of the six lines; is_goal() and evaluation_reward() are the
// simulation's ground truth.

#include <chrono>
#include <cstring>
#include <functional>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "nuno/common/latest.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/learner/dataset.hpp"
#include "nuno/learner_service/folding_environment.hpp"
#include "nuno_msgs/msg/SimControlPubSubTypes.h"
#include "simulated_robot_suite.hpp"

namespace nuno {
namespace {

using namespace std::chrono_literals;
namespace topics = common::topics;

class FoldingEnvironmentTest : public testing::SimulatedRobotSuite<23> {
 protected:
  static std::string logs() { return robot_->logs(); }

  /// What nuno sim reset does: the scene asked for, then the ground truth showing it at rest.
  static std::function<void(std::uint64_t)> lay_out(common::DdsNode& node, const std::string& garment) {
    return [&node, garment](std::uint64_t seed) {
      common::Writer<nuno_msgs::msg::SimControl, nuno_msgs::msg::SimControlPubSubType> control(
          node, topics::sim_control("nextage"), topics::kCommand);
      common::Latest<nuno_msgs::msg::ClothState, nuno_msgs::msg::ClothStatePubSubType> truth(
          node, topics::sim_cloth_state("nextage"), topics::kLatest);
      const auto until = [](const std::function<bool()>& done, std::chrono::seconds timeout) {
        for (auto end = std::chrono::steady_clock::now() + timeout; !done();) {
          if (std::chrono::steady_clock::now() > end) return false;
          std::this_thread::sleep_for(10ms);
        }
        return true;
      };
      ASSERT_TRUE(until([&] { return control.matched_readers() > 0 && truth.get().has_value(); }, 20s));
      const std::uint32_t before = truth.get()->scene_resets();
      nuno_msgs::msg::SimControl reset;
      reset.command(nuno_msgs::msg::SimControl_Constants::RESET_SCENE);
      reset.scene(garment);
      reset.seed(static_cast<std::uint32_t>(seed));
      ASSERT_TRUE(control.write(reset));
      ASSERT_TRUE(until([&] { return truth.get()->scene_resets() > before && truth.get()->settled(); }, 60s));
    };
  }
};

TEST_F(FoldingEnvironmentTest, ResetLaysTheShirtOutWithSixLinesAndItIsNotTheGoal) {
  common::DdsNode node("folding-environment-test", robot_->domain());
  learner_service::FoldingEnvironment env(node, {.garment = "shirt", .lay_out = lay_out(node, "shirt")});
  EXPECT_EQ(env.action_count(), 6);
  ASSERT_NO_THROW(env.reset(0)) << logs();
  ASSERT_TRUE(env.scene().fold_lines.has_value());
  const auto& lines = *env.scene().fold_lines;
  ASSERT_TRUE(lines.garment_found());
  ASSERT_EQ(lines.lines().size(), 6u);
  for (const auto& line : lines.lines()) EXPECT_TRUE(line.valid()) << line.name();
  // The observation is the scene's own image, resized.
  const cv::Mat rgb = perception::rgb8_view(env.scene().image);
  EXPECT_EQ(std::memcmp(learner::observation_from_image(rgb).data, env.observation().data(), learner::kObservationBytes), 0);
  ASSERT_TRUE(env.truth().has_value());
  EXPECT_EQ(env.truth()->scene(), "shirt");
  EXPECT_FALSE(env.is_goal());
  EXPECT_NEAR(env.evaluation_reward(), 0.24, 0.05);  // the spread shirt against its folded goal
}

TEST_F(FoldingEnvironmentTest, TheGoalSequenceFoldsTheShirtStepByStep) {
  common::DdsNode node("folding-environment-test", robot_->domain());
  learner_service::FoldingEnvironment env(node, {.garment = "shirt", .lay_out = lay_out(node, "shirt")});
  ASSERT_NO_THROW(env.reset(1)) << logs();
  const auto goal = learner_service::goal_fold_sequence("shirt");
  ASSERT_EQ(goal.size(), 3u);
  ASSERT_EQ(learner_service::folding_steps("shirt"), 3);
  ASSERT_EQ(learner_service::folding_steps("shorts"), 2);
  double iou = env.evaluation_reward();
  for (std::size_t k = 0; k < goal.size(); ++k) {
    SCOPED_TRACE("fold " + std::to_string(k));
    const auto before = env.scene().stamp_ns();
    const learner::StepResult r = env.step(goal[k]);
    ASSERT_FALSE(r.aborted) << r.abort_reason << logs();
    EXPECT_TRUE(env.last_result().success()) << env.last_result().reason();
    EXPECT_GT(env.scene().stamp_ns(), before);
    ASSERT_TRUE(env.truth().has_value());
    // The side folds land within the success rule; the third varies from run to run (fold_test).
    if (k < 2) {
      EXPECT_LT(env.truth()->fold_distances_m()[k], 0.04f);
    }
    EXPECT_GT(env.evaluation_reward(), iou - 0.05) << "the silhouette moved away from the goal";
    iou = env.evaluation_reward();
  }
  EXPECT_GT(iou, 0.6);
  EXPECT_EQ(env.is_goal(), env.truth()->folded());
}

TEST_F(FoldingEnvironmentTest, AnUnknownGarmentIsRefusedWithTheNames) {
  common::DdsNode node("folding-environment-test", robot_->domain());
  try {
    learner_service::FoldingSettings settings;
    settings.garment = "socks";
    learner_service::FoldingEnvironment env(node, settings);
    FAIL() << "socks accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'socks' is not shirt or shorts"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace nuno
