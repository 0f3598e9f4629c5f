// nuno-learner train: GA-GAIL (or a baseline) on the handkerchief task through the robot's
// topics, from a dataset recorded with nuno teach. Writes RUN/run.txt, RUN/metrics.csv (a row
// per iteration), RUN/checkpoint and RUN/curve.png (after every iteration); --resume
// continues; Ctrl-C finishes the running iteration, saves and exits; a second Ctrl-C stops
// after the running pick-and-drop and loses that iteration.

#include <cstdio>
#include <fstream>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "learner_app.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/learner/runtime.hpp"
#include "nuno/learner_service/handkerchief_environment.hpp"

namespace nuno::learner_app {
namespace {

namespace fs = std::filesystem;

/// Thrown out of an iteration by a second Ctrl-C.
struct StoppedNow {};

/// What the scenes' environments share: the status board, Ctrl-C, the sample count.
struct SharedProgress {
  SharedProgress(StatusBoard& b, common::ShutdownSignal& s) : board(b), shutdown(s) {}
  StatusBoard& board;
  common::ShutdownSignal& shutdown;
  std::mutex mutex;  // the scenes step on threads of their own: everything here under it
  bool announced = false;
  std::int64_t steps_taken = 0;
};

/// The handkerchief environment of one scene, also counting how its episodes end (success
/// is the paper's: the red share of the cloth above 0.8 at the episode's last frame,
/// measured from the image), telling the status board about every step, and seeing Ctrl-C
/// between steps.
class ScoredEnvironment final : public learner::Environment {
 public:
  ScoredEnvironment(learner_service::HandkerchiefEnvironment& env, SharedProgress& shared, int steps_per_episode)
      : env_(env), shared_(shared), steps_per_episode_(steps_per_episode) {}
  struct Tally {
    int episodes = 0, successes = 0, reached = 0;  // reached: above 0.8 at some frame of the episode
    double final_red_share_sum = 0;
    learner_service::HandkerchiefTiming timing;  // since the last call

