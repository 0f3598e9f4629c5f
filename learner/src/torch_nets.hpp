#pragma once
// Private to the learner: the torch modules, the optimiser and the tensor helpers shared
// by the discriminators and the generators. The only header of the module that includes
// torch (a narrow set of torch headers: torch/torch.h costs far more to compile).

#include <string>
#include <utility>
#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/container/any.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/linear.h>
#include <torch/serialize/archive.h>

#include "kernels.hpp"
#include "nuno/learner/observation.hpp"
#include "nuno/learner/optimiser.hpp"

namespace nuno::learner {
class Generator;
class Discriminators;
}  // namespace nuno::learner

namespace nuno::learner::detail {

/// The three convolutional layers of the DQN trunk with ReLUs: [n, 3, 84, 84] in [0, 1]
/// to [n, 3136] (64 maps of 7 x 7).
struct ConvTrunkImpl : torch::nn::Module {
  ConvTrunkImpl();
  torch::Tensor forward(torch::Tensor images);
  /// The last conv layer's activations (after its ReLU), [n, 64, 7, 7]: what forward() flattens.
  torch::Tensor maps(torch::Tensor images);
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr}, conv3{nullptr};
};
TORCH_MODULE(ConvTrunk);

inline constexpr int64_t kConvMaps = 64;
inline constexpr int64_t kConvRows = 7, kConvCols = 7;
inline constexpr int64_t kConvFeatures = kConvMaps * kConvRows * kConvCols;
inline constexpr int64_t kHiddenUnits = 512;

/// FC 512 with ReLU, then a linear layer with `outputs` outputs.
struct HeadImpl : torch::nn::Module {
  explicit HeadImpl(int64_t outputs);
  torch::Tensor forward(torch::Tensor features);
  torch::nn::Linear hidden{nullptr}, out{nullptr};
};
TORCH_MODULE(Head);

/// Trunk plus head: the generators' P- or Q-network.
struct ValueNetImpl : torch::nn::Module {
  explicit ValueNetImpl(int64_t outputs);
  torch::Tensor forward(torch::Tensor images) { return head->forward(conv->forward(images)); }
  ConvTrunk conv{nullptr};
  Head head{nullptr};
};
TORCH_MODULE(ValueNet);

/// The networks inside Generator and Discriminators, for grad_cam.cpp (both classes make
/// it a friend). Each function is defined beside the class whose insides it reads.
struct NetworkAccess {
  /// The online network (generators.cpp).
  static ValueNet online(const Generator& generator);
  /// D_D's (goal = false) or D_G's trunk and head; null modules when the discriminator does
  /// not exist (discriminators.cpp). A shared trunk is the same module for both.
  static std::pair<ConvTrunk, Head> discriminator(const Discriminators& discriminators, bool goal);
};

/// Graves' RMSProp with global-norm clipping (nuno/learner/optimiser.hpp). Buffers are
/// allocated once; step() allocates only the gradient norms.
class GravesRmsProp {
 public:
  GravesRmsProp(std::vector<torch::Tensor> parameters, const RmsPropSettings& settings);
  void zero_grad();
  /// One update of every parameter that has a gradient, the gradients scaled to a joint norm
  /// of at most gradient_clip_norm as they are read (the gradient tensors stay as they are).
  void step();
  void save(torch::serialize::OutputArchive& archive, const std::string& prefix) const;
  void load(torch::serialize::InputArchive& archive, const std::string& prefix);

 private:
  std::vector<torch::Tensor> parameters_, mean_square_, mean_gradient_, delta_;
  RmsPropSettings settings_;
  GravesRmsPropFactors factors_;
};

/// Observations as network input: float [n, 3, 84, 84], contiguous, scaled to [0, 1].
/// `groups` are concatenated in order.
torch::Tensor to_input(std::initializer_list<ObservationRefs> groups);

/// Copies every parameter and buffer of `from` into `to` (same architecture).
void copy_weights(const torch::nn::Module& from, torch::nn::Module& to);

/// Integer metadata in a checkpoint (written as a 1-element int64 tensor).
void write_int(torch::serialize::OutputArchive& archive, const std::string& key, int64_t value);
/// Reads metadata written by write_int; throws std::runtime_error naming `what` when missing.
int64_t read_int(torch::serialize::InputArchive& archive, const std::string& key, const std::string& what);

/// Saves `archive` to `path`, wrapping torch's errors in std::runtime_error naming the file.
void save_archive(torch::serialize::OutputArchive& archive, const std::string& path, const char* what);
/// Loads `path` into `archive`, wrapping torch's errors in std::runtime_error naming the file.
void load_archive(torch::serialize::InputArchive& archive, const std::string& path, const char* what);

}  // namespace nuno::learner::detail
