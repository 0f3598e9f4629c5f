#pragma once
// The one interface through which the learner knows a task (DESIGN.md, "Rules of the
// house"): the paper's simulation benchmarks implement it in-process, the robot's DDS
// environment will implement it over topics. Discrete actions, image observations.

#include <cstdint>
#include <string>

#include "nuno/learner/observation.hpp"

namespace nuno::learner {

/// What one environment step reports besides the new observation.
struct StepResult {
  /// The task itself ended the episode (a "stop" action, say). The learner's episode
  /// length T (Algorithm 1) is a separate time limit that the environment does not know.
  bool terminal = false;
  /// The step could not be carried out (on the robot: a skill result that did not come in
  /// time, a refused motion). The observation is then not a consequence of the action:
  /// whoever steps ends the episode before this step, stores nothing of it and reports
  /// `abort_reason`. Never set together with `terminal`.
  bool aborted = false;
  std::string abort_reason;
};

/// A task with discrete actions and 84 x 84 RGB observations.
///
/// The public methods check their preconditions and call the private do_* hooks, so an
/// implementation never sees an action out of range or a step before the first reset.
/// An environment is not thread-safe: one caller at a time.
class Environment {
 public:
  virtual ~Environment() = default;

  /// Number of discrete actions; actions are 0 .. action_count() - 1. Constant for the
  /// environment's lifetime.
  int action_count() const { return do_action_count(); }

  /// Starts a new episode. `seed` drives any randomness of the initial state; a task with
  /// a fixed initial state (the paper's pick-and-place) ignores it.
  void reset(std::uint64_t seed);

  /// Applies `action`. Throws std::out_of_range for an action outside
  /// [0, action_count()) and std::logic_error before the first reset().
  StepResult step(int action);

  /// The current observation (after the last reset() or step()); the reference stays
  /// valid, with changing contents, until the environment is destroyed.
  const Observation& observation() const;

  /// Whether the current state is a goal state by the task's rule (the paper's "Goal
  /// state" rows). Picks goal labels out of demonstrations, and counts the generated
  /// episodes that reach a goal (IterationLog, for evaluation only); the learner's reward
  /// never reads it.
  bool is_goal() const;

  /// The task's reward for the current state (the paper's "Reward for evaluation"): for
  /// evaluating policies and training demonstrators only. GA-GAIL never sees it.
  double evaluation_reward() const;

  /// True when reset() and step() mostly wait on something outside the process (a robot,
  /// simulated or real, over DDS): a trainer with several such environments then resets
  /// and steps them at once, each on a thread of its own (still one caller at a time for
  /// each). In-process tasks keep the default, false: a thread per step would cost more
  /// than their steps do.
  bool steps_concurrently() const { return do_steps_concurrently(); }

 protected:
  Environment() = default;
  Environment(const Environment&) = default;
  Environment& operator=(const Environment&) = default;

 private:
  virtual int do_action_count() const = 0;
  virtual void do_reset(std::uint64_t seed) = 0;
  virtual StepResult do_step(int action) = 0;
  virtual const Observation& do_observation() const = 0;
  virtual bool do_is_goal() const = 0;
  virtual double do_evaluation_reward() const = 0;
  virtual bool do_steps_concurrently() const { return false; }

  bool started_ = false;
};

}  // namespace nuno::learner
