#include "nuno/learner_service/handkerchief_environment.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "scene_observation.hpp"

namespace nuno::learner_service {

HandkerchiefEnvironment::HandkerchiefEnvironment(common::DdsNode& node, HandkerchiefSettings settings,
                                                 common::ShutdownSignal* shutdown)
    : settings_(std::move(settings)),
      shutdown_(shutdown),
      skills_(node, settings_.robot, shutdown),
      scenes_(node, settings_.robot, settings_.camera, shutdown) {}

const perception::PerceivedScene& HandkerchiefEnvironment::scene() const {
  if (!scene_) throw std::logic_error("HandkerchiefEnvironment::scene before reset(): call reset(seed) first");
  return *scene_;
}

std::optional<std::string> HandkerchiefEnvironment::take_scene_after(const nuno_msgs::msg::SkillResult& result) {
  auto scene = scenes_.wait_for_scene(perception::stamp_ns(result.header().stamp()), settings_.scene_timeout);
  const double wait_s = settings_.scene_timeout.count() / 1000.0;
  if (!scene) {
    if (shutdown_ && shutdown_->received()) return "interrupted";
    if (scenes_.candidates_seen() == 0)
      return "no GraspCandidates on " + scenes_.candidates_topic() + " within " + std::to_string(wait_s) +
             " s (fix: start nuno-perception)";
    return "no image stamped after the skill's end with its GraspCandidates within " + std::to_string(wait_s) +
           " s (fix: check that nuno-hal's camera publishes on " + scenes_.image_topic() + ")";
  }
  if (const auto problem = detail::observe(*scene, observation_)) return problem;
  scene_ = std::move(scene);
  return std::nullopt;
}

void HandkerchiefEnvironment::do_reset(std::uint64_t seed) {
  if (settings_.reset_pick_places == 0) {
    // The scene as someone else left it: the first image taken after this call.
    const std::int64_t newest_ns = scenes_.newest_image_stamp_ns();
    last_result_ = {};
    last_result_.header().stamp().sec(static_cast<std::int32_t>(newest_ns / 1000000000));
    last_result_.header().stamp().nanosec(static_cast<std::uint32_t>(newest_ns % 1000000000));
    if (const auto error = take_scene_after(last_result_)) throw std::runtime_error("episode start: " + *error);
    if (!scene_->candidates.cloth_found())
      throw std::runtime_error("episode start: the cloth is not in the head camera's view; put it on the table");
    return;
  }
  const auto started = std::chrono::steady_clock::now();
  struct Count {  // the reset's wall time, however it ends
    EnvironmentTiming& t;
    std::chrono::steady_clock::time_point started;
    ~Count() {
      t.reset_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      ++t.resets;
    }
  } count{timing_, started};
  nuno_msgs::msg::SkillRequest request;
  request.skill(nuno_msgs::msg::SkillRequest_Constants::RANDOM_PICK_PLACE);
  request.arm(nuno_msgs::msg::SkillRequest_Constants::ARM_AUTO);
  request.count(settings_.reset_pick_places);
  request.seed(static_cast<std::uint32_t>(seed ^ (seed >> 32)));
  for (int attempt = 0;; ++attempt) {
    const skills::SkillCall call = skills_.call(request, settings_.reset_timeout);
    if (!call.answered) throw std::runtime_error("episode reset: " + call.error);
    // A reset that did fewer pick-and-drops still leaves a scene to start from; one that
    // did none on a cloth that is not in view cannot.
    last_result_ = call.result;
    if (const auto error = take_scene_after(call.result)) throw std::runtime_error("episode reset: " + *error);
    if (scene_->candidates.cloth_found()) return;
    // The last step threw it off the table: wait for it to be put back (by a person; the
    // simulation does it once the cloth has come to rest), then reset once more.
    if (attempt == 0 && wait_for_cloth_in_view()) continue;
    throw std::runtime_error("episode reset: the cloth is not in the head camera's view" +
                             (call.result.reason().empty() ? std::string() : " (" + call.result.reason() + ")") +
                             " and did not come back within " +
                             std::to_string(settings_.cloth_return_timeout.count() / 1000) +
                             " s; put it back on the table in front of the robot, then start again");
  }
}

bool HandkerchiefEnvironment::wait_for_cloth_in_view() {
  const auto deadline = std::chrono::steady_clock::now() + settings_.cloth_return_timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (shutdown_ && shutdown_->received()) return false;
    const auto scene = scenes_.wait_for_scene(scenes_.newest_image_stamp_ns(), std::chrono::milliseconds(1000));
    if (scene && scene->candidates.cloth_found()) return true;
  }
  return false;
}

