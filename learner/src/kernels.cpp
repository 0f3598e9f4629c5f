#include "kernels.hpp"

#include <cmath>

#include "nuno/learner/observation.hpp"

// Built with -O3 -fno-math-errno -ffp-contract=off (learner/CMakeLists.txt): vectorised, with
// no multiply and add fused that torch rounds separately; the fused ones are written as std::fma.

namespace nuno::learner::detail {

GravesRmsPropFactors::GravesRmsPropFactors(const RmsPropSettings& s)
    : decay(static_cast<float>(s.decay)),
      one_minus_decay(static_cast<float>(1.0 - s.decay)),
      momentum(static_cast<float>(s.momentum)),
      epsilon(static_cast<float>(s.epsilon)),
      negative_learning_rate(static_cast<float>(-s.learning_rate)) {}

// x86-64-v3 (AVX2 and FMA) vectorises the loops with hardware FMA; the default clone calls
// libm's fma, slower but the same numbers.
#if defined(__x86_64__) && defined(__GNUC__)
#define NUNO_LEARNER_KERNEL __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define NUNO_LEARNER_KERNEL
#endif

NUNO_LEARNER_KERNEL
void graves_rmsprop_update(float* __restrict parameter, const float* __restrict gradient, float gradient_scale,
                           float* __restrict mean_square, float* __restrict mean_gradient, float* __restrict delta,
                           std::size_t count, const GravesRmsPropFactors& f) {
  const float a = f.decay, one_minus_a = f.one_minus_decay, mu = f.momentum, eps = f.epsilon,
              negative_lr = f.negative_learning_rate;
  for (std::size_t i = 0; i < count; ++i) {
    const float g = gradient[i] * gradient_scale;                         // clip_grad_norm_'s mul_
    const float n = std::fma(one_minus_a * g, g, mean_square[i] * a);   // mul_(a).addcmul_(g, g, 1 - a)
    const float m = std::fma(g, one_minus_a, mean_gradient[i] * a);     // mul_(a).add_(g, 1 - a)
    const float root = std::sqrt(std::fma(-1.0f * m, m, n) + eps);       // addcmul_out(n, m, m, -1), add_(eps).sqrt_()
    const float d = delta[i] * mu + negative_lr * g / root;              // mul_(mu).addcdiv_(g, root, -lr)
    mean_square[i] = n;
    mean_gradient[i] = m;
    delta[i] = d;
    parameter[i] += d;
  }
}

NUNO_LEARNER_KERNEL
void observation_to_planes(const std::uint8_t* __restrict pixels, float* __restrict planes) {
  constexpr std::size_t kPlane = std::size_t{kObservationHeight_px} * kObservationWidth_px;
  static_assert(kObservationChannels == 3);
  const float scale = 1.0f / 255.0f;  // mul_(1.0f / 255.0f): the same float
  float* __restrict r = planes;
  float* __restrict g = planes + kPlane;
  float* __restrict b = planes + 2 * kPlane;
  for (std::size_t p = 0; p < kPlane; ++p) {
    r[p] = static_cast<float>(pixels[3 * p]) * scale;
    g[p] = static_cast<float>(pixels[3 * p + 1]) * scale;
    b[p] = static_cast<float>(pixels[3 * p + 2]) * scale;
  }
}

}  // namespace nuno::learner::detail
