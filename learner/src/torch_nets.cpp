#include "torch_nets.hpp"

#include <dlfcn.h>
#include <malloc.h>

#include <filesystem>
#include <limits>
#include <stdexcept>

#include <ATen/Parallel.h>
#include <torch/nn/functional/activation.h>
#include <torch/utils.h>

#include "nuno/learner/files.hpp"
#include "nuno/learner/runtime.hpp"

namespace nuno::learner {
namespace detail {

ConvTrunkImpl::ConvTrunkImpl() {
  // The DQN trunk (Mnih et al. 2015), the paper's discriminator figure: 8x8/4 x32, 4x4/2 x64, 3x3/1 x64.
  conv1 = register_module("conv1", torch::nn::Conv2d(torch::nn::Conv2dOptions(kObservationChannels, 32, 8).stride(4)));
  conv2 = register_module("conv2", torch::nn::Conv2d(torch::nn::Conv2dOptions(32, 64, 4).stride(2)));
  conv3 = register_module("conv3", torch::nn::Conv2d(torch::nn::Conv2dOptions(64, 64, 3).stride(1)));
}

torch::Tensor ConvTrunkImpl::maps(torch::Tensor images) {
  auto x = torch::relu(conv1->forward(images));
  x = torch::relu(conv2->forward(x));
  return torch::relu(conv3->forward(x));
}

torch::Tensor ConvTrunkImpl::forward(torch::Tensor images) { return maps(images).flatten(1); }

HeadImpl::HeadImpl(int64_t outputs) {
  hidden = register_module("hidden", torch::nn::Linear(kConvFeatures, kHiddenUnits));
  out = register_module("out", torch::nn::Linear(kHiddenUnits, outputs));
}

torch::Tensor HeadImpl::forward(torch::Tensor features) { return out->forward(torch::relu(hidden->forward(features))); }

ValueNetImpl::ValueNetImpl(int64_t outputs) {
  conv = register_module("conv", ConvTrunk());
  head = register_module("head", Head(outputs));
}

GravesRmsProp::GravesRmsProp(std::vector<torch::Tensor> parameters, const RmsPropSettings& settings)
    : parameters_(std::move(parameters)), settings_(settings), factors_(settings) {
  settings_.validate();
  for (const auto& p : parameters_) {
    mean_square_.push_back(torch::zeros_like(p));
    mean_gradient_.push_back(torch::zeros_like(p));
    delta_.push_back(torch::zeros_like(p));
  }
}

void GravesRmsProp::zero_grad() {
  for (auto& p : parameters_) {
    if (p.grad().defined()) p.mutable_grad().zero_();
  }
}

void GravesRmsProp::step() {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> gradients;
  for (const auto& p : parameters_) gradients.push_back(p.grad());
  // torch::nn::utils::clip_grad_norm_'s factor, computed as it computes it; the kernel applies
  // it to each gradient as it reads it instead of a pass of its own.
  float gradient_scale = 1.0f;
  if (settings_.gradient_clip_norm > 0.0) {
    std::vector<torch::Tensor> norms;
    for (const auto& g : gradients) {
      if (g.defined()) norms.push_back(g.norm(2));
    }
    if (!norms.empty()) {
      const auto total_norm = norms.size() == 1 ? norms[0] : torch::stack(norms).norm(2);
      gradient_scale = torch::clamp(settings_.gradient_clip_norm / (total_norm + 1e-6), c10::nullopt, 1.0).item<float>();
    }
  }
  for (std::size_t i = 0; i < parameters_.size(); ++i) {
    if (!gradients[i].defined()) continue;
    const auto g = gradients[i].contiguous();  // autograd's gradients already are: no copy
    if (!parameters_[i].is_contiguous() || parameters_[i].scalar_type() != torch::kFloat) {
      throw std::logic_error("GravesRmsProp: parameter " + std::to_string(i) + " is not a contiguous float tensor");
    }
    float* const parameter = parameters_[i].data_ptr<float>();
    const float* const gradient = g.data_ptr<float>();
    float* const mean_square = mean_square_[i].data_ptr<float>();
    float* const mean_gradient = mean_gradient_[i].data_ptr<float>();
    float* const delta = delta_[i].data_ptr<float>();
    // Element-wise, so splitting it over torch's threads (as its own ops would) changes no bit.
    at::parallel_for(0, g.numel(), at::internal::GRAIN_SIZE, [&](int64_t begin, int64_t end) {
      graves_rmsprop_update(parameter + begin, gradient + begin, gradient_scale, mean_square + begin, mean_gradient + begin,
                            delta + begin, static_cast<std::size_t>(end - begin), factors_);
    });
  }
}

void GravesRmsProp::save(torch::serialize::OutputArchive& archive, const std::string& prefix) const {
  for (std::size_t i = 0; i < parameters_.size(); ++i) {
    const auto k = std::to_string(i);
    archive.write(prefix + ".n." + k, mean_square_[i], /*is_buffer=*/true);
    archive.write(prefix + ".m." + k, mean_gradient_[i], true);
    archive.write(prefix + ".d." + k, delta_[i], true);
  }
}

void GravesRmsProp::load(torch::serialize::InputArchive& archive, const std::string& prefix) {
  torch::NoGradGuard no_grad;
  for (std::size_t i = 0; i < parameters_.size(); ++i) {
    const auto k = std::to_string(i);
    torch::Tensor t;
    archive.read(prefix + ".n." + k, t, true);
    mean_square_[i].copy_(t);
    archive.read(prefix + ".m." + k, t, true);
    mean_gradient_[i].copy_(t);
    archive.read(prefix + ".d." + k, t, true);
    delta_[i].copy_(t);
  }
}

torch::Tensor to_input(std::initializer_list<ObservationRefs> groups) {
  std::vector<const Observation*> observations;
  for (const auto& g : groups) observations.insert(observations.end(), g.begin(), g.end());
  const auto count = static_cast<int64_t>(observations.size());
  auto input = torch::empty({count, kObservationChannels, kObservationHeight_px, kObservationWidth_px}, torch::kFloat);
  float* const planes = input.data_ptr<float>();
  constexpr auto kFloatsEach = static_cast<std::ptrdiff_t>(kObservationBytes);
  // A grain of 2 observations (42,336 floats) is about torch's own grain for element-wise ops.
  at::parallel_for(0, count, 2, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) observation_to_planes(observations[static_cast<std::size_t>(i)]->data(), planes + i * kFloatsEach);
  });
  return input;
}

