#pragma once
// The generators: a value network on 84 x 84 RGB states with one output per action,
// trained from (s, a, s', r_s') minibatches against a target network that is copied once
// per GA-GAIL iteration (Algorithm 1, "Update target network"). The network is the DQN
// trunk (conv 8x8/4 x32, 4x4/2 x64, 3x3/1 x64, ReLU, FC 512, ReLU) plus a linear layer
// with action_count outputs, the same shape as the discriminators'.
//
// EdpnGenerator: the Entropy-maximizing Deep P-Network (Eqs. 24-27); the outputs are
// action preferences P(s, a; theta). DqnGenerator: DQN for the baselines (GA-GAIL (DQN),
// GAIL (DQN)); the outputs are Q(s, a; theta).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <random>
#include <span>

#include "nuno/learner/edpn_math.hpp"
#include "nuno/learner/observation.hpp"
#include "nuno/learner/optimiser.hpp"

namespace nuno::learner {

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
  /// (P(s, .; theta) for EDPN, Q(s, .; theta) for DQN). `out` must be n * action_count long.
  void values(ObservationRefs states, std::span<float> out) const;

  /// The behaviour policy pi(.|s) for `states`, n x action_count row-major.
  void policy(ObservationRefs states, std::span<float> out) const;

  /// Samples an action for one observation from policy(). Deterministic for a given rng state.
  int sample_action(const Observation& observation, std::mt19937_64& rng) const;

  /// The teaching signals y for `batch`, from the target network (EDPN: Eq. 26; DQN:
  /// r + gamma max_a' Q-(s', a')). `out` must be batch size long.
  void teaching_signals(const TransitionBatch& batch, std::span<float> out) const;

  /// One gradient step on the mean of (y - value(s, a; theta))^2 (Eq. 27), y from the target
  /// network. Throws std::invalid_argument for an inconsistent batch or an action out of range.
  GeneratorStep update(const TransitionBatch& batch);

  /// Behavioural cloning: one gradient step on the mean of -log pi(a|s) over the pairs,
  /// pi the behaviour policy's softmax form (EDPN: Eq. 24; DQN: softmax of Q). The target
  /// network is not read. Throws std::invalid_argument for mismatched sizes, an empty
  /// batch or an action out of range. GeneratorStep::loss is the cross-entropy.
  GeneratorStep clone_update(ObservationRefs states, std::span<const int> actions);

  /// theta- = theta (Algorithm 1: once per iteration, after the K update epochs).
  void update_target();

  /// Writes both networks, the optimiser state and the settings to `path`, replacing it.
  /// Throws std::runtime_error naming the file when it cannot be written.
  void save(const std::filesystem::path& path) const;
  /// Reads what save() wrote. Throws std::runtime_error naming the file when it is missing,
  /// not a checkpoint, or from another kind of generator or action count.
  void load(const std::filesystem::path& path);

  struct Impl;  // the networks and optimiser; defined in generators.cpp

 protected:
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

}  // namespace nuno::learner
