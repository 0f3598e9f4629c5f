#pragma once
// The two discriminators of GA-GAIL (paper, "Discriminator optimization" and the figure
// "Network structure of D_D(s) and D_G(s)"): each maps an 84 x 84 RGB state to one logit
// through the DQN trunk (conv 8x8/4 x32, 4x4/2 x64, 3x3/1 x64, ReLU, FC 512, ReLU) and a
// linear output. As in the paper, D_D and D_G share their convolutional layers (the fixed
// D_G variant has its own); each has its own FC 512 and output. Labels: demonstration and
// goal states 1, generated states 0 (nuno/learner/reward.hpp).

#include <filesystem>
#include <memory>
#include <span>

#include "nuno/learner/observation.hpp"
#include "nuno/learner/optimiser.hpp"

namespace nuno::learner {

/// Which discriminators exist and how they are trained. Defaults: GA-GAIL as in the paper.
struct DiscriminatorSettings {
  bool demonstration = true;  // D_D(s); false: GA-GAIL w/o D_D
  bool goal = true;           // D_G(s); false: GAIL (EDPN / DQN), w/o D_G
  bool shared_conv = true;    // D_D and D_G share the three conv layers (the paper's GA-GAIL)
  RmsPropSettings optimiser{};  // one RMSProp over all discriminator parameters (Algorithm 1 steps on J_D + J_G)
  unsigned long long random_seed = 1;  // weight initialisation (seeds torch's global generator)
};

/// Losses and batch accuracies of one discriminator step, measured on the batch before
/// the step. Fields of a discriminator that does not exist are 0.
struct DiscriminatorStep {
  double demonstration_loss = 0;  // J_D on the batch (Eq. 16)
  double goal_loss = 0;           // J_G on the batch (Eq. 17)
  double demonstration_accuracy = 0;          // share of demonstration states with D_D > 0.5
  double demonstration_generated_accuracy = 0;  // share of generated states with D_D < 0.5
  double goal_accuracy = 0;                   // share of goal states with D_G > 0.5
  double goal_generated_accuracy = 0;         // share of generated states with D_G < 0.5
};

/// D_D(s) and D_G(s) with their optimiser. Not thread-safe.
class Discriminators {
 public:
  /// Builds the networks (initialised from settings.random_seed) and the optimiser.
  /// Throws std::invalid_argument for bad optimiser settings or when neither discriminator is enabled.
  explicit Discriminators(const DiscriminatorSettings& settings);
  ~Discriminators();
  Discriminators(Discriminators&&) noexcept;
  Discriminators& operator=(Discriminators&&) noexcept;

  const DiscriminatorSettings& settings() const;

  /// One gradient step on J_D + J_G (Eqs. 16, 17; Algorithm 1, "Update two discriminators"),
  /// each expectation estimated by its minibatch mean. `generated` must be non-empty,
  /// `demonstration` non-empty when D_D exists, `goal` non-empty when D_G exists (an
  /// argument for a missing discriminator is ignored). Throws std::invalid_argument otherwise.
  DiscriminatorStep update(ObservationRefs generated, ObservationRefs demonstration, ObservationRefs goal);

  /// The logits of D_D and D_G for `states` (D = sigmoid(logit)). Each output span is
  /// either empty (not wanted) or states.size() long; asking for a missing discriminator
  /// throws std::logic_error.
  void logits(ObservationRefs states, std::span<float> demonstration_logits, std::span<float> goal_logits) const;

  /// Eq. 19 for every next state s': softplus(x_D) + softplus(x_G) over the discriminators
  /// that exist. `rewards` must be next_states.size() long.
  void rewards(ObservationRefs next_states, std::span<float> rewards) const;

  /// Writes networks and optimiser state to `path` (torch archive), replacing it.
  /// Throws std::runtime_error naming the file when it cannot be written.
  void save(const std::filesystem::path& path) const;
  /// Reads what save() wrote. Throws std::runtime_error naming the file when it is
  /// missing, not a checkpoint, or was saved with another set of discriminators.
  void load(const std::filesystem::path& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Eq. 19 from logits, on tensors the way Discriminators::rewards() computes it:
/// rewards[i] = softplus(demonstration_logits[i]) + softplus(goal_logits[i]); an empty
/// span counts as absent. Spans of one length (or empty).
void rewards_from_logits(std::span<const float> demonstration_logits, std::span<const float> goal_logits,
                         std::span<float> rewards);

}  // namespace nuno::learner
