// The tasks nuno train learns: the paper's settings of each, a robot's environment of the
// task, and the initial states the simulation lays out for eval and the test trials.

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "learner_app.hpp"
#include "nuno/common/paths.hpp"
#include "nuno/learner_service/folding_environment.hpp"
#include "nuno/learner_service/handkerchief_environment.hpp"

namespace nuno::learner_app {

const TaskParameters& task_parameters(const std::string& task) {
  // The paper's tables: "Parameter setting of GA-GAIL algorithm" of the handkerchief task and
  // of the folding task (shirt and shorts differ in T only).
  static const TaskParameters kHandkerchief{
      .steps = 30, .iterations = 14, .eta = 1.0, .sigma = 0.05, .discriminator_epochs = 5, .generator_epochs = 10,
      .folding = false, .measure = "red share of the cloth", .measure_short = "red share",
      .measure_column = "red_share_of_cloth",
      .success = "red share of the cloth > 0.80 at the end", .test_init = "flat-green", .test_init_text = "flat green-up",
      .eval_inits = "flat-green,flat-red,crumpled,random"};
  static const TaskParameters kShirt{
      .steps = 3, .iterations = 13, .eta = 0.7, .sigma = 0.03, .discriminator_epochs = 10, .generator_epochs = 20,
      .folding = true, .measure = "goal silhouette IoU", .measure_short = "goal silhouette IoU",
      .measure_column = "goal_silhouette_iou",
      .success = "folded at the end: the simulation's goal silhouette IoU >= 0.70, folds within 0.04 m",
      .test_init = "straight", .test_init_text = "laid out straight", .eval_inits = "straight,turned"};
  static const TaskParameters kShorts = [] {
    TaskParameters p = kShirt;
    p.steps = 2;
    p.iterations = 11;
    return p;
  }();
  if (task == "handkerchief") return kHandkerchief;
  if (task == "shirt") return kShirt;
  if (task == "shorts") return kShorts;
  throw SettingsError("task '" + task + "' is not one nuno train learns (fix: " + kTaskNames + ")");
}

namespace {

/// `nuno sim reset --scene SCENE --seed SEED` on the robot's domain, as a child.
void lay_out_scene(const std::string& scene, unsigned long long seed, const RobotAt& where) {
  const std::string nuno = (common::executable_dir() / "nuno").string();
  std::vector<std::string> args{nuno, "--domain", std::to_string(where.domain), "--robot", where.robot,
                                "sim", "reset", "--scene", scene, "--seed", std::to_string(seed % 4294967296ull)};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    // A group of its own: a Ctrl-C in the terminal is nuno-learner's to handle (it finishes
    // the iteration), not a kill of the reset half done.
    setpgid(0, 0);
    sigset_t all;
    sigfillset(&all);
    pthread_sigmask(SIG_UNBLOCK, &all, nullptr);
    // Its cloth-state lines would break up the trial lines; its errors still show.
    if (const int null = open("/dev/null", O_WRONLY); null >= 0) dup2(null, STDOUT_FILENO);
    execv(nuno.c_str(), argv.data());
    std::fprintf(stderr, "nuno-learner: cannot run %s: %s\n", nuno.c_str(), std::strerror(errno));
    _exit(127);
  }
  int status = 0;
  if (pid < 0 || waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("`nuno sim reset --scene " + scene + " --seed " + std::to_string(seed % 4294967296ull) +
                             "` for robot " + where.robot + " on domain " + std::to_string(where.domain) +
                             " failed (above); the simulation lays scenes out, a real robot cannot");
  // Images in flight were taken before the cloth settled: the trial starts from a later one.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
}

class HandkerchiefRobot final : public TaskRobot {
 public:
  HandkerchiefRobot(common::DdsNode& node, learner_service::HandkerchiefSettings settings,
                    common::ShutdownSignal* shutdown)
      : env_(node, std::move(settings), shutdown) {}
  learner::Environment& environment() override { return env_; }
  const sensor_msgs::msg::Image& image() const override { return env_.scene().image; }
  double measure() const override { return env_.scene().candidates.red_share_of_cloth(); }
  const learner_service::EnvironmentTiming& timing() const override { return env_.timing(); }

 private:
  learner_service::HandkerchiefEnvironment env_;
};

class FoldingRobot final : public TaskRobot {
 public:
  FoldingRobot(common::DdsNode& node, learner_service::FoldingSettings settings, common::ShutdownSignal* shutdown)
      : env_(node, std::move(settings), shutdown) {}
  learner::Environment& environment() override { return env_; }
  const sensor_msgs::msg::Image& image() const override { return env_.scene().image; }
  double measure() const override { return env_.truth() ? env_.truth()->goal_silhouette_iou() : 0.0; }
  const learner_service::EnvironmentTiming& timing() const override { return env_.timing(); }

 private:
  learner_service::FoldingEnvironment env_;
};

}  // namespace

std::unique_ptr<TaskRobot> make_task_robot(const std::string& task, common::DdsNode& node, const RobotAt& where,
                                           bool laid_out, common::ShutdownSignal* shutdown) {
  if (!task_parameters(task).folding) {
    learner_service::HandkerchiefSettings settings;
    settings.robot = where.robot;
    if (laid_out) settings.reset_pick_places = 0;
    return std::make_unique<HandkerchiefRobot>(node, std::move(settings), shutdown);
  }
  learner_service::FoldingSettings settings;
  settings.robot = where.robot;
  settings.garment = task;
  // The paper's "spread by a human": the simulation spreads the garment, from the episode's seed.
  if (!laid_out) settings.lay_out = [task, where](std::uint64_t seed) { lay_out_scene(task, seed, where); };
  return std::make_unique<FoldingRobot>(node, std::move(settings), shutdown);
}

void lay_out_init(const std::string& task, const std::string& init, unsigned long long seed, const RobotAt& where) {
  if (init == "random") return;
  const bool folding = task_parameters(task).folding;
  try {
    // The garment's scene with seed 0 lies straight, with any other seed turned and shifted.
    if (folding) lay_out_scene(task, init == "straight" ? 0 : std::max<unsigned long long>(seed, 1), where);
    else lay_out_scene(init, seed, where);
  } catch (const std::exception& e) {
    throw std::runtime_error("initial state " + init + ": " + e.what());
  }
}

}  // namespace nuno::learner_app
