// nuno teach: record demonstrations of the handkerchief or folding task into a dataset
// (docs/datasets.md, docs/handkerchief-task.md, docs/folding-task.md). A handkerchief episode
// starts with the paper's reset (three random pick-and-drops), a shirt or shorts one with the
// garment spread out by the simulation; then a person types the actions (terminal mode) or
// the scripted demonstrator chooses them with a configurable error rate (the paper's
// imperfect human demonstrations, reproducibly). Every finished episode is on disk at once;
// Ctrl-C loses only the episode being recorded.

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
#include <thread>
#include <vector>

#include "cli.hpp"
#include "teach_window.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/latest.hpp"
#include "nuno/common/time.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/learner/dataset.hpp"
#include "nuno/learner_service/folding_environment.hpp"
#include "nuno/learner_service/handkerchief_environment.hpp"
#include "nuno/perception/fold_lines.hpp"
#include "sim_reset.hpp"
#include "sensor_msgs/msg/CameraInfoPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace nuno::cli {
namespace {

namespace learner = nuno::learner;
namespace topics = common::topics;
using namespace std::chrono_literals;

struct TeachOptions {
  std::string task = "handkerchief";  // or shirt, shorts (folding)
  std::string dataset;
  bool resume = false;
  int episodes = 5;
  int max_steps = 0;  // 0: the task's, handkerchief 20, a garment its goal folds (shirt 3, shorts 2)
  bool scripted = false;
  bool window = false;
  double error_rate = 0.3;
  std::uint32_t seed = 1;
};

learner::DatasetPoint dataset_point(const nuno_msgs::msg::GraspPoint& p) {
  return learner::DatasetPoint{p.u_px(), p.v_px(), p.position().x(), p.position().y(), p.position().z()};
}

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
  for (const auto& p : scene.candidates.picks()) f.picks.push_back(dataset_point(p));
  for (const auto& p : scene.candidates.drops()) f.drops.push_back(dataset_point(p));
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

/// How the recorded episodes end up: saved, discarded by the person, or lost to the robot or
/// the scene before their first action (the scripted demonstrator records those again from a
/// new reset, kScriptedAttempts in all). Also the scripted demonstrator's mistakes. Both
/// tasks' loops keep their books here.
class EpisodeBook {
 public:
  enum class Next { kNextEpisode, kAgain, kStop };

  EpisodeBook(const TeachOptions& o, Context& context) : o_(o), context_(context), mistakes_(o.seed) {}

  /// The seed of episode `index`'s reset: seed x 1000 + index, + 1,000,000 per attempt.
  std::uint64_t reset_seed(int index) const {
    return o_.seed * 1000ULL + static_cast<std::uint64_t>(index) + 1000000ULL * static_cast<std::uint64_t>(attempt_);
  }
  /// Whether the scripted demonstrator's next action is a mistake (at --error-rate).
  bool mistake() {
    // Raw bits, not std's distributions: those differ between standard libraries.
    return static_cast<double>(mistakes_() >> 11) * 0x1.0p-53 < o_.error_rate;
  }
  /// A uniformly random one of `count` actions (a mistake's).
  int random_action(int count) { return static_cast<int>(mistakes_() % static_cast<std::uint64_t>(count)); }

  /// Commits `episode` (kept, with an action) or discards it; `lost_to` says why it ended
  /// before its first action, when it did. Ctrl-C discards the episode being recorded.
  Next finish(learner::DatasetWriter::Episode& episode, int index, bool keep, bool quit, const std::string& lost_to) {
    if (context_.shutdown && context_.shutdown->received()) {
      quit = true;
      keep = false;  // Ctrl-C: the episode being recorded is lost, the finished ones stay
    }
    if (keep && episode.frame_count() >= 2) {
      episode.commit();
      std::printf("episode %d saved: %zu steps\n", index, episode.frame_count() - 1);
      attempt_ = 0;
      return quit ? Next::kStop : Next::kNextEpisode;
    }
    episode.discard();
    std::printf("episode %d discarded\n", index);
    if (quit) return Next::kStop;
    if (lost_to.empty()) return Next::kNextEpisode;  // the person's d
    lost_.push_back("episode " + std::to_string(index) + " (attempt " + std::to_string(attempt_ + 1) + "): " + lost_to);
    if (!o_.scripted) return Next::kNextEpisode;
    if (++attempt_ < kScriptedAttempts) {
      std::printf("  recording episode %d again from a new reset\n", index);
      return Next::kAgain;
    }
    std::fprintf(stderr, "nuno teach: episode %d could not be recorded in %d attempts; stopping\n", index,
                 kScriptedAttempts);
    return Next::kStop;
  }

