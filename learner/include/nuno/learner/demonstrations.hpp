#pragma once
// Demonstrations and goal labels (paper, Algorithm 1: "Load demonstrations M_D and goal
// labels M_G"; the tables' "Demonstrations" and "Goal state" rows).
//
// A demonstration is a trajectory of observations and the actions between them, with, per
// state, what the environment said about it while it was recorded: whether it was a goal
// state (Environment::is_goal) and its evaluation reward. Those two are used only to pick
// goal labels and to score the demonstrations (the normalisation of the paper's curves);
// GA-GAIL's reward never reads them.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "nuno/learner/environment.hpp"
#include "nuno/learner/observation.hpp"

namespace nuno::learner {

/// One recorded trajectory s_0, a_0, s_1, ..., a_{n-1}, s_n.
struct Trajectory {
  std::vector<Observation> states;          // s_0 .. s_n (n + 1 images)
  std::vector<int> actions;                 // a_0 .. a_{n-1} (n actions)
  std::vector<std::uint8_t> goal;           // per state: the environment's goal test (n + 1 flags)
  std::vector<double> evaluation_reward;    // per state: the task's evaluation reward (n + 1 values)
  bool terminal = false;                    // the task ended the trajectory at s_n (not a time limit)

  std::size_t step_count() const { return actions.size(); }
  /// Sum of the evaluation reward over s_1 .. s_n: the "total reward" the paper's curves scale.
  double evaluation_return() const;
  /// Throws std::invalid_argument naming `what` unless the four arrays have matching sizes
  /// (n + 1 states, n actions in [0, action_count), n + 1 flags and rewards). action_count
  /// <= 0 skips the range check.
  void validate(const std::string& what, int action_count = 0) const;
};

/// The demonstrations M_D.
struct Demonstrations {
  std::vector<Trajectory> trajectories;

  std::size_t step_count() const;
  /// Mean evaluation_return() over the trajectories (0 when there are none).
  double mean_evaluation_return() const;
  /// Every trajectory's validate(); also refuses an empty set.
  void validate(const std::string& what, int action_count = 0) const;
};

/// Writes `demonstrations` to `path` (nuno's binary demonstration format, version 1),
/// replacing it through a temporary file so a failed write leaves no half file. Throws
/// std::runtime_error naming the file when it cannot be written.
void save_demonstrations(const Demonstrations& demonstrations, const std::filesystem::path& path);

/// Reads what save_demonstrations() wrote. Throws std::runtime_error naming the file and
/// the fix when it is missing, not a demonstration file, from another format version, or
/// truncated.
Demonstrations load_demonstrations(const std::filesystem::path& path);

/// A policy for recording: the action to take in the environment's current state.
using RecordingPolicy = std::function<int(const Environment&)>;

/// Records `count` trajectories of at most `steps` steps each from `env` with `policy`,
/// resetting with seeds seed, seed + 1, ... A trajectory stops early when the task ends it,
/// or at its last good state when a step is aborted (StepResult::aborted); one aborted at
/// its first step is left out, so fewer than `count` may come back.
Demonstrations record_demonstrations(Environment& env, const RecordingPolicy& policy, int count, int steps,
                                     std::uint64_t seed);

/// How goal labels M_G are picked out of the demonstrations (paper, "Comparison with
/// different goal label selection methods"); every rule reads the recorded goal flags and
/// evaluation rewards, as the paper's do ("each goal label selection method is based on
/// rewards").
enum class GoalLabelSelection {
  kAllGoalStates,        // every demonstration state the goal test accepts (the paper's GA-GAIL)
  kLastFramesOfBest,     // the last two states of the best-scoring trajectories (those that reached a goal)
  kOneBestGoalState,     // the single goal state with the highest evaluation reward
};

/// "all-goal-states", "last-frames-of-best", "one-best-goal-state".
const char* goal_label_selection_name(GoalLabelSelection selection);
/// Parses a goal_label_selection_name(); throws std::invalid_argument listing the names.
GoalLabelSelection parse_goal_label_selection(const std::string& name);

/// A state of the demonstrations: trajectories[trajectory].states[state].
struct StateIndex {
  std::size_t trajectory = 0;
  std::size_t state = 0;
  bool operator==(const StateIndex&) const = default;
};

/// The states `selection` picks, in trajectory order (kLastFramesOfBest: best trajectory
/// first). Reads only the goal flags and evaluation rewards, so `demonstrations` may hold
/// blank observations. Throws std::invalid_argument when the rule picks nothing (no
/// demonstration reached a goal state), naming the fix (better demonstrations).
/// `best_count` is how many best trajectories kLastFramesOfBest takes (at least 1).
std::vector<StateIndex> select_goal_states(const Demonstrations& demonstrations, GoalLabelSelection selection,
                                           int best_count = 2);

/// The observations of select_goal_states(): the goal labels M_G.
std::vector<Observation> select_goal_labels(const Demonstrations& demonstrations, GoalLabelSelection selection,
                                            int best_count = 2);

}  // namespace nuno::learner
