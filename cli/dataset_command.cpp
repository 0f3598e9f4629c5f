// nuno dataset info|check|label: look at, verify and goal-label a dataset that nuno teach
// recorded (docs/datasets.md). Files only: no DDS, no robot.

#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "nuno/learner/dataset.hpp"
#include "nuno/perception/fold_lines.hpp"

namespace nuno::cli {
namespace {

namespace learner = nuno::learner;

struct DatasetOptions {
  std::string dir;
  int episode = -1;
  int frame = -1;
  bool clear = false;
  std::string method;
  int best_count = 2;
};

// A fold-lines dataset's episodes: its folds by name and its goal labels (the operator's
// selection: there is no goal test on an image).
int print_fold_episodes(const DatasetOptions& o, const std::vector<int>& indices) {
  std::printf("goal states: the frames labelled so\n");
  std::printf("%8s %6s %12s  %-44s %s\n", "episode", "steps", "goal labels", "folds", "demonstrator");
  int steps = 0, labels = 0, labelled_last = 0;
  for (int index : indices) {
    const auto e = learner::read_dataset_episode(o.dir, index, false);
    int episode_labels = 0;
    for (const auto& f : e.frames) episode_labels += f.goal_label;
    std::string folds;
    for (int a : e.actions)
      folds += (folds.empty() ? "" : ", ") +
               (a >= 0 && a < perception::kFoldLineCount ? std::string(perception::kFoldLineNames[static_cast<std::size_t>(a)])
                                                         : std::to_string(a));
    steps += static_cast<int>(e.actions.size());
    labels += episode_labels;
    labelled_last += !e.frames.empty() && e.frames.back().goal_label;
    std::printf("%8d %6zu %12d  %-44s %s\n", index, e.actions.size(), episode_labels, folds.c_str(), e.demonstrator.c_str());
  }
  std::printf("%zu episodes, %d steps, %d goal labels; %d of %zu episodes end in a goal state\n", indices.size(), steps,
              labels, labelled_last, indices.size());
  return 0;
}

int print_info(const DatasetOptions& o) {
  const learner::DatasetInfo info = learner::read_dataset_info(o.dir);
  const auto& a = info.actions;
  std::printf("dataset %s: task %s, schema %d\n", o.dir.c_str(), info.task.c_str(), info.schema_version);
  if (info.fold_lines()) {
    std::printf("actions: %d fold lines (", info.fold_line_count);
    for (int k = 0; k < info.fold_line_count && k < perception::kFoldLineCount; ++k)
      std::printf("%s%d %s", k ? ", " : "", k, std::string(perception::kFoldLineNames[static_cast<std::size_t>(k)]).c_str());
    std::printf(")\n");
  } else {
    std::printf("actions: %d (%d picks x %d drops, action = pick * %d + drop)\n", a.size(), a.pick_count, a.drop_count,
                a.drop_count);
  }
  std::printf("camera: %dx%d, frame %s; observations 84x84 RGB\n", info.camera.width_px, info.camera.height_px,
              info.camera.frame_id.c_str());
  const auto indices = learner::dataset_episode_indices(o.dir);
  if (info.fold_lines()) return print_fold_episodes(o, indices);
  std::printf("goal test: red share of the cloth above %.2f\n", info.goal_red_share_of_cloth);
  int steps = 0, labels = 0, reaching = 0;
  // The red shares of the cloth, as nuno-perception measured them, at the first and last frame.
  std::printf("%8s %6s %12s %12s %10s %10s  %s\n", "episode", "steps", "goal labels", "goal states", "red first",
              "red last", "demonstrator");
  for (int index : indices) {
    const auto e = learner::read_dataset_episode(o.dir, index, false);
    int episode_labels = 0, goal_states = 0;
    for (const auto& f : e.frames) {
      episode_labels += f.goal_label;
      goal_states += f.red_share_of_cloth > info.goal_red_share_of_cloth;
    }
    steps += static_cast<int>(e.actions.size());
    labels += episode_labels;
    reaching += goal_states > 0;
    std::printf("%8d %6zu %12d %12d %10.2f %10.2f  %s\n", index, e.actions.size(), episode_labels, goal_states,
                e.frames.front().red_share_of_cloth, e.frames.back().red_share_of_cloth, e.demonstrator.c_str());
  }
  std::printf("%zu episodes, %d steps, %d goal labels; %d of %zu episodes pass through a goal state\n", indices.size(),
              steps, labels, reaching, indices.size());
  return 0;
}

int run_check(const DatasetOptions& o) {
  const learner::DatasetCheck check = learner::check_dataset(o.dir);
  for (const auto& p : check.problems) std::printf("problem: %s\n", p.c_str());
  for (const auto& n : check.notes) std::printf("note: %s\n", n.c_str());
  if (!check.ok()) {
    std::printf("%s: %zu problem(s); the dataset cannot be trained on until they are fixed\n", o.dir.c_str(),
                check.problems.size());
    return 1;
  }
  std::printf("%s: ok, %d episodes, %d steps, %d goal labels, every image decoded\n", o.dir.c_str(), check.episodes,
              check.steps, check.goal_labels);
  return 0;
}

int run_label(const DatasetOptions& o) {
  const bool by_hand = o.episode >= 0 || o.frame >= 0;
  if (by_hand == !o.method.empty()) {
    std::fprintf(stderr, "nuno dataset label: give either --episode and --frame, or --method\n");
    return 2;
  }
  if (by_hand) {
    if (o.episode < 0 || o.frame < 0) {
      std::fprintf(stderr, "nuno dataset label: --episode and --frame go together\n");
      return 2;
    }
    const auto e = learner::read_dataset_episode(o.dir, o.episode, false);
    if (o.frame >= static_cast<int>(e.frames.size())) {
      std::fprintf(stderr, "nuno dataset label: episode %d has frames 0..%zu, not %d\n", o.episode,
                   e.frames.size() - 1, o.frame);
      return 2;
    }
    std::vector<bool> labels;
    for (const auto& f : e.frames) labels.push_back(f.goal_label);
    labels[static_cast<std::size_t>(o.frame)] = !o.clear;
    learner::write_dataset_goal_labels(o.dir, o.episode, labels);
    std::printf("episode %d frame %d: %s\n", o.episode, o.frame, o.clear ? "no longer a goal label" : "goal label");
    return 0;
  }
  // One of the paper's rules over the whole dataset; it replaces every label.
  const auto selection = learner::parse_goal_label_selection(o.method);
  const auto indices = learner::dataset_episode_indices(o.dir);
  const auto picked = learner::select_goal_states(learner::dataset_demonstrations(o.dir), selection, o.best_count);
  for (std::size_t t = 0; t < indices.size(); ++t) {
    const auto e = learner::read_dataset_episode(o.dir, indices[t], false);
    std::vector<bool> labels(e.frames.size(), false);
    for (const auto& s : picked) {
      if (s.trajectory == t) labels[s.state] = true;
    }
    learner::write_dataset_goal_labels(o.dir, indices[t], labels);
  }
  std::printf("%s: %zu goal labels:", o.method.c_str(), picked.size());
  for (const auto& s : picked) std::printf(" episode %d frame %zu;", indices[s.trajectory], s.state);
  std::printf("\n");
  return 0;
}

// Runs `f`, turning what it throws into a message and exit code 1.
template <typename F>
void guarded(Context& context, const char* name, F f) {
  try {
    context.exit_code = f();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno dataset %s: %s\n", name, e.what());
    context.exit_code = 1;
  }
}

}  // namespace

void add_dataset_commands(CLI::App& app, Context& context) {
  auto options = std::make_shared<DatasetOptions>();
  DatasetOptions& o = *options;
  auto* dataset = app.add_subcommand("dataset", "look at, check and goal-label recorded demonstrations (docs/datasets.md)");
  dataset->require_subcommand(1);

  auto* info = dataset->add_subcommand("info", "the dataset's task, action space, camera and a line per episode");
  info->add_option("DIR", o.dir, "the dataset folder")->required();
  info->callback([&context, options] { guarded(context, "info", [&] { return print_info(*options); }); });

  auto* check = dataset->add_subcommand(
      "check", "read every file and decode every image; exit 1 and list the problems if the dataset is unusable");
  check->add_option("DIR", o.dir, "the dataset folder")->required();
  check->callback([&context, options] { guarded(context, "check", [&] { return run_check(*options); }); });

  auto* label = dataset->add_subcommand(
      "label", "mark goal states: one frame by hand (--episode, --frame [--clear]) or a rule for the whole dataset (--method)");
  label->add_option("DIR", o.dir, "the dataset folder")->required();
  label->add_option("--episode", o.episode, "episode number (nuno dataset info lists them)");
  label->add_option("--frame", o.frame, "frame number in the episode, 0 = the episode's first image");
  label->add_flag("--clear", o.clear, "remove the frame's goal label instead of setting it");
  label->add_option("--method", o.method,
                    "the paper's rules, on the task's goal test (red share of the cloth above the dataset's threshold): "
                    "all-goal-states, last-frames-of-best, one-best-goal-state; replaces every label")
      ->check(CLI::IsMember({"all-goal-states", "last-frames-of-best", "one-best-goal-state"}));
  label->add_option("--best", o.best_count, "last-frames-of-best: how many best episodes")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  label->callback([&context, options] { guarded(context, "label", [&] { return run_label(*options); }); });
}

}  // namespace nuno::cli
