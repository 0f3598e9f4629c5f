// nuno teach: record demonstrations of the handkerchief task into a dataset
// (docs/datasets.md, docs/handkerchief-task.md). Each episode starts with the paper's reset
// (three random pick-and-drops); then a person types the actions (terminal mode) or the
// scripted demonstrator chooses them with a configurable error rate (the paper's imperfect
// human demonstrations, reproducibly). Every finished episode is on disk at once; Ctrl-C
// loses only the episode being recorded.

#include <poll.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "teach_window.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/latest.hpp"
#include "nuno/common/time.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/learner/dataset.hpp"
#include "nuno/learner_service/handkerchief_environment.hpp"
#include "sensor_msgs/msg/CameraInfoPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace nuno::cli {
namespace {

namespace learner = nuno::learner;
namespace topics = common::topics;
using namespace std::chrono_literals;

struct TeachOptions {
  std::string dataset;
  bool resume = false;
  int episodes = 5;
  int max_steps = 20;
  bool scripted = false;
  bool window = false;
  double error_rate = 0.3;
  std::uint32_t seed = 1;
};

learner::DatasetFrame frame_of(const perception::PerceivedScene& scene,
                               const std::optional<sensor_msgs::msg::JointState>& joints) {
  learner::DatasetFrame f;
  const auto& image = scene.image;
  f.image = perception::rgb8_view(image).clone();
  f.observation = learner::observation_from_image(f.image);
  f.stamp_s = common::to_seconds(image.header().stamp());
  if (joints) {
    f.joint_names = joints->name();
    f.joint_positions_rad.assign(joints->position().begin(), joints->position().end());
  }
  const auto point = [](const nuno_msgs::msg::GraspPoint& p) {
    return learner::DatasetPoint{p.u_px(), p.v_px(), p.position().x(), p.position().y(), p.position().z()};
  };
  for (const auto& p : scene.candidates.picks()) f.picks.push_back(point(p));
  for (const auto& p : scene.candidates.drops()) f.drops.push_back(point(p));
  f.red_share_of_cloth = scene.candidates.red_share_of_cloth();
  f.red_share_of_image = scene.candidates.red_share_of_image();
  return f;
}

/// A line from stdin, or nullopt on end of input or Ctrl-C (signals are blocked: polled).
std::optional<std::string> read_line(common::ShutdownSignal* shutdown) {
  while (true) {
    pollfd fd{STDIN_FILENO, POLLIN, 0};
    if (::poll(&fd, 1, 100) > 0) {
      std::string line;
      if (!std::getline(std::cin, line)) return std::nullopt;
      return line;
    }
    if (shutdown && shutdown->wait(0ms)) return std::nullopt;
  }
}

void print_scene(const perception::PerceivedScene& scene) {
  const auto& c = scene.candidates;
  std::printf("  red share of the cloth %.2f (goal above 0.80), of the image %.3f\n", c.red_share_of_cloth(),
              c.red_share_of_image());
  std::printf("  picks:");
  for (std::size_t k = 0; k < c.picks().size(); ++k)
    std::printf(" %zu(%.2f,%.2f)", k, c.picks()[k].position().x(), c.picks()[k].position().y());
  std::printf("\n  drops:");
  for (std::size_t k = 0; k < c.drops().size(); ++k)
    std::printf(" %zu(%.2f,%.2f)", k, c.drops()[k].position().x(), c.drops()[k].position().y());
  std::printf("\n");
}

/// Terminal mode: "P D" (pick and drop numbers), g (this frame is a goal state), e (end and
/// keep the episode), d (discard it), q (quit, keeping finished episodes).
Choice ask(const learner::PickDropActions& actions, int& action, common::ShutdownSignal* shutdown) {
  while (true) {
    std::printf("pick drop (0-%d 0-%d), g = goal, e = end episode, d = discard episode, q = quit > ",
                actions.pick_count - 1, actions.drop_count - 1);
    std::fflush(stdout);
    const auto line = read_line(shutdown);
    if (!line) return Choice::kQuit;
    if (const auto choice = parse_typed_choice(*line, actions, action)) return *choice;
    std::printf("  not understood: type a pick number and a drop number, e.g. \"3 4\", or g, e, d, q\n");
  }
}

int run_teach(Context& context, const TeachOptions& o) {
  common::DdsNode node("nuno-teach", context.domain_id);
  learner_service::HandkerchiefSettings settings;
  settings.robot = context.robot;
  learner_service::HandkerchiefEnvironment env(node, settings, context.shutdown);
  common::Latest<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType> joints(
      node, topics::joint_states(context.robot), topics::kSensorData);
  common::Latest<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType> camera(
      node, topics::camera_info(context.robot, settings.camera), topics::kLatched);

  // The dataset's camera, from camera_info (latched by nuno-hal).
  std::optional<sensor_msgs::msg::CameraInfo> info_msg;
  for (int i = 0; i < 100 && !(info_msg = camera.get()); ++i) {
    if (context.shutdown && context.shutdown->wait(50ms)) return 130;
  }
  if (!info_msg) {
    std::fprintf(stderr, "nuno teach: no %s within 5 s (fix: start nuno-hal on domain %u with the camera on)\n",
                 topics::camera_info(context.robot, settings.camera).c_str(), context.domain_id);
    return 1;
  }
  learner::DatasetInfo info;
  info.actions = settings.actions;
  info.goal_red_share_of_cloth = settings.goal_red_share_of_cloth;
  info.camera = {.width_px = static_cast<int>(info_msg->width()),
                 .height_px = static_cast<int>(info_msg->height()),
                 .frame_id = info_msg->header().frame_id(),
                 .distortion_model = info_msg->distortion_model(),
                 .d = std::vector<double>(info_msg->d().begin(), info_msg->d().end()),
                 .k = info_msg->k()};
  auto writer = o.resume ? learner::DatasetWriter::open_for_append(o.dataset, info)
                         : learner::DatasetWriter::create(o.dataset, info);
  std::mt19937_64 mistakes(o.seed);
  std::optional<TeachWindow> window;
  if (o.window && !o.scripted) window.emplace(settings.actions);
  const std::string demonstrator =
      o.scripted ? "scripted error_rate=" + std::to_string(o.error_rate) + " seed=" + std::to_string(o.seed) : "human";
  std::printf("recording %d episode(s) of at most %d steps into %s (episode %d on), demonstrator: %s\n", o.episodes,
              o.max_steps, o.dataset.c_str(), writer.next_episode_index(), demonstrator.c_str());

  // Episodes lost to the robot or the scene (not to the person's d or q): the scripted
  // demonstrator records such an episode again from a new reset, a few times.
  std::vector<std::string> lost;
  int attempt = 0;  // of the episode being recorded, from 0
  constexpr int kScriptedAttempts = 3;
  for (int e = 0; e < o.episodes; ++e) {
    const int index = writer.next_episode_index();
    const std::uint64_t reset_seed =
        o.seed * 1000ULL + static_cast<std::uint64_t>(index) + 1000000ULL * static_cast<std::uint64_t>(attempt);
    std::printf("episode %d: reset (three random pick-and-drops, seed %llu)...\n", index,
                static_cast<unsigned long long>(reset_seed));
    std::fflush(stdout);
    env.reset(reset_seed);
    // Three random pick-and-drops sometimes leave the red side up already: nothing to show.
    for (int again = 1; o.scripted && env.is_goal() && again <= 10; ++again) {
      std::printf("  the reset left the cloth red side up (%.2f); resetting again\n",
                  env.scene().candidates.red_share_of_cloth());
      env.reset(reset_seed + 100000 * static_cast<std::uint64_t>(again));
    }
    std::string lost_to;  // why the episode ended before its first action, when it did
    auto episode = writer.begin_episode(demonstrator);
    episode.add_frame(frame_of(env.scene(), joints.get()));
    bool quit = false, keep = true;
    int rank = 0;  // the scripted demonstrator's candidate: the next nearest after one that changed nothing
    for (int step = 0; step < o.max_steps; ++step) {
      int action = 0;
      if (o.scripted) {
        if (env.is_goal()) {  // the demonstrator marks the goal state and ends the episode
          if (step == 0) lost_to = "eleven resets in a row left the cloth red side up";
          episode.set_goal_label(episode.frame_count() - 1, true);
          break;
        }
        // Raw bits, not std's distributions: those differ between standard libraries.
        const bool mistake = static_cast<double>(mistakes() >> 11) * 0x1.0p-53 < o.error_rate;
        action = mistake ? static_cast<int>(mistakes() % static_cast<std::uint64_t>(settings.actions.size()))
                         : learner_service::scripted_handkerchief_action(env.scene().candidates, settings.actions, rank);
      } else {
        print_scene(env.scene());
        Choice choice = Choice::kQuit;
        if (window) {
          window->set_scene(env.scene());
          choice = ask_in_window(*window, action, context.shutdown).value_or(Choice::kQuit);
        } else {
          choice = ask(settings.actions, action, context.shutdown);
        }
        if (choice == Choice::kGoal) {
          episode.set_goal_label(episode.frame_count() - 1, true);
          std::printf("  frame %zu marked as a goal state\n", episode.frame_count() - 1);
          --step;
          continue;
        }
        if (choice == Choice::kEnd) break;
        if (choice == Choice::kDiscard) keep = false;
        if (choice == Choice::kDiscard || choice == Choice::kQuit) {
          quit = choice == Choice::kQuit;
          if (quit && episode.frame_count() < 2) keep = false;
          break;
        }
      }
      const double red_before = env.scene().candidates.red_share_of_cloth();
      const learner::StepResult r = env.step(action);
      if (r.aborted) {
        std::printf("  step %d aborted: %s; the episode ends here\n", step, r.abort_reason.c_str());
        if (step == 0) lost_to = "step 0 aborted: " + r.abort_reason;
        break;
      }
      episode.add_action(action);
      episode.add_frame(frame_of(env.scene(), joints.get()));
      rank = std::abs(env.scene().candidates.red_share_of_cloth() - red_before) < 0.02 ? rank + 1 : 0;
      std::printf("  step %d: pick %d drop %d -> red share of the cloth %.2f%s\n", step,
                  settings.actions.pick_of(action), settings.actions.drop_of(action),
                  env.scene().candidates.red_share_of_cloth(), env.last_result().success() ? "" : " (skill failed)");
      std::fflush(stdout);
      if (!env.scene().candidates.cloth_found()) {
        std::printf("  the cloth left the camera's view; the episode ends here\n");
        break;
      }
      if (context.shutdown && context.shutdown->wait(0ms)) break;
    }
    if (context.shutdown && context.shutdown->received()) {
      quit = true;
      keep = false;  // Ctrl-C: the episode being recorded is lost, the finished ones stay
    }
    if (keep && episode.frame_count() >= 2) {
      episode.commit();
      std::printf("episode %d saved: %zu steps\n", index, episode.frame_count() - 1);
      attempt = 0;
    } else {
      episode.discard();
      std::printf("episode %d discarded\n", index);
      if (!quit && !lost_to.empty()) {
        lost.push_back("episode " + std::to_string(index) + " (attempt " + std::to_string(attempt + 1) + "): " + lost_to);
        if (o.scripted && ++attempt < kScriptedAttempts) {
          std::printf("  recording episode %d again from a new reset\n", index);
          --e;
          continue;
        }
        if (o.scripted) {
          std::fprintf(stderr, "nuno teach: episode %d could not be recorded in %d attempts; stopping\n", index,
                       kScriptedAttempts);
          break;
        }
        attempt = 0;
      }
    }
    if (quit) break;
  }
  std::printf("%s: %zu episodes (nuno dataset info %s)\n", o.dataset.c_str(),
              learner::dataset_episode_indices(o.dataset).size(), o.dataset.c_str());
  if (context.shutdown && context.shutdown->received()) return 130;
  // A scripted episode recorded on a later attempt was not lost (attempt is back to 0); a
  // person's aborted one was.
  const bool short_of_episodes = o.scripted ? attempt > 0 : !lost.empty();
  if (short_of_episodes) {
    for (const auto& why : lost) std::fprintf(stderr, "nuno teach: %s\n", why.c_str());
    std::fprintf(stderr, "nuno teach: fewer episodes saved than the %d asked for (the reasons above)\n", o.episodes);
    return 1;
  }
  return 0;
}

}  // namespace

