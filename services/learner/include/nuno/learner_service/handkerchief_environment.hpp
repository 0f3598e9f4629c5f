#pragma once
// The paper's handkerchief task over DDS (DESIGN.md, "Data flow of one learning step"): the
// learner's Environment implemented with the robot's topics only, so it runs the same on
// the simulation and on the real NEXTAGE. Used by nuno-learner, nuno teach and nuno eval.
//
//   observation  the head camera's image after the cloth settled, as 84 x 84 RGB
//                (learner::observation_from_image)
//   actions      60 = the 10 pick candidates x the 6 drop points of the GraspCandidates that
//                nuno-perception made from that very image (paired by stamp)
//   step(a)      SkillRequest PICK_PLACE (pick a / 6, drop a % 6) -> SkillResult -> the first
//                image stamped after the result, with its candidates
//   reset(seed)  SkillRequest RANDOM_PICK_PLACE, 3 pick-and-drops from `seed` (the paper's
//                reset on the real robot), then the next image
//   is_goal      red share of the cloth above 0.8, measured from the image by perception
//   evaluation   red share of the image (the paper's reward for evaluation)
//
// A reset that finds the cloth out of view (the last step threw it off the table) waits for
// it to be put back, by a person or by the simulation, and tries once more.
// A step whose result or next image does not come in time is aborted (StepResult::aborted,
// with the reason): the episode ends there and nothing waits forever. A skill that answered
// "failed" (no plan for that candidate: the robot did not move; or a missed grasp) is an
// ordinary step: its next image shows what the robot did.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "nuno/common/dds.hpp"
#include "nuno/common/signals.hpp"
#include "nuno/learner/dataset.hpp"
#include "nuno/learner/environment.hpp"
#include "nuno/learner_service/environment_timing.hpp"
#include "nuno/perception/scene_watch.hpp"
#include "nuno/skills/skill_client.hpp"

namespace nuno::learner_service {

struct HandkerchiefSettings {
  std::string robot = "nextage";
  std::string camera = "head_camera";
  learner::PickDropActions actions;  // must match perception's 10 picks and 6 drops
  /// The paper's three random actions; 0: reset() moves nothing and starts from the scene as
  /// it is (the first image after the call), laid out by someone else (nuno eval's --init).
  std::uint32_t reset_pick_places = 3;
  double goal_red_share_of_cloth = 0.8;  // the paper's "red area finally exceeds 80 %"
  /// One pick-and-drop, request to result (the carrying skill takes 5-8 s of robot time; on
  /// the real robot at velocity_scale 0.5 about that in wall time).
  std::chrono::milliseconds step_timeout{120000};
  /// The episode reset (reset_pick_places pick-and-drops).
  std::chrono::milliseconds reset_timeout{360000};
  /// After a result: the first image stamped after it, and perception's candidates for it.
  std::chrono::milliseconds scene_timeout{10000};
  /// A reset that finds the cloth out of view waits this long for it to be put back, then
  /// tries once more.
  std::chrono::milliseconds cloth_return_timeout{120000};
};

class HandkerchiefEnvironment final : public learner::Environment {
 public:
  HandkerchiefEnvironment(common::DdsNode& node, HandkerchiefSettings settings,
                          common::ShutdownSignal* shutdown = nullptr);

  const HandkerchiefSettings& settings() const { return settings_; }
  /// The image and candidates the current observation was made from (after reset()):
  /// what nuno teach draws and a dataset records.
  const perception::PerceivedScene& scene() const;
  /// The last SkillResult (of the reset or the last step).
  const nuno_msgs::msg::SkillResult& last_result() const { return last_result_; }
  const EnvironmentTiming& timing() const { return timing_; }

 private:
  int do_action_count() const override { return settings_.actions.size(); }
  /// Throws std::runtime_error naming what did not happen (no nuno-skills, the reset
  /// failed, no image or candidates, the cloth out of view) and the fix: an episode cannot
  /// start without a scene.
  void do_reset(std::uint64_t seed) override;
  learner::StepResult do_step(int action) override;
  const learner::Observation& do_observation() const override { return observation_; }
  bool do_is_goal() const override;
  double do_evaluation_reward() const override;
  // Its steps wait on the robot: several of these (one per domain) step at once.
  bool do_steps_concurrently() const override { return true; }

  /// Waits for the scene after the last result; the reason when it did not come.
  std::optional<std::string> take_scene_after(const nuno_msgs::msg::SkillResult& result);
  /// Whether an image shows the cloth again within settings_.cloth_return_timeout.
  bool wait_for_cloth_in_view();

  HandkerchiefSettings settings_;
  common::ShutdownSignal* shutdown_;
  skills::SkillClient skills_;
  perception::SceneWatch scenes_;
  std::optional<perception::PerceivedScene> scene_;
  nuno_msgs::msg::SkillResult last_result_;
  learner::Observation observation_{};
  EnvironmentTiming timing_;
};

/// The scripted demonstrator's choice for turning the cloth over (what the end-to-end test's
/// script does by hand): pick the candidate nearest the robot (the cloth's near edge) and
/// drop it at the far drop point (row 1) nearest to it sideways, so the near edge is
/// folded over the far one. Needs the full 10 x 6 candidates. `rank` > 0 picks the
/// rank-th nearest candidate instead (0 the nearest; modulo the pick count): what a person
/// tries when the nearest one changed nothing.
int scripted_handkerchief_action(const nuno_msgs::msg::GraspCandidates& candidates,
                                 const learner::PickDropActions& actions, int rank = 0);

}  // namespace nuno::learner_service
