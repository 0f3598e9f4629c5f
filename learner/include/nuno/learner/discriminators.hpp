#pragma once
// The two discriminators of GA-GAIL (paper, "Discriminator optimization" and the figure
// "Network structure of D_D(s) and D_G(s)"): each maps an 84 x 84 RGB state to one logit
// through the DQN trunk (conv 8x8/4 x32, 4x4/2 x64, 3x3/1 x64, ReLU, FC 512, ReLU) and a
// linear output. As in the paper, D_D and D_G share their convolutional layers (the fixed
// D_G variant has its own); each has its own FC 512 and output. Labels: demonstration and
// goal states 1, generated states 0 (nuno/learner/reward.hpp).
//
// The paper's "GA-GAIL w/ D_D(s,a) and D_G(s)" (section "Comparison with different
// discriminator settings") gives D_D the action as well, without a network structure for
// it. Ours (DiscriminatorSettings::demonstration_action_count > 0): D_D's output layer has
// one logit per action and D_D(s,a) is the logit at a, the way a DQN scores Q(s, a). The
// trunk, its sharing with D_G and the FC 512 stay as they are, so the setting costs one
// wider output layer; D_G(s) is unchanged. D_D(s,a) scores a generated transition
// (s, a, s') by the pair (s, a) that led to s', where D_D(s) scores s' itself.

#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include "nuno/learner/observation.hpp"
#include "nuno/learner/optimiser.hpp"

namespace nuno::learner {

namespace detail {
struct NetworkAccess;  // grad_cam.cpp's way to the networks (src/torch_nets.hpp)
}  // namespace detail

/// The discriminators a gradient penalty applies to (DiscriminatorSettings::gradient_penalty_on).
enum class PenalisedDiscriminators {
  kBoth,           // D_D(s) and D_G
  kDemonstration,  // D_D(s) only
  kGoal,           // D_G only
};
/// "both", "demonstration", "goal".
const char* penalised_discriminators_name(PenalisedDiscriminators on);
/// The inverse of penalised_discriminators_name(); throws std::invalid_argument listing the names.
PenalisedDiscriminators parse_penalised_discriminators(const std::string& name);

/// Which discriminators exist and how they are trained. Defaults: GA-GAIL as in the paper.
struct DiscriminatorSettings {
  bool demonstration = true;  // D_D(s); false: GA-GAIL w/o D_D
  // 0: D_D(s). > 0: D_D(s,a) over actions [0, demonstration_action_count) (the
  // generator's action count), "GA-GAIL w/ D_D(s,a) and D_G(s)"; needs demonstration.
  int demonstration_action_count = 0;
  bool goal = true;           // D_G(s); false: GAIL (EDPN / DQN), w/o D_G
  bool shared_conv = true;    // D_D and D_G share the three conv layers (the paper's GA-GAIL)
  RmsPropSettings optimiser{};  // one RMSProp over all discriminator parameters (Algorithm 1 steps on J_D + J_G)
  unsigned long long random_seed = 1;  // weight initialisation (seeds torch's global generator), input shifts
  /// 0: the paper. > 0 (at most kMaxInputShift_px): a regulariser the paper does not use,
  /// DrQ's random shift: update() moves each image of its minibatches by up to this many
  /// pixels in x and y (the border repeated), so that a discriminator cannot tell a few goal
  /// or demonstration frames from near-copies of them by exact pixel positions. Rewards and
  /// logits see the images as they are. The shifts follow from random_seed and the update's
  /// number, so a run resumed from a checkpoint shifts as an unbroken one would.
  int input_shift_px = 0;
  static constexpr int kMaxInputShift_px = 20;
  /// 0: the paper. > 0: another regulariser the paper does not use, a zero-centred gradient
  /// penalty (Thanh-Tung et al. 2019, "GP-0"): update() adds gradient_penalty x the mean
  /// |d logit / d x|^2 at points x on the segments from its generated states to its
  /// demonstration states (D_D(s); not D_D(s,a)) and to its goal states (D_G), at random
  /// (from random_seed and the update's number) along each. A discriminator that memorises a
  /// few frames jumps from "generated" to "demonstration" right at them and rewards nothing
  /// near them; the penalty makes the logit climb along the way.
  double gradient_penalty = 0;
  static constexpr double kMaxGradientPenalty = 1e6;  // the configs' bound: any larger swamps J_D
  /// Which of the two take gradient_penalty; a discriminator that does not exist takes none.
  PenalisedDiscriminators gradient_penalty_on = PenalisedDiscriminators::kBoth;
};

/// Losses and batch accuracies of one discriminator step, measured on the batch before
/// the step. Fields of a discriminator that does not exist are 0.
struct DiscriminatorStep {
  double demonstration_loss = 0;  // J_D on the batch (Eq. 16)
  double goal_loss = 0;           // J_G on the batch (Eq. 17)
  double demonstration_accuracy = 0;          // share of demonstration states (pairs for D_D(s,a)) with D_D > 0.5
  double demonstration_generated_accuracy = 0;  // share of generated states (pairs for D_D(s,a)) with D_D < 0.5
  double goal_accuracy = 0;                   // share of goal states with D_G > 0.5
  double goal_generated_accuracy = 0;         // share of generated states with D_G < 0.5
};

/// One minibatch for Discriminators::update(). Each discriminator reads its own fields and
/// ignores the others: D_D(s) reads generated_next_states and demonstration_states; D_D(s,a)
/// reads generated_states with generated_actions and demonstration_states with
/// demonstration_actions; D_G reads generated_next_states and goal_states.
struct DiscriminatorBatch {
  ObservationRefs generated_states{};            // s of generated transitions (s, a, s')
  std::span<const int> generated_actions{};      // a taken in each s, in [0, demonstration_action_count)
  ObservationRefs generated_next_states{};       // s' of generated transitions
  ObservationRefs demonstration_states{};        // demonstration states
  std::span<const int> demonstration_actions{};  // the demonstrator's action in each demonstration state
  ObservationRefs goal_states{};                 // goal-labelled states
};

/// D_D(s) or D_D(s,a), and D_G(s), with their optimiser. Not thread-safe.
class Discriminators {
 public:
  /// Builds the networks (initialised from settings.random_seed) and the optimiser.
  /// Throws std::invalid_argument for bad optimiser settings, when neither discriminator is
  /// enabled, for a negative demonstration_action_count or one > 0 without D_D, for an
  /// input_shift_px outside [0, kMaxInputShift_px] or a gradient_penalty outside [0, kMaxGradientPenalty].
  explicit Discriminators(const DiscriminatorSettings& settings);
  ~Discriminators();
  Discriminators(Discriminators&&) noexcept;
  Discriminators& operator=(Discriminators&&) noexcept;