  /// Prints the dataset's episode count; 130 after Ctrl-C, 1 (each reason printed) when fewer
  /// episodes were saved than asked for because some were lost, else 0.
  int exit_code() const {
    std::printf("%s: %zu episodes (nuno dataset info %s)\n", o_.dataset.c_str(),
                learner::dataset_episode_indices(o_.dataset).size(), o_.dataset.c_str());
    if (context_.shutdown && context_.shutdown->received()) return 130;
    // A scripted episode recorded on a later attempt was not lost (attempt_ is back to 0); a
    // person's aborted one was.
    if (o_.scripted ? attempt_ == 0 : lost_.empty()) return 0;
    for (const auto& why : lost_) std::fprintf(stderr, "nuno teach: %s\n", why.c_str());
    std::fprintf(stderr, "nuno teach: fewer episodes saved than the %d asked for (the reasons above)\n", o_.episodes);
    return 1;
  }

 private:
  static constexpr int kScriptedAttempts = 3;
  const TeachOptions& o_;
  Context& context_;
  std::mt19937_64 mistakes_;
  std::vector<std::string> lost_;
  int attempt_ = 0;  // of the episode being recorded, from 0
};

/// What a person's choice does to the episode being recorded: g marks its last frame a goal
/// state and asks again; e ends it (kept), d discards it, q quits (keeping it if it has an
/// action); an action is taken.
enum class AfterChoice { kAct, kAskAgain, kEndEpisode };
AfterChoice apply_choice(Choice choice, learner::DatasetWriter::Episode& episode, bool& keep, bool& quit) {
  switch (choice) {
    case Choice::kAction: return AfterChoice::kAct;
    case Choice::kGoal:
      episode.set_goal_label(episode.frame_count() - 1, true);
      std::printf("  frame %zu marked as a goal state\n", episode.frame_count() - 1);
      return AfterChoice::kAskAgain;
    case Choice::kEnd: return AfterChoice::kEndEpisode;
    case Choice::kDiscard: keep = false; return AfterChoice::kEndEpisode;
    case Choice::kQuit:
      quit = true;
      if (episode.frame_count() < 2) keep = false;
      return AfterChoice::kEndEpisode;
  }
  return AfterChoice::kEndEpisode;
}

using JointStates = common::Latest<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;

std::string demonstrator_of(const TeachOptions& o) {
  return o.scripted ? "scripted error_rate=" + std::to_string(o.error_rate) + " seed=" + std::to_string(o.seed) : "human";
}

learner::DatasetWriter open_dataset(const TeachOptions& o, const learner::DatasetInfo& info) {
  return o.resume ? learner::DatasetWriter::open_for_append(o.dataset, info) : learner::DatasetWriter::create(o.dataset, info);
}

int teach_handkerchief(Context& context, const TeachOptions& o, common::DdsNode& node, const JointStates& joints,
                       const learner::DatasetCamera& camera) {
  learner_service::HandkerchiefSettings settings;
  settings.robot = context.robot;
  learner_service::HandkerchiefEnvironment env(node, settings, context.shutdown);
  learner::DatasetInfo info;
  info.actions = settings.actions;
  info.goal_red_share_of_cloth = settings.goal_red_share_of_cloth;
  info.camera = camera;
  auto writer = open_dataset(o, info);
  std::optional<TeachWindow> window;
  if (o.window && !o.scripted) window.emplace(settings.actions);
  const std::string demonstrator = demonstrator_of(o);
  std::printf("recording %d episode(s) of at most %d steps into %s (episode %d on), demonstrator: %s\n", o.episodes,
              o.max_steps, o.dataset.c_str(), writer.next_episode_index(), demonstrator.c_str());

  EpisodeBook book(o, context);
  for (int e = 0; e < o.episodes; ++e) {
    const int index = writer.next_episode_index();
    const std::uint64_t reset_seed = book.reset_seed(index);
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
        action = book.mistake() ? book.random_action(settings.actions.size())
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
        const AfterChoice after = apply_choice(choice, episode, keep, quit);
        if (after == AfterChoice::kAskAgain) {
          --step;
          continue;
        }
        if (after == AfterChoice::kEndEpisode) break;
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
    const EpisodeBook::Next next = book.finish(episode, index, keep, quit, lost_to);
    if (next == EpisodeBook::Next::kAgain) --e;
    if (next == EpisodeBook::Next::kStop) break;
  }
  return book.exit_code();
}

/// A fold-lines dataset's frame: the image, its observation, joints, and the six fold lines.
learner::DatasetFrame fold_frame_of(const perception::PerceivedScene& scene, const std::optional<sensor_msgs::msg::JointState>& joints) {
  learner::DatasetFrame f = frame_of(scene, joints);
  f.picks.clear();
  f.drops.clear();
  if (scene.fold_lines && scene.fold_lines->garment_found()) {
    for (const auto& line : scene.fold_lines->lines()) {
      learner::DatasetFoldLine l{.name = line.name(), .valid = line.valid(), .picks = {}, .drops = {}};
      for (const auto& p : line.picks()) l.picks.push_back(dataset_point(p));
      for (const auto& p : line.drops()) l.drops.push_back(dataset_point(p));
      f.fold_lines.push_back(std::move(l));
    }
  }
  return f;
}

/// "2", "right-side": a fold line's number; nullopt for anything else.
std::optional<int> parse_fold_line(const std::string& text) {
  for (int k = 0; k < perception::kFoldLineCount; ++k)
    if (text == std::to_string(k) || text == perception::kFoldLineNames[static_cast<std::size_t>(k)]) return k;
  return std::nullopt;
}

/// Terminal mode of the folding task: a fold line (number or name), g, e, d, q as for the handkerchief.
Choice ask_fold_line(int& action, common::ShutdownSignal* shutdown) {
  while (true) {
    std::printf("fold line (0-%d or its name), g = goal, e = end episode, d = discard episode, q = quit > ",
                perception::kFoldLineCount - 1);
    std::fflush(stdout);
    const auto line = read_line(shutdown);
    if (!line) return Choice::kQuit;
    std::string word = *line;
    word.erase(0, word.find_first_not_of(' '));
    word.erase(word.find_last_not_of(' ') + 1);
    if (word == "g") return Choice::kGoal;
    if (word == "e") return Choice::kEnd;
    if (word == "d") return Choice::kDiscard;
    if (word == "q") return Choice::kQuit;
    if (const auto k = parse_fold_line(word)) {
      action = *k;
      return Choice::kAction;
    }
    std::printf("  not understood: type a fold line's number or name, e.g. \"0\" or \"left-side\", or g, e, d, q\n");
  }
}

void print_fold_lines(const perception::PerceivedScene& scene) {
  std::printf("  fold lines:");
  if (scene.fold_lines)
    for (std::size_t k = 0; k < scene.fold_lines->lines().size(); ++k)
      std::printf(" %zu %s%s", k, scene.fold_lines->lines()[k].name().c_str(),
                  scene.fold_lines->lines()[k].valid() ? "" : " (misses)");
  std::printf("\n");
}

/// The simulation's truth of the garment, when there is one: "goal silhouette IoU 0.52, not folded".
std::string fold_truth_text(const learner_service::FoldingEnvironment& env) {
  if (!env.truth()) return "no ground truth";
  char text[96];
  std::snprintf(text, sizeof text, "goal silhouette IoU %.2f, %s", env.truth()->goal_silhouette_iou(),
                env.truth()->folded() ? "FOLDED" : "not folded");
  return text;
}

int teach_folding(Context& context, const TeachOptions& o, common::DdsNode& node, const JointStates& joints,
                  const learner::DatasetCamera& camera) {
  learner_service::FoldingSettings settings;
  settings.robot = context.robot;
  settings.garment = o.task;
  // The paper's "spread by a human": the simulation spreads the garment for every episode.
  settings.lay_out = [&context, &o](std::uint64_t seed) {
    const SimResetOutcome laid = reset_sim_scene(
        context, {.scene = o.task, .seed = static_cast<std::uint32_t>(seed % 4294967296ULL), .count = 0,
                  .timeout_s = 120.0, .wait_settled = true});
    if (!laid.state) throw std::runtime_error("laying the " + o.task + " out: " + laid.error);
    // Images in flight were taken before the garment settled: the episode starts from a later one.
    std::this_thread::sleep_for(200ms);
  };
  learner_service::FoldingEnvironment env(node, settings, context.shutdown);
  learner::DatasetInfo info;
  info.task = o.task;
  info.action_kind = learner::kFoldLinesKind;
  info.fold_line_count = perception::kFoldLineCount;
  info.camera = camera;
  auto writer = open_dataset(o, info);
  const auto goal = learner_service::goal_fold_sequence(o.task);
  std::string goal_names;
  for (int k : goal) goal_names += (goal_names.empty() ? "" : ", ") + std::string(perception::kFoldLineNames[static_cast<std::size_t>(k)]);
  const std::string demonstrator = demonstrator_of(o);
  std::printf("recording %d %s episode(s) of at most %d folds into %s (episode %d on), demonstrator: %s%s\n",
              o.episodes, o.task.c_str(), o.max_steps, o.dataset.c_str(), writer.next_episode_index(),
              demonstrator.c_str(), o.scripted ? (" (folds " + goal_names + ")").c_str() : "");

  EpisodeBook book(o, context);
  for (int e = 0; e < o.episodes; ++e) {
    const int index = writer.next_episode_index();
    const std::uint64_t reset_seed = book.reset_seed(index);
    std::printf("episode %d: the %s spread out (nuno sim reset --scene %s --seed %llu)...\n", index, o.task.c_str(),
                o.task.c_str(), static_cast<unsigned long long>(reset_seed % 4294967296ULL));
    std::fflush(stdout);
    env.reset(reset_seed);
    std::string lost_to;
    auto episode = writer.begin_episode(demonstrator);
    episode.add_frame(fold_frame_of(env.scene(), joints.get()));
    bool quit = false, keep = true;
    std::size_t next_goal_fold = 0;  // the scripted demonstrator's place in the goal sequence
    for (int step = 0; step < o.max_steps; ++step) {
      int action = 0;
      if (o.scripted) {
        // A mistake folds another line (the wrong one, or a right one out of order); the
        // sequence goes on from where it was.
        const int right = goal[std::min(next_goal_fold, goal.size() - 1)];
        if (book.mistake()) {
          action = (right + 1 + book.random_action(perception::kFoldLineCount - 1)) % perception::kFoldLineCount;
        } else {
          action = right;
          ++next_goal_fold;
        }
      } else {
        std::printf("  %s\n", fold_truth_text(env).c_str());
        print_fold_lines(env.scene());
        const Choice choice = ask_fold_line(action, context.shutdown);
        const AfterChoice after = apply_choice(choice, episode, keep, quit);
        if (after == AfterChoice::kAskAgain) {
          --step;
          continue;
        }
        if (after == AfterChoice::kEndEpisode) break;
      }
      const learner::StepResult r = env.step(action);
      if (r.aborted) {
        std::printf("  step %d aborted: %s; the episode ends here\n", step, r.abort_reason.c_str());
        if (step == 0) lost_to = "step 0 aborted: " + r.abort_reason;
        break;
      }
      episode.add_action(action);
      episode.add_frame(fold_frame_of(env.scene(), joints.get()));
      std::printf("  step %d: fold %s%s -> %s\n", step, perception::kFoldLineNames[static_cast<std::size_t>(action)].data(),
                  env.last_result().success() ? "" : " (failed or missed: the robot did not fold)",
                  fold_truth_text(env).c_str());
      std::fflush(stdout);
      if (!env.scene().fold_lines || !env.scene().fold_lines->garment_found()) {
        std::printf("  the garment left the camera's view; the episode ends here\n");
        break;
      }
      // The paper's operator selects the goal states; the scripted one takes the simulation's "folded".
      if (o.scripted && env.is_goal()) {
        episode.set_goal_label(episode.frame_count() - 1, true);
        break;
      }
      if (context.shutdown && context.shutdown->wait(0ms)) break;
    }
    const EpisodeBook::Next next = book.finish(episode, index, keep, quit, lost_to);
    if (next == EpisodeBook::Next::kAgain) --e;
    if (next == EpisodeBook::Next::kStop) break;
  }
  return book.exit_code();
}

int run_teach(Context& context, TeachOptions o) {
  const bool folding = o.task != "handkerchief";
  if (folding && o.window)
    throw std::invalid_argument("--window draws the handkerchief's picks and drops; for --task " + o.task +
                                " type the fold lines in the terminal (nuno perception show draws them)");
  if (o.max_steps == 0) o.max_steps = folding ? learner_service::folding_steps(o.task) : 20;
  common::DdsNode node("nuno-teach", context.domain_id);
  const std::string camera_name = learner_service::HandkerchiefSettings{}.camera;
  JointStates joints(node, topics::joint_states(context.robot), topics::kSensorData);
  common::Latest<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType> camera(
      node, topics::camera_info(context.robot, camera_name), topics::kLatched);

  // The dataset's camera, from camera_info (latched by nuno-hal).
  std::optional<sensor_msgs::msg::CameraInfo> info_msg;
  for (int i = 0; i < 100 && !(info_msg = camera.get()); ++i) {
    if (context.shutdown && context.shutdown->wait(50ms)) return 130;
  }
  if (!info_msg) {
    std::fprintf(stderr, "nuno teach: no %s within 5 s (fix: start nuno-hal on domain %u with the camera on)\n",
                 topics::camera_info(context.robot, camera_name).c_str(), context.domain_id);
    return 1;
  }
  const learner::DatasetCamera dataset_camera{.width_px = static_cast<int>(info_msg->width()),
                                              .height_px = static_cast<int>(info_msg->height()),
                                              .frame_id = info_msg->header().frame_id(),
                                              .distortion_model = info_msg->distortion_model(),
                                              .d = std::vector<double>(info_msg->d().begin(), info_msg->d().end()),
                                              .k = info_msg->k()};
  return folding ? teach_folding(context, o, node, joints, dataset_camera)
                 : teach_handkerchief(context, o, node, joints, dataset_camera);
}

}  // namespace

