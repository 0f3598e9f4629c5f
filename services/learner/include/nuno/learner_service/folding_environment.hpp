#pragma once
// The paper's folding task over DDS (docs/folding-task.md): the learner's Environment on the
// robot's topics, like HandkerchiefEnvironment, with the six fold lines as its actions.
//
//   observation  the head camera's image after the garment settled, as 84 x 84 RGB
//   actions      6 = the fold lines of the FoldLines nuno-perception made from that very
//                image (paired by stamp), in its order: left-side, centre, right-side,
//                bottom-quarter, bottom-half, top-quarter
//   step(a)      SkillRequest FOLD with line a's grasps and put-downs -> SkillResult -> the
//                first image stamped after the result, with its candidates and fold lines.
//                A line that misses the garment (FoldLine.valid false) moves nothing and is
//                an ordinary step: the next image shows the garment as it was
//   reset(seed)  the settings' lay_out(seed) (the paper: "spread by a human"; on the
//                simulation, nuno sim reset --scene shirt|shorts --seed), then the next image
//   is_goal      the simulation's ground truth, ClothState.folded (labels, metrics and
//                evaluation only; never a reward); false without ground truth
//   evaluation   ClothState.goal_silhouette_iou; 0 without ground truth

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "nuno/common/dds.hpp"
#include "nuno/common/latest.hpp"
#include "nuno/common/signals.hpp"
#include "nuno/learner/environment.hpp"
#include "nuno/learner_service/environment_timing.hpp"
#include "nuno/perception/scene_watch.hpp"
#include "nuno/skills/skill_client.hpp"
#include "nuno_msgs/msg/ClothStatePubSubTypes.h"

namespace nuno::learner_service {

/// The folding task's garments and their goal sequences, as fold-line indices (docs/folding-task.md).
inline constexpr std::array<const char*, 2> kFoldingGarments{"shirt", "shorts"};
/// The goal's folds in the demonstrated order: shirt left-side, right-side, bottom-half;
/// shorts centre, bottom-half. Empty for any other name.
std::span<const int> goal_fold_sequence(const std::string& garment);
/// The paper's T: one step per goal fold (shirt 3, shorts 2); 0 for any other name.
inline int folding_steps(const std::string& garment) { return static_cast<int>(goal_fold_sequence(garment).size()); }

struct FoldingSettings {
  std::string robot = "nextage";
  std::string camera = "head_camera";
  std::string garment = "shirt";  // which goal sequence, and for messages
  /// Lays the garment out for an episode from `seed`. Empty: an episode starts from the scene
  /// as it is (spread by someone else).
  std::function<void(std::uint64_t seed)> lay_out;
  /// Read rt/<robot>/sim/cloth_state for is_goal() and evaluation_reward(): a simulation's
  /// ground truth, for labels, metrics and evaluation. false on the real robot.
  bool ground_truth = true;
  std::chrono::milliseconds step_timeout{120000};  // one fold, request to result
  std::chrono::milliseconds scene_timeout{10000};  // after a result: its image, candidates and fold lines
  std::chrono::milliseconds truth_timeout{10000};  // after an image: the ground truth of a garment at rest
};

class FoldingEnvironment final : public learner::Environment {
 public:
  FoldingEnvironment(common::DdsNode& node, FoldingSettings settings, common::ShutdownSignal* shutdown = nullptr);

  const FoldingSettings& settings() const { return settings_; }
  /// The image, candidates and fold lines the current observation was made from (after reset()).
  const perception::PerceivedScene& scene() const;
  /// The ground truth of the current scene (ground_truth only; nullopt before reset()).
  const std::optional<nuno_msgs::msg::ClothState>& truth() const { return truth_; }
  /// The last SkillResult (of the last step; failed with the reason for a line that missed).
  const nuno_msgs::msg::SkillResult& last_result() const { return last_result_; }
  /// Steps whose line missed the garment (nothing moved), since construction.
  int missed_lines() const { return missed_lines_; }
  const EnvironmentTiming& timing() const { return timing_; }

 private:
  int do_action_count() const override;
  void do_reset(std::uint64_t seed) override;
  learner::StepResult do_step(int action) override;
  const learner::Observation& do_observation() const override { return observation_; }
  bool do_is_goal() const override;
  double do_evaluation_reward() const override;
  bool do_steps_concurrently() const override { return true; }

  /// Waits for the scene (and its ground truth) stamped after `after_ns`; the reason when it did not come.
  std::optional<std::string> take_scene_after(std::int64_t after_ns);

  FoldingSettings settings_;
  common::ShutdownSignal* shutdown_;
  skills::SkillClient skills_;
  perception::SceneWatch scenes_;
  std::optional<common::Latest<nuno_msgs::msg::ClothState, nuno_msgs::msg::ClothStatePubSubType>> truths_;
  std::optional<perception::PerceivedScene> scene_;
  std::optional<nuno_msgs::msg::ClothState> truth_;
  nuno_msgs::msg::SkillResult last_result_;
  learner::Observation observation_{};
  int missed_lines_ = 0;
  EnvironmentTiming timing_;
};

}  // namespace nuno::learner_service
