#pragma once
// nuno-learner's commands (`nuno train`, `nuno eval` and `nuno explain` run them): a run
// folder's settings, the trainer built from them, the status it publishes while it works.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "nuno/common/dds.hpp"
#include "nuno/common/signals.hpp"
#include "nuno/learner/ga_gail.hpp"
#include "nuno/learner/generators.hpp"
#include "nuno/learner_service/handkerchief_environment.hpp"
#include "nuno_msgs/msg/LearnerStatus.h"
#include "nuno_msgs/msg/LearnerStatusPubSubTypes.h"

namespace nuno::learner_app {

/// What a run is: written to RUN/run.txt by train, read back by --resume and eval.
struct RunSpec {
  std::string task = "handkerchief";
  std::string demos;   // the dataset folder (absolute in run.txt)
  std::string method = "ga-gail";
  int episodes = 10;   // M; the paper's handkerchief table: M 10, T 30, eta 1, sigma 0.05, J 5, K 10
  int steps = 30;      // T
  unsigned long long seed = 1;

  /// run.txt's text ("key = value" lines).
  std::string describe() const;
  /// Reads RUN/run.txt; throws std::runtime_error naming the file and the fix.
  static RunSpec read(const std::filesystem::path& run);
};

/// Where the topics are.
struct Connection {
  std::uint32_t domain = 0;
  std::string robot = "nextage";
  int threads = 2;  // torch threads
  /// train: robots (simulated scenes) on domains domain .. domain + scenes - 1, an episode
  /// on each at once; eval uses the first.
  int scenes = 1;
  /// train, instead of `scenes`: robots on `domain` told apart by their namespaces
  /// (rt/sim0/..., rt/sim1/...), an episode on each at once.
  std::vector<std::string> robots;
};

/// The trainer for `spec` on `envs` (instances of the task, in lockstep), with its demonstrations and goal labels from the
/// dataset and the paper's handkerchief settings. Throws for a dataset it cannot use.
std::unique_ptr<learner::GaGailTrainer> make_trainer(const RunSpec& spec, std::vector<learner::Environment*> envs);

/// The demonstrations' own success rate: share of the dataset's episodes whose last frame
/// has a red share of the cloth above the dataset's goal threshold (the paper's
/// "Imperfect demo" column).
double demonstration_success_rate(const std::filesystem::path& demos);

/// Publishes rt/nuno/learner/status (reliable, keep last 1) and draws the progress line on
/// stderr: rewritten in place on a terminal, otherwise left to the callers' lines.
class StatusBoard {
 public:
  StatusBoard(common::DdsNode& node, nuno_msgs::msg::LearnerStatus initial);
  nuno_msgs::msg::LearnerStatus& status() { return status_; }
  /// Stamps and writes the status, and redraws the progress line; `samples_this_process`
  /// feeds the estimate of the time left.
  void publish(std::int64_t samples_this_process = -1);
  /// Ends the progress line (before other output).
  void break_line();

 private:
  common::Writer<nuno_msgs::msg::LearnerStatus, nuno_msgs::msg::LearnerStatusPubSubType> writer_;
  nuno_msgs::msg::LearnerStatus status_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  bool terminal_;
  bool line_open_ = false;
};

/// RUN/checkpoint, where nuno train keeps a run's one checkpoint (it replaces it after every
/// iteration, so it always holds the policy after the last finished one). Throws
/// std::runtime_error naming the run when it has none yet.
std::filesystem::path run_checkpoint(const std::filesystem::path& run);

/// Settings that cannot work as given (a config, a run folder holding another run, a dataset
/// it cannot use): fixed by a person, not by a restart. nuno-learner exits with 2.
class SettingsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TrainOptions {
  std::filesystem::path out;  // the run folder
  bool resume = false;        // continue the run in `out` (--resume)
  int iterations = 14;        // the paper's 4,200 samples at M x T = 300
  /// > 0: after every iteration that many trials from flat green-up (laid out by the
  /// simulation) with the policy as it is, into RUN/test.csv and metrics.csv's test columns.
  int test_trials = 0;
  /// As nuno-learner@.service (train --config): the run in `out` is continued when there is
  /// one (a restart resumes from the last checkpoint) and started otherwise; READY=1 and
  /// WATCHDOG=1 go to systemd or `nuno up`; SIGTERM stops at the next pick-and-drop (the
  /// iteration in progress is lost, the checkpoint before it kept).
  bool service = false;
};

/// train --config FILE: the [train] section (docs/configuration.md), the same settings as
/// train's options; relative paths are from the file's folder. Sets options.service.
/// Throws common::ConfigError naming the file, line and key.
TrainOptions read_train_config(const std::filesystem::path& file, RunSpec& spec, Connection& connection);

int train_command(const RunSpec& spec, const TrainOptions& options, const Connection& connection,
                  common::ShutdownSignal& shutdown);

struct EvalOptions {
  std::string inits = "flat-green";  // comma-separated: random, flat-green, flat-red, crumpled
  int trials = 5;
  int steps = 0;  // 0: the run's T
  unsigned long long seed = 1;
  std::string out;  // default RUN/eval
};
int eval_command(const std::filesystem::path& run, const EvalOptions& options, const Connection& connection,
                 common::ShutdownSignal& shutdown);

struct ExplainOptions {
  std::string image;                  // any image OpenCV reads
  std::string out;                    // default: beside the image, <stem>-gradcam.png
  int action = -1;                    // -1: the network's best action
  std::string network = "generator";  // generator, demonstration-discriminator, goal-discriminator
};
/// nuno-learner explain: the Grad-CAM map (nuno/learner/grad_cam.hpp) of a trained run's
/// network on one image, drawn over it in the JET colours into a PNG; one line on stdout
/// says what was written. Throws naming the run, checkpoint, image, action or network and the fix.
int explain_command(const std::filesystem::path& run, const ExplainOptions& options, const Connection& connection);

/// Lays the simulated cloth out as `scene` (flat-green, flat-red, crumpled) with `nuno sim
/// reset`, run as a child on connection's domain; throws naming the scene when it fails (a
/// real robot has no sim/control).
void lay_out_scene(const std::string& scene, unsigned long long seed, const Connection& connection);

/// One trial of a policy: env.reset(seed), then `steps` pick-and-drops with actions sampled
/// from `policy`; success is the paper's (the red share of the cloth above the goal
/// threshold at the end, measured from the image).
struct Trial {
  std::vector<cv::Mat> frames_rgb;         // the scene's image at the start and after every step
  std::vector<double> red_share_of_cloth;  // of each frame
  int steps = 0;                           // taken
  std::string abort_reason;                // not empty: a step was aborted and the trial ended there
  int goal_reached_at_step = -1;           // the first frame above the threshold; -1: none
  bool success = false;
  bool aborted() const { return !abort_reason.empty(); }
};
Trial run_trial(learner_service::HandkerchiefEnvironment& env, std::uint64_t seed, const learner::Generator& policy,
                int steps, std::mt19937_64& rng);

/// Draws the success rate against samples (iteration x M x T, the paper's axis) of the
/// runs' metrics.csv into `png`, one band per method over its runs, with the first run's
/// demonstrations' own success rate as a reference line; a single run also gets its final
/// red share of the cloth. Throws std::runtime_error naming a missing or malformed file.
void plot_runs(const std::vector<std::filesystem::path>& runs, const std::filesystem::path& png);

}  // namespace nuno::learner_app
