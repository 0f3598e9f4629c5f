#pragma once
// The generators: a value network on 84 x 84 RGB states with one output per action,
// trained from (s, a, s', r_s') minibatches against a target network that is copied once
// per GA-GAIL iteration (Algorithm 1, "Update target network"). The network is the DQN
// trunk (conv 8x8/4 x32, 4x4/2 x64, 3x3/1 x64, ReLU, FC 512, ReLU) plus a linear layer
// with action_count outputs, the same shape as the discriminators'.
//
// EdpnGenerator: the Entropy-maximizing Deep P-Network (Eqs. 24-27); the outputs are
// action preferences P(s, a; theta). DqnGenerator: DQN for the baselines (GA-GAIL (DQN),
// GAIL (DQN)); the outputs are Q(s, a; theta). DqfdGenerator and NacGenerator: the two
// RL-from-imperfect-demonstration baselines of the paper's "Comparison with RL from
// imperfect demonstration" (DQfD, Hester et al. 2018; NAC, Gao et al. 2018), trained on
// demonstrations with rewards and then on the task reward; the outputs are Q(s, a; theta).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <random>
#include <span>

#include "nuno/learner/edpn_math.hpp"
#include "nuno/learner/observation.hpp"
#include "nuno/learner/optimiser.hpp"

namespace nuno::learner {

namespace detail {
struct NetworkAccess;  // grad_cam.cpp's way to the networks (src/torch_nets.hpp)
}  // namespace detail

/// A minibatch of transitions (s, a, s', r_s'), all spans of one length n > 0.
struct TransitionBatch {
  ObservationRefs states;              // s
  std::span<const int> actions;        // a, in [0, action_count)
  ObservationRefs next_states;         // s'
  std::span<const float> rewards;      // r_s' (Eq. 19)
  std::span<const std::uint8_t> terminal;  // empty: none terminal; else n flags, non-zero drops gamma V(s')
};

/// What one generator update measured (before the step).
struct GeneratorStep {
  double loss = 0;         // mean over the batch of (y - P(s, a; theta))^2 (Eq. 27) or the DQN analogue
  double mean_target = 0;  // mean teaching signal y
};

/// Settings shared by both generators.
struct GeneratorSettings {
  int action_count = 0;     // outputs of the network (> 0)
  double discount = 0.99;   // gamma; the paper's tables do not give it
  RmsPropSettings optimiser{};  // the paper gives RMSProp only for the discriminators; DQN's defaults used here too
  unsigned long long random_seed = 1;  // weight initialisation (seeds torch's global generator)
};

/// A value-based generator with an online and a target network. Not thread-safe.
class Generator {
 public:
  virtual ~Generator();
  Generator(Generator&&) noexcept;
  Generator& operator=(Generator&&) noexcept;

  int action_count() const;
  const GeneratorSettings& settings() const;

  /// The online network's outputs for `states`: n x action_count row-major into `out`
  /// (P(s, .; theta) for EDPN, Q(s, .; theta) for the others). `out` must be n * action_count long.
  void values(ObservationRefs states, std::span<float> out) const;

  /// The behaviour policy pi(.|s) for `states`, n x action_count row-major.
  void policy(ObservationRefs states, std::span<float> out) const;

  /// Samples an action for one observation from policy(). Deterministic for a given rng state.
  int sample_action(const Observation& observation, std::mt19937_64& rng) const;

  /// The teaching signals y for `batch`, from the target network (EDPN: Eq. 26; DQN, DQfD:
  /// r + gamma max_a' Q-(s', a'); NAC: r + gamma V-(s')). `out` must be batch size long.
  void teaching_signals(const TransitionBatch& batch, std::span<float> out) const;

  /// One gradient step on the mean of (y - value(s, a; theta))^2 (Eq. 27), y from the target
  /// network (NAC: its own objective, see NacGenerator). Throws std::invalid_argument for an
  /// inconsistent batch or an action out of range.
  GeneratorStep update(const TransitionBatch& batch);

  /// Behavioural cloning: one gradient step on the mean of -log pi(a|s) over the pairs,
  /// pi the behaviour policy's softmax form (EDPN: Eq. 24; DQN, DQfD: softmax of Q; NAC: its
  /// policy, the softmax of Q / alpha). The target
  /// network is not read. Throws std::invalid_argument for mismatched sizes, an empty
  /// batch or an action out of range. GeneratorStep::loss is the cross-entropy.
  GeneratorStep clone_update(ObservationRefs states, std::span<const int> actions);

  /// theta- = theta (Algorithm 1: once per iteration, after the K update epochs).
  void update_target();

  /// Writes both networks, the optimiser state and the settings to `path`, replacing it.
  /// Throws std::runtime_error naming the file when it cannot be written.
  void save(const std::filesystem::path& path) const;
  /// Reads what save() wrote. Throws std::runtime_error naming the file when it is missing,
  /// not a checkpoint, or from another kind of generator or action count (DQfD, NAC: or
  /// with other margin, supervised_weight or temperature settings).
  void load(const std::filesystem::path& path);

  struct Impl;  // the networks and optimiser; defined in generators.cpp

