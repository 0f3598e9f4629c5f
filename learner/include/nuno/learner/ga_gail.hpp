#pragma once
// The GA-GAIL trainer: Algorithm 1 of the paper, and the baselines it is compared with,
// on any Environment (nuno/learner/environment.hpp).
//
// One iteration (Algorithm 1):
//   1. M episodes of at most T steps with the behaviour policy (EDPN: the softmax of
//      Eq. 24; DQN: epsilon-greedy), each transition (s, a, s') stored in the local memory;
//   2. J epochs over the memory in shuffled minibatches: a gradient step on J_D + J_G
//      (Eqs. 16, 17) with a generated minibatch from the memory, a demonstration minibatch
//      from M_D and a goal minibatch from M_G (labels: demonstration / goal 1, generated 0);
//   3. the reward r_s' = -log(1 - D_D(s')) - log(1 - D_G(s')) (Eq. 19) of every stored
//      transition, from the updated discriminators, as softplus of their logits;
//   4. K epochs over the memory in shuffled minibatches of the generator update (EDPN:
//      Eqs. 26-27; DQN: r + gamma max Q-), then theta- = theta.
// Behavioural cloning replaces 2-4 by K epochs of cross-entropy on the demonstrations'
// (s, a) pairs; its M episodes only measure it.
//
// The two RL-from-demonstrations baselines of the paper (DQfD, NAC; generators.hpp) have
// no discriminators: they train on the task's reward, the environment's evaluation
// reward of s', and start with demonstration_pretraining_updates minibatches of the
// demonstrations' transitions (with those rewards) before iteration 1. Then step 4 runs on
// the memory with that reward: DQfD adds a demonstration minibatch with its margin loss to
// every update, NAC trains on its own transitions only. EDPN (task reward), ours, is the
// EDPN generator on that reward with no demonstrations and no pre-training: how far the
// generator of the paper's tables gets when its reward is the task's own (a diagnostic for
// the adversarial methods, which can do no better than the reward they learn).
//
// For every other method the environment's evaluation reward is read only to log how well
// the episodes did (IterationLog::mean_evaluation_return); nothing that trains reads it.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "nuno/learner/demonstrations.hpp"
#include "nuno/learner/discriminators.hpp"
#include "nuno/learner/edpn_math.hpp"
#include "nuno/learner/environment.hpp"
#include "nuno/learner/generators.hpp"
#include "nuno/learner/optimiser.hpp"

