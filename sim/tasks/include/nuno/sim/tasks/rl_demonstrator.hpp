#pragma once
// The paper's demonstrator for its simulation tasks (tables' "Demonstrations" rows and
// "Learning from imperfect demonstrations"): "an RL policy that maximizes the reward for
// evaluation"; imperfect demonstrations come from "a during-learning policy that can
// sometimes achieve the goal state", perfect ones from "an after-learning policy that can
// stably achieve the goal state", both sampled with the exploring policy.
//
// The paper does not say what that RL policy observes. Here it is tabular Q-learning on the
// simulator's own small state (a task's state key: joint lattice indices, grid cells and
// phase flags), not on the image: a policy of the same kind (it maximises the evaluation
// reward, it gets better with updates, it explores epsilon-greedily) that learns in
// seconds instead of the hours an image-based learner would need on this machine. The
// table is snapshotted during learning; every snapshot is scored by how often its
// exploring policy reaches a goal state within the demonstrations' length.

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include "nuno/learner/demonstrations.hpp"
#include "nuno/learner/environment.hpp"

namespace nuno::sim::tasks {

/// A task's simulator state as a key: equal keys for states that behave the same.
using StateKey = std::function<std::uint64_t(const learner::Environment&)>;

/// Tabular Q-learning (one-step, with each episode replayed backwards once more) on the
/// evaluation reward. Defaults: tuned on the twice-reaching task, the slower learner of the
/// two (docs/learner.md, "Demonstrations": its exploring policy first reaches the goal in
/// 30 steps after ~2,000 episodes and levels off at 20-50 %).
struct QLearningSettings {
  int episodes = 10000;         // training episodes
  int steps_per_episode = 60;   // each ends at this time limit (not terminal: bootstrapped)
  double learning_rate = 0.5;   // alpha
  double discount = 0.98;       // gamma: the +5 of the true target must outweigh the dip after the switch
  double exploration = 0.1;     // epsilon while learning, and of the imperfect demonstrator
  double perfect_exploration = 0.0;  // the perfect demonstrator is greedy: it "stably achieves the goal"
  int snapshot_every = 10;      // training episodes between snapshots
  int test_episodes = 40;       // episodes scoring each snapshot
  int test_steps = 30;          // their length: the demonstrations' 30 steps
  /// The imperfect demonstrator is the first snapshot whose success rate lies in
  /// [imperfect_min_success, imperfect_max_success] ("sometimes achieves the goal"), on
  /// test_episodes and again on five times as many. Pick-and-place learns all at once
  /// (from under 5 % to about 70 % in one episode), hence the wide band.
  double imperfect_min_success = 0.2;
  double imperfect_max_success = 0.8;
  /// The perfect demonstrator (the last table at perfect_exploration) must reach this success rate.
  double perfect_min_success = 0.8;

  /// Throws std::invalid_argument naming the field and its allowed range.
  void validate() const;
};

/// A Q-table and an exploration rate: the behaviour policy of one snapshot.
class QTablePolicy {
 public:
  struct Table;  // state key -> action values
  QTablePolicy(std::shared_ptr<const Table> table, int action_count, double exploration);

  /// Epsilon-greedy on the table (unseen states: all values 0; ties: the lowest action).
  int action(const learner::Environment& env, const StateKey& key, std::mt19937_64& rng) const;
  double exploration() const { return exploration_; }
  /// States the table holds.
  std::size_t state_count() const;

 private:
  std::shared_ptr<const Table> table_;
  int action_count_;
  double exploration_;
};

/// One snapshot during learning.
struct DemonstratorSnapshot {
  int episodes = 0;           // training episodes before it
  double success_rate = 0;    // share of test episodes reaching a goal state (exploring policy)
  double mean_return = 0;     // their mean evaluation return over test_steps
};

/// The trained demonstrator of one task: learns in the constructor (deterministic for a
/// seed), keeps the snapshots' scores and the two chosen policies.
class RlDemonstrator {
 public:
  /// Trains on instances made by `make`. Throws std::invalid_argument for bad settings and
  /// std::runtime_error when no snapshot is imperfect or the last is not perfect enough,
  /// naming the rates and the fix (more episodes, another band).
  RlDemonstrator(const std::function<std::unique_ptr<learner::Environment>()>& make, StateKey key,
                 const QLearningSettings& settings, std::uint64_t seed);
  /// `trained`'s tables and snapshots, recording in environments made by `make`: the same
  /// task drawn another way (TaskView). The tables key on the simulator's state, not on the
  /// image, so training again in that view would learn the same ones.
  RlDemonstrator(const RlDemonstrator& trained, std::function<std::unique_ptr<learner::Environment>()> make);

  const QLearningSettings& settings() const { return settings_; }
  const std::vector<DemonstratorSnapshot>& snapshots() const { return snapshots_; }
  /// Index into snapshots() of the imperfect and of the perfect demonstrator.
  std::size_t imperfect_snapshot() const { return imperfect_; }
  std::size_t perfect_snapshot() const { return snapshots_.size() - 1; }
  /// The perfect demonstrator's success rate (the last table at perfect_exploration).
  double perfect_success_rate() const { return perfect_success_rate_; }

  /// A recording policy (learner::record_demonstrations) of the imperfect or the perfect
  /// demonstrator, with its own random generator seeded with `seed`. `perfect_exploration`
  /// >= 0 replaces the perfect one's epsilon (settings().perfect_exploration, greedy): the
  /// paper's demonstrations come from "exploring policies", and a greedy policy from a fixed
  /// initial state records one trajectory five times.
  learner::RecordingPolicy policy(bool perfect, std::uint64_t seed, double perfect_exploration = -1) const;

  /// `count` demonstrations of `steps` steps, environment and policy seeded from `seed`.
  learner::Demonstrations record(bool perfect, int count, int steps, std::uint64_t seed,
                                 double perfect_exploration = -1) const;

  /// The demonstrator's mean evaluation return over `episodes` episodes of `steps` steps
  /// (the 1 of the paper's normalised curves when steps is the learner's T). Seeded.
  double mean_return(bool perfect, int episodes, int steps, std::uint64_t seed, double perfect_exploration = -1) const;

 private:
  std::function<std::unique_ptr<learner::Environment>()> make_;
  StateKey key_;
  QLearningSettings settings_;
  std::vector<DemonstratorSnapshot> snapshots_;
  std::size_t imperfect_ = 0;
  double perfect_success_rate_ = 0;
  std::shared_ptr<const QTablePolicy::Table> perfect_table_;
  int action_count_ = 0;
  std::shared_ptr<const QTablePolicy> imperfect_policy_, perfect_policy_;
};

}  // namespace nuno::sim::tasks
