// nuno sim reset|state: scene control and ground truth of a simulated robot
// (rt/<robot>/sim/...). A real robot has no such topics: these commands then say so.

#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "sim_reset.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/hal/simulation_control.hpp"
#include "nuno_msgs/msg/ClothStatePubSubTypes.h"
#include "nuno_msgs/msg/SimControlPubSubTypes.h"

namespace nuno::cli {
namespace {

using ClothStateReader = common::Reader<nuno_msgs::msg::ClothState, nuno_msgs::msg::ClothStatePubSubType>;
using SimControlWriter = common::Writer<nuno_msgs::msg::SimControl, nuno_msgs::msg::SimControlPubSubType>;
using Clock = std::chrono::steady_clock;

struct SimOptions {
  SimReset reset;
  bool no_wait = false;
};

/// The latest ClothState, and a way to wait for one that satisfies a condition.
class ClothStateWatch {
 public:
  ClothStateWatch(common::DdsNode& node, const std::string& robot)
      : reader_(node, common::topics::sim_cloth_state(robot), common::topics::kLatest,
                [this](const nuno_msgs::msg::ClothState& msg) {
                  std::lock_guard lock(mutex_);
                  latest_ = msg;
                }) {}

  /// Waits until the latest state satisfies `done`, Ctrl-C or the deadline; the state or nullopt.
  template <typename Predicate>
  std::optional<nuno_msgs::msg::ClothState> wait(Predicate done, Clock::time_point deadline,
                                                 common::ShutdownSignal* shutdown) {
    while (true) {
      {
        std::lock_guard lock(mutex_);
        if (latest_ && done(*latest_)) return latest_;
      }
      if (Clock::now() >= deadline) return std::nullopt;
      // Signals are blocked in every thread: Ctrl-C is seen only by waiting for it.
      if (shutdown ? shutdown->wait(std::chrono::milliseconds(20))
                   : (std::this_thread::sleep_for(std::chrono::milliseconds(20)), false))
        return std::nullopt;
    }
  }

 private:
  std::mutex mutex_;
  std::optional<nuno_msgs::msg::ClothState> latest_;
  ClothStateReader reader_;  // last: its callback uses the members above
};

void print_state(const nuno_msgs::msg::ClothState& s) {
  std::printf("scene: %s (resets: %u, refused or failed: %u), t=%d.%03u s\n", s.scene().c_str(), s.scene_resets(),
              s.scene_reset_failures(), s.header().stamp().sec(), s.header().stamp().nanosec() / 1000000);
  std::printf("red share of cloth: %.3f   red share of image: %.3f   front-up share: %.3f\n", s.red_share_of_cloth(),
              s.red_share_of_image(), s.front_up_share());
  std::printf("covered area: %.4f m^2   max speed: %.4f m/s   %s%s\n", s.covered_area_m2(), s.max_speed_mps(),
              s.settled() ? "settled" : "moving", s.grasped() ? ", grasped" : "");
  if (s.fallen_cloth_put_back() > 0)
    std::printf("fell off the table and was put back: %u times\n", s.fallen_cloth_put_back());
  if (!s.fold_names().empty()) {
    // A garment: how far each goal fold is made (docs/folding-task.md).
    std::printf("goal folds (mirror distance, m):");
    for (std::size_t k = 0; k < s.fold_names().size() && k < s.fold_distances_m().size(); ++k)
      std::printf(" %s %.3f", s.fold_names()[k].c_str(), s.fold_distances_m()[k]);
    std::printf("\ngoal silhouette IoU: %.3f   %s\n", s.goal_silhouette_iou(), s.folded() ? "FOLDED" : "not folded");
  }
}

std::string no_sim_message(const Context& context, double timeout_s) {
  char text[256];
  std::snprintf(text, sizeof text,
                "no %s within %.1f s (fix: start nuno-hal with driver = sim and sim_state_rate_hz > 0 on domain %u; a real "
                "robot has no sim topics)",
                common::topics::sim_cloth_state(context.robot).c_str(), timeout_s, context.domain_id);
  return text;
}

}  // namespace

SimResetOutcome reset_sim_scene(Context& context, const SimReset& reset) {
  namespace SC = nuno_msgs::msg::SimControl_Constants;
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<long>(reset.timeout_s * 1000));
  common::DdsNode node("nuno-cli", context.domain_id);
  ClothStateWatch watch(node, context.robot);
  SimControlWriter writer(node, common::topics::sim_control(context.robot), common::topics::kCommand);

