// nuno-learner train: GA-GAIL (or a baseline) on a task (handkerchief, shirt, shorts) through
// the robot's topics, from a dataset recorded with nuno teach. Writes RUN/run.txt,
// RUN/metrics.csv (a row per iteration), RUN/checkpoint and RUN/curve.png (after every
// iteration), RUN/test.csv with --test-trials; --scenes runs episodes on several robots (one
// per domain) at once; --resume continues; Ctrl-C finishes the running iteration, saves and
// exits; a second Ctrl-C stops after the running step and loses that iteration.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <stdexcept>

#include "learner_app.hpp"
#include "nuno/common/service_notify.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/learner/files.hpp"
#include "nuno/learner/runtime.hpp"

namespace nuno::learner_app {
namespace {

namespace fs = std::filesystem;

/// Thrown out of an iteration by a second Ctrl-C.
struct StoppedNow {};

/// What the scenes' environments share: the status board, Ctrl-C, the sample count.
struct SharedProgress {
  SharedProgress(StatusBoard& b, common::ShutdownSignal& s, bool service) : board(b), shutdown(s), service(service) {}
  StatusBoard& board;
  common::ShutdownSignal& shutdown;
  const bool service;  // TrainOptions::service: the first SIGTERM stops now
  common::ProgressWatchdog watchdog;  // every reset and pick-and-drop is progress
  std::mutex mutex;  // the scenes step on threads of their own: everything here under it
  const char* step_name = "pick-and-drop";  // what a step is: "pick-and-drop" or "fold"
  bool announced = false;
  std::int64_t steps_taken = 0;
  std::uint32_t ended_episodes = 0;  // of the running iteration: all T steps done, or aborted
};

/// The task environment of one scene, also counting how its episodes end (success is the
/// paper's: the task's goal test at the episode's last frame), telling the status board about
/// every step, and seeing Ctrl-C between steps.
class ScoredEnvironment final : public learner::Environment {
 public:
  ScoredEnvironment(TaskRobot& robot, SharedProgress& shared, int steps_per_episode)
      : robot_(robot), env_(robot.environment()), shared_(shared), steps_per_episode_(steps_per_episode) {}
  struct Tally {
    int episodes = 0, successes = 0, reached = 0;  // reached: a goal state at some frame of the episode
    double final_measure_sum = 0;                  // TaskRobot::measure of the episodes' last frames
    learner_service::EnvironmentTiming timing;     // since the last call

    void add(const Tally& other) {
      episodes += other.episodes, successes += other.successes, reached += other.reached;
      final_measure_sum += other.final_measure_sum;
      timing.add(other.timing);
    }
  };
  /// Closes the running episode's count; returns the tally since the last call.
  Tally take_tally() {
    close_episode();
    Tally t = tally_;
    t.timing = robot_.timing().since(timing_);
    timing_ = robot_.timing();
    tally_ = {};
    return t;
  }