 protected:
  friend struct detail::NetworkAccess;
  explicit Generator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// EDPN (Eqs. 23-27): softmax policy with inverse temperature eta / (1 + sigma eta) on the
/// action preferences; sigma = 0 gives DPN.
class EdpnGenerator final : public Generator {
 public:
  /// Throws std::invalid_argument for bad settings or temperature.
  EdpnGenerator(const GeneratorSettings& settings, const EdpnTemperature& temperature);
  const EdpnTemperature& temperature() const;
};

/// DQN for the baselines: epsilon-greedy policy on Q, target r + gamma max_a' Q-(s', a').
class DqnGenerator final : public Generator {
 public:
  /// Throws std::invalid_argument for bad settings or an exploration rate outside [0, 1].
  DqnGenerator(const GeneratorSettings& settings, double exploration_epsilon);
  /// The epsilon of the epsilon-greedy policy (the paper gives no schedule; the caller sets it).
  void set_exploration_epsilon(double epsilon);
  double exploration_epsilon() const;
};

/// DQfD's settings beyond GeneratorSettings.
struct DqfdSettings {
  double margin = 0.8;               // l(a_E, a) for a != a_E in J_E (Hester et al. 2018); >= 0
  double supervised_weight = 1.0;    // lambda_E on J_E (Hester et al.'s lambda_2); >= 0
  double exploration_epsilon = 0.01; // epsilon-greedy rate (Hester et al.'s 0.01)

  /// Throws std::invalid_argument naming the field unless margin and supervised_weight are
  /// finite and >= 0 and exploration_epsilon is in [0, 1].
  void validate() const;
};

/// What one DqfdGenerator::demonstration_update measured (before the step).
struct DemonstrationStep {
  double td_loss = 0;      // mean of (y - Q(s, a))^2 over the transitions of both batches
  double margin_loss = 0;  // mean of J_E over the demonstration batch
  double mean_target = 0;  // mean y over both batches
};

/// Deep Q-learning from Demonstrations (Hester et al. 2018), reduced to what nuno's
/// generators share. Implemented:
///   - the epsilon-greedy policy on Q and the 1-step target y = r + gamma max_a' Q-(s', a')
///     of DqnGenerator; update() is DqnGenerator's step on the squared 1-step TD error
///     (DQN here uses the squared error, not Huber, so DQfD does too);
///   - demonstration_update(): one step on J = J_DQ + lambda_E J_E, J_DQ the mean squared
///     1-step TD error over the demonstration and generated transitions together (one
///     minibatch, as DQfD samples both from one replay), J_E = max_a [Q(s, a) + l(a_E, a)]
///     - Q(s, a_E) the large-margin loss on the demonstration transitions only. Pre-training
///     is this with generated = nullptr; afterwards the caller mixes demonstrations into every
///     update (the trainer decides the proportion).
/// Left out of the original: the n-step (n = 10) return loss J_n (lambda_1), the L2
/// regularisation (lambda_3), prioritised replay with its demonstration bonus, and the
/// double-DQN target and dueling network of PDD DQN (the DQN trunk of the other generators
/// is used); the target network is copied when the caller calls update_target(). The
/// defaults (margin 0.8, lambda_E 1, epsilon 0.01) are Hester et al.'s as we know them,
/// not re-checked against their text here.
class DqfdGenerator final : public Generator {
 public:
  /// Throws std::invalid_argument for bad settings.
  DqfdGenerator(const GeneratorSettings& settings, const DqfdSettings& dqfd);
  /// The settings, exploration_epsilon as last set.
  const DqfdSettings& dqfd_settings() const;
  /// Throws std::invalid_argument for epsilon outside [0, 1].
  void set_exploration_epsilon(double epsilon);
  double exploration_epsilon() const;

  /// One gradient step on J_DQ + lambda_E J_E (see the class comment), targets from the
  /// target network. `generated` may be null (demonstration-only pre-training). Throws
  /// std::invalid_argument for an inconsistent batch or an action out of range.
  DemonstrationStep demonstration_update(const TransitionBatch& demonstration, const TransitionBatch* generated);
};

/// NAC's settings beyond GeneratorSettings.
struct NacSettings {
  /// alpha, the entropy temperature: V(s) = alpha logsumexp(Q(s, .) / alpha). 0.1 is our
  /// choice; the NAC paper's value could not be checked here.
  double temperature = 0.1;

  /// Throws std::invalid_argument naming the field unless temperature is finite and > 0.
  void validate() const;
};

/// Normalized Actor-Critic (Gao et al. 2018) on the Q-network: V(s) = alpha logsumexp(Q(s, .)
/// / alpha), pi(a|s) = exp((Q(s, a) - V(s)) / alpha) (the softmax of Q / alpha, sampled to act),
/// teaching signal Q^(s, a) = r + gamma V-(s') from the target network (r alone at a terminal).
/// update(), on demonstrations and on generated data alike (NAC's single objective), is one
/// step on the mean of the surrogate
///   sg(Q(s, a) - Q^) (Q(s, a) - V(s)) + 1/2 (V(s) - sg(V^(s)))^2,
///   V^(s) = Q^(s, a) + alpha H(pi(.|s)),
/// whose gradient is NAC's (grad Q - grad V)(Q - Q^) + grad V (V - V^); sg = no gradient.
/// V^ is NAC's E_{a~pi}[r + gamma V-(s')] + alpha H(pi(.|s)) as we know it (not re-checked
/// against the paper's text here), with the expectation taken at the batch's action and the
/// entropy exact over the actions. The one-sample alternative V^ = Q^ - alpha log pi(a|s) is
/// not used: with it the V term's gradient cancels the -grad V of the first term exactly and
/// the update becomes soft Q-learning, NAC without its normalisation. GeneratorStep::loss is
/// the mean of (Q(s, a) - Q^)^2; clone_update() fits the softmax of Q / alpha.
/// Left out of the original: importance weights (which NAC's paper also drops),
/// its replay and target-update schedule (the caller's), and its network.
class NacGenerator final : public Generator {
 public:
  /// Throws std::invalid_argument for bad settings.
  NacGenerator(const GeneratorSettings& settings, const NacSettings& nac);
  const NacSettings& nac_settings() const;
};

}  // namespace nuno::learner
