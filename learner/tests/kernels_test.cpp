// The learner's loops (learner/src/kernels.hpp) against the torch ops they replaced, bit for
// bit, so runs repeat the figures published before them: the optimiser step against
// clip_grad_norm_ and mul_/addcmul_/add_/addcmul_out/sqrt_/addcdiv_ per parameter, and
// observations as input against a permuted copy_ and mul_. The only learner test that
// includes torch (narrow headers).

#include <gtest/gtest.h>

#include <cstdint>
#include <initializer_list>
#include <random>
#include <vector>

#include "nuno/learner/observation.hpp"
#include "nuno/learner/runtime.hpp"
#include "torch_nets.hpp"
// After torch_nets.hpp: clip_grad.h does not include the tensor headers it uses.
#include <torch/nn/utils/clip_grad.h>

namespace nuno::learner::detail {
namespace {

// The optimiser as it was written with torch's ops (torch_nets.cpp before the kernel).
struct TorchOpsRmsProp {
  TorchOpsRmsProp(std::vector<torch::Tensor> p, const RmsPropSettings& s) : parameters(std::move(p)), settings(s) {
    for (const auto& t : parameters) {
      n.push_back(torch::zeros_like(t));
      m.push_back(torch::zeros_like(t));
      d.push_back(torch::zeros_like(t));
      scratch.push_back(torch::empty_like(t));
    }
  }
  void step() {
    if (settings.gradient_clip_norm > 0.0) torch::nn::utils::clip_grad_norm_(parameters, settings.gradient_clip_norm);
    torch::NoGradGuard no_grad;
    const double a = settings.decay;
    for (std::size_t i = 0; i < parameters.size(); ++i) {
      const auto& g = parameters[i].grad();
      if (!g.defined()) continue;
      n[i].mul_(a).addcmul_(g, g, 1.0 - a);
      m[i].mul_(a).add_(g, 1.0 - a);
      at::addcmul_out(scratch[i], n[i], m[i], m[i], -1.0);
      scratch[i].add_(settings.epsilon).sqrt_();
      d[i].mul_(settings.momentum).addcdiv_(g, scratch[i], -settings.learning_rate);
      parameters[i].add_(d[i]);
    }
  }
  std::vector<torch::Tensor> parameters, n, m, d, scratch;
  RmsPropSettings settings;
};

// Sizes of the DQN trunk's and heads' tensors: lone biases, a vector tail, the FC 512 weight.
std::vector<torch::Tensor> parameters_like_a_network() {
  std::vector<torch::Tensor> out;
  for (const int64_t count : std::initializer_list<int64_t>{1, 10, 64, 512, 6144, kConvFeatures * kHiddenUnits}) {
    out.push_back(torch::randn({count}).mul_(0.05).requires_grad_(true));
  }
  return out;
}

int64_t differing_floats(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  int64_t count = 0;
  for (std::size_t i = 0; i < a.size(); ++i) count += (a[i] != b[i]).sum().item<int64_t>();
  return count;
}

// `gradient_size` scales the random gradients: large ones are clipped, small ones are not.
void expect_bit_identical(const RmsPropSettings& settings, double gradient_size) {
  torch::manual_seed(7);
  auto kernel_parameters = parameters_like_a_network();
  std::vector<torch::Tensor> ops_parameters;
  for (const auto& p : kernel_parameters) ops_parameters.push_back(p.detach().clone().requires_grad_(true));
  GravesRmsProp kernel(kernel_parameters, settings);
  TorchOpsRmsProp ops(ops_parameters, settings);
  for (int step = 0; step < 4; ++step) {
    for (std::size_t i = 0; i < kernel_parameters.size(); ++i) {
      const auto g = torch::randn(kernel_parameters[i].sizes()).mul_(gradient_size);
      kernel_parameters[i].mutable_grad() = g.clone();
      ops_parameters[i].mutable_grad() = g.clone();
    }
    kernel.step();
    ops.step();
    ASSERT_EQ(differing_floats(kernel_parameters, ops_parameters), 0) << "after step " << step + 1;
  }
}

TEST(GravesRmsPropKernel, MatchesTorchsOpsBitForBitWhenClipping) {
  set_compute_threads(1, 1);
  expect_bit_identical({}, 0.01);  // the gradients' joint norm is about 13: clipped to the table's 5
}

TEST(GravesRmsPropKernel, MatchesTorchsOpsBitForBitOnTwoThreads) {
  set_compute_threads(2, 1);  // the FC weight is split between them
  expect_bit_identical({}, 0.01);
  set_compute_threads(1, 1);
}

TEST(GravesRmsPropKernel, MatchesTorchsOpsBitForBitWithoutClipping) {
  set_compute_threads(1, 1);
  expect_bit_identical({}, 1e-4);                                                      // norm about 0.13: not clipped
  expect_bit_identical({.learning_rate = 0.001, .momentum = 0.0, .gradient_clip_norm = 0}, 0.01);  // clipping off
}

// to_input as it was written with torch's ops (torch_nets.cpp before observation_to_planes).
torch::Tensor to_input_with_torch_ops(const std::vector<Observation>& observations) {
  std::vector<std::uint8_t> bytes;
  for (const auto& o : observations) bytes.insert(bytes.end(), o.begin(), o.end());
  const auto hwc = torch::from_blob(bytes.data(),
                                    {static_cast<int64_t>(observations.size()), kObservationHeight_px,
                                     kObservationWidth_px, kObservationChannels},
                                    torch::kUInt8);
  auto input = torch::empty({hwc.size(0), kObservationChannels, kObservationHeight_px, kObservationWidth_px}, torch::kFloat);
  input.copy_(hwc.permute({0, 3, 1, 2}));
  return input.mul_(1.0f / 255.0f);
}

TEST(ObservationKernel, InputMatchesTorchsOpsBitForBit) {
  std::mt19937 rng(11);
  std::vector<Observation> observations(7);  // every byte value, in every channel
  for (auto& o : observations)
    for (auto& byte : o) byte = static_cast<std::uint8_t>(rng());
  for (std::size_t i = 0; i < 256 * 3; ++i) observations[0][i] = static_cast<std::uint8_t>(i / 3);
  std::vector<const Observation*> refs;
  for (const auto& o : observations) refs.push_back(&o);
  const auto expected = to_input_with_torch_ops(observations);
  for (const int threads : {1, 2}) {
    set_compute_threads(threads, 1);
    const auto input = to_input({ObservationRefs(refs.data(), 4), ObservationRefs(refs.data() + 4, 3)});
    ASSERT_EQ(input.sizes(), expected.sizes());
    EXPECT_EQ((input != expected).sum().item<int64_t>(), 0) << "on " << threads << " threads";
  }
  set_compute_threads(1, 1);
}

}  // namespace
}  // namespace nuno::learner::detail
