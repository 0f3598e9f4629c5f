// nuno-train: GA-GAIL (or a baseline) on the handkerchief task through the robot's topics,
// from a dataset recorded with nuno teach. `nuno train ...` runs it (the nuno command does
// not link torch). Writes RUN/run.txt, RUN/metrics.csv (a row per iteration) and
// RUN/checkpoint (after every iteration); --resume continues; Ctrl-C finishes the running
// iteration, saves and exits.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

#include "nuno/common/dds.hpp"
#include "nuno/common/signals.hpp"
#include "nuno/learner/dataset.hpp"
#include "nuno/learner/ga_gail.hpp"
#include "nuno/learner/runtime.hpp"
#include "nuno/learner_service/handkerchief_environment.hpp"

namespace {

namespace fs = std::filesystem;
using namespace nuno;

struct TrainOptions {
  std::string task = "handkerchief";
  std::string demos;
  std::string method = "ga-gail";
  int iterations = 14;  // the paper's 4,200 samples at M x T = 300
  std::string out;
  bool resume = false;
  int episodes = 10;  // the paper's handkerchief table: M 10, T 30, eta 1, sigma 0.05, J 5, K 10
  int steps = 30;
  unsigned long long seed = 1;
  int threads = 2;
  std::uint32_t domain = 0;
  std::string robot = "nextage";
};

/// The handkerchief environment, also counting how its episodes end: success is the paper's,
/// the red share of the cloth above 0.8 at the episode's last frame, measured from the image.
class ScoredEnvironment final : public learner::Environment {
 public:
  explicit ScoredEnvironment(learner_service::HandkerchiefEnvironment& env) : env_(env) {}
  /// Closes the running episode's count; returns {episodes, successes, mean final red share} since the last call.
  struct Tally {
    int episodes = 0, successes = 0;
    double final_red_share_sum = 0;
  };
  Tally take_tally() {
    close_episode();
    Tally t = tally_;
    tally_ = {};
    return t;
  }

 private:
  void close_episode() {
    if (!running_) return;
    running_ = false;
    ++tally_.episodes;
    tally_.successes += env_.is_goal();
    tally_.final_red_share_sum += env_.scene().candidates.red_share_of_cloth();
  }
  int do_action_count() const override { return env_.action_count(); }
  void do_reset(std::uint64_t seed) override {
    close_episode();
    env_.reset(seed);
    running_ = true;
  }
  learner::StepResult do_step(int action) override { return env_.step(action); }
  const learner::Observation& do_observation() const override { return env_.observation(); }
  bool do_is_goal() const override { return env_.is_goal(); }
  double do_evaluation_reward() const override { return env_.evaluation_reward(); }

