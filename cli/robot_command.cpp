// nuno robot move|gripper|state|activate|deactivate|estop: command the robot through nuno-hal.

#include <functional>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>

#include "cli.hpp"
#include "image_file.hpp"
#include "robot_client.hpp"
#include "nuno/hal/text.hpp"

namespace nuno::cli {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

struct RobotOptions {
  double timeout_s = 5.0;
  // move
  std::string group;
  std::vector<std::string> assignments;
  double duration_s = 0;
  // gripper
  std::string hand;
  std::string action;
  // snapshot
  std::string camera = "head_camera";
  std::string out = "frame.png";
};

/// Connects a client or prints why not; nullptr on failure (exit code set).
std::unique_ptr<RobotClient> connect(Context& context, common::DdsNode& node, double timeout_s) {
  auto client = std::make_unique<RobotClient>(node, context.robot, context.shutdown);
  const std::string error = client->connect(std::chrono::milliseconds(static_cast<long>(timeout_s * 1000)));
  if (!error.empty()) {
    std::fprintf(stderr, "nuno robot: %s\n", error.c_str());
    context.exit_code = 1;
    return nullptr;
  }
  return client;
}

int report(const char* what, const CommandResult& result) {
  if (result.ok) {
    std::printf("%s: %s\n", what, result.outcome.c_str());
    return 0;
  }
  std::fprintf(stderr, "%s: %s: %s\n", what, result.outcome.c_str(), result.reason.c_str());
  return result.outcome == "TIMEOUT" ? 2 : 1;
}

void run_move(Context& context, const RobotOptions& options) {
  std::vector<std::string> joints;
  std::vector<double> positions;
  for (const auto& assignment : options.assignments) {
    const auto eq = assignment.find('=');
    const auto value = eq == std::string::npos ? std::nullopt : parse_angle_rad(assignment.substr(eq + 1));
    if (!value) {
      std::fprintf(stderr, "nuno robot move: '%s' is not JOINT=VALUE (fix: e.g. LARM_JOINT0=0.3 or LARM_JOINT0=20deg)\n",
                   assignment.c_str());
      context.exit_code = 2;
      return;
    }
    joints.push_back(assignment.substr(0, eq));
    positions.push_back(*value);
  }
  common::DdsNode node("nuno-cli", context.domain_id);
  auto client = connect(context, node, options.timeout_s);
  if (!client) return;
  const auto timeout = std::chrono::milliseconds(static_cast<long>(options.timeout_s * 1000));
  const auto result = client->move(options.group, joints, positions, options.duration_s, timeout);
  context.exit_code = report(("move " + options.group).c_str(), result);
}

void run_gripper(Context& context, const RobotOptions& options) {
  common::DdsNode node("nuno-cli", context.domain_id);
  auto client = connect(context, node, options.timeout_s);
  if (!client) return;
  const auto timeout = std::chrono::milliseconds(static_cast<long>(options.timeout_s * 1000));
  const auto result = client->gripper(options.hand, options.action == "close", timeout);
  context.exit_code = report(("gripper " + options.hand).c_str(), result);
}

void run_state(Context& context, const RobotOptions& options) {
  common::DdsNode node("nuno-cli", context.domain_id);
  auto client = connect(context, node, options.timeout_s);
  if (!client) return;
  client->sleep(std::chrono::milliseconds(200));  // let gripper states arrive
  const auto state = client->joint_state();
  const auto hal = client->hal_state();
  if (hal) {
    static const char* kStates[] = {"unconfigured", "inactive", "active", "finalized"};
    const auto s = hal->lifecycle_state();
    std::printf("driver: %s (%s), clock: %s, real-time factor %.2f%s\n", hal->driver().c_str(),
                s < 4 ? kStates[s] : "?", hal->clock_mode().c_str(), hal->real_time_factor(),
                hal->emergency_stop() ? ", EMERGENCY STOP ENGAGED (nuno robot estop --release)" : "");
    if (!hal->fault().empty()) std::printf("fault: %s\n", hal->fault().c_str());
  }
  std::printf("time: %d.%09u s\n", state->header().stamp().sec(), state->header().stamp().nanosec());
  std::printf("%-14s %12s %10s %14s %11s\n", "joint", "position_rad", "deg", "velocity_rad_s", "effort_nm");
  for (std::size_t i = 0; i < state->name().size(); ++i) {
    const double p = i < state->position().size() ? state->position()[i] : NAN;
    const double v = i < state->velocity().size() ? state->velocity()[i] : NAN;
    const double e = i < state->effort().size() ? state->effort()[i] : NAN;
    std::printf("%-14s %12.4f %10.2f %14.4f %11.3f\n", state->name()[i].c_str(), p, p * kRadToDeg, v, e);
  }
  static const char* kGripper[] = {"open", "closed", "opening", "closing"};
  for (const auto& gripper : client->model().grippers()) {
    const auto g = client->gripper_state(gripper.hand);
    if (!g) {
      std::printf("%s: no state received\n", gripper.hand.c_str());
      continue;
    }
    std::printf("%s: %s, width %.3f m, %u commands rejected%s%s\n", gripper.hand.c_str(),
                g->state() < 4 ? kGripper[g->state()] : "?", g->width_m(), g->rejected_commands(),
                g->last_rejection().empty() ? "" : " (last: ", g->last_rejection().empty() ? "" : (g->last_rejection() + ")").c_str());
  }
}

void run_snapshot(Context& context, const RobotOptions& options) {
  common::DdsNode node("nuno-cli", context.domain_id);
  auto client = connect(context, node, options.timeout_s);
  if (!client) return;
  if (!client->model().camera(options.camera)) {
    const std::string known = hal::text::join(client->model().cameras(), &hal::CameraSpec::name);
    std::fprintf(stderr, "nuno robot snapshot: no camera '%s' (fix: one of %s)\n", options.camera.c_str(), known.c_str());
    context.exit_code = 2;
    return;
  }
  const auto timeout = std::chrono::milliseconds(static_cast<long>(options.timeout_s * 1000));
  const auto image = client->wait_for_image(options.camera, client->image_count(options.camera), timeout);
  if (!image) {
    std::fprintf(stderr, "nuno robot snapshot: no image on the %s topic within %.1f s (is camera_rate_hz > 0?)\n",
                 options.camera.c_str(), options.timeout_s);
    context.exit_code = 1;
    return;
  }
  if (const std::string error = save_image(*image, options.out); !error.empty()) {
    std::fprintf(stderr, "nuno robot snapshot: %s\n", error.c_str());
    context.exit_code = 1;
    return;
  }
  std::printf("saved %s %ux%u (t=%d.%03u s) to %s\n", options.camera.c_str(), image->width(), image->height(),
              image->header().stamp().sec(), image->header().stamp().nanosec() / 1000000, options.out.c_str());
}

/// Connects, sends one lifecycle-like request to nuno-hal and reports its outcome.
void run_hal_request(Context& context, const RobotOptions& options, const char* what,
                     const std::function<CommandResult(RobotClient&, RobotClient::Duration)>& request) {
  common::DdsNode node("nuno-cli", context.domain_id);
  auto client = connect(context, node, options.timeout_s);
  if (!client) return;
  const auto timeout = std::chrono::milliseconds(static_cast<long>(options.timeout_s * 1000));
  context.exit_code = report(what, request(*client, timeout));
}

void run_lifecycle(Context& context, const RobotOptions& options, bool active) {
  run_hal_request(context, options, active ? "activate" : "deactivate",
                  [active](RobotClient& c, RobotClient::Duration t) { return c.set_active(active, t); });
}

void run_emergency_stop(Context& context, const RobotOptions& options, bool engage) {
  run_hal_request(context, options, engage ? "estop" : "estop --release",
                  [engage](RobotClient& c, RobotClient::Duration t) { return c.set_emergency_stop(engage, t); });
}

}  // namespace

