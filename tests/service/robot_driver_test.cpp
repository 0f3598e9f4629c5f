// `driver = nextage-ros1` is the only change: the robot emulator (over the simulated robot,
// cloth and camera) stands in for the NEXTAGE on a rosmaster started here (ROS_MASTER_URI);
// nuno-hal runs the sim profile's config with its driver line changed, nuno-perception and
// nuno-skills as for the simulation. Then what a user
// does: nuno robot move, nuno skill pick-place, nuno teach, nuno train — and a robot that
// freezes and comes back, seen on hal/state.

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "child_process.hpp"

namespace nuno {
namespace {

using json = nlohmann::json;
constexpr const char* kNuno = NUNO_BIN_DIR "/nuno";

class RobotDriverTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string bin = NUNO_BIN_DIR;
    const std::string port = std::to_string(testing::free_loopback_port());
    master_uri_ = "http://127.0.0.1:" + port;
    env_ = {{"ROS_DOMAIN_ID", std::to_string(testing::test_domain(20))},
            {"ROS_LOG_DIR", (std::filesystem::temp_directory_path() / "nuno-robot-driver-ros").string()}};
    // As for any ROS 1 node, the robot's master is in the environment.
    env_["ROS_MASTER_URI"] = master_uri_;
    master_ = new testing::ChildProcess("/usr/bin/rosmaster", {"--core", "-p", port}, env_);
    robot_ = new testing::ChildProcess(bin + "/nuno-nextage-emulator", {"--robot", "sim", "--camera-rate-hz", "10"}, env_);
    // The robot is up before nuno-hal starts, as on a real robot (nuno-hal waits 10 s for it).
    for (int i = 0; i < 600 && robot_->stdout_text().find("serving") == std::string::npos; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    // The sim profile's HAL config with its driver line changed: the swap. The other changes
    // are this test machine's (no real-time priority, a slower camera, the URDF's path).
    std::ifstream in(std::string(NUNO_DEPLOY_DIR) + "/config/hal-sim.conf");
    std::stringstream text;
    text << in.rdbuf();
    std::string config = text.str();
    config = std::regex_replace(config, std::regex("\ndriver = sim\n"), "\ndriver = nextage-ros1\n");
    config = std::regex_replace(config, std::regex("\nrealtime_priority = [0-9]+\n"), "\nrealtime_priority = 0\n");
    config = std::regex_replace(config, std::regex("\ncamera_rate_hz = [0-9]+\n"), "\ncamera_rate_hz = 10\n");
    config = std::regex_replace(config, std::regex("\nurdf = urdf/"), "\nurdf = " + std::string(NUNO_DEPLOY_DIR) + "/urdf/");
    const auto hal_config = testing::write_temp_file("robot-driver-hal.conf", config);
    hal_ = new testing::ChildProcess(bin + "/nuno-hal", {"--config", hal_config.string()}, env_);
    perception_ = new testing::ChildProcess(
        bin + "/nuno-perception", {"--config", testing::write_temp_file("robot-driver-perception.conf", "[perception]\n").string()},
        env_);
    skills_ = new testing::ChildProcess(
        bin + "/nuno-skills", {"--config", testing::write_temp_file("robot-driver-skills.conf", "[skills]\n").string()}, env_);
  }
  static void TearDownTestSuite() {
    for (auto* p : {skills_, perception_, hal_, robot_, master_}) delete p;
  }

