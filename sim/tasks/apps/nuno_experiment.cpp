// nuno-experiment: the paper's comparisons on its simulation tasks (`nuno experiment ...`
// execs this program, so the nuno command itself does not link torch).
//
//   nuno-experiment run CONFIG [--resume] [--methods M,..] [--seeds S,..]
//                                           methods x seeds from an INI config (or a share of
//                                           them): per-run metrics.csv and checkpoint,
//                                           curves.png, summary.csv
//   nuno-experiment single --task ... --method ... --seed ... [--csv F] [--checkpoint D [--resume]]
//                                           one run from flags, a line per iteration
//
// Both make their runs with sim::tasks::TaskRun (task_run.hpp). Run with OPENBLAS_NUM_THREADS=1.

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "nuno/common/config.hpp"
#include "nuno/learner/files.hpp"
#include "nuno/learner/runtime.hpp"
#include "nuno/sim/tasks/experiment.hpp"
#include "nuno/sim/tasks/task_run.hpp"

using namespace nuno;

namespace {

std::atomic<bool> g_stop{false};
// The first Ctrl-C stops after the running iteration (its checkpoint written); a second one
// ends the program at once.
void on_signal(int signal) {
  static const char message[] = "\nnuno-experiment: stopping after this iteration (Ctrl-C again to quit at once)\n";
  if (g_stop.exchange(true)) {
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  [[maybe_unused]] const auto written = write(STDERR_FILENO, message, sizeof message - 1);
}

struct RunOptions {
  std::string config_path;
  bool resume = false;
  std::vector<std::string> methods;        // --methods: a share of the config's (empty: all)
  std::vector<unsigned long long> seeds;   // --seeds
};

int run_config(const RunOptions& o) {
  const auto config = sim::tasks::load_experiment_config(o.config_path);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  sim::tasks::ExperimentOptions options;
  options.resume = o.resume;
  for (const auto& key : o.methods) options.methods.push_back(learner::parse_method(key));
  options.seeds = o.seeds;
  options.progress = &std::cerr;
  options.progress_in_place = isatty(STDERR_FILENO) != 0;
  options.log = &std::cout;
  options.keep_going = [] { return !g_stop.load(); };
  const auto report = sim::tasks::run_experiment(config, options);
  if (g_stop) {
    std::string share;
    for (std::size_t i = 0; i < o.methods.size(); ++i) share += (i == 0 ? " --methods " : ",") + o.methods[i];
    for (std::size_t i = 0; i < o.seeds.size(); ++i) share += (i == 0 ? " --seeds " : ",") + std::to_string(o.seeds[i]);
    std::printf("stopped after %d iterations; continue with: nuno experiment run %s --resume%s\n", report.iterations_run,
                o.config_path.c_str(), share.c_str());
    return 130;
  }
  std::printf("%d runs (%d finished before, %d resumed), %d iterations run; curves: %s, goal episodes: %s, summary: %s\n",
              report.runs, report.runs_skipped, report.runs_resumed, report.iterations_run,
              (config.out / "curves.png").string().c_str(), (config.out / "goal-episodes.png").string().c_str(),
              (config.out / "summary.csv").string().c_str());
  return 0;
}

struct SingleOptions {
  std::string task = "twice-reaching", method = "ga-gail", demonstrator = "rl", demonstrations = "imperfect",
              goal_labels = "all-goal-states";
  std::string csv, checkpoint;
  int iterations = 50, threads = 1, environments = 0, episodes = 0, steps = 0;
  unsigned long long seed = 1;
  double imperfect_mistakes = -1, perfect_exploration = -1, imperfect_min_success = -1, eta = 0, sigma = -1;
  bool resume = false, draw_step_count = false;
};

int run_single(const SingleOptions& o) {
  learner::set_compute_threads(o.threads, 1);
  learner::reuse_freed_memory();
  sim::tasks::RunSpec spec;
  spec.task = o.task;
  spec.settings = sim::tasks::paper_task(o.task).table_settings;
  if (o.episodes > 0) spec.settings.episodes_per_iteration = o.episodes;
  if (o.steps > 0) spec.settings.steps_per_episode = o.steps;
  if (o.eta > 0) spec.settings.temperature.eta = o.eta;
  if (o.sigma >= 0) spec.settings.temperature.sigma = o.sigma;
  spec.settings.method = learner::parse_method(o.method);
  spec.settings.random_seed = o.seed;
  spec.demonstrator = o.demonstrator == "rl" ? sim::tasks::Demonstrator::kRl : sim::tasks::Demonstrator::kScripted;
  spec.perfect_demonstrations = o.demonstrations == "perfect";
  spec.imperfect_mistakes = o.imperfect_mistakes;
  spec.perfect_exploration = o.perfect_exploration;
  spec.imperfect_min_success = o.imperfect_min_success;
  spec.goal_labels = learner::parse_goal_label_selection(o.goal_labels);
  spec.environments = o.environments;
  spec.view.step_count = o.draw_step_count;
  if (o.draw_step_count && !sim::tasks::paper_task(o.task).draws_step_count)
    throw std::invalid_argument("task " + o.task + " has no step count to draw (fix: drop --draw-step-count; only "
                                "twice-reaching draws one)");
  if (o.resume && o.checkpoint.empty()) throw std::invalid_argument("--resume needs --checkpoint DIR");
  if (spec.perfect_exploration >= 0 && !(spec.perfect_demonstrations && spec.demonstrator == sim::tasks::Demonstrator::kRl))
    throw std::invalid_argument("--perfect-exploration applies to the rl demonstrator's perfect demonstrations only "
                                "(fix: add --demonstrations perfect, or drop it)");
  if (spec.imperfect_min_success >= 0 && !(!spec.perfect_demonstrations && spec.demonstrator == sim::tasks::Demonstrator::kRl))
    throw std::invalid_argument("--imperfect-min-success applies to the rl demonstrator's imperfect demonstrations only "
                                "(fix: drop it, or drop --demonstrations perfect / --demonstrator scripted)");

  const auto normalisation = sim::tasks::normalisation_for(spec);
  sim::tasks::TaskRun run(spec, normalisation);
  std::printf("%s on %s, %s demonstrations (%d of 5 reach the goal, %zu goal labels), seed %llu\n",
              learner::method_name(spec.settings.method), o.task.c_str(), o.demonstrations.c_str(),
              run.demonstrations_reaching_goal(), run.goal_label_count(), o.seed);
  std::printf("%s\n", sim::tasks::demonstrator_summary(spec).c_str());
  std::printf("T-step returns: random %.2f, demonstrator %.2f\n", normalisation.random_return,
              normalisation.demonstrator_return);
  if (o.resume) {
    run.load_checkpoint(o.checkpoint);
    std::printf("resumed at iteration %d\n", run.iteration());
  }
  std::ofstream csv;
  if (!o.csv.empty()) {
    // The rows the checkpoint holds, in this version's columns (none without --resume).
    learner::write_file_whole(o.csv, o.resume ? sim::tasks::metrics_csv_kept(o.csv, static_cast<std::size_t>(run.iteration()))
                                              : sim::tasks::metrics_csv_header() + "\n");
    csv.open(o.csv, std::ios::app);
    if (!csv) throw std::runtime_error("cannot write " + o.csv);
  }
  while (run.iteration() < o.iterations) {
    const auto it = run.run_iteration();
    const auto& log = it.log;
    std::printf("iter %4d  return %9.2f  score %6.3f  goal %d/%d  D_D acc %.2f/%.2f  D_G acc %.2f/%.2f  reward %.3f  "
                "loss %.4f  entropy %.2f  %.1f s (episodes %.1f, D %.1f, P %.1f)\n",
                log.iteration, log.mean_evaluation_return, it.normalised_score, log.goal_episodes, log.episodes,
                log.demonstration_accuracy,
                log.demonstration_generated_accuracy, log.goal_accuracy, log.goal_generated_accuracy, log.mean_reward,
                log.generator_loss, log.mean_policy_entropy, log.seconds, log.generation_seconds, log.discriminator_seconds,
                log.generator_seconds);
    std::fflush(stdout);
    if (csv.is_open()) csv << sim::tasks::metrics_csv_row(it) << '\n' << std::flush;
    if (!o.checkpoint.empty()) run.save_checkpoint(o.checkpoint);
  }
  return 0;
}

// CLI11's Range lets "nan" through (every comparison with it is false), and the options below
// read a value outside their range as "not given": without this "--eta nan" ran the table's eta.
const CLI::Validator kFiniteNumber(
    [](std::string& text) {
      double value = 0;
      try {
        value = std::stod(text);
      } catch (const std::exception&) {
        return std::string();  // not a number at all: CLI11's own conversion says so
      }
      return std::isfinite(value) ? std::string() : text + " is not a finite number (fix: give a number, e.g. 0.1)";
    },
    "FINITE", "finite");

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nuno-experiment: GA-GAIL and its baselines on the paper's simulation tasks (docs/learner.md)"};
  app.require_subcommand(1);

  RunOptions r;
  auto* run = app.add_subcommand("run", "run methods x seeds from an experiment config (INI), resumable");
  run->add_option("CONFIG", r.config_path, "the config, e.g. deploy/config/experiments/twice-reaching.conf")->required();
  run->add_flag("--resume", r.resume, "skip finished runs and continue partial ones from their checkpoints");
  run->add_option("--methods", r.methods,
                  "run only these of the config's methods, comma-separated (default: all); e.g. one process per "
                  "core on one out folder: curves.png and summary.csv still show every run of the config")
      ->delimiter(',');
  run->add_option("--seeds", r.seeds, "run only these of the config's seeds, comma-separated (default: all)")
      ->delimiter(',');

  SingleOptions o;
  auto* single = app.add_subcommand("single", "one run from flags, a line per iteration");
  single->add_option("--task", o.task, "twice-reaching or pick-and-place (each with its table's eta, sigma, M, T)")
      ->check(CLI::IsMember({"twice-reaching", "pick-and-place"}));
  single->add_option("--method", o.method, nuno::learner::method_keys());
  single->add_option("--demonstrator", o.demonstrator,
                     "rl (the paper's: a Q-learning policy on the evaluation reward, mid-learning for imperfect "
                     "demonstrations) or scripted (the task's scripted action with random mistakes)")
      ->check(CLI::IsMember({"rl", "scripted"}));
  single->add_option("--demonstrations", o.demonstrations, "imperfect or perfect")->check(CLI::IsMember({"imperfect", "perfect"}));
  single->add_option("--imperfect-mistakes", o.imperfect_mistakes,
                     "the scripted demonstrator's random-action rate for imperfect demonstrations (default: the task's)")
      ->check(kFiniteNumber & CLI::Range(0.0, 1.0));
  single->add_option("--perfect-exploration", o.perfect_exploration,
                     "the RL perfect demonstrator's epsilon while recording (default: greedy, 0)")
      ->check(kFiniteNumber & CLI::Range(0.0, 1.0));
  const sim::tasks::QLearningSettings band;  // both tasks' band
  single->add_option("--imperfect-min-success", o.imperfect_min_success,
                     "the RL imperfect demonstrator is the first snapshot reaching the goal in at least this share "
                     "of tries (at most " + common::config_number(band.imperfect_max_success) + "; default " +
                         common::config_number(band.imperfect_min_success) + ")")
      ->check(kFiniteNumber & CLI::Range(0.0, band.imperfect_max_success));
  single->add_flag("--draw-step-count", o.draw_step_count,
                   "draw the steps since the reset in the observation's upper-left corner, as the paper's "
                   "twice-reaching figure does (twice-reaching only)");
  single->add_option("--goal-labels", o.goal_labels, "all-goal-states, last-frames-of-best, one-best-goal-state");
  single->add_option("--iterations", o.iterations, "GA-GAIL iterations I")->check(CLI::PositiveNumber);
  single->add_option("--seed", o.seed, "random seed of the run");
  single->add_option("--episodes", o.episodes, "M (default: the task's table, 10 or 30)");
  single->add_option("--steps", o.steps, "T (default: the task's table, 300 or 150)");
  single->add_option("--eta", o.eta, "eta (default: the task's table, 0.25 or 0.2)")->check(kFiniteNumber & CLI::PositiveNumber);
  single->add_option("--sigma", o.sigma, "sigma (default: the task's table, 0.04 or 0.05)")->check(kFiniteNumber & CLI::NonNegativeNumber);
  single->add_option("--environments", o.environments,
                     "task instances whose episodes run in lockstep, one policy batch per step (default: M)");
  single->add_option("--threads", o.threads, "torch threads (OpenBLAS stays at 1)")->check(CLI::PositiveNumber);
  single->add_option("--csv", o.csv, "per-iteration CSV to write (the columns of metrics.csv)");
  single->add_option("--checkpoint", o.checkpoint, "checkpoint directory, written after every iteration");
  single->add_flag("--resume", o.resume, "continue from --checkpoint");

  CLI11_PARSE(app, argc, argv);
  try {
    if (run->parsed()) return run_config(r);
    return run_single(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno-experiment: %s\n", e.what());
    return 1;
  }
}
