// nuno skill pick-place|reset|fold: ask nuno-skills for a pick-and-place, a random episode
// reset or a fold along one of nuno-perception's fold lines.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cli.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/perception/fold_lines.hpp"
#include "nuno/perception/scene_watch.hpp"
#include "nuno/skills/arm_choice.hpp"
#include "nuno/skills/skill_client.hpp"

namespace nuno::cli {
namespace {

namespace SR = nuno_msgs::msg::SkillRequest_Constants;

struct SkillOptions {
  std::vector<double> pick;  // x y
  double pick_z_m = 0.80;    // the table top
  std::vector<double> drop;  // x y
  double drop_z_m = 0.80;
  std::string arm = "auto";
  std::uint32_t count = 3;
  std::uint32_t seed = 0;
  std::string line;  // fold: a fold line's name or index
  double timeout_s = 120;
};

std::string fold_line_names() {
  std::string names;
  for (const std::string_view name : perception::kFoldLineNames) names += (names.empty() ? "" : ", ") + std::string(name);
  return names;
}

// The fold lines of the newest image nuno-perception has seen, within `wait_s`.
std::optional<nuno_msgs::msg::FoldLines> latest_fold_lines(common::DdsNode& node, const std::string& robot, double wait_s,
                                                           std::string& error) {
  perception::SceneWatch watch(node, robot, "head_camera", nullptr, /*fold_lines=*/true);
  const auto scene = watch.wait_for_scene(std::numeric_limits<std::int64_t>::min(),
                                          std::chrono::milliseconds(static_cast<long>(wait_s * 1000)));
  if (scene && scene->fold_lines->garment_found()) return scene->fold_lines;
  const std::string topic = watch.fold_lines_topic();
  error = !scene && watch.fold_lines_seen() == 0
              ? "nothing on " + topic + " within " + std::to_string(static_cast<int>(wait_s)) +
                    " s (fix: is nuno-perception running? nuno topic hz " + topic + ")"
          : !scene ? "no image with its fold lines within " + std::to_string(static_cast<int>(wait_s)) +
                         " s (fix: check that nuno-hal's camera publishes)"
                   : "nuno-perception sees no garment (fix: lay one out, e.g. nuno sim reset --scene shirt)";
  return std::nullopt;
}

// A result's arm: the one used, or ARM_AUTO when none was.
const char* arm_name(std::uint8_t arm) {
  return arm == SR::ARM_AUTO ? "none" : skills::to_string(static_cast<skills::ArmChoice>(arm));
}

void run_request(Context& context, const SkillOptions& options, nuno_msgs::msg::SkillRequest request,
                 const char* what) {
  request.arm(options.arm == "left" ? SR::ARM_LEFT : options.arm == "right" ? SR::ARM_RIGHT : SR::ARM_AUTO);
  common::DdsNode node("nuno-cli", context.domain_id);
  skills::SkillClient client(node, context.robot, context.shutdown);
  const auto call = client.call(request, std::chrono::milliseconds(static_cast<long>(options.timeout_s * 1000)));
  if (!call.answered) {
    std::fprintf(stderr, "nuno skill %s: %s\n", what, call.error.c_str());
    context.exit_code = 2;
    return;
  }
  const auto& r = call.result;
  std::printf("%s: %s\narm: %s\nactions: %u\nplanning: %.1f ms\nexecution: %.3f s (robot time)\nwall: %.3f s\n", what,
              r.success() ? "SUCCEEDED" : "FAILED", arm_name(r.arm()), r.actions_done(), 1e3 * r.planning_s(),
              r.execution_s(), call.wall_s);
  if (!r.success()) {
    std::fprintf(stderr, "reason: %s\n", r.reason().c_str());
    context.exit_code = 1;
  }
}

}  // namespace

void add_skill_commands(CLI::App& app, Context& context) {
  auto options = std::make_shared<SkillOptions>();
  auto* skill = app.add_subcommand("skill", "ask nuno-skills for a manipulation (docs/skills.md)");
  skill->require_subcommand(1);
  skill->fallthrough();
  const auto common_options = [&](CLI::App* command) {
    command->add_option("--arm", options->arm, "auto (the arm that reaches, the nearer if both), left or right")
        ->check(CLI::IsMember({"auto", "left", "right"}))
        ->capture_default_str();
    command->add_option("--timeout", options->timeout_s, "seconds to wait for the result")->capture_default_str();
  };

  auto* pick_place = skill->add_subcommand(
      "pick-place", "pick at (X, Y) on the table, drop at (X, Y): nuno skill pick-place --pick 0.40 0.15 --drop 0.45 0.0");
  pick_place->add_option("--pick", options->pick, "pick point X Y, world frame, m")->required()->expected(2);
  pick_place->add_option("--pick-z", options->pick_z_m, "height to grasp at (the table top), m")->capture_default_str();
  pick_place->add_option("--drop", options->drop, "drop point X Y, world frame, m")->required()->expected(2);
  pick_place->add_option("--drop-z", options->drop_z_m, "height of the surface to drop onto, m")->capture_default_str();
  common_options(pick_place);
  pick_place->callback([&context, options] {
    nuno_msgs::msg::SkillRequest request;
    request.skill(SR::PICK_PLACE);
    request.pick().x(options->pick[0]);
    request.pick().y(options->pick[1]);
    request.pick().z(options->pick_z_m);
    request.drop().x(options->drop[0]);
    request.drop().y(options->drop[1]);
    request.drop().z(options->drop_z_m);
    run_request(context, *options, request, "pick-place");
  });

  auto* fold = skill->add_subcommand(
      "fold", "fold the garment along one of nuno-perception's fold lines: nuno skill fold --line left-side");
  fold->add_option("--line", options->line, "the fold line: " + fold_line_names() + ", or its index 0-5")
      ->required();
  fold->add_option("--timeout", options->timeout_s, "seconds to wait for the result")->capture_default_str();
  fold->callback([&context, options] {
    int index = -1;
    for (int k = 0; k < perception::kFoldLineCount; ++k)
      if (options->line == perception::kFoldLineNames[static_cast<std::size_t>(k)] || options->line == std::to_string(k))
        index = k;
    if (index < 0) {
      std::fprintf(stderr, "nuno skill fold: --line '%s' is no fold line (fix: one of %s, or 0-5)\n", options->line.c_str(),
                   fold_line_names().c_str());
      context.exit_code = 2;
      return;
    }
    common::DdsNode node("nuno-cli", context.domain_id);
    std::string error;
    const auto lines = latest_fold_lines(node, context.robot, 5.0, error);
    if (!lines) {
      std::fprintf(stderr, "nuno skill fold: %s\n", error.c_str());
      context.exit_code = 2;
      return;
    }
    if (static_cast<std::size_t>(index) >= lines->lines().size() || !lines->lines()[index].valid()) {
      std::string valid;
      for (const auto& l : lines->lines())
        if (l.valid()) valid += (valid.empty() ? "" : ", ") + l.name();
      std::fprintf(stderr,
                   "nuno skill fold: the %s line misses the garment in the latest image, or finds no cloth to grasp on "
                   "its moving side (valid now: %s; fix: choose one of those, nuno perception show draws them)\n",
                   std::string(perception::kFoldLineNames[static_cast<std::size_t>(index)]).c_str(),
                   valid.empty() ? "none" : valid.c_str());
      context.exit_code = 1;
      return;
    }
    const auto& line = lines->lines()[index];
    const nuno_msgs::msg::SkillRequest request = skills::fold_request(line);
    for (std::size_t k = 0; k < line.picks().size(); ++k)
      std::printf("grasp %zu: (%.3f, %.3f) -> (%.3f, %.3f)\n", k, line.picks()[k].position().x(),
                  line.picks()[k].position().y(), line.drops()[k].position().x(), line.drops()[k].position().y());
    run_request(context, *options, request, "fold");
  });

  auto* reset = skill->add_subcommand(
      "reset", "the paper's episode reset: COUNT random pick-places between perception's candidates and drop points");
  reset->add_option("--count", options->count, "number of random pick-places")->capture_default_str()->check(
      CLI::Range(1u, 10000u));
  reset->add_option("--seed", options->seed, "seed of the random choices")->capture_default_str();
  common_options(reset);
  reset->callback([&context, options] {
    nuno_msgs::msg::SkillRequest request;
    request.skill(SR::RANDOM_PICK_PLACE);
    request.count(options->count);
    request.seed(options->seed);
    run_request(context, *options, request, "reset");
  });
}

}  // namespace nuno::cli
