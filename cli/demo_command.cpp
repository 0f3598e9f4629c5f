// nuno demo: start the simulated robot, move the head and both arms through a short
// sequence while printing live joint states, save a head-camera frame, stop.

#include <atomic>
#include <csignal>
#include <cstring>
#include <functional>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include "cli.hpp"
#include "image_file.hpp"
#include "nuno/common/paths.hpp"
#include "robot_client.hpp"

namespace nuno::cli {
namespace {

struct DemoOptions {
  std::string config = common::deploy_path("config/hal-sim.conf").string();
  std::string out = "nuno-demo.png";
  std::string hal = (common::executable_dir() / "nuno-hal").string();
  double timeout_s = 30;
};

/// nuno-hal as a child process, stopped with SIGTERM when this goes away.
class HalProcess {
 public:
  HalProcess(const std::string& binary, const std::string& config, std::uint32_t domain_id) {
    pid_ = fork();
    if (pid_ == 0) {
      sigset_t all;
      sigfillset(&all);
      pthread_sigmask(SIG_UNBLOCK, &all, nullptr);  // main() blocked them for itself only
      setenv("ROS_DOMAIN_ID", std::to_string(domain_id).c_str(), 1);
      execl(binary.c_str(), binary.c_str(), "--config", config.c_str(), static_cast<char*>(nullptr));
      std::fprintf(stderr, "nuno demo: cannot start %s: %s\n", binary.c_str(), std::strerror(errno));
      _exit(127);
    }
  }
  ~HalProcess() { stop(); }
  bool started() const { return pid_ > 0; }
  bool exited() {
    if (pid_ <= 0) return true;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return true;
    }
    return false;
  }
  void stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    for (int i = 0; i < 100 && !exited(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }

 private:
  pid_t pid_ = -1;
};

/// Prints a line of joint positions four times a second until stopped.
class LiveJointPrinter {
 public:
  explicit LiveJointPrinter(RobotClient& client) : client_(client), thread_([this] { loop(); }) {}
  ~LiveJointPrinter() {
    running_ = false;
    thread_.join();
  }