    void add(const Tally& other) {
      episodes += other.episodes, successes += other.successes, reached += other.reached;
      final_red_share_sum += other.final_red_share_sum;
      timing.reset_s += other.timing.reset_s, timing.step_skill_s += other.timing.step_skill_s;
      timing.step_planning_s += other.timing.step_planning_s, timing.step_scene_s += other.timing.step_scene_s;
      timing.resets += other.timing.resets, timing.steps += other.timing.steps;
    }
  };
  /// Closes the running episode's count; returns the tally since the last call.
  Tally take_tally() {
    close_episode();
    Tally t = tally_;
    const auto& now = env_.timing();
    t.timing = {.reset_s = now.reset_s - timing_.reset_s,
                .step_skill_s = now.step_skill_s - timing_.step_skill_s,
                .step_planning_s = now.step_planning_s - timing_.step_planning_s,
                .step_scene_s = now.step_scene_s - timing_.step_scene_s,
                .resets = now.resets - timing_.resets,
                .steps = now.steps - timing_.steps};
    timing_ = now;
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
    tally_.final_red_share_sum += env_.scene().candidates.red_share_of_cloth();
  }
  int do_action_count() const override { return env_.action_count(); }
  // Between robot actions: the first Ctrl-C lets the iteration finish, the second stops here.
  void check_shutdown() {
    const int signals = shared_.shutdown.count();
    if (signals >= 2) throw StoppedNow{};
    std::lock_guard lock(shared_.mutex);
    if (signals == 1 && !shared_.announced) {
      shared_.announced = true;
      shared_.board.break_line();
      std::fprintf(stderr, "Ctrl-C: finishing iteration %u (then saved); Ctrl-C again to stop after this "
                           "pick-and-drop and lose it\n", shared_.board.status().iteration() + 1);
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
    env_.reset(seed);
    running_ = true;
    reached_ = env_.is_goal();
    episode_steps_ = 0;
  }
  learner::StepResult do_step(int action) override {
    check_shutdown();
    learner::StepResult r = env_.step(action);
    std::lock_guard lock(shared_.mutex);
    auto& s = shared_.board.status();
    if (!r.aborted) {
      reached_ = reached_ || env_.is_goal();
      ++shared_.steps_taken;
      // The iteration's last step: the networks' updates come next.
      if (++episode_steps_ == steps_per_episode_ && s.episode() == s.episodes_per_iteration()) s.state("updating");
      s.samples(s.samples() + 1);
    } else {
      s.message(r.abort_reason);
    }
    shared_.board.publish(shared_.steps_taken);
    return r;
  }
  const learner::Observation& do_observation() const override { return env_.observation(); }
  bool do_is_goal() const override { return env_.is_goal(); }
  double do_evaluation_reward() const override { return env_.evaluation_reward(); }
  bool do_steps_concurrently() const override { return env_.steps_concurrently(); }

  learner_service::HandkerchiefEnvironment& env_;
  SharedProgress& shared_;
  const int steps_per_episode_;
  int episode_steps_ = 0;
  bool running_ = false, reached_ = false;
  Tally tally_;
  learner_service::HandkerchiefTiming timing_;
};

// The trainer's columns, then how the episodes ended and where their wall time went
// (generation_seconds = reset + skill + scene + the policy's forward passes).
std::string csv_header() {
  return learner::IterationLog::csv_header() +
         ",success_rate,mean_final_red_share_of_cloth,goal_reached_rate,reset_seconds,skill_seconds,"
         "skill_planning_seconds,scene_seconds";
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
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

int train_command(const RunSpec& spec, const fs::path& out, bool resume, int iterations, const Connection& connection,
                  common::ShutdownSignal& shutdown) {
  if (spec.task != "handkerchief") throw std::invalid_argument("--task " + spec.task + ": only handkerchief runs on the robot");
  const fs::path checkpoint = out / "checkpoint", metrics = out / "metrics.csv", run_txt = out / "run.txt";
  if (resume) {
    if (!fs::exists(run_txt)) throw std::runtime_error(out.string() + " holds no run to resume (no run.txt); drop --resume");
    if (read_text(run_txt) != spec.describe())
      throw std::runtime_error(run_txt.string() + " was written with other settings; resume with the same --demos, "
                               "--method, --episodes, --steps and --seed, or choose another --out");
  } else if (fs::exists(out) && !fs::is_empty(out)) {
    throw std::runtime_error(out.string() + " is not empty; continue it with --resume or choose another --out");
  }
  if (connection.domain + connection.scenes - 1 > 232)
    throw std::invalid_argument("--scenes " + std::to_string(connection.scenes) + " from --domain " +
                                std::to_string(connection.domain) + " goes past DDS domain 232; start lower");
  learner::set_compute_threads(connection.threads, 1);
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
    learner_service::HandkerchiefSettings env_settings;
    env_settings.robot = connection.robot;
    // A robot (a simulated scene) per domain, from connection.domain on; the status goes out
    // on the first. No shutdown signal for the environments: a step in progress finishes
    // (the robot is mid-motion); Ctrl-C is seen between steps.
    std::vector<std::unique_ptr<common::DdsNode>> scene_nodes;
    std::vector<std::unique_ptr<learner_service::HandkerchiefEnvironment>> robots;
    std::vector<std::unique_ptr<ScoredEnvironment>> scenes;
    std::vector<learner::Environment*> envs;
    SharedProgress shared(board, shutdown);
    for (int k = 0; k < connection.scenes; ++k) {
      common::DdsNode* scene_node = &node;
      if (k > 0) {
        scene_nodes.push_back(std::make_unique<common::DdsNode>("nuno-learner", connection.domain + k));
        scene_node = scene_nodes.back().get();
      }
      robots.push_back(std::make_unique<learner_service::HandkerchiefEnvironment>(*scene_node, env_settings));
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
    const auto trainer = make_trainer(spec, envs);

    fs::create_directories(out);
    if (resume && read_text(metrics).rfind(csv_header() + "\n", 0) != 0)
      throw std::runtime_error(metrics.string() + " is not a metrics.csv of this version (fix: move the run folder away)");
    if (resume && fs::exists(checkpoint / "trainer.txt")) {
      trainer->load_checkpoint(checkpoint);
      std::fprintf(stderr, "resumed %s at iteration %d\n", out.c_str(), trainer->iteration());
    } else {
      std::ofstream(run_txt) << spec.describe();
      std::ofstream(metrics) << csv_header() << "\n";
    }
    board.status().iteration(static_cast<std::uint32_t>(trainer->iteration()));
    board.status().samples(static_cast<std::uint64_t>(trainer->iteration()) * spec.episodes * spec.steps);
    const std::string where =
        connection.scenes == 1 ? "domain " + std::to_string(connection.domain)
                               : std::to_string(connection.scenes) + " scenes at once, domains " +
                                     std::to_string(connection.domain) + "-" +
                                     std::to_string(connection.domain + connection.scenes - 1);
    std::fprintf(stderr, "%s on the handkerchief task: M %d x T %d, %d iterations (%lld samples), %s; status on %s\n",
                 board.status().method().c_str(), spec.episodes, spec.steps, iterations,
                 static_cast<long long>(board.status().samples_planned()), where.c_str(),
                 common::topics::learner_status().c_str());
    while (trainer->iteration() < iterations) {
      board.status().state("collecting");
      board.status().episode(0);
      board.publish(shared.steps_taken);
      learner::IterationLog log;
      try {
        log = trainer->run_iteration();
      } catch (const StoppedNow&) {
        board.break_line();
        board.status().state("stopped");
        board.status().message("Ctrl-C twice during iteration " + std::to_string(trainer->iteration() + 1) +
                               ": it is lost; --resume continues after iteration " + std::to_string(trainer->iteration()));
        board.publish();
        std::fprintf(stderr, "stopped during iteration %d, which is lost; --resume continues after iteration %d\n",
                     trainer->iteration() + 1, trainer->iteration());
        return 130;
      }
      const auto tally = take_tally();
      const double success = tally.episodes ? static_cast<double>(tally.successes) / tally.episodes : 0.0;
      const double red = tally.episodes ? tally.final_red_share_sum / tally.episodes : 0.0;
      const double reached = tally.episodes ? static_cast<double>(tally.reached) / tally.episodes : 0.0;
      std::ofstream(metrics, std::ios::app) << log.csv_row() << ',' << success << ',' << red << ',' << reached << ','
                                            << tally.timing.reset_s << ',' << tally.timing.step_skill_s << ','
                                            << tally.timing.step_planning_s << ',' << tally.timing.step_scene_s << "\n";
      trainer->save_checkpoint(checkpoint);
      plot_runs({out}, out / "curve.png");
      copy_log(log, board.status());
      board.status().success_rate(static_cast<float>(success));
      board.status().mean_final_red_share_of_cloth(static_cast<float>(red));
      board.status().goal_reached_rate(static_cast<float>(reached));
      board.status().episode(0);
      board.break_line();
      for (const auto& reason : log.abort_reasons) std::fprintf(stderr, "  aborted episode: %s\n", reason.c_str());
      std::fprintf(stderr,
                   "iteration %d/%d: %lld samples, success %.2f (%d of %d; goal reached in %d), final red share %.2f, "
                   "D_D acc %.2f/%.2f, "
                   "D_G acc %.2f/%.2f, %.0f s (resets %.0f s, pick-and-drops %.0f s, images %.0f s, networks %.0f s)\n",
                   log.iteration, iterations, static_cast<long long>(log.environment_steps), success, tally.successes,
                   tally.episodes, tally.reached, red, log.demonstration_accuracy, log.demonstration_generated_accuracy,
                   log.goal_accuracy, log.goal_generated_accuracy, log.seconds, tally.timing.reset_s,
                   tally.timing.step_skill_s, tally.timing.step_scene_s,
                   log.discriminator_seconds + log.generator_seconds);
      board.publish(shared.steps_taken);
      if (shutdown.count() > 0) {
        board.break_line();
        board.status().state("stopped");
        board.status().message("Ctrl-C after iteration " + std::to_string(trainer->iteration()) + "; continue with --resume");
        board.publish();
        std::fprintf(stderr, "stopped after iteration %d; continue with --resume\n", trainer->iteration());
        return 130;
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
