// nuno-nextage-emulator: a NEXTAGE Open's ROS 1 interface without the robot, for tests of
// the nextage-ros1 driver. It serves what the robot's bridge serves — /joint_states at
// 200 Hz, /motor_states, the four FollowJointTrajectory actions, a camera — plus the hand
// services of nuno's hand adapter and a servo switch, over a nuno robot: `fake` (ideal
// interpolation within the real velocity limits, a grey image) or `sim` (the Simbody robot
// with the cloth, rendered). The servo switch: the /nextage/servo service (std_srvs/SetBool)
// or the signals SIGUSR1 (off) and SIGUSR2 (on). docs/nextage-ros1.md.

#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <thread>
#include <tuple>
#include <vector>

#include "bridge_server.hpp"
#include "nuno/hal/registry.hpp"
#include "nuno/nextage_ros1/driver.hpp"
#include "nuno/sim/sim_driver.hpp"

namespace {

using namespace nuno;
using nextage_ros1::GoalOutcome;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }
// Test hooks, as an operator's servo switch: SIGUSR1 turns the servos off, SIGUSR2 on.
std::atomic<int> g_servo_request{0};  // 0: none, 1: on, -1: off
void on_servo_signal(int signal) { g_servo_request = signal == SIGUSR2 ? 1 : -1; }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "nuno-nextage-emulator: serves a NEXTAGE Open's ROS 1 bridge interface (joint_states, motor_states,\n"
      "FollowJointTrajectory actions, hand services, a camera) over a fake or simulated robot, for tests\n"
      "of the nextage-ros1 driver. Needs a running rosmaster. docs/nextage-ros1.md."};
  std::string master_uri = std::getenv("ROS_MASTER_URI") ? std::getenv("ROS_MASTER_URI") : "http://localhost:11311";
  std::string robot = "fake";
  std::string urdf = NUNO_DEFAULT_URDF;
  double joint_states_rate_hz = 200;
  double camera_rate_hz = 10;
  std::uint64_t seed = 0;
  app.add_option("--master-uri", master_uri, "the ROS master (default: $ROS_MASTER_URI, else http://localhost:11311)");
  app.add_option("--robot", robot, "what moves behind the interface: fake (ideal) or sim (Simbody, cloth)")
      ->check(CLI::IsMember({"fake", "sim"}))
      ->capture_default_str();
  app.add_option("--urdf", urdf, "robot description")->check(CLI::ExistingFile)->capture_default_str();
  app.add_option("--joint-states-rate-hz", joint_states_rate_hz, "rate of /joint_states (the robot: 200)")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--camera-rate-hz", camera_rate_hz, "rate of the camera topics; 0: no camera")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  app.add_option("--seed", seed, "random seed of the simulation")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    const auto model = hal::RobotModel::from_urdf_file(urdf);
    hal::DriverRegistry registry;
    sim::register_sim_driver(registry);
    hal::DriverConfig config;
    if (robot == "sim") {
      config.entries = {{"clock", {"realtime", "emulator"}}, {"random_seed", {std::to_string(seed), "emulator"}},
                        {"realtime_priority", {"0", "emulator"}}};
    }
    const auto driver = registry.create(robot, model, config);
    if (auto s = driver->configure(); !s.ok) throw std::runtime_error(s.reason);
    if (auto s = driver->activate(); !s.ok) throw std::runtime_error(s.reason);

    // It serves what the nextage-ros1 driver's defaults expect: one source for the names.
    const auto& groups = model->groups();
    const nextage_ros1::Ros1Settings expected = nextage_ros1::parse_ros1_settings({}, *model);
    nextage_ros1::ServerSettings settings;
    settings.master_uri = master_uri;
    settings.joint_states_topic = expected.joint_states_topic;
    settings.motor_states_topic = expected.motor_states_topic;
    for (const auto& g : groups) settings.trajectory_actions.push_back(nextage_ros1::trajectory_action_of(expected, g.name));
    for (const auto& [camera, topic] : expected.image_topics) {
      settings.image_topics.push_back(topic);  // <ns>/image_raw, and its <ns>/camera_info
      settings.camera_info_topics.push_back(topic.substr(0, topic.rfind('/')) + "/camera_info");
    }
    struct HandCommand {
      std::string hand;
      hal::GripperAction action;
    };
    std::vector<HandCommand> hand_commands;
    for (const auto& h : expected.hands) {
      settings.hand_services.push_back(h.open.name);
      hand_commands.push_back({h.hand, hal::GripperAction::Open});
      settings.hand_services.push_back(h.close.name);
      hand_commands.push_back({h.hand, hal::GripperAction::Close});
    }

    std::mutex mutex;  // active_ and servo_on
    std::vector<std::uint64_t> active(groups.size(), 0);  // the token each group executes
    bool servo_on = true;
    std::unique_ptr<nextage_ros1::BridgeServer> server;

    nextage_ros1::BridgeServer::Handlers handlers;
    handlers.on_goal = [&](std::size_t a, const nextage_ros1::TrajectoryGoal& goal, std::uint64_t token) -> std::string {
      std::lock_guard lock(mutex);
      if (!servo_on) return "the servos are off";
      hal::TrajectoryRequest request;
      request.joint_names = goal.joint_names;
      for (const auto& p : goal.points) request.points.push_back({p.positions, p.velocities, {}, {}, p.time_from_start_s});
      if (auto s = driver->execute_trajectory(groups[a].name, request, token); !s.ok) return s.reason;
      active[a] = token;
      return {};
    };
    handlers.on_cancel = [&](std::size_t a, std::uint64_t token) {
      std::lock_guard lock(mutex);
      if (active[a] != token) return;
      (void)driver->stop_trajectory(groups[a].name, "cancelled by the client");
      active[a] = 0;
    };
    handlers.on_hand = [&](std::size_t h) -> std::string {
      std::lock_guard lock(mutex);
      if (!servo_on) return "the servos are off";
      const auto s = driver->command_gripper(hand_commands[h].hand, hand_commands[h].action);
      return s.ok ? std::string() : s.reason;
    };
    handlers.on_servo = [&](bool on) -> std::string {
      {
        std::lock_guard lock(mutex);
        if (on == servo_on) return {};
        if (on) {
          if (auto s = driver->activate(); !s.ok) return s.reason;
        } else {
          (void)driver->deactivate();  // every group stops and holds where it is
          std::fill(active.begin(), active.end(), 0);
        }
        servo_on = on;
      }
      if (!on) server->abort_all("the servos went off");  // the server is never called under `mutex`
      std::printf("nuno-nextage-emulator: servo %s\n", on ? "on" : "off");
      std::fflush(stdout);
      return {};
    };
    server = std::make_unique<nextage_ros1::BridgeServer>(settings, handlers);

    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::signal(SIGUSR1, on_servo_signal);
    std::signal(SIGUSR2, on_servo_signal);
    std::printf("nuno-nextage-emulator: serving a %s NEXTAGE on %s (%zu joints, %zu groups, %zu hand services)\n",
                robot.c_str(), master_uri.c_str(), model->joints().size(), groups.size(), settings.hand_services.size());
    std::fflush(stdout);

    // The camera on its own thread: a simulated image takes milliseconds to render.
    std::thread camera([&] {
      if (camera_rate_hz <= 0) return;
      const auto period = std::chrono::duration<double>(1.0 / camera_rate_hz);
      auto next = std::chrono::steady_clock::now();
      hal::CameraImage frame;
      nextage_ros1::Image image;
      while (!g_stop) {
        next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
        std::this_thread::sleep_until(next);
        for (std::size_t c = 0; c < model->cameras().size(); ++c) {
          const auto& spec = model->cameras()[c];
          hal::CameraIntrinsics k;
          if (!driver->capture_image(spec.name, frame).ok || !driver->camera_intrinsics(spec.name, k).ok) continue;
          image.width = frame.width_px;
          image.height = frame.height_px;
          image.encoding = "rgb8";
          image.step = static_cast<std::uint32_t>(3 * frame.width_px);
          image.data = frame.rgb;
          server->publish_image(c, image, {k.optical_frame, k.width_px, k.height_px, k.fx_px, k.fy_px, k.cx_px, k.cy_px});
        }
      }
    });

    const auto period = std::chrono::duration<double>(1.0 / joint_states_rate_hz);
    auto next = std::chrono::steady_clock::now();
    hal::JointStateSample sample;
    nextage_ros1::JointStates states;
    for (const auto& j : model->joints()) states.names.push_back(j.name);
    nextage_ros1::MotorStates motors;
    motors.names = states.names;
    int cycle = 0;
    while (!g_stop) {
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next);
      if (std::chrono::steady_clock::now() - next > 10 * period) next = std::chrono::steady_clock::now();
      if (const int servo = g_servo_request.exchange(0); servo != 0) (void)handlers.on_servo(servo > 0);
      if (!driver->read_joint_states(sample).ok) continue;
      states.position = sample.position_rad;
      states.velocity = sample.velocity_rad_s;
      states.effort = sample.effort_nm;
      server->publish_joint_states(states);
      // Goals that ended on the robot: report them (the preempted ones the server ended).
      // Collected under `mutex`, reported after: the server calls the handlers under its
      // own lock, so it is never called under ours.
      std::vector<std::tuple<std::size_t, std::uint64_t, GoalOutcome>> ended;
      bool servo_now = true;
      {
        std::lock_guard lock(mutex);
        servo_now = servo_on;
        for (std::size_t a = 0; a < groups.size(); ++a) {
          if (active[a] == 0) continue;
          const hal::TrajectoryProgress p = driver->trajectory_progress(groups[a].name);
          if (p.trajectory_id != active[a]) continue;
          if (p.phase == hal::TrajectoryPhase::Succeeded) {
            ended.emplace_back(a, active[a], GoalOutcome{GoalOutcome::Kind::Succeeded, 0, ""});
            active[a] = 0;
          } else if (p.phase == hal::TrajectoryPhase::Aborted) {
            ended.emplace_back(a, active[a], GoalOutcome{GoalOutcome::Kind::Aborted, -4, p.reason});  // PATH_TOLERANCE_VIOLATED
            active[a] = 0;
          }
        }
      }
      for (const auto& [a, token, outcome] : ended) server->finish_goal(a, token, outcome);
      if (++cycle % std::max(1, static_cast<int>(joint_states_rate_hz / 10)) == 0) {
        motors.servo_on.assign(motors.names.size(), servo_now);
        server->publish_motor_states(motors);
      }
    }
    camera.join();
    server.reset();
    driver->shutdown();
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno-nextage-emulator: %s\n", e.what());
    return 1;
  }
}