  static testing::RunResult nuno(const std::vector<std::string>& args, int timeout_s = 120) {
    return testing::run(kNuno, args, env_, std::chrono::seconds(timeout_s));
  }
  static std::string logs() {
    return "\n--- nuno-hal:\n" + hal_->stderr_text() + "\n--- emulator:\n" + robot_->stdout_text() + robot_->stderr_text() +
           "\n--- nuno-skills:\n" + skills_->stderr_text();
  }
  // Polls `nuno robot state` until `text` shows in it.
  static bool state_shows(const std::string& text, int timeout_s = 30) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
    while (std::chrono::steady_clock::now() < deadline) {
      if (nuno({"robot", "state", "--timeout", "5"}).out.find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
    return false;
  }

  // Polls the latched rt/nextage/hal/state until `text` shows in its YAML.
  static bool hal_state_shows(const std::string& text, int timeout_s = 20) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
    while (std::chrono::steady_clock::now() < deadline) {
      if (nuno({"topic", "echo", "rt/nextage/hal/state", "--once", "--wait", "5"}).out.find(text) != std::string::npos)
        return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
    return false;
  }

  static inline std::string master_uri_;
  static inline std::map<std::string, std::string> env_;
  static inline testing::ChildProcess *master_, *robot_, *hal_, *perception_, *skills_;
  std::filesystem::path dir_ = std::filesystem::temp_directory_path() / ("nuno-robot-driver-" + std::to_string(getpid()));
};

TEST_F(RobotDriverTest, RobotMoveAndSkillPickPlaceRunOnTheRobotsRos1Interface) {
  ASSERT_TRUE(state_shows("driver: nextage-ros1 (active)")) << logs();
  const auto moved = nuno({"robot", "move", "head", "HEAD_JOINT0=0.2"});
  ASSERT_EQ(moved.exit_code, 0) << moved.out << moved.err << logs();
  const auto state = nuno({"robot", "state"}).out;
  const std::smatch m = [&] {
    std::smatch found;
    std::regex_search(state, found, std::regex("HEAD_JOINT0 +(-?[0-9.]+)"));
    return found;
  }();
  ASSERT_FALSE(m.empty()) << state;
  EXPECT_NEAR(std::stod(m[1]), 0.2, 0.02) << state;
  ASSERT_EQ(nuno({"robot", "move", "head", "HEAD_JOINT0=0"}).exit_code, 0);

  // The cloth's nearest candidate, dropped at the middle drop point: as a person would.
  const auto shown = nuno({"perception", "show", "--json", "--wait", "30"});
  ASSERT_EQ(shown.exit_code, 0) << shown.err;
  const json candidates = json::parse(shown.out);
  ASSERT_TRUE(candidates.value("cloth_found", false)) << shown.out;
  const json* nearest = &candidates["picks"][0];
  for (const auto& p : candidates["picks"])
    if (p["x_m"].get<double>() < (*nearest)["x_m"].get<double>()) nearest = &p;
  const auto done = nuno({"skill", "pick-place", "--pick", std::to_string((*nearest)["x_m"].get<double>()),
                          std::to_string((*nearest)["y_m"].get<double>()), "--drop", "0.45", "0.0", "--timeout", "120"},
                         150);
  EXPECT_NE(done.out.find("SUCCEEDED"), std::string::npos) << done.out << done.err << logs();
}

TEST_F(RobotDriverTest, TeachAndTrainRunOnTheRobotsRos1Interface) {
  const std::string demos = (dir_ / "demos").string(), run = (dir_ / "run").string();
  auto r = nuno({"teach", "--dataset", demos, "--scripted", "--seed", "5", "--episodes", "1", "--max-steps", "1"}, 300);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << logs();
  r = nuno({"dataset", "label", demos, "--episode", "0", "--frame", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = nuno({"train", "--demos", demos, "--episodes", "1", "--steps", "1", "--iterations", "1", "--threads", "1", "--out", run},
           400);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << logs();
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(run) / "metrics.csv"));
  std::filesystem::remove_all(dir_);
}

TEST_F(RobotDriverTest, AFrozenRobotShowsAsAFaultAndActivationWorksWhenItIsBack) {
  ASSERT_TRUE(state_shows("(active)")) << logs();
  ASSERT_EQ(kill(robot_->pid(), SIGSTOP), 0);  // the robot goes silent
  EXPECT_TRUE(hal_state_shows("no joint_states from the robot")) << logs();
  EXPECT_TRUE(hal_state_shows("lifecycle_state: 1"));  // INACTIVE
  EXPECT_NE(nuno({"robot", "activate", "--timeout", "3"}).exit_code, 0) << "activation is refused while it lasts";
  ASSERT_EQ(kill(robot_->pid(), SIGCONT), 0);
  EXPECT_TRUE(hal_state_shows("fault: ''")) << logs();
  const auto activate = nuno({"robot", "activate", "--timeout", "20"});
  EXPECT_EQ(activate.exit_code, 0) << activate.out << activate.err << logs();
  EXPECT_TRUE(state_shows("(active)")) << logs();
}

}  // namespace
}  // namespace nuno
