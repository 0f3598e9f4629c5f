// nuno-learner: the learner on the robot's topics (links torch; the nuno command runs it
// for `nuno train`, `nuno eval` and `nuno explain`).
//   nuno-learner train --demos DIR [--task shirt] --method ga-gail --out RUN [--resume]
//   nuno-learner train --config learner.conf        (nuno-learner@.service: resumes by itself)
//   nuno-learner eval RUN --init random,flat-green,crumpled --trials 5
//   nuno-learner explain RUN --image FRAME.png [--action N] [--network generator]
//   nuno-learner plot RUN... --out PNG [--test-only]

#include <cstdio>

#include <CLI/CLI.hpp>

#include "learner_app.hpp"
#include "nuno/common/config.hpp"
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
  CLI::App app{"nuno-learner: GA-GAIL and its baselines on the handkerchief and folding tasks, through the robot's topics"};
  app.require_subcommand(1);
  app.fallthrough();  // --domain, --robot, --threads also after the subcommand
  app.add_option("--domain", connection.domain, "DDS domain id (default: $ROS_DOMAIN_ID or 0)");
  app.add_option("--robot", connection.robot, "robot namespace of the topics")->capture_default_str();
  app.add_option("--threads", connection.threads, "torch threads")->check(CLI::PositiveNumber)->capture_default_str();

  learner_app::RunSpec spec;
  learner_app::TrainOptions options;
  std::string out, config;
  auto* train = app.add_subcommand("train", "learn from a dataset recorded with nuno teach; writes RUN/metrics.csv, "
                                            "RUN/curve.png and RUN/checkpoint after every iteration");
  train->add_option("--task", spec.task,
                    "handkerchief (turn it red side up with pick-and-drops), shirt or shorts (fold it along fold lines; "
                    "needs a dataset of that task, nuno teach --task); sets the paper's T, iterations, eta, sigma, J, K")
      ->check(CLI::IsMember({"handkerchief", "shirt", "shorts"}))
      ->capture_default_str();
  auto* config_option = train->add_option(
      "--config", config,
      "the settings below from a file's [train] section instead (docs/configuration.md), as nuno-learner@.service "
      "runs it: the run in its out = folder is continued when there is one, so a restart resumes from the last "
      "checkpoint; SIGTERM stops at the next pick-and-drop");
  bool check_config = false;
  train->add_flag("--check-config", check_config, "with --config: check it, print the effective settings, exit")
      ->needs(config_option);
  std::vector<CLI::Option*> settings;
  settings.push_back(train->add_option("--demos", spec.demos, "the dataset recorded with nuno teach (required)"));
  settings.push_back(train->add_option("--method", spec.method, learner::method_keys())->capture_default_str());
  auto* iterations_option = train->add_option(
      "--iterations", options.iterations,
      "GA-GAIL iterations (default: the paper's samples, handkerchief 14 = 4,200, shirt 13 = 390, shorts 11 = 220)");
  settings.push_back(iterations_option->check(CLI::PositiveNumber));
  settings.push_back(train->add_option("--out", out, "the run folder (required)"));
  settings.push_back(train->add_flag("--resume", options.resume, "continue the run in --out from its checkpoint"));
  settings.push_back(train->add_option("--episodes", spec.episodes, "M, episodes per iteration")->check(CLI::PositiveNumber)->capture_default_str());
  auto* steps_option = train->add_option(
      "--steps", spec.steps, "T, actions per episode (default: the task's, handkerchief 30, shirt 3, shorts 2)");
  settings.push_back(steps_option->check(CLI::PositiveNumber));
  settings.push_back(train->add_option("--seed", spec.seed, "networks, sampling and the episodes' resets")->capture_default_str());
  settings.push_back(train->add_option("--discriminator-input-shift", spec.discriminator_input_shift_px,
                                       "not the paper's (0): shift each discriminator minibatch image at random by up "
                                       "to this many pixels, against a D_G that memorises its few goal frames")
                         ->check(CLI::Range(0, learner::DiscriminatorSettings::kMaxInputShift_px))
                         ->capture_default_str());
  settings.push_back(train->add_option("--discriminator-gradient-penalty", spec.discriminator_gradient_penalty,
                                       "not the paper's (0): the weight of a zero-centred gradient penalty between "
                                       "generated and labelled states, against discriminators that reward only the "
                                       "frames they memorised (D_D(s) and D_G; D_G only with D_D(s,a))")
                         ->check(CLI::Range(0.0, learner::DiscriminatorSettings::kMaxGradientPenalty))
                         ->capture_default_str());
  settings.push_back(train->add_option("--discriminator-gradient-penalty-on", spec.discriminator_gradient_penalty_on,
                                       "which discriminators the penalty applies to: both, demonstration (D_D(s)) or "
                                       "goal (D_G)")
                         ->check(CLI::IsMember({"both", "demonstration", "goal"}))
                         ->capture_default_str());
  settings.push_back(train->add_option("--test-trials", options.test_trials,
                    "after every iteration, trials of T steps from flat green-up (folding: the garment laid out "
                    "straight) with the policy as it is (the paper's learning curves: 3; the simulation lays the cloth "
                    "out): RUN/test.csv and metrics.csv's test columns")
      ->check(CLI::Range(0, 100))
      ->capture_default_str());
  settings.push_back(train->add_option("--scenes", connection.scenes,
                    "robots to run episodes on at once, one per DDS domain from --domain on, each with its own "
                    "nuno-hal, nuno-perception and nuno-skills (deploy/main-job.sh starts 2 simulated ones)")
      ->check(CLI::Range(1, 16))
      ->capture_default_str());
  auto* robots_option = train->add_option(
      "--robots", connection.robots,
      "instead of --scenes: robots on this one domain, told apart by their namespaces (sim0,sim1: rt/sim0/..., "
      "rt/sim1/...), an episode on each at once, each with its own nuno-hal, nuno-perception and nuno-skills")
      ->delimiter(',');
  robots_option->excludes(settings.back());  // --scenes
  settings.push_back(robots_option);
  for (CLI::Option* option : settings) option->excludes(config_option);

  std::string run;
  learner_app::EvalOptions eval_options;
  auto* eval = app.add_subcommand("eval", "try a trained run's policy: the success table and an image strip per trial "
                                          "(RUN/eval/)");
  eval->add_option("run", run, "the run folder of nuno train")->required();
  eval->add_option("--init", eval_options.inits,
                   "initial states, comma-separated; handkerchief: flat-green (the default), flat-red, crumpled (laid "
                   "out by the simulation), random (three random pick-and-drops, the paper's reset); shirt, shorts: "
                   "straight (the default), turned (laid out by the simulation, turned and shifted)");
  eval->add_option("--trials", eval_options.trials, "trials per initial state")->check(CLI::PositiveNumber)->capture_default_str();
  eval->add_option("--steps", eval_options.steps, "actions per trial (0: the run's T)")->capture_default_str();
  eval->add_option("--seed", eval_options.seed, "the policy's sampling and the initial states")->capture_default_str();
  eval->add_option("--out", eval_options.out, "where the strips and trials.csv go (default RUN/eval)");

  learner_app::ExplainOptions explain_options;
  auto* explain = app.add_subcommand(
      "explain", "where a trained run's network looks in one image: its Grad-CAM heat map (red high, blue low "
                 "attention) over the image, as a PNG; no robot needed (docs/learner.md, \"nuno explain\")");
  explain->add_option("run", run, "the run folder of nuno train (its last checkpoint is used)")->required();
  explain->add_option("--image", explain_options.image,
                      "the image to explain: any file OpenCV reads (PNG, JPEG, ...), e.g. a frame-NNN.png of a "
                      "dataset; made 84 x 84 the way camera images become observations (required)")
      ->required();
  explain->add_option("--out", explain_options.out, "the PNG to write (default: beside the image, <stem>-gradcam.png)");
  explain->add_option("--action", explain_options.action,
                      "the action whose output is explained: pick p, drop d is action 6p + d; for shirt and shorts "
                      "the fold line's number, 0 left-side .. 5 top-quarter (default: the network's best action; "
                      "D_D(s) and D_G(s) have a single output and take none)")
      ->check(CLI::Validator(
          [](std::string& text) {
            return !text.empty() && text.front() == '-'
                       ? text + " is not an action (fix: 0 or more; pick p, drop d is action 6p + d, or a fold line's number)"
                       : std::string();
          },
          "N", "action"));
  explain->add_option("--network", explain_options.network,
                      "generator (the policy's P- or Q-network), demonstration-discriminator (D_D) or "
                      "goal-discriminator (D_G)")
      ->check(CLI::IsMember({"generator", "demonstration-discriminator", "goal-discriminator"}))
      ->capture_default_str();

  std::vector<std::string> runs;
  std::string png;
  auto* plot = app.add_subcommand("plot", "success rate against samples of one or more runs (a band per method)");
  plot->add_option("runs", runs, "run folders")->required();
  plot->add_option("--out", png, "the PNG to write")->required();
  bool test_only = false;
  plot->add_flag("--test-only", test_only,
                 "only the test trials' curves (runs trained with --test-trials), a band per method: the paper's figure");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*train) {
      if (!config.empty()) {
        options = learner_app::read_train_config(config, spec, connection);
        if (check_config) {
          std::printf("[train]\ntask = %s\ndemos = %s\nmethod = %s\niterations = %d\nout = %s\nepisodes = %d\n"
                      "steps = %d\nseed = %llu\ntest_trials = %d\nscenes = %d\nthreads = %d\n"
                      "discriminator_input_shift_px = %d\ndiscriminator_gradient_penalty = %s\n"
                      "discriminator_gradient_penalty_on = %s\n",
                      spec.task.c_str(), spec.demos.c_str(), spec.method.c_str(), options.iterations, options.out.c_str(),
                      spec.episodes, spec.steps, spec.seed, options.test_trials, connection.scenes, connection.threads,
                      spec.discriminator_input_shift_px, common::config_number(spec.discriminator_gradient_penalty).c_str(),
                      spec.discriminator_gradient_penalty_on.c_str());
          return 0;
        }
      } else {
        if (spec.demos.empty() || out.empty()) throw learner_app::SettingsError("train needs --demos DIR and --out RUN (or --config FILE)");
        options.out = out;
        const auto& task = learner_app::task_parameters(spec.task);
        if (steps_option->count() == 0) spec.steps = task.steps;
        if (iterations_option->count() == 0) options.iterations = task.iterations;
      }
      return learner_app::train_command(spec, options, connection, shutdown);
    }
    if (*eval) return learner_app::eval_command(run, eval_options, connection, shutdown);
    if (*explain) return learner_app::explain_command(run, explain_options, connection);
    std::vector<std::filesystem::path> folders(runs.begin(), runs.end());
    learner_app::plot_runs(folders, png, test_only);
    std::fprintf(stderr, "wrote %s\n", png.c_str());
    return 0;
  } catch (const learner_app::SettingsError& e) {
    std::fprintf(stderr, "nuno-learner: %s\n", e.what());
    return 2;  // for a person to fix: nuno-learner@.service does not restart on it (RestartPreventExitStatus=2)
  } catch (const common::ConfigError& e) {
    std::fprintf(stderr, "nuno-learner: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno-learner: %s\n", e.what());
    return 1;
  }
}
