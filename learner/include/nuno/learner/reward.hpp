#pragma once
// The GA-GAIL reward and the discriminators' label conventions (paper Eqs. 16, 17, 19).
//
// A discriminator outputs a logit x; D(s) = sigmoid(x) is the probability that s is a
// demonstration (D_D) or a goal (D_G) state. Since -log(1 - sigmoid(x)) = softplus(x),
// the reward r_s' = -log(1 - D_D(s')) - log(1 - D_G(s')) is computed from the logits as
// softplus(x_D) + softplus(x_G), which is exact and finite for every finite logit, where
// the literal form overflows (1 - sigmoid(x) rounds to 0 for x > ~17 in float).

#include <cmath>

namespace nuno::learner {

/// Target label of demonstration states for D_D (Eq. 16: the -log D_D term).
inline constexpr float kDemonstrationLabel = 1.0f;
/// Target label of goal states for D_G (Eq. 17: the -log D_G term).
inline constexpr float kGoalLabel = 1.0f;
/// Target label of the generator's states for both discriminators (the -log(1 - D) terms).
inline constexpr float kGeneratedLabel = 0.0f;

/// softplus(x) = log(1 + exp(x)) = -log(1 - sigmoid(x)), stable for any finite x:
/// max(x, 0) + log1p(exp(-|x|)).
inline double softplus(double x) { return std::fmax(x, 0.0) + std::log1p(std::exp(-std::fabs(x))); }

/// Eq. 19 from the logits of D_D and D_G at the next state s':
/// -log(1 - D_D(s')) - log(1 - D_G(s')). Non-negative; grows as s' looks more like a
/// demonstration or a goal. GAIL without D_G uses softplus(demonstration_logit) alone.
inline double ga_gail_reward(double demonstration_logit, double goal_logit) {
  return softplus(demonstration_logit) + softplus(goal_logit);
}

}  // namespace nuno::learner
