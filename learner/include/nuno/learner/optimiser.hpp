#pragma once
// RMSProp as the paper's table gives it (Table "Parameters of RMSProp to optimize D_D and
// D_G": learning rate 0.00025, momentum 0.95, epsilon 0.01, gradient clipping 5, batch 32).
// Those are the DQN values in the form of Graves' RMSProp (arXiv:1308.0850, Eqs. 38-41),
// which keeps a running mean n of g^2 and a running mean m of g, divides by
// sqrt(n - m^2 + eps) (eps inside the root) and applies momentum to the step:
//   n <- a n + (1-a) g^2;  m <- a m + (1-a) g;  d <- mu d - lr g / sqrt(n - m^2 + eps);  theta += d
// torch::optim::RMSprop(centered, momentum) has the same shape but adds eps outside the
// root, which with eps = 0.01 lets steps grow ten times larger where gradients are steady,
// so nuno implements the rule itself (docs/learner.md, "Optimiser").

namespace nuno::learner {

/// Graves' RMSProp with global-norm gradient clipping. Defaults: the paper's table.
struct RmsPropSettings {
  double learning_rate = 0.00025;  // lr
  double decay = 0.95;             // a: decay of the running means of g and g^2 (DQN's "squared gradient momentum")
  double momentum = 0.95;          // mu: the table's "Momentum"
  double epsilon = 0.01;           // eps, inside the square root (the table's "Epsilon")
  double gradient_clip_norm = 5.0;  // gradients are scaled so their joint L2 norm is at most this; <= 0: no clipping

  /// Throws std::invalid_argument naming the field unless lr > 0, 0 <= decay < 1,
  /// 0 <= momentum < 1 and epsilon > 0.
  void validate() const;
};

}  // namespace nuno::learner
