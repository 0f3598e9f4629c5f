// One learning run on one of the paper's simulation tasks: a method of its comparison, one
// seed, demonstrations imperfect or perfect, a per-iteration CSV, optional checkpoints.
// Until `nuno experiment run` exists this is how a run is made by hand:
//
//   OPENBLAS_NUM_THREADS=1 build/bin/nuno_sim_task_experiment --task twice-reaching --method ga-gail
//       --demonstrations imperfect --iterations 100 --seed 1 --csv run.csv [--checkpoint dir [--resume]]
//   (one command line)
//
// Every line printed (and every CSV row) carries the normalised score of the paper's
// figures: (return - random) / (demonstrator - random), the returns of T-step episodes under
// the evaluation reward, "random" the uniform policy's and "demonstrator" that of the
// policy that recorded the demonstrations (the scripted one with its mistake rate).

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <random>

#include <CLI/CLI.hpp>

#include "nuno/learner/ga_gail.hpp"
#include "nuno/learner/runtime.hpp"
#include "nuno/sim/tasks/pick_and_place.hpp"
#include "nuno/sim/tasks/twice_reaching.hpp"

using namespace nuno;

namespace {

// One task: the environment, its scripted demonstrator and the paper's table.
struct Task {
  std::unique_ptr<learner::Environment> env;  // for evaluation and the demonstrator
  std::function<int()> scripted;
  std::function<std::unique_ptr<learner::Environment>()> make;  // more instances for the trainer
  std::function<learner::Demonstrations(double mistakes, std::uint64_t seed)> demonstrations;
  double imperfect_mistakes;  // the rate at which about 2 of 5 demonstrations reach the goal
};

Task make_task(const std::string& name, learner::GaGailSettings& s) {
  Task t;
  if (name == "twice-reaching") {
    auto env = std::make_unique<sim::tasks::TwiceReaching>();
    auto* raw = env.get();
    t.scripted = [raw] { return raw->scripted_action(); };
    t.env = std::move(env);
    t.make = [] { return std::make_unique<sim::tasks::TwiceReaching>(); };
    t.demonstrations = [](double p, std::uint64_t seed) { return sim::tasks::twice_reaching_demonstrations(p, 5, 30, seed); };
    t.imperfect_mistakes = 0.35;
    s.temperature = {.eta = 0.25, .sigma = 0.04};
    s.episodes_per_iteration = 10;
    s.steps_per_episode = 300;
  } else {
    auto env = std::make_unique<sim::tasks::PickAndPlace>();
    auto* raw = env.get();
    t.scripted = [raw] { return raw->scripted_action(); };
    t.env = std::move(env);
    t.make = [] { return std::make_unique<sim::tasks::PickAndPlace>(); };
    t.demonstrations = [](double p, std::uint64_t seed) { return sim::tasks::pick_and_place_demonstrations(p, 5, 30, seed); };
    t.imperfect_mistakes = 0.6;
    s.temperature = {.eta = 0.2, .sigma = 0.05};
    s.episodes_per_iteration = 30;
    s.steps_per_episode = 150;
  }
  return t;
}

// The demonstrator's return over T-step episodes: the scripted policy with its mistakes.
double demonstrator_return(Task& task, double mistake_probability, int episodes, int steps, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  double total = 0.0;
  const auto actions = static_cast<std::uint64_t>(task.env->action_count());
  for (int e = 0; e < episodes; ++e) {
    task.env->reset(rng());
    for (int t = 0; t < steps; ++t) {
      const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
      task.env->step(u < mistake_probability ? static_cast<int>(rng() % actions) : task.scripted());
      total += task.env->evaluation_reward();
    }
  }
  return total / episodes;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"GA-GAIL and its baselines on the paper's simulation tasks"};
  std::string task_name = "twice-reaching", method_text = "ga-gail", demos_kind = "imperfect", csv_path, checkpoint, goal_rule = "all-goal-states";
  int iterations = 50, threads = 1, environments = 0;
  unsigned long long seed = 1;
  double imperfect_mistakes = -1;
  bool resume = false;
  learner::GaGailSettings s;
  app.add_option("--task", task_name, "twice-reaching or pick-and-place (each with its table's eta, sigma, M, T)")
      ->check(CLI::IsMember({"twice-reaching", "pick-and-place"}));
  app.add_option("--method", method_text, "ga-gail, gail-edpn, ga-gail-dqn, gail-dqn, bc, ga-gail-without-dd, ga-gail-fixed-dg");
  app.add_option("--demonstrations", demos_kind, "imperfect or perfect")->check(CLI::IsMember({"imperfect", "perfect"}));
  app.add_option("--imperfect-mistakes", imperfect_mistakes, "the imperfect demonstrator's random-action rate (default: the task's, about 2 of 5 reach the goal)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--goal-labels", goal_rule, "all-goal-states, last-frames-of-best, one-best-goal-state");
  app.add_option("--iterations", iterations, "GA-GAIL iterations I")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "random seed of the run");
  int episodes = 0, steps = 0;
  double eta = 0, sigma = -1;
  app.add_option("--episodes", episodes, "M (default: the task's table, 10 or 30)");
  app.add_option("--steps", steps, "T (default: the task's table, 300 or 150)");
  app.add_option("--eta", eta, "eta (default: the task's table, 0.25 or 0.2)");
  app.add_option("--sigma", sigma, "sigma (default: the task's table, 0.04 or 0.05)");
  app.add_option("--environments", environments,
                 "task instances whose episodes run in lockstep, one policy batch per step (default: M)");
  app.add_option("--threads", threads, "torch threads (OpenBLAS stays at 1)")->check(CLI::PositiveNumber);
  app.add_option("--csv", csv_path, "per-iteration CSV to write");
  app.add_option("--checkpoint", checkpoint, "checkpoint directory, written after every iteration");
  app.add_flag("--resume", resume, "continue from --checkpoint");
  CLI11_PARSE(app, argc, argv);

  try {
    learner::set_compute_threads(threads, 1);
    Task task = make_task(task_name, s);
    if (episodes > 0) s.episodes_per_iteration = episodes;
    if (steps > 0) s.steps_per_episode = steps;
    if (eta > 0) s.temperature.eta = eta;
    if (sigma >= 0) s.temperature.sigma = sigma;
    if (imperfect_mistakes < 0) imperfect_mistakes = task.imperfect_mistakes;
    s.method = learner::parse_method(method_text);
    s.random_seed = seed;
    const double mistakes = demos_kind == "perfect" ? 0.0 : imperfect_mistakes;
    const auto demos = task.demonstrations(mistakes, 1000 + seed);
    const auto rule = learner::parse_goal_label_selection(goal_rule);
    std::vector<learner::Observation> goals;
    if (learner::uses_goal_discriminator(s.method)) goals = learner::select_goal_labels(demos, rule);

    learner::Environment& env = *task.env;
    const double random = learner::random_policy_return(env, 20, s.steps_per_episode, 7);
    const double demonstrator = demonstrator_return(task, mistakes, 20, s.steps_per_episode, 7);
    std::printf("%s on %s, %s demonstrations (%d of 5 reach the goal, %zu goal labels), seed %llu\n",
                learner::method_name(s.method), task_name.c_str(), demos_kind.c_str(),
                static_cast<int>(std::count_if(demos.trajectories.begin(), demos.trajectories.end(),
                                               [](const auto& t) { return t.goal.back() != 0; })),
                goals.size(), seed);
    std::printf("T-step returns: random %.2f, demonstrator %.2f\n", random, demonstrator);

    std::vector<std::unique_ptr<learner::Environment>> instances;
    std::vector<learner::Environment*> envs;
    for (int i = 0; i < (environments > 0 ? environments : s.episodes_per_iteration); ++i) {
      instances.push_back(task.make());
      envs.push_back(instances.back().get());
    }
    learner::GaGailTrainer trainer(envs, demos, goals, s);
    if (resume) {
      if (checkpoint.empty()) throw std::invalid_argument("--resume needs --checkpoint DIR");
      trainer.load_checkpoint(checkpoint);
      std::printf("resumed at iteration %d\n", trainer.iteration());
    }
    std::ofstream csv;
    if (!csv_path.empty()) {
      const bool append = resume && std::filesystem::exists(csv_path);
      csv.open(csv_path, append ? std::ios::app : std::ios::trunc);
      if (!csv) throw std::runtime_error("cannot write " + csv_path);
      if (!append) csv << learner::IterationLog::csv_header() << ",normalised_score\n";
    }
    while (trainer.iteration() < iterations) {
      const auto log = trainer.run_iteration();
      const double score = (log.mean_evaluation_return - random) / (demonstrator - random);
      std::printf("iter %4d  return %9.2f  score %6.3f  D_D acc %.2f/%.2f  D_G acc %.2f/%.2f  reward %.3f  "
                  "loss %.4f  %.1f s (episodes %.1f, D %.1f, P %.1f)\n",
                  log.iteration, log.mean_evaluation_return, score, log.demonstration_accuracy,
                  log.demonstration_generated_accuracy, log.goal_accuracy, log.goal_generated_accuracy, log.mean_reward,
                  log.generator_loss, log.seconds, log.generation_seconds, log.discriminator_seconds,
                  log.generator_seconds);
      std::fflush(stdout);
      if (csv.is_open()) csv << log.csv_row() << ',' << score << '\n' << std::flush;
      if (!checkpoint.empty()) trainer.save_checkpoint(checkpoint);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno_sim_task_experiment: %s\n", e.what());
    return 1;
  }
  return 0;
}
