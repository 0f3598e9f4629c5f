#pragma once
// Private to the learner: two loops that replace chains of torch's element-wise ops, each
// chain a pass over memory per op. No torch in here, so kernels.cpp compiles with the flags
// that keep each loop bit-identical to the ops it replaced (learner/tests/kernels_test.cpp
// compares them bit for bit), and every run repeats the figures published before them.

#include <cstddef>
#include <cstdint>

#include "nuno/learner/optimiser.hpp"

namespace nuno::learner::detail {

/// The RMSProp settings as the floats torch's ops round them to.
struct GravesRmsPropFactors {
  explicit GravesRmsPropFactors(const RmsPropSettings& s);
  float decay, one_minus_decay, momentum, epsilon, negative_learning_rate;
};

/// One Graves' RMSProp update (nuno/learner/optimiser.hpp) of `count` floats of a parameter:
/// with g = gradient[i] * gradient_scale (the clipping factor, 1 for none),
///   n <- a n + (1-a) g^2;  m <- a m + (1-a) g;  d <- mu d - lr g / sqrt(n - m^2 + eps);  theta += d
/// rounded as torch's mul_, addcmul_, add_, addcmul_out, sqrt_ and addcdiv_ round them on CPUs
/// with FMA. Those ops take eleven passes over the parameter, gradient and buffers (1.7 million
/// floats each for the P-network).
void graves_rmsprop_update(float* parameter, const float* gradient, float gradient_scale, float* mean_square,
                           float* mean_gradient, float* delta, std::size_t count, const GravesRmsPropFactors& f);

/// One observation (84 x 84 x 3 bytes, rows of R, G, B) as network input: three 84 x 84 float
/// planes in [0, 1], the value of torch's copy_ of the [H, W, C] bytes permuted to [C, H, W]
/// followed by mul_(1 / 255) — one pass instead of a strided copy and a second pass.
void observation_to_planes(const std::uint8_t* pixels, float* planes);

}  // namespace nuno::learner::detail