namespace nuno::learner {

/// The methods of the paper's comparisons, named as in its figures.
enum class Method {
  kGaGail,             // "GA-GAIL": D_D(s) + D_G(s) (shared conv), EDPN
  kGailEdpn,           // "GAIL (EDPN)": D_D(s) only, EDPN
  kGaGailDqn,          // "GA-GAIL (DQN)": D_D(s) + D_G(s), DQN
  kGailDqn,            // "GAIL (DQN)": D_D(s) only, DQN
  kBehaviouralCloning,  // "BC": the P-network's softmax fitted to the demonstrations' actions
  kGaGailWithoutDd,    // "GA-GAIL w/o D_D(s)": D_G(s) only, EDPN
  kGaGailFixedDg,      // "GA-GAIL w/ D_D(s) and fixed D_G(s)": D_G pre-trained, then frozen, own conv layers
  kGaGailStateActionDd,  // "GA-GAIL w/ D_D(s,a) and D_G(s)": D_D sees the action too
  kDqfd,               // "DQfD": DQN with demonstrations on the task reward
  kNac,                // "NAC": Normalized Actor-Critic on the task reward
  kEdpnTaskReward,     // "EDPN (task reward)": EDPN on the task reward alone (ours, a diagnostic)
};

/// The paper's name: "GA-GAIL", "GAIL (EDPN)", "GA-GAIL (DQN)", "GAIL (DQN)", "BC",
/// "GA-GAIL w/o D_D(s)", "GA-GAIL w/ D_D(s) and fixed D_G(s)", "GA-GAIL w/ D_D(s,a) and
/// D_G(s)", "DQfD", "NAC", and ours, "EDPN (task reward)".
const char* method_name(Method method);
/// The same names in config spelling: ga-gail, gail-edpn, ga-gail-dqn, gail-dqn, bc,
/// ga-gail-without-dd, ga-gail-fixed-dg, ga-gail-state-action-dd, dqfd, nac, edpn-task-reward.
const char* method_key(Method method);
/// Every method_key(), comma-separated, in the order above (for --help and error messages).
std::string method_keys();
/// Parses a method_key() or a method_name(); throws std::invalid_argument listing the keys.
Method parse_method(const std::string& text);

bool uses_demonstration_discriminator(Method method);
/// Whether the method has a D_G(s), adversarial or fixed (both need goal labels).
bool uses_goal_discriminator(Method method);
bool uses_dqn(Method method);
/// DQfD, NAC and EDPN (task reward): trained on the environment's evaluation reward, not
/// on discriminators.
bool uses_task_reward(Method method);
/// DQfD and NAC: demonstration_pretraining_updates minibatches of the demonstrations before
/// iteration 1 (EDPN (task reward) has no demonstrations: what the generator learns alone).
bool pretrains_on_demonstrations(Method method);
/// Every method but EDPN (task reward): the demonstrations (or their goal labels) shape what
/// it learns, not only the score's scale.
bool learns_from_demonstrations(Method method);

/// Everything Algorithm 1 is given. Defaults: the paper's twice-reaching tables (Table
/// "Parameter setting of GA-GAIL algorithm" and the discriminators' RMSProp table).
struct GaGailSettings {
  Method method = Method::kGaGail;
  int episodes_per_iteration = 10;  // M
  int steps_per_episode = 300;      // T: the time limit of an episode
  int discriminator_epochs = 1;     // J
  int generator_epochs = 1;         // K
  int minibatch_size = 32;          // the RMSProp table's batch size, for every network
  /// E, the local memory's size in transitions; 0 means M x T (the memory holds exactly one
  /// iteration's episodes). Older episodes leave whole when it is full.
  int memory_transitions = 0;
  EdpnTemperature temperature{};     // eta, sigma (twice-reaching: 0.25, 0.04)
  double discount = 0.99;            // gamma; the paper does not give it
  double dqn_exploration_epsilon = 0.1;  // the DQN baselines' epsilon-greedy rate; the paper does not give it
  RmsPropSettings discriminator_optimiser{};  // the paper's RMSProp table
  /// 0: the paper. > 0: the discriminators' minibatches shifted at random by up to this many
  /// pixels (DiscriminatorSettings::input_shift_px), a regulariser the paper does not use.
  int discriminator_input_shift_px = 0;
  /// The discriminators' zero-centred gradient penalty (DiscriminatorSettings::gradient_penalty),
  /// a regulariser the paper does not use; 0: none.
  double discriminator_gradient_penalty = 0;
  /// Which discriminators take it (DiscriminatorSettings::gradient_penalty_on); a choice
  /// other than both needs a penalty, and the discriminator it names in the method.
  PenalisedDiscriminators discriminator_gradient_penalty_on = PenalisedDiscriminators::kBoth;
  RmsPropSettings generator_optimiser{};      // the paper gives none; the same table
  /// The fixed D_G(s) variant: D_G is trained before the first iteration on the goal labels
  /// (label 1) against this many states of uniformly random episodes of T steps (label 0),
  /// the paper's 4,500, for this many epochs of minibatches (the paper does not say), then
  /// never again.
  int fixed_goal_random_states = 4500;
  int fixed_goal_epochs = 5;
  /// DQfD and NAC: minibatches of demonstration transitions before iteration 1 (the
  /// papers pre-train far longer, 750,000 for DQfD; this is what fits here: 1,000 take
  /// about 30 s); the target network is copied after every M x T / minibatch of them, as
  /// often as during training.
  int demonstration_pretraining_updates = 1000;
  DqfdSettings dqfd{};  // margin 0.8, lambda_E 1, epsilon 0.01
  NacSettings nac{};    // alpha 0.1
  unsigned long long random_seed = 1;  // network initialisation, shuffling, sampling, episode seeds

