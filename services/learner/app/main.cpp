// nuno-learner: the learner on the robot's topics (links torch; the nuno command runs it
// for `nuno train` and `nuno eval`).
//   nuno-learner train --demos DIR --method ga-gail --iterations 14 --out RUN [--resume]
//   nuno-learner eval RUN --init random,flat-green,crumpled --trials 5
//   nuno-learner plot RUN... --out PNG

#include <cstdio>

#include <CLI/CLI.hpp>

#include "learner_app.hpp"
#include "nuno/learner/ga_gail.hpp"

int main(int argc, char** argv) {
  using namespace nuno;
  common::ShutdownSignal shutdown;
  learner_app::Connection connection;
  try {
    connection.domain = common::effective_domain_id(0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno-learner: %s\n", e.what());
    return 2;
  }
  CLI::App app{"nuno-learner: GA-GAIL and its baselines on the handkerchief task, through the robot's topics"};
  app.require_subcommand(1);
  app.fallthrough();  // --domain, --robot, --threads also after the subcommand
  app.add_option("--domain", connection.domain, "DDS domain id (default: $ROS_DOMAIN_ID or 0)");
  app.add_option("--robot", connection.robot, "robot namespace of the topics")->capture_default_str();
  app.add_option("--threads", connection.threads, "torch threads")->check(CLI::PositiveNumber)->capture_default_str();

  learner_app::RunSpec spec;
  std::string out;
  bool resume = false;
  int iterations = 14;  // the paper's 4,200 samples at M x T = 300
  auto* train = app.add_subcommand("train", "learn from a dataset recorded with nuno teach; writes RUN/metrics.csv, "
                                            "RUN/curve.png and RUN/checkpoint after every iteration");
  train->add_option("--task", spec.task, "handkerchief")->capture_default_str();
  train->add_option("--demos", spec.demos, "the dataset recorded with nuno teach")->required();
  train->add_option("--method", spec.method, learner::method_keys())->capture_default_str();
  train->add_option("--iterations", iterations, "GA-GAIL iterations (the paper: 14 = 4,200 samples)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  train->add_option("--out", out, "the run folder")->required();
  train->add_flag("--resume", resume, "continue the run in --out from its checkpoint");
  train->add_option("--episodes", spec.episodes, "M, episodes per iteration")->check(CLI::PositiveNumber)->capture_default_str();
  train->add_option("--steps", spec.steps, "T, pick-and-drops per episode")->check(CLI::PositiveNumber)->capture_default_str();
  train->add_option("--seed", spec.seed, "networks, sampling and the episodes' resets")->capture_default_str();
  int test_trials = 0;
  train->add_option("--test-trials", test_trials,
                    "after every iteration, trials of T steps from flat green-up with the policy as it is (the paper's "
                    "learning curves: 3; the simulation lays the cloth out): RUN/test.csv and metrics.csv's test columns")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  train->add_option("--scenes", connection.scenes,
                    "robots to run episodes on at once, one per DDS domain from --domain on, each with its own "
                    "nuno-hal, nuno-perception and nuno-skills (deploy/main-job.sh starts 2 simulated ones)")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();

  std::string run;
  learner_app::EvalOptions eval_options;
  auto* eval = app.add_subcommand("eval", "try a trained run's policy: the success table and an image strip per trial "
                                          "(RUN/eval/)");
  eval->add_option("run", run, "the run folder of nuno train")->required();
  eval->add_option("--init", eval_options.inits,
                   "initial states, comma-separated: random (three random pick-and-drops, the paper's reset), "
                   "flat-green, flat-red, crumpled (laid out by the simulation)")
      ->capture_default_str();
  eval->add_option("--trials", eval_options.trials, "trials per initial state")->check(CLI::PositiveNumber)->capture_default_str();
  eval->add_option("--steps", eval_options.steps, "pick-and-drops per trial (0: the run's T)")->capture_default_str();
  eval->add_option("--seed", eval_options.seed, "the policy's sampling and the initial states")->capture_default_str();
  eval->add_option("--out", eval_options.out, "where the strips and trials.csv go (default RUN/eval)");

  std::vector<std::string> runs;
  std::string png;
  auto* plot = app.add_subcommand("plot", "success rate against samples of one or more runs (a band per method)");
  plot->add_option("runs", runs, "run folders")->required();
  plot->add_option("--out", png, "the PNG to write")->required();

  CLI11_PARSE(app, argc, argv);
  try {
    if (*train) return learner_app::train_command(spec, out, resume, iterations, test_trials, connection, shutdown);
    if (*eval) return learner_app::eval_command(run, eval_options, connection, shutdown);
    std::vector<std::filesystem::path> folders(runs.begin(), runs.end());
    learner_app::plot_runs(folders, png);
    std::fprintf(stderr, "wrote %s\n", png.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno-learner: %s\n", e.what());
    return 1;
  }
}
