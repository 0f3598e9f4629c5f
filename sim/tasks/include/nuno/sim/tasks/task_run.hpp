#pragma once
// One learning run on one of the paper's simulation tasks: a method of its comparisons, one
// seed, imperfect or perfect demonstrations, every iteration scored on the paper's
// normalised scale. The one way a run is made: `nuno-experiment run CONFIG` runs methods x
// seeds of these, `nuno-experiment single` one of them from flags.
//
// The demonstrations are the paper's: 5 of 30 steps from an RL policy on the evaluation
// reward, mid-learning for imperfect ones, after learning for perfect ones
// (rl_demonstrator.hpp); a scripted demonstrator with a random-action rate is the other
// choice (`demonstrator = scripted`).
//
// The normalised score of the paper's figures is (return - random) / (demonstrator -
// random): "return" the mean evaluation return of the iteration's M episodes, "random" the
// uniform policy's and "demonstrator" the policy that recorded the demonstrations, each
// the mean of T-step episode returns under the evaluation reward, so random = 0 and the
// demonstrations used = 1.

#include <compare>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "nuno/learner/demonstrations.hpp"
#include "nuno/learner/environment.hpp"
#include "nuno/learner/ga_gail.hpp"
#include "nuno/sim/tasks/rl_demonstrator.hpp"

namespace nuno::sim::tasks {

/// What a run's task instances draw beyond the task's own view.
struct TaskView {
  bool step_count = false;  // the steps since the reset in the upper-left corner (twice-reaching only)
  auto operator<=>(const TaskView&) const = default;  // a key of rl_demonstrator()'s cache
};

/// One of the paper's simulation tasks with its table and its demonstrator.
struct PaperTask {
  std::string name;  // "twice-reaching", "pick-and-place"
  std::function<std::unique_ptr<learner::Environment>(const TaskView& view)> make;
  bool draws_step_count = false;  // whether make() honours TaskView::step_count
  /// The scripted demonstrator's action in `env`'s current state (env made by make()).
  std::function<int(const learner::Environment& env)> scripted_action;
  /// The table's 5 demonstrations of 30 steps, with the given random-action rate.
  std::function<learner::Demonstrations(double mistake_probability, std::uint64_t seed, const TaskView& view)>
      demonstrations;
  /// The scripted demonstrator's random-action rate for "imperfect" demonstrations.
  double imperfect_mistakes = 0;
  /// The RL demonstrator: the simulator's state key and its Q-learning settings.
  StateKey state_key;
  QLearningSettings demonstrator_settings;
  /// The task's GA-GAIL table (eta, sigma, M, T) applied to the defaults.
  learner::GaGailSettings table_settings;

  /// make() bound to `view`. Throws std::invalid_argument when the task cannot draw what
  /// `view` asks.
  std::function<std::unique_ptr<learner::Environment>()> factory(const TaskView& view = {}) const;
};

/// "twice-reaching", "pick-and-place".
std::vector<std::string> paper_task_names();
/// The task of that name; throws std::invalid_argument listing the names.
const PaperTask& paper_task(const std::string& name);

/// The task's RL demonstrator recording in `view`, trained (seed 1) on the first use of
/// each task and imperfect_min_success in this process and kept. Its table does not depend on the view (it learns on the state key).
/// `imperfect_min_success` >= 0 replaces the lower end of its imperfect band
/// (QLearningSettings::imperfect_min_success): a later snapshot, one that reaches the goal
/// more often. Thread-safe. Throws what RlDemonstrator throws.
const RlDemonstrator& rl_demonstrator(const std::string& task, const TaskView& view = {},
                                      double imperfect_min_success = -1);

/// Who records a run's demonstrations.
enum class Demonstrator {
  kRl,        // the paper's: rl_demonstrator()
  kScripted,  // the task's scripted action with a random-action rate (mistakes)
};
/// "rl", "scripted".
const char* demonstrator_name(Demonstrator demonstrator);

/// Everything one run is given.
struct RunSpec {
  std::string task = "twice-reaching";
  /// Settings: the task's table_settings with any overrides; method and random_seed are
  /// this run's.
  learner::GaGailSettings settings = paper_task("twice-reaching").table_settings;
  Demonstrator demonstrator = Demonstrator::kRl;
  bool perfect_demonstrations = false;  // imperfect by default
  double imperfect_mistakes = -1;       // the scripted demonstrator's; < 0: the task's rate
  double perfect_exploration = -1;      // the RL perfect demonstrator's epsilon; < 0: greedy (its settings')
  double imperfect_min_success = -1;    // the RL imperfect demonstrator's least success rate; < 0: its settings' (0.2)
  learner::GoalLabelSelection goal_labels = learner::GoalLabelSelection::kAllGoalStates;
  TaskView view;  // what the demonstrations' and the learner's observations draw beyond the task's view
  /// Task instances whose episodes run in lockstep (one policy batch per step); 0: M.
  int environments = 0;
  int normalisation_episodes = 20;  // T-step episodes for the random and demonstrator returns