  learner_service::HandkerchiefEnvironment& env_;
  bool running_ = false;
  Tally tally_;
};

std::string csv_header() { return learner::IterationLog::csv_header() + ",success_rate,mean_final_red_share_of_cloth"; }

std::string describe(const TrainOptions& o) {
  std::ostringstream out;
  out << "task = " << o.task << "\ndemos = " << fs::absolute(o.demos).string() << "\nmethod = " << o.method
      << "\nM = " << o.episodes << "\nT = " << o.steps << "\nseed = " << o.seed << "\n";
  return out.str();
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

int train(const TrainOptions& o, common::ShutdownSignal& shutdown) {
  if (o.task != "handkerchief") throw std::invalid_argument("--task " + o.task + ": only handkerchief runs on the robot");
  const fs::path out = o.out;
  const fs::path checkpoint = out / "checkpoint", metrics = out / "metrics.csv", spec = out / "run.txt";
  if (o.resume) {
    if (!fs::exists(spec)) throw std::runtime_error(out.string() + " holds no run to resume (no run.txt); drop --resume");
    if (read_file(spec) != describe(o))
      throw std::runtime_error(spec.string() + " was written with other settings; resume with the same --demos, "
                               "--method, --episodes, --steps and --seed, or choose another --out");
  } else if (fs::exists(out) && !fs::is_empty(out)) {
    throw std::runtime_error(out.string() + " is not empty; continue it with --resume or choose another --out");
  }

  const learner::Demonstrations demos = learner::dataset_demonstrations(o.demos);
  const auto method = learner::parse_method(o.method);
  std::vector<learner::Observation> goals;
  if (learner::uses_goal_discriminator(method)) {
    goals = learner::dataset_goal_labels(o.demos);
    if (goals.empty())
      throw std::runtime_error(o.demos + " has no goal labels; mark them with nuno dataset label (by hand or --method)");
  }
  learner::GaGailSettings settings;
  settings.method = method;
  settings.episodes_per_iteration = o.episodes;
  settings.steps_per_episode = o.steps;
  settings.temperature = {.eta = 1.0, .sigma = 0.05};
  settings.discriminator_epochs = 5;
  settings.generator_epochs = 10;
  settings.random_seed = o.seed;
  settings.validate();
  learner::set_compute_threads(o.threads, 1);
  learner::seed_torch(o.seed);

  common::DdsNode node("nuno-train", o.domain);
  learner_service::HandkerchiefSettings env_settings;
  env_settings.robot = o.robot;
  // No shutdown signal for the environment: a step in progress finishes (the robot is
  // mid-motion); Ctrl-C is seen between iterations.
  learner_service::HandkerchiefEnvironment robot(node, env_settings);
  ScoredEnvironment env(robot);
  learner::GaGailTrainer trainer(env, demos, goals, settings);

  fs::create_directories(out);
  if (o.resume && read_file(metrics).rfind(csv_header() + "\n", 0) != 0)
    throw std::runtime_error(metrics.string() + " is not a metrics.csv of this version (fix: move the run folder away)");
  if (o.resume && fs::exists(checkpoint / "trainer.txt")) {
    trainer.load_checkpoint(checkpoint);
    std::fprintf(stderr, "resumed %s at iteration %d\n", out.c_str(), trainer.iteration());
  } else {
    std::ofstream(spec) << describe(o);
    std::ofstream(metrics) << csv_header() << "\n";
  }
  std::fprintf(stderr, "%s on the handkerchief task: %zu demonstrations, %zu goal labels, M %d x T %d, %d iterations\n",
               learner::method_name(method), demos.trajectories.size(), goals.size(), o.episodes, o.steps,
               o.iterations);
  const auto started = std::chrono::steady_clock::now();
  const int first = trainer.iteration();
  while (trainer.iteration() < o.iterations) {
    const learner::IterationLog log = trainer.run_iteration();
    const auto tally = env.take_tally();
    const double success = tally.episodes ? static_cast<double>(tally.successes) / tally.episodes : 0.0;
    const double red = tally.episodes ? tally.final_red_share_sum / tally.episodes : 0.0;
    std::ofstream(metrics, std::ios::app) << log.csv_row() << ',' << success << ',' << red << "\n";
    trainer.save_checkpoint(checkpoint);
    for (const auto& reason : log.abort_reasons) std::fprintf(stderr, "  aborted episode: %s\n", reason.c_str());
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    const double eta = elapsed / (trainer.iteration() - first) * (o.iterations - trainer.iteration());
    std::fprintf(stderr,
                 "iteration %d/%d: %lld samples, success %.2f (%d of %d), final red share %.2f, D_D acc %.2f/%.2f, "
                 "D_G acc %.2f/%.2f, %.0f s, ETA %.0f min\n",
                 log.iteration, o.iterations, static_cast<long long>(log.environment_steps), success, tally.successes,
                 tally.episodes, red, log.demonstration_accuracy, log.demonstration_generated_accuracy,
                 log.goal_accuracy, log.goal_generated_accuracy, log.seconds, eta / 60);
    if (shutdown.wait(std::chrono::milliseconds(0))) {
      std::fprintf(stderr, "stopped after iteration %d; continue with --resume\n", trainer.iteration());
      return 130;
    }
  }
  std::fprintf(stderr, "done: %s\n", metrics.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  common::ShutdownSignal shutdown;
  TrainOptions o;
  try {
    o.domain = common::effective_domain_id(0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno-train: %s\n", e.what());
    return 2;
  }
  CLI::App app{"nuno-train: GA-GAIL and its baselines on the handkerchief task, through the robot's topics"};
  app.add_option("--task", o.task, "handkerchief")->capture_default_str();
  app.add_option("--demos", o.demos, "the dataset recorded with nuno teach")->required();
  app.add_option("--method", o.method, learner::method_keys())->capture_default_str();
  app.add_option("--iterations", o.iterations, "GA-GAIL iterations (the paper: 14 = 4,200 samples)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--out", o.out, "the run folder")->required();
  app.add_flag("--resume", o.resume, "continue the run in --out from its checkpoint");
  app.add_option("--episodes", o.episodes, "M, episodes per iteration")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--steps", o.steps, "T, pick-and-drops per episode")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--seed", o.seed, "networks, sampling and the episodes' resets")->capture_default_str();
  app.add_option("--threads", o.threads, "torch threads")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id (default: $ROS_DOMAIN_ID or 0)");
  app.add_option("--robot", o.robot, "robot namespace of the topics")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    return train(o, shutdown);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno-train: %s\n", e.what());
    return 1;
  }
}
