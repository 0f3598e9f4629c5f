#pragma once
// Private to the learner: one Graves' RMSProp update (nuno/learner/optimiser.hpp) of a
// parameter tensor's floats in a single pass. torch's element-wise ops take eleven passes
// over the parameter, gradient and buffers (about 1.7 million floats each for a DQN trunk
// with its FC 512 head); one pass made training steps 7-8 % faster (docs/benchmarks.md). No
// torch in here, so the kernel compiles with the flags that keep it bit-identical to those ops.

#include <cstddef>

#include "nuno/learner/optimiser.hpp"

namespace nuno::learner::detail {

/// The settings as the floats torch's ops round them to.
struct GravesRmsPropFactors {
  explicit GravesRmsPropFactors(const RmsPropSettings& s);
  float decay, one_minus_decay, momentum, epsilon, negative_learning_rate;
};

/// For i < count, with g = gradient[i] * gradient_scale (the clipping factor, 1 for none):
///   n <- a n + (1-a) g^2;  m <- a m + (1-a) g;  d <- mu d - lr g / sqrt(n - m^2 + eps);  theta += d
/// rounded exactly as torch's mul_, addcmul_, add_, addcmul_out, sqrt_ and addcdiv_ round
/// them on CPUs with FMA (learner/tests/graves_rmsprop_test.cpp compares them bit for bit),
/// so runs repeat the figures published before the kernel existed.
void graves_rmsprop_update(float* parameter, const float* gradient, float gradient_scale, float* mean_square,
                           float* mean_gradient, float* delta, std::size_t count, const GravesRmsPropFactors& f);

}  // namespace nuno::learner::detail