  /// The scripted demonstrator's random-action rate (0 for perfect demonstrations).
  double mistakes() const;
  /// The run's 5 demonstrations of 30 steps (seed 1000 + random_seed; from the RL
  /// demonstrator, the first set of seeds seed + 100 k in which one reaches the goal).
  learner::Demonstrations demonstrations() const;
  /// "key = value" lines of everything that fixes the run's results (not the iteration
  /// count): a resumed run must match them.
  std::string describe() const;
};

/// One line on who records `spec`'s demonstrations, e.g. "RL demonstrator (Q-learning on the
/// evaluation reward): imperfect = the table after 4550 of 10000 episodes (reaches the goal
/// within 30 steps in 25 % of tries), perfect = after 10000 (100 %)".
std::string demonstrator_summary(const RunSpec& spec);

/// The 0 and 1 of the normalised score.
struct Normalisation {
  double random_return = 0;
  double demonstrator_return = 0;
  double score(double evaluation_return) const;
};

/// The random and demonstrator returns of `spec` (its task, T, demonstrator,
/// normalisation_episodes; seeded, the same for every method and seed).
Normalisation normalisation_for(const RunSpec& spec);

/// What one iteration did, with its normalised score.
struct ScoredIteration {
  learner::IterationLog log;
  double normalised_score = 0;
};

/// A run: its demonstrations (seed 1000 + random_seed), goal labels, task instances and
/// trainer. Not copyable.
class TaskRun {
 public:
  /// Throws std::invalid_argument for a bad spec (settings, an unknown task, demonstrations
  /// without a goal state for a method with D_G).
  TaskRun(const RunSpec& spec, const Normalisation& normalisation);
  ~TaskRun();
  TaskRun(const TaskRun&) = delete;
  TaskRun& operator=(const TaskRun&) = delete;

  const RunSpec& spec() const { return spec_; }
  const Normalisation& normalisation() const { return normalisation_; }
  /// The 5 demonstrations the run learns from (their goal flags from the task's goal test).
  const learner::Demonstrations& demonstrations() const { return demonstrations_; }
  /// Demonstrations that pass through a goal state.
  int demonstrations_reaching_goal() const { return demonstrations_reaching_goal_; }
  std::size_t goal_label_count() const { return goal_label_count_; }
  int iteration() const;
  ScoredIteration run_iteration();
  void save_checkpoint(const std::filesystem::path& directory) const;
  void load_checkpoint(const std::filesystem::path& directory);

 private:
  RunSpec spec_;
  Normalisation normalisation_;
  learner::Demonstrations demonstrations_;
  int demonstrations_reaching_goal_ = 0;
  std::size_t goal_label_count_ = 0;
  std::vector<std::unique_ptr<learner::Environment>> instances_;
  std::unique_ptr<learner::GaGailTrainer> trainer_;
};

/// The per-iteration CSV of a run (metrics.csv): the header, and one row.
std::string metrics_csv_header();
std::string metrics_csv_row(const ScoredIteration& iteration);
/// The header before goal_episodes and goal_steps were added: read_metrics() reads such
/// files, and metrics_csv_kept() rewrites them with the two columns empty in the old rows.
std::string previous_metrics_csv_header();
/// The metrics.csv at `csv` (none yet: only the header) cut to its first `rows` rows, in this
/// version's header: what a resumed run continues (a crash may have left a row its checkpoint
/// does not hold). Throws std::runtime_error naming the file when the header is neither version's.
std::string metrics_csv_kept(const std::filesystem::path& csv, std::size_t rows);

}  // namespace nuno::sim::tasks