void add_teach_command(CLI::App& app, Context& context) {
  auto options = std::make_shared<TeachOptions>();
  auto* teach = app.add_subcommand(
      "teach",
      "record demonstrations into a dataset: handkerchief episodes start with three random pick-and-drops, "
      "shirt and shorts ones with the garment spread out by the simulation; type the actions, or let the scripted "
      "demonstrator choose (--scripted)");
  teach->add_option("--task", options->task,
                    "handkerchief (pick-and-drops), or shirt or shorts (fold lines: type a line's number or name)")
      ->check(CLI::IsMember({"handkerchief", learner_service::kFoldingGarments[0], learner_service::kFoldingGarments[1]}))
      ->capture_default_str();
  teach->add_option("--dataset", options->dataset, "the dataset folder (new, or an existing one with --resume)")
      ->required();
  teach->add_flag("--resume", options->resume, "add episodes to the existing dataset");
  teach->add_flag("--window", options->window,
                  "show the image with numbered picks and drops: click a pick, then a drop; keys g (goal), e (end), "
                  "d (discard), q (quit); typed lines work as in the terminal mode too");
  teach->add_option("--episodes", options->episodes, "episodes to record")->check(CLI::PositiveNumber)->capture_default_str();
  teach->add_option("--max-steps", options->max_steps,
                    "actions per episode at most (default: handkerchief 20; shirt 3, shorts 2, the paper's T)")
      ->check(CLI::PositiveNumber);
  teach->add_flag("--scripted", options->scripted,
                  "the scripted demonstrator: handkerchief, near edge over to the far side (the next nearest edge point "
                  "after one that changed nothing); shirt, the folds left-side, right-side, bottom-half, shorts centre, "
                  "bottom-half; a random action at --error-rate; it marks the first goal state (handkerchief: red share "
                  "of the cloth above 0.8; garments: the simulation's folded) and ends the episode there");
  teach->add_option("--error-rate", options->error_rate, "--scripted: share of random actions (imperfect demonstrations)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  teach->add_option("--seed", options->seed,
                    "resets and lay-outs (seed x 1000 + episode, + 1000000 per attempt when an episode is recorded "
                    "again) and the scripted demonstrator's mistakes")
      ->capture_default_str();
  teach->callback([&context, options] {
    try {
      context.exit_code = run_teach(context, *options);  // a copy: the task's defaults fill it in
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