  /// E in transitions (memory_transitions, or M x T when that is 0).
  int memory_capacity() const;
  /// Throws std::invalid_argument naming the field, its value and the allowed range.
  void validate() const;
};

/// What one iteration did. Discriminator figures are means over the iteration's minibatches,
/// each measured on its batch before that batch's step; fields of a discriminator the
/// method lacks are 0. Accuracies near 1 on both kinds of states mean a discriminator has
/// won, the known warning sign before a generator collapses.
struct IterationLog {
  int iteration = 0;            // 1-based
  std::int64_t environment_steps = 0;  // cumulative
  int episodes = 0;             // this iteration's
  double mean_evaluation_return = 0;  // mean over this iteration's episodes of the summed evaluation reward (evaluation only)
  double mean_episode_length = 0;
  double mean_policy_entropy = 0;  // nats, the behaviour policy's at every generated step (uniform: log of the action count)
  int aborted_episodes = 0;        // episodes an aborted step ended early (StepResult::aborted)
  std::vector<std::string> abort_reasons;  // their StepResult::abort_reason, in order (not in the CSV)
  // The task's goal test on the generated states s_1 .. s_n, for evaluation only like
  // mean_evaluation_return (not in the CSV: nuno train's success columns measure its tasks):
  int goal_episodes = 0;  // this iteration's episodes that pass through a goal state
  int goal_steps = 0;     // their steps that end in one, summed
  int memory_transitions = 0;
  double demonstration_loss = 0;                 // J_D
  double goal_loss = 0;                          // J_G
  double demonstration_accuracy = 0;             // D_D > 1/2 on demonstration states
  double demonstration_generated_accuracy = 0;   // D_D < 1/2 on generated states
  double goal_accuracy = 0;                      // D_G > 1/2 on goal states
  double goal_generated_accuracy = 0;            // D_G < 1/2 on generated states
  double mean_reward = 0;        // mean Eq. 19 reward over the memory after the discriminator update
  double generator_loss = 0;     // mean (y - P(s, a))^2, the DQN analogue, or BC's cross-entropy
  double mean_teaching_signal = 0;  // mean y
  double seconds = 0;            // wall time of the iteration, of which:
  double generation_seconds = 0;     // step 1 (episodes: one policy forward pass per step)
  double discriminator_seconds = 0;  // steps 2-3 (discriminator updates and rewards)
  double generator_seconds = 0;      // step 4 (generator updates; BC's cloning)

  /// The CSV header matching csv_row(): "iteration,environment_steps,...".
  static std::string csv_header();
  std::string csv_row() const;
};

/// The evaluation return of the uniform random policy: mean over `episodes` of the summed
/// evaluation reward of T = steps steps (the 0 of the paper's normalised curves). Seeded.
double random_policy_return(Environment& env, int episodes, int steps, std::uint64_t seed);

/// Runs Algorithm 1 (or a baseline) on one environment or several instances of it. Not
/// thread-safe; the environments are used only from the calling thread, only inside
/// run_iteration().
class GaGailTrainer {
 public:
  /// Checks and keeps everything Algorithm 1 is given. `goal_labels` may be empty when the
  /// method has no D_G; `demonstrations` must have steps for every method but the ones
  /// without D_D and BC (GA-GAIL w/o D_D still needs them for its goal labels, which the
  /// caller has already chosen). Throws std::invalid_argument naming what is missing or bad.
  GaGailTrainer(Environment& environment, Demonstrations demonstrations, std::vector<Observation> goal_labels,
                const GaGailSettings& settings);
  /// The same on several instances of one task (same action count): each iteration's M
  /// episodes run in lockstep, up to environments.size() at a time, and the policy sees
  /// their states as one batch (one forward pass per step for all of them instead of one
  /// per environment). The results depend on the number of environments, not on timing.
  /// When every one steps_concurrently() (robots over DDS), each runs its share of the M
  /// episodes (episode e on environment e % N) on a thread of its own instead, not waiting
  /// for the others between steps, each episode with its own random numbers drawn
  /// beforehand: reproducible for reproducible environments, whichever robot is faster.
  /// The trainer does not own them; they must outlive it.
  GaGailTrainer(std::vector<Environment*> environments, Demonstrations demonstrations,
                std::vector<Observation> goal_labels, const GaGailSettings& settings);
  ~GaGailTrainer();
  GaGailTrainer(const GaGailTrainer&) = delete;
  GaGailTrainer& operator=(const GaGailTrainer&) = delete;

  const GaGailSettings& settings() const;
  /// Iterations done so far (0 before the first).
  int iteration() const;

  /// One iteration of Algorithm 1 (see the file comment). Throws std::runtime_error with
  /// the abort reasons when the local memory is still empty after the episodes (every one
  /// was aborted at its first step: the environment is broken, not the policy).
  IterationLog run_iteration();

  /// The generator being trained (its policy is the learnt policy).
  const Generator& generator() const;
  /// The discriminators; nullptr for behavioural cloning.
  const Discriminators* discriminators() const;

  /// Writes a checkpoint directory (created if needed): trainer.txt (method, iteration, step
  /// count, random generator state, and the subfolder holding the rest) and that subfolder
  /// with generator.pt, discriminators.pt (torch archives of the networks and optimiser
  /// states; fixed_goal.pt for the fixed D_G variant) and memory.bin (the local memory).
  /// All or nothing: a save killed half-way leaves the previous checkpoint whole. Continuing
  /// from it with load_checkpoint() gives the same iterations as not stopping. Throws
  /// std::runtime_error naming the file that cannot be written.
  void save_checkpoint(const std::filesystem::path& directory) const;
  /// Reads what save_checkpoint() wrote into a trainer built with the same settings.
  /// Throws std::runtime_error naming the file and the fix when a file is missing or
  /// holds another method, action count or format.
  void load_checkpoint(const std::filesystem::path& directory);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nuno::learner