 private:
  void close_episode() {
    if (!running_) return;
    running_ = false;
    ++tally_.episodes;
    tally_.successes += env_.is_goal();
    tally_.reached += reached_;
    tally_.final_measure_sum += robot_.measure();
  }
  int do_action_count() const override { return env_.action_count(); }
  // Between robot actions: the first Ctrl-C lets the iteration finish, the second stops here
  // (a service stops at the first: systemd waits TimeoutStopSec=, not an iteration).
  void check_shutdown() {
    shared_.watchdog.beat();
    const int signals = shared_.shutdown.count();
    if (signals >= 2 || (signals == 1 && shared_.service)) throw StoppedNow{};
    std::lock_guard lock(shared_.mutex);
    if (signals == 1 && !shared_.announced) {
      shared_.announced = true;
      shared_.board.break_line();
      std::fprintf(stderr, "Ctrl-C: finishing iteration %u (then saved); Ctrl-C again to stop after this "
                           "%s and lose it\n", shared_.board.status().iteration() + 1, shared_.step_name);
    }
  }
  void do_reset(std::uint64_t seed) override {
    check_shutdown();
    close_episode();
    {
      std::lock_guard lock(shared_.mutex);
      auto& s = shared_.board.status();
      s.episode(std::min(s.episode() + 1, s.episodes_per_iteration()));
      shared_.board.publish(shared_.steps_taken);
    }
    try {
      env_.reset(seed);
    } catch (const std::exception&) {
      // A stop that came during the reset (a garment's lay-out is a child process, which
      // systemd stops with the rest of the unit) is a stop, not a failure.
      if (shared_.shutdown.count() > 0) throw StoppedNow{};
      throw;
    }
    running_ = true;
    reached_ = env_.is_goal();
    episode_steps_ = 0;
  }
  learner::StepResult do_step(int action) override {
    check_shutdown();
    learner::StepResult r = env_.step(action);
    std::lock_guard lock(shared_.mutex);
    auto& s = shared_.board.status();
    bool ended = r.aborted;
    if (!r.aborted) {
      reached_ = reached_ || env_.is_goal();
      ++shared_.steps_taken;
      ended = ++episode_steps_ == steps_per_episode_;
      s.samples(s.samples() + 1);
    } else {
      s.message(r.abort_reason);
    }
    // The iteration's last episode has ended: the networks' updates come next.
    if (ended && ++shared_.ended_episodes == s.episodes_per_iteration()) s.state("updating");
    shared_.board.publish(shared_.steps_taken);
    return r;
  }
  const learner::Observation& do_observation() const override { return env_.observation(); }
  bool do_is_goal() const override { return env_.is_goal(); }
  double do_evaluation_reward() const override { return env_.evaluation_reward(); }
  bool do_steps_concurrently() const override { return env_.steps_concurrently(); }