void copy_weights(const torch::nn::Module& from, torch::nn::Module& to) {
  torch::NoGradGuard no_grad;
  const auto src = from.named_parameters(true);
  auto dst = to.named_parameters(true);
  for (const auto& item : src) dst[item.key()].copy_(item.value());
  const auto src_buffers = from.named_buffers(true);
  auto dst_buffers = to.named_buffers(true);
  for (const auto& item : src_buffers) dst_buffers[item.key()].copy_(item.value());
}

void write_int(torch::serialize::OutputArchive& archive, const std::string& key, int64_t value) {
  archive.write(key, torch::tensor({value}, torch::kInt64), /*is_buffer=*/true);
}

int64_t read_int(torch::serialize::InputArchive& archive, const std::string& key, const std::string& what) {
  torch::Tensor t;
  if (!archive.try_read(key, t, true) || t.numel() != 1) {
    throw std::runtime_error(what + ": no '" + key + "' entry; is this a nuno learner checkpoint?");
  }
  return t.item<int64_t>();
}

void save_archive(torch::serialize::OutputArchive& archive, const std::string& path, const char* what) {
  try {
    write_file_whole(path, [&](std::ostream& out) { archive.save_to(out); });
  } catch (const c10::Error& e) {
    throw std::runtime_error(std::string(what) + ": cannot write checkpoint " + path + " (" + e.what_without_backtrace() +
                             "); check that the directory exists and is writable");
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string(what) + ": checkpoint: " + e.what());
  }
}

void load_archive(torch::serialize::InputArchive& archive, const std::string& path, const char* what) {
  if (!std::filesystem::exists(path)) {
    throw std::runtime_error(std::string(what) + ": checkpoint " + path + " does not exist");
  }
  try {
    archive.load_from(path);
  } catch (const c10::Error& e) {
    throw std::runtime_error(std::string(what) + ": " + path + " is not a readable checkpoint (" +
                             e.what_without_backtrace() + ")");
  }
}

}  // namespace detail

ComputeThreads set_compute_threads(int torch_threads, int blas_threads) {
  if (torch_threads < 1 || blas_threads < 1) {
    throw std::invalid_argument("set_compute_threads: thread counts must be >= 1 (got torch " +
                                std::to_string(torch_threads) + ", BLAS " + std::to_string(blas_threads) + ")");
  }
  at::set_num_threads(torch_threads);
  ComputeThreads out;
  out.torch_threads = at::get_num_threads();
  // Present only when libblas.so.3 is OpenBLAS (Debian's alternatives); then it overrides
  // OPENBLAS_NUM_THREADS for the rest of the process.
  using SetThreads = void (*)(int);
  if (auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
    set(blas_threads);
    out.blas_set = true;
  }
  return out;
}

void reuse_freed_memory() {
#if defined(__GLIBC__)
  // Fixed thresholds also stop glibc from adapting them back (mallopt(3)).
  mallopt(M_MMAP_THRESHOLD, kReusedBlock_bytes);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
#endif
}

void seed_torch(unsigned long long seed) { torch::manual_seed(seed); }

}  // namespace nuno::learner
