#include "nuno/learner_service/folding_environment.hpp"

#include <stdexcept>
#include <thread>

#include "nuno/common/time.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/perception/fold_lines.hpp"
#include "scene_observation.hpp"

namespace nuno::learner_service {
namespace {

constexpr std::array<int, 3> kShirtGoal{0, 2, 4};  // left-side, right-side, bottom-half
constexpr std::array<int, 2> kShortsGoal{1, 4};    // centre, bottom-half

std::int64_t stamp_ns_of(const builtin_interfaces::msg::Time& t) { return perception::stamp_ns(t); }

}  // namespace

std::span<const int> goal_fold_sequence(const std::string& garment) {
  if (garment == "shirt") return kShirtGoal;
  if (garment == "shorts") return kShortsGoal;
  return {};
}

FoldingEnvironment::FoldingEnvironment(common::DdsNode& node, FoldingSettings settings, common::ShutdownSignal* shutdown)
    : settings_(std::move(settings)),
      shutdown_(shutdown),
      skills_(node, settings_.robot, shutdown),
      scenes_(node, settings_.robot, settings_.camera, shutdown, /*fold_lines=*/true) {
  if (goal_fold_sequence(settings_.garment).empty())
    throw std::invalid_argument("FoldingEnvironment: garment '" + settings_.garment + "' is not shirt or shorts");
  if (settings_.ground_truth) truths_.emplace(node, common::topics::sim_cloth_state(settings_.robot), common::topics::kLatest);
}

const perception::PerceivedScene& FoldingEnvironment::scene() const {
  if (!scene_) throw std::logic_error("FoldingEnvironment::scene before reset(): call reset(seed) first");
  return *scene_;
}

int FoldingEnvironment::do_action_count() const { return perception::kFoldLineCount; }

std::optional<std::string> FoldingEnvironment::take_scene_after(std::int64_t after_ns) {
  auto scene = scenes_.wait_for_scene(after_ns, settings_.scene_timeout);
  const double wait_s = settings_.scene_timeout.count() / 1000.0;
  if (!scene) {
    if (shutdown_ && shutdown_->received()) return "interrupted";
    if (scenes_.fold_lines_seen() == 0)
      return "no FoldLines on " + scenes_.fold_lines_topic() + " within " + std::to_string(wait_s) +
             " s (fix: start nuno-perception)";
    return "no image stamped after the fold with its GraspCandidates and FoldLines within " + std::to_string(wait_s) +
           " s (fix: check that nuno-hal's camera publishes on " + scenes_.image_topic() + ")";
  }
  if (const auto problem = detail::observe(*scene, observation_)) return problem;
  scene_ = std::move(scene);
  if (truths_) {
    // The ground truth of this scene: the garment at rest, stamped no earlier than the image
    // (both on the robot's clock).
    const std::int64_t image_ns = scene_->stamp_ns();
    const auto deadline = std::chrono::steady_clock::now() + settings_.truth_timeout;
    for (;;) {
      const auto t = truths_->get();
      if (t && t->settled() && stamp_ns_of(t->header().stamp()) >= image_ns) {
        truth_ = t;
        break;
      }
      if (std::chrono::steady_clock::now() > deadline)
        return "no settled " + common::topics::sim_cloth_state(settings_.robot) + " after the image within " +
               std::to_string(settings_.truth_timeout.count() / 1000.0) +
               " s (fix: the ground truth is the simulation's; on the real robot set ground_truth off)";
      if (shutdown_ && shutdown_->received()) return "interrupted";
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  return std::nullopt;
}

namespace {
double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

void FoldingEnvironment::do_reset(std::uint64_t seed) {
  const auto started = std::chrono::steady_clock::now();
  struct Count {  // the reset's wall time, however it ends
    EnvironmentTiming& t;
    std::chrono::steady_clock::time_point started;
    ~Count() {
      t.reset_s += seconds_since(started);
      ++t.resets;
    }
  } count{timing_, started};
  if (settings_.lay_out) settings_.lay_out(seed);
  // The scene as laid out: the first image taken after it.
  if (const auto error = take_scene_after(scenes_.newest_image_stamp_ns())) throw std::runtime_error("episode start: " + *error);
  if (!scene_->fold_lines || !scene_->fold_lines->garment_found())
    throw std::runtime_error("episode start: no garment in the head camera's view; spread the " + settings_.garment +
                             " on the table in front of the robot");
  last_result_ = {};
}

learner::StepResult FoldingEnvironment::do_step(int action) {
  const auto& lines = *scene_->fold_lines;
  if (!lines.garment_found() || lines.lines().size() != static_cast<std::size_t>(perception::kFoldLineCount))
    return {.aborted = true,
            .abort_reason = "the image holds " + std::to_string(lines.lines().size()) + " fold lines (garment " +
                            (lines.garment_found() ? "found" : "not in view") + "), not the 6 the actions need"};
  const auto& line = lines.lines()[static_cast<std::size_t>(action)];
  if (!line.valid()) {
    // Nothing to fold there: the robot does not move, and the step is the scene as it is.
    ++missed_lines_;
    last_result_ = {};
    last_result_.success(false);
    last_result_.reason("fold line " + line.name() +
                        " misses the garment or finds no cloth to grasp on its moving side; the robot did not move");
    ++timing_.steps;
    const auto started = std::chrono::steady_clock::now();
    const auto error = take_scene_after(scenes_.newest_image_stamp_ns());
    timing_.step_scene_s += seconds_since(started);
    if (error) return {.aborted = true, .abort_reason = "after fold line " + line.name() + ": " + *error};
    return {};
  }
  auto started = std::chrono::steady_clock::now();
  const skills::SkillCall call = skills_.call(skills::fold_request(line), settings_.step_timeout);
  timing_.step_skill_s += seconds_since(started);
  ++timing_.steps;
  if (!call.answered) return {.aborted = true, .abort_reason = "fold " + line.name() + ": " + call.error};
  timing_.step_planning_s += call.result.planning_s();
  last_result_ = call.result;
  started = std::chrono::steady_clock::now();
  const auto error = take_scene_after(stamp_ns_of(call.result.header().stamp()));
  timing_.step_scene_s += seconds_since(started);
  if (error) return {.aborted = true, .abort_reason = "after fold " + line.name() + ": " + *error};
  return {};
}

bool FoldingEnvironment::do_is_goal() const { return truth_ && truth_->folded(); }

double FoldingEnvironment::do_evaluation_reward() const { return truth_ ? truth_->goal_silhouette_iou() : 0.0; }

}  // namespace nuno::learner_service