  TaskRobot& robot_;
  learner::Environment& env_;
  SharedProgress& shared_;
  const int steps_per_episode_;
  int episode_steps_ = 0;
  bool running_ = false, reached_ = false;
  Tally tally_;
  learner_service::EnvironmentTiming timing_;
};

// The trainer's columns, then how the episodes ended and where their wall time went
// (generation_seconds = reset + skill + scene + the policy's forward passes).
std::string csv_header(const TaskParameters& task) {
  const std::string measure = task.measure_column;
  return learner::IterationLog::csv_header() + ",success_rate,mean_final_" + measure +
         ",goal_reached_rate,reset_seconds,skill_seconds,skill_planning_seconds,scene_seconds,test_success_rate,"
         "test_mean_final_" + measure;
}

std::string test_csv_header(const TaskParameters& task) {
  return std::string("iteration,trial,seed,steps,aborted,final_") + task.measure_column + ",success,goal_reached_at_step";
}

/// The iteration's test trials (--test-trials): what the paper's learning curves show.
struct TestTally {
  int trials = 0, successes = 0;
  double final_measure_sum = 0;
  /// NaN without trials: an empty cell of the curve.
  double success_rate() const { return trials ? static_cast<double>(successes) / trials : std::nan(""); }
  double mean_final_measure() const { return trials ? final_measure_sum / trials : std::nan(""); }
};

// `trials` trials of T steps from the task's test_init, laid out by the simulation on the
// robot `where`, with the policy as it is after `iteration`; a row each in test.csv. A first
// Ctrl-C skips the trials not started yet.
TestTally test_policy(TaskRobot& robot, const learner::Generator& policy, int iteration, int trials, const RunSpec& spec,
                      const RobotAt& where, common::ShutdownSignal& shutdown, StatusBoard& board,
                      const fs::path& test_csv) {
  const TaskParameters& task = task_parameters(spec.task);
  TestTally tally;
  const bool fresh = !fs::exists(test_csv);  // also a run resumed with tests that had none
  std::ofstream csv(test_csv, std::ios::app);
  if (fresh) csv << test_csv_header(task) << "\n";
  for (int trial = 1; trial <= trials && shutdown.count() == 0; ++trial) {
    const std::uint64_t seed = spec.seed * 1000000 + static_cast<std::uint64_t>(iteration) * 100 + trial;
    lay_out_init(spec.task, task.test_init, seed, where);
    std::mt19937_64 rng(seed);
    const Trial t = run_trial(robot, seed, policy, spec.steps, rng);
    ++tally.trials;
    tally.successes += t.success;
    tally.final_measure_sum += t.measure.back();
    csv << iteration << ',' << trial << ',' << seed << ',' << t.steps << ',' << t.aborted() << ',' << t.measure.back()
        << ',' << t.success << ',' << t.goal_reached_at_step << "\n" << std::flush;
    board.break_line();
    std::fprintf(stderr, "  test trial %d/%d from %s: %s %.2f after %d steps: %s%s\n", trial, trials, task.test_init_text,
                 task.measure, t.measure.back(), t.steps, t.success ? "success" : (t.aborted() ? "aborted" : "failure"),
                 t.aborted() ? (" (" + t.abort_reason + ")").c_str() : "");
  }
  return tally;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// Keeps `csv`'s header and the rows of iterations up to `iteration` (its first column): a
/// run killed after writing an iteration's rows but before its checkpoint does that
/// iteration again, and must not count it twice. Replaced by a rename.
void keep_rows_up_to(const fs::path& csv, int iteration) {
  if (!fs::exists(csv)) return;
  std::ifstream in(csv);
  std::string kept, line;
  bool first = true;
  while (std::getline(in, line)) {
    if (first || std::atoi(line.c_str()) <= iteration) kept += line + "\n";
    first = false;
  }
  in.close();
  learner::write_file_whole(csv, kept);
}

void copy_log(const learner::IterationLog& log, nuno_msgs::msg::LearnerStatus& s) {
  s.iteration(static_cast<std::uint32_t>(log.iteration));
  s.samples(static_cast<std::uint64_t>(log.environment_steps));
  s.aborted_episodes(static_cast<std::uint32_t>(log.aborted_episodes));
  s.policy_entropy(static_cast<float>(log.mean_policy_entropy));
  s.demonstration_loss(static_cast<float>(log.demonstration_loss));
  s.goal_loss(static_cast<float>(log.goal_loss));
  s.generator_loss(static_cast<float>(log.generator_loss));
  s.demonstration_accuracy(static_cast<float>(log.demonstration_accuracy));
  s.demonstration_generated_accuracy(static_cast<float>(log.demonstration_generated_accuracy));
  s.goal_accuracy(static_cast<float>(log.goal_accuracy));
  s.goal_generated_accuracy(static_cast<float>(log.goal_generated_accuracy));
}

}  // namespace

int train_command(const RunSpec& spec, const TrainOptions& options, const Connection& connection,
                  common::ShutdownSignal& shutdown) {
  const fs::path& out = options.out;
  const int iterations = options.iterations, test_trials = options.test_trials;
  const TaskParameters& task = task_parameters(spec.task);
  const fs::path checkpoint = out / "checkpoint", metrics = out / "metrics.csv", run_txt = out / "run.txt",
                 test_csv = out / "test.csv";
  // A service continues its run after a restart; a person says --resume.
  const bool resume = options.resume || (options.service && fs::exists(run_txt));
  const std::string same_settings = options.service ? "put back the [train] settings it was started with"
                                                    : "resume with the same --task, --demos, --method, --episodes, "
                                                      "--steps, --seed, --discriminator-input-shift, "
                                                      "--discriminator-gradient-penalty and "
                                                      "--discriminator-gradient-penalty-on";
  if (resume) {
    if (!fs::exists(run_txt)) throw SettingsError(out.string() + " holds no run to resume (no run.txt); drop --resume");
    if (read_text(run_txt) != spec.describe())
      throw SettingsError(run_txt.string() + " was written with other settings; " + same_settings +
                          ", or choose another " + (options.service ? "out =" : "--out"));
  } else if (fs::exists(out) && !fs::is_empty(out)) {
    if (fs::exists(run_txt)) throw SettingsError(out.string() + " is not empty; continue it with --resume or choose another --out");
    throw SettingsError(out.string() + " is not empty and holds no run (no run.txt); choose another " +
                        (options.service ? "out =" : "--out"));
  }
  for (const std::string& robot : connection.robots)
    if (robot.empty() || robot.find_first_of("/ \t") != std::string::npos)
      throw SettingsError("--robots: '" + robot + "' is not a robot namespace (fix: names like sim0,sim1, without '/' or spaces)");
  if (connection.domain + connection.scenes - 1 > 232)
    throw SettingsError("--scenes " + std::to_string(connection.scenes) + " from --domain " +
                        std::to_string(connection.domain) + " goes past DDS domain 232; start lower");
  learner::set_compute_threads(connection.threads, 1);
  learner::reuse_freed_memory();
  learner::seed_torch(spec.seed);

  common::DdsNode node("nuno-learner", connection.domain);
  nuno_msgs::msg::LearnerStatus initial;
  initial.run(fs::absolute(out).string());
  initial.task(spec.task);
  initial.method(learner::method_name(learner::parse_method(spec.method)));
  initial.state("starting");
  initial.iterations(static_cast<std::uint32_t>(iterations));
  initial.episodes_per_iteration(static_cast<std::uint32_t>(spec.episodes));
  initial.samples_planned(static_cast<std::uint64_t>(iterations) * spec.episodes * spec.steps);
  initial.remaining_s(-1);
  StatusBoard board(node, initial);
  const auto fail = [&](const std::string& why) {
    board.break_line();
    board.status().state("failed");
    board.status().message(why);
    board.publish();
  };
  try {
    // A robot (a simulated scene) per domain, from connection.domain on; the status goes out
    // on the first. No shutdown signal for the environments: a step in progress finishes
    // (the robot is mid-motion); Ctrl-C is seen between steps.
    std::vector<std::unique_ptr<common::DdsNode>> scene_nodes;
    std::vector<std::unique_ptr<TaskRobot>> robots;
    std::vector<std::unique_ptr<ScoredEnvironment>> scenes;
    std::vector<learner::Environment*> envs;
    SharedProgress shared(board, shutdown, options.service);
    shared.step_name = task.folding ? "fold" : "pick-and-drop";
    const int scene_count = connection.robots.empty() ? connection.scenes : static_cast<int>(connection.robots.size());
    const RobotAt first{.domain = connection.domain,
                        .robot = connection.robots.empty() ? connection.robot : connection.robots.front()};
    for (int k = 0; k < scene_count; ++k) {
      common::DdsNode* scene_node = &node;
      RobotAt where = first;
      if (!connection.robots.empty()) {
        where.robot = connection.robots[static_cast<std::size_t>(k)];  // all on this node's domain
      } else if (k > 0) {
        where.domain = connection.domain + static_cast<std::uint32_t>(k);
        scene_nodes.push_back(std::make_unique<common::DdsNode>("nuno-learner", where.domain));
        scene_node = scene_nodes.back().get();
      }
      robots.push_back(make_task_robot(spec.task, *scene_node, where, /*laid_out=*/false, nullptr));
      scenes.push_back(std::make_unique<ScoredEnvironment>(*robots.back(), shared, spec.steps));
      envs.push_back(scenes.back().get());
    }
    // The episodes' counts summed over the scenes; their time split per scene (the scenes
    // run at once, so that is the iteration's wall time in each part).
    const auto take_tally = [&] {
      ScoredEnvironment::Tally sum;
      for (auto& scene : scenes) sum.add(scene->take_tally());
      const double n = static_cast<double>(scenes.size());
      sum.timing.reset_s /= n, sum.timing.step_skill_s /= n, sum.timing.step_planning_s /= n, sum.timing.step_scene_s /= n;
      return sum;
    };
    const auto trainer = [&] {
      try {
        return make_trainer(spec, envs);
      } catch (const std::exception& e) {  // the dataset: nothing a restart mends
        throw SettingsError(e.what());
      }
    }();
    // The test trials' scenes are laid out by the simulation: the first scene's robot.
    std::unique_ptr<TaskRobot> test_robot;
    if (test_trials > 0) test_robot = make_task_robot(spec.task, node, first, /*laid_out=*/true, nullptr);

    fs::create_directories(out);
    if (resume && read_text(metrics).rfind(csv_header(task) + "\n", 0) != 0)
      throw SettingsError(metrics.string() + " is not a metrics.csv of this version (fix: move the run folder away)");
    if (resume && fs::exists(checkpoint / "trainer.txt")) {
      trainer->load_checkpoint(checkpoint);
      keep_rows_up_to(metrics, trainer->iteration());
      keep_rows_up_to(test_csv, trainer->iteration());
      std::fprintf(stderr, "resumed %s at iteration %d\n", out.c_str(), trainer->iteration());
    } else if (resume) {
      // Killed before its first checkpoint: that iteration again, from the start.
      std::ofstream(metrics, std::ios::trunc) << csv_header(task) << "\n";
      fs::remove(test_csv);
    } else {
      std::ofstream(run_txt) << spec.describe();
      std::ofstream(metrics) << csv_header(task) << "\n";
    }
    board.status().iteration(static_cast<std::uint32_t>(trainer->iteration()));
    board.status().samples(static_cast<std::uint64_t>(trainer->iteration()) * spec.episodes * spec.steps);
    std::string robot_list;
    for (const auto& r : connection.robots) robot_list += (robot_list.empty() ? "" : ", ") + r;
    const std::string where =
        !connection.robots.empty()
            ? std::to_string(connection.robots.size()) + " robots at once (" + robot_list + ") on domain " +
                  std::to_string(connection.domain)
        : connection.scenes == 1 ? "domain " + std::to_string(connection.domain)
                                 : std::to_string(connection.scenes) + " scenes at once, domains " +
                                       std::to_string(connection.domain) + "-" +
                                       std::to_string(connection.domain + connection.scenes - 1);
    std::fprintf(stderr, "%s on the %s task: M %d x T %d, %d iterations (%lld samples), %s; status on %s\n",
                 board.status().method().c_str(), spec.task.c_str(), spec.episodes, spec.steps, iterations,
                 static_cast<long long>(board.status().samples_planned()), where.c_str(),
                 common::topics::learner_status().c_str());
    const auto progress = [&] {
      return "iteration " + std::to_string(trainer->iteration()) + "/" + std::to_string(iterations) + " done, " +
             out.string();
    };
    common::notify_ready(progress());
    struct Stopping {  // however train ends
      ~Stopping() { common::notify_stopping(); }
    } stopping;
    while (trainer->iteration() < iterations) {
      shared.watchdog.beat();
      board.status().state("collecting");
      shared.ended_episodes = 0;
      board.status().message("");  // an earlier iteration's abort reason is in its own line of the log
      board.status().episode(0);
      board.publish(shared.steps_taken);
      learner::IterationLog log;
      try {
        log = trainer->run_iteration();
      } catch (const StoppedNow&) {
        board.break_line();
        board.status().state("stopped");
        const std::string how = options.service ? "stopped" : "Ctrl-C twice";
        const std::string next = options.service ? "the next start continues" : "--resume continues";
        board.status().message(how + " during iteration " + std::to_string(trainer->iteration() + 1) + ": it is lost; " +
                               next + " after iteration " + std::to_string(trainer->iteration()));
        board.publish();
        std::fprintf(stderr, "stopped during iteration %d, which is lost; %s after iteration %d\n",
                     trainer->iteration() + 1, next.c_str(), trainer->iteration());
        return options.service ? 0 : 130;  // a service asked to stop has stopped as asked
      }
      const auto tally = take_tally();
      TestTally test;
      std::string test_error;  // the iteration is saved first, then this is reported
      if (test_robot) {
        board.status().state("testing");
        board.publish(shared.steps_taken);
        try {
          test = test_policy(*test_robot, trainer->generator(), trainer->iteration(), test_trials, spec, first, shutdown,
                             board, test_csv);
        } catch (const std::exception& e) {
          test_error = e.what();
        }
      }
      const double success = tally.episodes ? static_cast<double>(tally.successes) / tally.episodes : 0.0;
      const double final_measure = tally.episodes ? tally.final_measure_sum / tally.episodes : 0.0;
      const double reached = tally.episodes ? static_cast<double>(tally.reached) / tally.episodes : 0.0;
      std::ofstream(metrics, std::ios::app) << log.csv_row() << ',' << success << ',' << final_measure << ','
                                            << reached << ',' << tally.timing.reset_s << ',' << tally.timing.step_skill_s
                                            << ',' << tally.timing.step_planning_s << ',' << tally.timing.step_scene_s
                                            << ',' << test.success_rate() << ',' << test.mean_final_measure() << "\n";
      trainer->save_checkpoint(checkpoint);
      plot_runs({out}, out / "curve.png");
      shared.watchdog.beat();
      common::notify_status(progress());
      if (!test_error.empty())
        throw std::runtime_error("test trials after iteration " + std::to_string(trainer->iteration()) + ": " +
                                 test_error + " (the iteration is saved: --resume without --test-trials goes on)");
      copy_log(log, board.status());
      board.status().success_rate(static_cast<float>(success));
      // A folding run has no red share: -1 (its goal silhouette IoU is in metrics.csv).
      board.status().mean_final_red_share_of_cloth(task.folding ? -1.0f : static_cast<float>(final_measure));
      board.status().goal_reached_rate(static_cast<float>(reached));
      board.status().test_success_rate(test.trials ? static_cast<float>(test.success_rate()) : -1.0f);
      board.status().episode(0);
      board.break_line();
      for (const auto& reason : log.abort_reasons) std::fprintf(stderr, "  aborted episode: %s\n", reason.c_str());
      std::fprintf(stderr,
                   "iteration %d/%d: %lld samples, success %.2f (%d of %d; goal reached in %d), final %s %.2f, "
                   "D_D acc %.2f/%.2f, "
                   "D_G acc %.2f/%.2f, %.0f s (resets %.0f s, %ss %.0f s, images %.0f s, networks %.0f s)\n",
                   log.iteration, iterations, static_cast<long long>(log.environment_steps), success, tally.successes,
                   tally.episodes, tally.reached, task.measure_short, final_measure, log.demonstration_accuracy, log.demonstration_generated_accuracy,
                   log.goal_accuracy, log.goal_generated_accuracy, log.seconds, tally.timing.reset_s, shared.step_name,
                   tally.timing.step_skill_s, tally.timing.step_scene_s,
                   log.discriminator_seconds + log.generator_seconds);
      if (test.trials)
        std::fprintf(stderr, "  test from %s: %d of %d trials succeeded, final %s %.2f\n", task.test_init_text,
                     test.successes, test.trials, task.measure_short, test.mean_final_measure());
      board.publish(shared.steps_taken);
      if (shutdown.count() > 0) {
        board.break_line();
        board.status().state("stopped");
        board.status().message("Ctrl-C after iteration " + std::to_string(trainer->iteration()) + "; continue with --resume");
        board.publish();
        std::fprintf(stderr, "stopped after iteration %d; continue with --resume\n", trainer->iteration());
        return options.service ? 0 : 130;  // a service asked to stop has stopped as asked
      }
    }
    board.break_line();
    board.status().state("done");
    board.status().message("");
    board.publish();
    std::fprintf(stderr, "done: %s, %s\n", metrics.c_str(), (out / "curve.png").c_str());
    return 0;
  } catch (const std::exception& e) {
    fail(e.what());
    throw;
  }
}

}  // namespace nuno::learner_app
