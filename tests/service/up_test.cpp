// The sim profile as a user brings it up where systemd is not PID 1: `nuno up sim` from the
// build tree's units, `nuno status`, kill -9 of each service in turn (restarted, the others
// keep running, the stack answers again), `nuno down`. Then a profile of one's own with a
// learner.conf, `nuno up PROFILE --with learner`: kill -9 of the learner mid-run, which is
// restarted and continues the run from its last checkpoint to the end. Then a nuno-hal whose
// driver call hangs, restarted by the watchdog; last, `nuno up robot` against the robot
// emulator.

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>
#include <thread>

#include <gtest/gtest.h>

#include <unistd.h>

#include "child_process.hpp"
#include "supervisor.hpp"

namespace nuno {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr const char* kNuno = NUNO_BIN_DIR "/nuno";

class UpTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Short: the notify sockets' paths must fit in 107 bytes.
    run_dir_ = fs::temp_directory_path() / ("nut-" + std::to_string(getpid()));
    fs::remove_all(run_dir_);
    fs::create_directories(run_dir_);
  }
  static void TearDownTestSuite() {
    nuno({"down"});
    fs::remove_all(run_dir_);
  }
  static testing::RunResult nuno(const std::vector<std::string>& args, std::chrono::milliseconds timeout = 120s) {
    return testing::run(kNuno, args, env(), timeout);
  }
  static std::map<std::string, std::string> env() {
    auto vars = extra_env_;
    vars["ROS_DOMAIN_ID"] = std::to_string(testing::test_domain(17));
    vars["NUNO_RUN_DIR"] = run_dir_.string();
    return vars;
  }
  static cli::StackState state() {
    cli::StackState s;
    cli::read_stack_state(run_dir_ / "nextage", s);
    return s;
  }
  static cli::UnitStatus unit(const std::string& name) {
    for (const auto& u : state().units)
      if (u.unit == name) return u;
    return {};
  }
  /// `name` active again after `restarts` restarts, within 30 s.
  static std::optional<cli::UnitStatus> wait_active(const std::string& name, int restarts) {
    for (auto deadline = std::chrono::steady_clock::now() + 30s; std::chrono::steady_clock::now() < deadline;) {
      const auto u = unit(name);
      if (u.state == "active" && u.restarts >= restarts) return u;
      std::this_thread::sleep_for(100ms);
    }
    return std::nullopt;
  }
  /// The stack answers: the HAL's state, a camera image with perception's candidates drawn, a
  /// skill request answered (refused: out of reach, so that nothing moves).
  static void expect_answering(const std::string& after) {
    const auto hal = nuno({"robot", "state", "--timeout", "10"});
    EXPECT_EQ(hal.exit_code, 0) << after << ": nuno robot state\n" << hal.out << hal.err;
    const fs::path png = run_dir_ / "show.png";
    const auto perception = nuno({"perception", "show", "--out", png.string(), "--wait", "20"});
    EXPECT_EQ(perception.exit_code, 0) << after << ": nuno perception show\n" << perception.out << perception.err;
    const auto skill = nuno({"skill", "pick-place", "--pick", "0.80", "0.0", "--drop", "0.40", "0.0", "--timeout", "20"});
    EXPECT_NE((skill.out + skill.err).find("out of reach"), std::string::npos)
        << after << ": nuno skill pick-place\n" << skill.out << skill.err;
  }

  static inline fs::path run_dir_;
  static inline std::map<std::string, std::string> extra_env_;  // ROS_MASTER_URI for the robot profile
};

TEST_F(UpTest, TheSimProfileComesUpAndHealsAfterKillMinus9OfEachService) {
  const auto up = nuno({"up", "sim"});
  ASSERT_EQ(up.exit_code, 0) << up.out << up.err;
  EXPECT_NE(up.out.find("nuno-hal@nextage.service           active"), std::string::npos) << up.out;

  const auto status = nuno({"status"});
  EXPECT_EQ(status.exit_code, 0) << status.out << status.err;
  for (const char* shown : {"nuno-hal@nextage.service", "nuno-perception@nextage.service", "nuno-skills@nextage.service",
                            "rt/nextage/joint_states", "rt/nextage/perception/grasp_candidates",
                            "rt/nextage/skills/result"})
    EXPECT_NE(status.out.find(shown), std::string::npos) << shown << " not in:\n" << status.out;
  expect_answering("after nuno up");

  const std::vector<std::string> units{"nuno-hal@nextage.service", "nuno-perception@nextage.service",
                                       "nuno-skills@nextage.service"};
  for (const std::string& killed : units) {
    const auto before = state();
    const int pid = unit(killed).pid;
    ASSERT_GT(pid, 0) << killed;
    ASSERT_EQ(kill(pid, SIGKILL), 0) << killed;
    const auto again = wait_active(killed, unit(killed).restarts + 1);
    ASSERT_TRUE(again) << killed << " not restarted:\n" << nuno({"status", "--no-topics"}).out;
    EXPECT_NE(again->pid, pid);
    for (const auto& other : before.units) {
      if (other.unit != killed) {
        EXPECT_EQ(unit(other.unit).pid, other.pid) << other.unit << " was restarted too";
      }
    }
    expect_answering("after kill -9 of " + killed);
  }

  std::vector<int> pids;
  for (const auto& u : state().units) pids.push_back(u.pid);
  const auto down = nuno({"down"});
  EXPECT_EQ(down.exit_code, 0) << down.out << down.err;
  for (int pid : pids) EXPECT_NE(kill(pid, 0), 0) << "pid " << pid << " still runs after nuno down";
  const auto after = nuno({"status", "--no-topics"});
  EXPECT_EQ(after.exit_code, 3) << after.out;
  EXPECT_NE(after.out.find("nothing is up"), std::string::npos) << after.out;
}