learner::StepResult HandkerchiefEnvironment::do_step(int action) {
  const auto& c = scene_->candidates;
  const auto& a = settings_.actions;
  if (!c.cloth_found() || static_cast<int>(c.picks().size()) != a.pick_count ||
      static_cast<int>(c.drops().size()) != a.drop_count) {
    return {.aborted = true,
            .abort_reason = "the image holds " + std::to_string(c.picks().size()) + " picks and " +
                            std::to_string(c.drops().size()) + " drops (cloth " +
                            (c.cloth_found() ? "found" : "not in view") + "), not the " + std::to_string(a.pick_count) +
                            " x " + std::to_string(a.drop_count) + " the actions need"};
  }
  nuno_msgs::msg::SkillRequest request;
  request.skill(nuno_msgs::msg::SkillRequest_Constants::PICK_PLACE);
  request.arm(nuno_msgs::msg::SkillRequest_Constants::ARM_AUTO);
  request.pick(c.picks()[static_cast<std::size_t>(a.pick_of(action))].position());
  request.drop(c.drops()[static_cast<std::size_t>(a.drop_of(action))].position());
  const auto since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  auto started = std::chrono::steady_clock::now();
  const skills::SkillCall call = skills_.call(request, settings_.step_timeout);
  timing_.step_skill_s += since(started);
  ++timing_.steps;
  if (!call.answered) return {.aborted = true, .abort_reason = "pick-and-drop " + std::to_string(action) + ": " + call.error};
  timing_.step_planning_s += call.result.planning_s();
  last_result_ = call.result;
  started = std::chrono::steady_clock::now();
  const auto error = take_scene_after(call.result);
  timing_.step_scene_s += since(started);
  if (error) {
    return {.aborted = true, .abort_reason = "after pick-and-drop " + std::to_string(action) + ": " + *error};
  }
  return {};
}

bool HandkerchiefEnvironment::do_is_goal() const {
  return scene().candidates.red_share_of_cloth() > settings_.goal_red_share_of_cloth;
}

double HandkerchiefEnvironment::do_evaluation_reward() const { return scene().candidates.red_share_of_image(); }

int scripted_handkerchief_action(const nuno_msgs::msg::GraspCandidates& c, const learner::PickDropActions& actions,
                                 int rank) {
  if (static_cast<int>(c.picks().size()) != actions.pick_count || static_cast<int>(c.drops().size()) != actions.drop_count)
    throw std::invalid_argument("scripted_handkerchief_action: the candidates do not match the action space");
  std::vector<int> by_x(static_cast<std::size_t>(actions.pick_count));
  for (int k = 0; k < actions.pick_count; ++k) by_x[static_cast<std::size_t>(k)] = k;
  std::stable_sort(by_x.begin(), by_x.end(),
                   [&](int a, int b) { return c.picks()[a].position().x() < c.picks()[b].position().x(); });
  const int pick = by_x[static_cast<std::size_t>(rank % actions.pick_count)];
  // Drops are row-major, 2 rows (near, far) x (drop_count / 2) columns.
  const int columns = actions.drop_count / 2;
  int drop = columns;
  for (int k = columns + 1; k < actions.drop_count; ++k) {
    const double y = c.picks()[pick].position().y();
    if (std::abs(c.drops()[k].position().y() - y) < std::abs(c.drops()[drop].position().y() - y)) drop = k;
  }
  return actions.action(pick, drop);
}

}  // namespace nuno::learner_service