  // The reset counter before ours tells when ours has been done.
  const auto before = watch.wait([](const auto&) { return true; }, deadline, context.shutdown);
  if (!before) return {.state = std::nullopt, .error = no_sim_message(context, reset.timeout_s)};
  while (writer.matched_readers() == 0 && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  nuno_msgs::msg::SimControl command;
  command.command(SC::RESET_SCENE);
  command.scene(reset.scene);
  command.seed(reset.seed);
  command.count(reset.count);
  if (writer.matched_readers() == 0 || !writer.write(command))
    return {.state = std::nullopt,
            .error = "nuno-hal does not read " + writer.topic_name() + " (fix: is its driver the simulation?)"};
  const std::uint32_t resets_before = before->scene_resets();
  const std::uint32_t failures_before = before->scene_reset_failures();
  const auto refused = [&](const nuno_msgs::msg::ClothState& s) { return s.scene_reset_failures() > failures_before; };
  const auto done = [&](const nuno_msgs::msg::ClothState& s) {
    return s.scene_resets() > resets_before && s.scene() == reset.scene;
  };
  const auto answered = watch.wait([&](const auto& s) { return refused(s) || done(s); }, deadline, context.shutdown);
  if (answered && refused(*answered)) return {.state = std::nullopt, .error = answered->scene_reset_error()};
  const auto after = answered && reset.wait_settled
                         ? watch.wait([&](const auto& s) { return done(s) && s.settled(); }, deadline, context.shutdown)
                         : answered;
  if (!after) {
    if (context.shutdown && context.shutdown->received()) return {.state = std::nullopt, .error = "interrupted"};
    char text[320];
    std::snprintf(text, sizeof text, "the reset to '%s' was not reported %s within %.1f s (fix: check nuno-hal's log)",
                  reset.scene.c_str(), answered ? "settled" : "done", reset.timeout_s);
    return {.state = std::nullopt, .error = text};
  }
  return {.state = after, .error = ""};
}

namespace {

void run_reset(Context& context, const SimOptions& options) {
  if (options.reset.scene == "crumpled" && options.reset.count > 0)
    std::fprintf(stderr, "nuno sim reset: crumpling with %u random pick-and-drops (about %u s)...\n",
                 options.reset.count, options.reset.count);
  SimReset reset = options.reset;
  reset.wait_settled = !options.no_wait;
  const SimResetOutcome outcome = reset_sim_scene(context, reset);
  if (!outcome.state) {
    std::fprintf(stderr, "nuno sim reset: %s%s\n", outcome.error.c_str(),
                 reset.scene == "crumpled" ? "; a crumple takes about a second per action: --timeout" : "");
    context.exit_code = 1;
    return;
  }
  print_state(*outcome.state);
}

void run_state(Context& context, const SimOptions& options) {
  const double timeout_s = options.reset.timeout_s;
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<long>(timeout_s * 1000));
  common::DdsNode node("nuno-cli", context.domain_id);
  ClothStateWatch watch(node, context.robot);
  const auto state = watch.wait([](const auto&) { return true; }, deadline, context.shutdown);
  if (!state) {
    std::fprintf(stderr, "nuno sim state: %s\n", no_sim_message(context, timeout_s).c_str());
    context.exit_code = 1;
    return;
  }
  print_state(*state);
}

}  // namespace

void add_sim_commands(CLI::App& app, Context& context) {
  auto options = std::make_shared<SimOptions>();
  auto* sim = app.add_subcommand("sim", "scene control and ground truth of the simulation (rt/<robot>/sim/...)");
  sim->require_subcommand(1);
  sim->fallthrough();

  auto* reset = sim->add_subcommand(
      "reset", "reset the robot and lay the cloth out: nuno sim reset --scene crumpled --seed 7 --count 3");
  reset->add_option("--scene", options->reset.scene,
                    "flat-green (back up), flat-red (front up), crumpled, or a garment spread out: shirt, shorts")
      ->check(CLI::IsMember(std::vector<std::string>(hal::kSceneNames.begin(), hal::kSceneNames.end())))
      ->capture_default_str();
  reset->add_option("--seed", options->reset.seed,
                    "crumpled: seed of the pick-and-drops; shirt, shorts: 0 straight, others turned and shifted a little")
      ->capture_default_str();
  reset->add_option("--count", options->reset.count, "crumpled: random pick-and-drops from flat green-up")
      ->check(CLI::Range(0, hal::SceneReset::kMaxCrumpleActions))
      ->capture_default_str();
  reset
      ->add_option("--timeout", options->reset.timeout_s,
                   "seconds to wait for the reset to be done and the cloth to settle (a crumple: about 1 s per action)")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  reset->add_flag("--no-wait", options->no_wait, "return once the reset is done, without waiting for the cloth to settle");
  reset->callback([&context, options] { run_reset(context, *options); });

  auto* state = sim->add_subcommand("state", "print the cloth's ground truth: red shares, covered area, motion");
  state->add_option("--timeout", options->reset.timeout_s, "seconds to wait for a cloth state")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  state->callback([&context, options] { run_state(context, *options); });
}

}  // namespace nuno::cli