TEST_F(UpTest, TheLearnerUnitResumesItsRunAfterKillMinus9AndFinishesIt) {
  // A profile of one's own: the fast-clock simulation, perception, skills, and a learner.conf
  // with relative paths (from its folder).
  const fs::path profile = run_dir_ / "train", demos = run_dir_ / "demos", run = run_dir_ / "run";
  fs::create_directories(profile);
  const fs::path configs = fs::path(NUNO_DEPLOY_DIR) / "config";
  fs::create_symlink(configs / "hal-sim-fast.conf", profile / "hal.conf");
  fs::create_symlink(configs / "perception.conf", profile / "perception.conf");
  fs::create_symlink(configs / "skills.conf", profile / "skills.conf");
  const auto without = nuno({"up", profile.string(), "--with", "learner"});
  EXPECT_EQ(without.exit_code, 1);
  EXPECT_NE(without.err.find("has no learner.conf"), std::string::npos) << without.err;

  // Demonstrations first, on the stack without the learner.
  auto r = nuno({"up", profile.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = nuno({"teach", "--dataset", demos.string(), "--scripted", "--seed", "5", "--episodes", "1", "--max-steps", "2"},
           300s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = nuno({"dataset", "label", demos.string(), "--episode", "0", "--frame", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  ASSERT_EQ(nuno({"down"}).exit_code, 0);

  std::ofstream(profile / "learner.conf") << "[train]\ndemos = ../demos\nout = ../run\nmethod = ga-gail\n"
                                             "iterations = 2\nepisodes = 1\nsteps = 2\nseed = 3\nthreads = 1\n";
  r = nuno({"up", profile.string(), "--with", "learner"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("nuno-learner@nextage.service       active"), std::string::npos) << r.out;
  const auto rows = [&] {
    std::ifstream in(run / "metrics.csv");
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
  };
  const std::string learner = "nuno-learner@nextage.service";
  const auto wait_for = [&](const std::function<bool()>& done, std::chrono::seconds timeout) {
    for (auto deadline = std::chrono::steady_clock::now() + timeout; std::chrono::steady_clock::now() < deadline;) {
      if (done()) return true;
      std::this_thread::sleep_for(200ms);
    }
    return false;
  };
  // Killed once the first iteration's checkpoint is written, during the second.
  ASSERT_TRUE(wait_for([&] { return fs::exists(run / "checkpoint" / "trainer.txt"); }, 300s))
      << nuno({"status", "--no-topics"}).out;
  const int pid = unit(learner).pid;
  ASSERT_GT(pid, 0);
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  ASSERT_TRUE(wait_for([&] { return unit(learner).state == "inactive"; }, 300s)) << nuno({"status", "--no-topics"}).out;
  const auto done = unit(learner);
  EXPECT_EQ(done.detail, "exited with code 0");
  EXPECT_EQ(done.restarts, 1);
  const auto metrics = rows();
  ASSERT_EQ(metrics.size(), 3u) << "a header and iterations 1 and 2, once each";
  EXPECT_EQ(metrics[1].rfind("1,", 0), 0u) << metrics[1];
  EXPECT_EQ(metrics[2].rfind("2,", 0), 0u) << metrics[2];
  std::ifstream log_file(done.log);
  const std::string log((std::istreambuf_iterator<char>(log_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("resumed " + run.string() + " at iteration 1"), std::string::npos) << log;
  EXPECT_NE(log.find("done: "), std::string::npos) << log;
  // The rest of the stack kept running.
  for (const auto& u : state().units) {
    if (u.unit != learner) {
      EXPECT_EQ(u.restarts, 0) << u.unit;
    }
  }
  EXPECT_EQ(nuno({"down"}).exit_code, 0);
}

TEST_F(UpTest, TheWatchdogRestartsAServiceWhoseDriverCallHangs) {
  // nuno-hal with the fake driver, whose joint-state read hangs for good 1 s after start: the
  // service says it is unhealthy, withholds its watchdog pings, and `nuno up` kills and
  // restarts it per the unit's WatchdogSec= and Restart=; the others keep running.
  const fs::path profile = run_dir_ / "hang";
  fs::create_directories(profile);
  std::ofstream(profile / "hal.conf") << "[hal]\nrobot = nextage\ndriver = fake\njoint_states_rate_hz = 200\n"
                                         "[fake]\nstall_joint_states_at_s = 1\nstall_joint_states_for_s = 600\n";
  const fs::path configs = fs::path(NUNO_DEPLOY_DIR) / "config";
  fs::create_symlink(configs / "perception.conf", profile / "perception.conf");
  fs::create_symlink(configs / "skills.conf", profile / "skills.conf");
  const auto up = nuno({"up", profile.string()});
  ASSERT_EQ(up.exit_code, 0) << up.out << up.err;
  const std::string hal = "nuno-hal@nextage.service";
  const int pid = unit(hal).pid;
  const auto others = state().units;
  const auto again = wait_active(hal, 1);  // unhealthy after 6 s, killed about 10 s later
  ASSERT_TRUE(again) << hal << " not restarted:\n" << nuno({"status", "--no-topics"}).out;
  EXPECT_NE(again->pid, pid);
  std::ifstream log_file(again->log);
  const std::string log((std::istreambuf_iterator<char>(log_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("unhealthy: the joint_states loop has not turned for"), std::string::npos) << log;
  EXPECT_NE(log.find("watchdog: no WATCHDOG=1 within WatchdogSec=; killed by SIGABRT"), std::string::npos) << log;
  for (const auto& other : others) {
    if (other.unit != hal) {
      EXPECT_EQ(unit(other.unit).pid, other.pid) << other.unit << " was restarted too";
    }
  }
  EXPECT_EQ(nuno({"down"}).exit_code, 0);
}

TEST_F(UpTest, TheRobotProfileComesUpAgainstTheRobotEmulatorAndHealsAfterKillMinus9OfNunoHal) {
#ifndef NUNO_HAVE_NEXTAGE_ROS1
  GTEST_SKIP() << "built with -DNUNO_NEXTAGE_ROS1=OFF: no nextage-ros1 driver, no emulator";
#endif
  // `nuno up robot` as on the robot PC, the NEXTAGE's ROS master in ROS_MASTER_URI; the
  // emulator (over the simulated robot and cloth) stands in for the robot.
  const std::string port = std::to_string(testing::free_loopback_port());
  extra_env_ = {{"ROS_MASTER_URI", "http://127.0.0.1:" + port},
                {"ROS_LOG_DIR", (run_dir_ / "ros-log").string()}};
  auto robot_env = env();
  testing::ChildProcess master("/usr/bin/rosmaster", {"--core", "-p", port}, robot_env);
  testing::ChildProcess robot(NUNO_BIN_DIR "/nuno-nextage-emulator", {"--robot", "sim", "--camera-rate-hz", "10"},
                              robot_env);
  for (int i = 0; i < 600 && robot.stdout_text().find("serving") == std::string::npos; ++i) std::this_thread::sleep_for(100ms);
  ASSERT_NE(robot.stdout_text().find("serving"), std::string::npos) << robot.stdout_text() << robot.stderr_text();

  const auto up = nuno({"up", "robot"});
  ASSERT_EQ(up.exit_code, 0) << up.out << up.err;
  const std::string hal = "nuno-hal@nextage.service";
  const auto robot_state = [&](const std::string& after) {
    const auto state = nuno({"robot", "state", "--timeout", "10"});
    EXPECT_EQ(state.exit_code, 0) << after << "\n" << state.out << state.err;
    EXPECT_NE(state.out.find("driver: nextage-ros1 (active)"), std::string::npos) << after << "\n" << state.out;
  };
  robot_state("after nuno up robot");
  const auto reset = nuno({"skill", "reset", "--count", "1", "--timeout", "60"});
  EXPECT_NE(reset.out.find("reset: SUCCEEDED"), std::string::npos) << reset.out << reset.err;

  const int pid = unit(hal).pid;
  ASSERT_GT(pid, 0);
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  const auto again = wait_active(hal, 1);
  ASSERT_TRUE(again) << hal << " not restarted:\n" << nuno({"status", "--no-topics"}).out;
  robot_state("after kill -9 of nuno-hal");
  EXPECT_EQ(nuno({"down"}).exit_code, 0);
  extra_env_.clear();
}

}  // namespace
}  // namespace nuno