  const DiscriminatorSettings& settings() const;

  /// One gradient step on J_D + J_G (Eqs. 16, 17; Algorithm 1, "Update two discriminators"),
  /// each expectation estimated by its minibatch mean. Every field a discriminator reads
  /// (see DiscriminatorBatch) must be non-empty, and for D_D(s,a) each action span as long
  /// as its states with every action in [0, demonstration_action_count). Throws
  /// std::invalid_argument naming the field otherwise.
  DiscriminatorStep update(const DiscriminatorBatch& batch);
  /// update() for D_D(s): `generated` are the generated next states s' (D_D(s) and D_G),
  /// `demonstration` and `goal` as in DiscriminatorBatch; an argument for a missing
  /// discriminator is ignored. Throws std::invalid_argument for D_D(s,a), which needs actions.
  DiscriminatorStep update(ObservationRefs generated, ObservationRefs demonstration, ObservationRefs goal);

  /// The logits of D_D and D_G for `states` (D = sigmoid(logit)); for D_D(s,a) the D_D
  /// logit of states[i] with actions[i]. Each output span is either empty (not wanted) or
  /// states.size() long; asking for a missing discriminator throws std::logic_error.
  /// `actions` is read only for D_D(s,a) logits: then one per state, in
  /// [0, demonstration_action_count), else std::invalid_argument.
  void logits(ObservationRefs states, std::span<const int> actions, std::span<float> demonstration_logits,
              std::span<float> goal_logits) const;
  /// logits() without actions: D_D(s) logits, or only D_G logits with D_D(s,a).
  void logits(ObservationRefs states, std::span<float> demonstration_logits, std::span<float> goal_logits) const;

  /// Eq. 19 for every generated transition (s, a, s'): softplus(x_D) + softplus(x_G(s'))
  /// over the discriminators that exist, x_D = x_D(s') for D_D(s) and x_D(s, a) for
  /// D_D(s,a). `rewards` must be next_states.size() long; `states` and `actions` are read
  /// only for D_D(s,a) and must then be as long, with actions in range
  /// (std::invalid_argument otherwise).
  void rewards(ObservationRefs states, std::span<const int> actions, ObservationRefs next_states,
               std::span<float> rewards) const;
  /// rewards() from next states alone, for D_D(s) or D_G alone; throws
  /// std::invalid_argument for D_D(s,a), which scores (s, a).
  void rewards(ObservationRefs next_states, std::span<float> rewards) const;

  /// Writes networks and optimiser state to `path` (torch archive), replacing it.
  /// Throws std::runtime_error naming the file when it cannot be written.
  void save(const std::filesystem::path& path) const;
  /// Reads what save() wrote. Throws std::runtime_error naming the file when it is
  /// missing, not a checkpoint, or was saved with another set of discriminators or another
  /// demonstration_action_count (checkpoints from before that field count as 0).
  void load(const std::filesystem::path& path);

 private:
  friend struct detail::NetworkAccess;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Eq. 19 from logits, on tensors the way Discriminators::rewards() computes it:
/// rewards[i] = softplus(demonstration_logits[i]) + softplus(goal_logits[i]); an empty
/// span counts as absent. Spans of one length (or empty).
void rewards_from_logits(std::span<const float> demonstration_logits, std::span<const float> goal_logits,
                         std::span<float> rewards);

}  // namespace nuno::learner