void add_teach_command(CLI::App& app, Context& context) {
  auto options = std::make_shared<TeachOptions>();
  auto* teach = app.add_subcommand(
      "teach",
      "record handkerchief demonstrations into a dataset: each episode starts with three random pick-and-drops; "
      "type the pick and drop numbers, or let the scripted demonstrator choose (--scripted)");
  teach->add_option("--dataset", options->dataset, "the dataset folder (new, or an existing one with --resume)")
      ->required();
  teach->add_flag("--resume", options->resume, "add episodes to the existing dataset");
  teach->add_flag("--window", options->window,
                  "show the image with numbered picks and drops: click a pick, then a drop; keys g (goal), e (end), "
                  "d (discard), q (quit); typed lines work as in the terminal mode too");
  teach->add_option("--episodes", options->episodes, "episodes to record")->check(CLI::PositiveNumber)->capture_default_str();
  teach->add_option("--max-steps", options->max_steps, "pick-and-drops per episode at most")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  teach->add_flag("--scripted", options->scripted,
                  "the scripted demonstrator: near edge over to the far side (the next nearest edge point after one that "
                  "changed nothing), a random action at --error-rate; it "
                  "marks the first goal state (red share of the cloth above 0.8) and ends the episode there");
  teach->add_option("--error-rate", options->error_rate, "--scripted: share of random actions (imperfect demonstrations)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  teach->add_option("--seed", options->seed, "resets (seed x 1000 + episode, + 1000000 per attempt when an episode is recorded again) and the scripted "
                    "demonstrator's mistakes")
      ->capture_default_str();
  teach->callback([&context, options] {
    try {
      context.exit_code = run_teach(context, *options);
    } catch (const std::exception& e) {
      // Ctrl-C during a reset ends the wait with an error; it is still a Ctrl-C (130), and
      // the episodes saved before stay.
      const bool interrupted = context.shutdown && context.shutdown->received();
      std::fprintf(stderr, "nuno teach: %s%s\n", e.what(), interrupted ? "; the episodes saved before it are kept" : "");
      context.exit_code = interrupted ? 130 : 1;
    }
  });
}

}  // namespace nuno::cli
