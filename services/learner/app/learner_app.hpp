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
#include "nuno/learner_service/environment_timing.hpp"
#include "sensor_msgs/msg/Image.h"
#include "nuno_msgs/msg/LearnerStatus.h"
#include "nuno_msgs/msg/LearnerStatusPubSubTypes.h"

namespace nuno::learner_app {

/// The tasks nuno train learns, with the paper's settings of each (its tables): handkerchief
/// (turning it over with pick-and-drops), shirt and shorts (folding along fold lines).
struct TaskParameters {
  int steps;       // T
  int iterations;  // the paper's samples at M = 10: handkerchief 4,200, shirt 390, shorts 220
  double eta, sigma;
  int discriminator_epochs, generator_epochs;  // J, K
  bool folding;
  const char* measure;         // what each frame is reported with ...
  const char* measure_short;   // ... in the iteration lines
  const char* measure_column;  // ... in metrics.csv (mean_final_...), test.csv and trials.csv (final_...)
  const char* success;         // the success test, for tables and plots
  const char* test_init;       // the initial state of --test-trials (lay_out_init) ...
  const char* test_init_text;  // ... in words: "flat green-up", "laid out straight"
  const char* eval_inits;      // every initial state eval knows, comma-separated; the first is its default
};
inline constexpr const char* kTaskNames = "handkerchief, shirt, shorts";
/// Throws SettingsError naming the task and kTaskNames.
const TaskParameters& task_parameters(const std::string& task);

/// What a run is: written to RUN/run.txt by train, read back by --resume and eval.
struct RunSpec {
  std::string task = "handkerchief";
  std::string demos;   // the dataset folder (absolute in run.txt)
  std::string method = "ga-gail";
  int episodes = 10;   // M (the paper's, every task)
  int steps = 30;      // T: nuno train sets its task's when not given
  unsigned long long seed = 1;
  /// Not the paper's (0): the discriminators' minibatch images shifted at random by up to this
  /// many pixels (learner::GaGailSettings::discriminator_input_shift_px).
  int discriminator_input_shift_px = 0;
  /// The discriminators' gradient penalty (learner::GaGailSettings::discriminator_gradient_penalty).
  double discriminator_gradient_penalty = 0;
  /// Which of them it applies to: both, demonstration or goal
  /// (learner::GaGailSettings::discriminator_gradient_penalty_on).
  std::string discriminator_gradient_penalty_on = "both";

  /// run.txt's text ("key = value" lines; the shift only when set, so that runs from before
  /// it still resume).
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
/// dataset and the paper's settings of the task. Throws for a dataset or a method the task cannot use.
std::unique_ptr<learner::GaGailTrainer> make_trainer(const RunSpec& spec, std::vector<learner::Environment*> envs);

/// The demonstrations' own success rate (the paper's "Imperfect demo" column): share of the
/// dataset's episodes whose last frame is a goal state, for pick-drop datasets a red share of
/// the cloth above the dataset's goal threshold, for fold-line ones a frame labelled goal.
double demonstration_success_rate(const std::filesystem::path& demos);

/// Where a robot is: its DDS domain and topic namespace.
struct RobotAt {
  std::uint32_t domain = 0;
  std::string robot = "nextage";
};

/// One robot's environment of a run's task (HandkerchiefEnvironment or FoldingEnvironment)
/// with what train and eval report of its frames.
class TaskRobot {
 public:
  virtual ~TaskRobot() = default;
  virtual learner::Environment& environment() = 0;
  /// The camera image the current observation was made from (after a reset).
  virtual const sensor_msgs::msg::Image& image() const = 0;
  /// The current frame's TaskParameters::measure: the red share of the cloth (from the image)
  /// or the goal silhouette IoU (the simulation's ground truth).
  virtual double measure() const = 0;
  virtual const learner_service::EnvironmentTiming& timing() const = 0;
};

/// The task's environment on the robot `where` (`node` on its domain). `laid_out`: reset()
/// moves nothing and starts from the scene as it is (lay_out_init lays eval's initial states
/// out first); otherwise the task's own reset: three random pick-and-drops (handkerchief), or
/// the garment's scene laid out by the simulation from the episode's seed (shirt, shorts).
std::unique_ptr<TaskRobot> make_task_robot(const std::string& task, common::DdsNode& node, const RobotAt& where,
                                           bool laid_out, common::ShutdownSignal* shutdown);

/// Lays the simulation out in the initial state `init` of TaskParameters::eval_inits with
/// `nuno sim reset`, run as a child on the robot's domain: handkerchief flat-green, flat-red,
/// crumpled (the scenes of those names); shirt and shorts straight (the garment's scene with
/// seed 0) and turned (its scene from `seed`: turned up to 0.10 rad and shifted). Nothing for
/// random (the handkerchief's own reset). Throws naming the state when it fails (a real robot
/// has no sim/control).
void lay_out_init(const std::string& task, const std::string& init, unsigned long long seed, const RobotAt& where);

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
  int iterations = 14;        // set from TaskParameters::iterations when not given
  /// > 0: after every iteration that many trials from the task's test_init (laid out by the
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
  std::string inits;  // comma-separated, of the task's TaskParameters::eval_inits; empty: the first of them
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

/// One trial of a policy: reset(seed), then `steps` actions sampled from `policy`; success is
/// the paper's, the task's goal test at the end (handkerchief: the red share of the cloth
/// above the goal threshold, measured from the image; folding: the simulation's "folded").
struct Trial {
  std::vector<cv::Mat> frames_rgb;  // the scene's image at the start and after every step
  std::vector<double> measure;      // of each frame: TaskRobot::measure
  std::vector<int> actions;         // the actions taken, in order
  int steps = 0;                           // taken
  std::string abort_reason;                // not empty: a step was aborted and the trial ended there
  int goal_reached_at_step = -1;           // the first frame that is a goal state; -1: none
  bool success = false;
  bool aborted() const { return !abort_reason.empty(); }
};
Trial run_trial(TaskRobot& robot, std::uint64_t seed, const learner::Generator& policy, int steps, std::mt19937_64& rng);

/// Draws the success rate against samples (iteration x M x T, the paper's axis) of the
/// runs' metrics.csv into `png`, one band per method over its runs, with the first run's
/// demonstrations' own success rate as a reference line; a single run also gets its final
/// measure (TaskParameters::measure). `test_only`: only the curves of the test trials
/// (--test-trials), one band per method: the paper's figure. The runs must be of one task.
/// Throws std::runtime_error naming a missing or malformed file, or with `test_only` a run
/// without test trials.
void plot_runs(const std::vector<std::filesystem::path>& runs, const std::filesystem::path& png, bool test_only = false);

}  // namespace nuno::learner_app