void add_robot_commands(CLI::App& app, Context& context) {
  auto options = std::make_shared<RobotOptions>();
  auto* robot = app.add_subcommand("robot", "command the robot through nuno-hal");
  robot->require_subcommand(1);
  robot->fallthrough();  // `nuno robot state --timeout 1` as well as `nuno robot --timeout 1 state`
  robot->add_option("--timeout", options->timeout_s, "seconds to wait for nuno-hal's answers")->capture_default_str();

  auto* move = robot->add_subcommand("move", "move joints of one group: nuno robot move larm LARM_JOINT0=0.3");
  move->add_option("group", options->group, "torso, head, larm or rarm")->required();
  move->add_option("targets", options->assignments, "JOINT=VALUE in rad, or with a 'deg' suffix")->required();
  move->add_option("--duration", options->duration_s,
                   "seconds for the motion (default: the shortest keeping every joint at half its velocity limit, at least 1 s)");
  move->callback([&context, options] { run_move(context, *options); });

  auto* gripper = robot->add_subcommand("gripper", "open or close a gripper: nuno robot gripper lhand close");
  gripper->add_option("hand", options->hand, "lhand or rhand")->required();
  gripper->add_option("action", options->action, "open or close")->required()->check(CLI::IsMember({"open", "close"}));
  gripper->callback([&context, options] { run_gripper(context, *options); });

  auto* state = robot->add_subcommand("state", "print joint positions, velocities, efforts and gripper states");
  state->callback([&context, options] { run_state(context, *options); });

  auto* snapshot = robot->add_subcommand("snapshot", "save the next camera image: nuno robot snapshot --out frame.png");
  snapshot->add_option("--camera", options->camera, "camera name")->capture_default_str();
  snapshot->add_option("--out", options->out, "image file to write (PNG)")->capture_default_str();
  snapshot->callback([&context, options] { run_snapshot(context, *options); });

  auto* activate = robot->add_subcommand("activate", "activate the driver: commands are accepted");
  activate->callback([&context, options] { run_lifecycle(context, *options, true); });
  auto* deactivate = robot->add_subcommand("deactivate", "deactivate the driver: groups hold, commands are refused");
  deactivate->callback([&context, options] { run_lifecycle(context, *options, false); });
  auto release = std::make_shared<bool>(false);
  auto* estop = robot->add_subcommand(
      "estop", "emergency stop: every group holds where it is, the driver goes inactive and refuses activation "
               "until the stop is released (--release) and the driver activated again");
  estop->add_flag("--release", *release, "release the emergency stop (the driver stays inactive)");
  estop->callback([&context, options, release] { run_emergency_stop(context, *options, !*release); });
}

}  // namespace nuno::cli