 private:
  void loop() {
    static const char* kShown[] = {"CHEST_JOINT0", "HEAD_JOINT0", "HEAD_JOINT1", "RARM_JOINT0",
                                   "RARM_JOINT1",  "LARM_JOINT0", "LARM_JOINT1"};
    while (running_) {
      if (const auto state = client_.joint_state()) {
        std::string line = "  t=" + std::to_string(state->header().stamp().sec() + state->header().stamp().nanosec() * 1e-9);
        line.resize(line.find('.') + 4 < line.size() ? line.find('.') + 4 : line.size());
        line += "s";
        for (const char* name : kShown) {
          for (std::size_t i = 0; i < state->name().size(); ++i) {
            if (state->name()[i] != name) continue;
            char item[48];
            std::snprintf(item, sizeof item, " %s=%+.3f", name, state->position()[i]);
            line += item;
          }
        }
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
  }
  RobotClient& client_;
  std::atomic<bool> running_{true};
  std::thread thread_;
};

void run_demo(Context& context, const DemoOptions& options) {
  const auto timeout = std::chrono::milliseconds(static_cast<long>(options.timeout_s * 1000));
  common::DdsNode node("nuno-demo", context.domain_id);
  std::unique_ptr<HalProcess> hal;
  {
    // Use a nuno-hal that already serves this domain, else start the simulated robot.
    RobotClient probe(node, context.robot, context.shutdown);
    if (probe.connect(std::chrono::milliseconds(1500)).empty()) {
      std::printf("nuno demo: using the nuno-hal already serving robot '%s' on domain %u\n", context.robot.c_str(),
                  context.domain_id);
    } else {
      if (!std::filesystem::exists(options.hal)) {
        std::fprintf(stderr, "nuno demo: %s not found (fix: build it, or pass --hal PATH)\n", options.hal.c_str());
        context.exit_code = 1;
        return;
      }
      std::printf("nuno demo: starting %s --config %s on domain %u\n", options.hal.c_str(), options.config.c_str(),
                  context.domain_id);
      std::fflush(stdout);
      hal = std::make_unique<HalProcess>(options.hal, options.config, context.domain_id);
    }
  }
  RobotClient client(node, context.robot, context.shutdown);
  if (const auto error = client.connect(timeout); !error.empty()) {
    std::fprintf(stderr, "nuno demo: %s\n", error.c_str());
    context.exit_code = 1;
    return;
  }
  std::printf("nuno demo: robot '%s' is up: %zu joints, groups:", client.model().name().c_str(),
              client.model().joints().size());
  for (const auto& g : client.model().groups()) std::printf(" %s", g.name.c_str());
  std::printf("\n");

  struct Step {
    const char* what;
    std::function<CommandResult()> run;
  };
  const auto move = [&](const char* group, std::vector<std::string> joints, std::vector<double> positions) {
    return [&client, group, joints, positions, timeout] { return client.move(group, joints, positions, 0, timeout); };
  };
  const auto grip = [&](const char* hand, bool close) {
    return [&client, hand, close, timeout] { return client.gripper(hand, close, timeout); };
  };
  const auto initial = client.model().initial_positions_rad();
  const auto home = [&](const char* group_name) {
    const auto* group = client.model().group(group_name);
    std::vector<double> positions;
    for (auto index : group->joint_indices) positions.push_back(initial[index]);
    return move(group_name, group->joint_names, positions);
  };
  std::vector<Step> steps = {
      {"head: look left", move("head", {"HEAD_JOINT0"}, {0.25})},
      {"head: look back at the table", home("head")},
      {"larm: reach out", move("larm", {"LARM_JOINT0", "LARM_JOINT1", "LARM_JOINT2"}, {0.3, -0.6, -1.3})},
      {"lhand: close", grip("lhand", true)},
      {"rarm: reach out", move("rarm", {"RARM_JOINT0", "RARM_JOINT1", "RARM_JOINT2"}, {-0.3, -0.6, -1.3})},
      {"rhand: close", grip("rhand", true)},
  };
  std::vector<Step> homing = {
      {"lhand: open", grip("lhand", false)},
      {"rhand: open", grip("rhand", false)},
      {"larm: back to the initial pose", home("larm")},
      {"rarm: back to the initial pose", home("rarm")},
  };

  int failures = 0;
  {
    LiveJointPrinter printer(client);
    auto run_steps = [&](std::vector<Step>& list) {
      for (auto& step : list) {
        std::printf("- %s\n", step.what);
        std::fflush(stdout);
        const auto result = step.run();
        if (!result.ok) {
          std::fprintf(stderr, "  %s failed: %s %s\n", step.what, result.outcome.c_str(), result.reason.c_str());
          ++failures;
          if (result.outcome == "INTERRUPTED") return false;
        }
      }
      return true;
    };
    if (run_steps(steps)) {
      const auto& camera = client.model().cameras().front().name;
      const auto image = client.wait_for_image(camera, client.image_count(camera), timeout);
      const std::string error = image ? save_image(*image, options.out) : "no image arrived";
      if (error.empty()) {
        std::printf("- saved the %s frame (%ux%u, arms reaching out) to %s\n", camera.c_str(), image->width(),
                    image->height(), options.out.c_str());
      } else {
        std::fprintf(stderr, "  no %s image could be saved to %s: %s\n", camera.c_str(), options.out.c_str(),
                     error.c_str());
        ++failures;
      }
      run_steps(homing);
    }
  }
  hal.reset();
  if (failures) std::fprintf(stderr, "nuno demo: %d step(s) failed\n", failures);
  else std::printf("nuno demo: done\n");
  context.exit_code = failures ? 1 : 0;
}

}  // namespace

void add_demo_command(CLI::App& app, Context& context) {
  auto options = std::make_shared<DemoOptions>();
  auto* demo = app.add_subcommand(
      "demo", "start the simulated NEXTAGE (unless a nuno-hal already serves the domain), move the head and both "
              "arms, print live joint states, save a head-camera frame");
  demo->add_option("--config", options->config, "nuno-hal config to start with")->capture_default_str();
  demo->add_option("--out", options->out, "where to save the camera frame (PNG)")->capture_default_str();
  demo->add_option("--hal", options->hal, "the nuno-hal binary")->capture_default_str();
  demo->add_option("--timeout", options->timeout_s, "seconds to wait for each step")->capture_default_str();
  demo->callback([&context, options] { run_demo(context, *options); });
}

}  // namespace nuno::cli
