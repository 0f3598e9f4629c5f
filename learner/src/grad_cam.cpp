// Grad-CAM of the generators' and discriminators' networks (nuno/learner/grad_cam.hpp).

#include "nuno/learner/grad_cam.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

#include <torch/csrc/autograd/autograd.h>
#include <torch/utils.h>

#include "nuno/learner/discriminators.hpp"
#include "nuno/learner/generators.hpp"
#include "torch_nets.hpp"

namespace nuno::learner {
namespace {

using ModuleList = std::vector<std::shared_ptr<torch::nn::Module>>;

static_assert(detail::kConvRows == kGradCamRows && detail::kConvCols == kGradCamCols,
              "grad_cam.hpp's grid is the trunk's last conv layer");

// Every module under `roots`, each once, a parent before its children (Module::modules is pre-order).
ModuleList all_modules(const ModuleList& roots) {
  ModuleList out;
  for (const auto& root : roots) {
    for (const auto& m : root->modules(/*include_self=*/true)) {
      if (std::find(out.begin(), out.end(), m) == out.end()) out.push_back(m);
    }
  }
  return out;
}

// Eval mode for the scope, then every module's own mode back. train(on) sets a module's
// children too, so the modes are put back parent first.
class EvalModeScope {
 public:
  explicit EvalModeScope(const ModuleList& roots) : modules_(all_modules(roots)) {
    for (const auto& m : modules_) training_.push_back(m->is_training());
    for (const auto& m : roots) m->eval();
  }
  ~EvalModeScope() {
    for (std::size_t i = 0; i < modules_.size(); ++i) modules_[i]->train(training_[i]);
  }
  EvalModeScope(const EvalModeScope&) = delete;
  EvalModeScope& operator=(const EvalModeScope&) = delete;

 private:
  ModuleList modules_;
  std::vector<bool> training_;
};

struct Explained {
  std::vector<float> cells;  // normalised
  double peak = 0;
  std::vector<float> outputs;  // the head's outputs for the observation
  int index = 0;               // the output explained
};

// Grad-CAM of output `index` (-1: the largest) of head(conv(observation)); `roots` are
// the modules whose modes are switched and put back.
Explained explain(const ModuleList& roots, detail::ConvTrunk conv, detail::Head head, const Observation& observation,
                  int index) {
  EvalModeScope eval(roots);
  const Observation* one[] = {&observation};
  torch::Tensor maps;
  {
    torch::NoGradGuard no_grad;
    maps = conv->maps(detail::to_input({ObservationRefs(one)}));  // A_k: [1, 64, 7, 7]
  }
  // A leaf of its own: the gradient ends at A and no parameter's .grad is written
  // (autograd::grad returns it instead of accumulating it).
  maps.requires_grad_(true);
  torch::AutoGradMode with_gradients(true);
  const auto outputs = head->forward(maps.flatten(1)).squeeze(0);  // [n]
  Explained e;
  {
    const auto values = outputs.detach().contiguous();
    e.outputs.assign(values.data_ptr<float>(), values.data_ptr<float>() + values.numel());
  }
  e.index = index >= 0 ? index
                       : static_cast<int>(std::max_element(e.outputs.begin(), e.outputs.end()) - e.outputs.begin());
  const auto gradient = torch::autograd::grad({outputs[e.index]}, {maps})[0];  // dy / dA_k
  torch::NoGradGuard no_grad;
  const auto weights = gradient.mean({2, 3}, /*keepdim=*/true);                // w_k: [1, 64, 1, 1]
  const auto raw = torch::relu((weights * maps.detach()).sum(1)).contiguous();  // [1, 7, 7]
  e.cells.assign(raw.data_ptr<float>(), raw.data_ptr<float>() + kGradCamRows * kGradCamCols);
  double peak = 0;
  for (float& v : e.cells) {
    if (!(v > 0.0f) || !std::isfinite(v)) v = 0.0f;  // NaN from a broken network counts as no evidence
    peak = std::max(peak, static_cast<double>(v));
  }
  if (peak > 0.0) {
    for (float& v : e.cells) v = static_cast<float>(std::min(1.0, v / peak));
    e.peak = peak;
  }
  return e;
}

double sigmoid(double x) { return x >= 0 ? 1.0 / (1.0 + std::exp(-x)) : std::exp(x) / (1.0 + std::exp(x)); }

std::pair<detail::ConvTrunk, detail::Head> discriminator_network(const Discriminators& d, DiscriminatorOutput which,
                                                                 const char* where) {
  auto network = detail::NetworkAccess::discriminator(d, which == DiscriminatorOutput::kGoal);
  if (!network.second) {
    throw std::invalid_argument(std::string(where) + ": these discriminators have no " +
                                (which == DiscriminatorOutput::kGoal ? "D_G(s) (DiscriminatorSettings::goal is false)"
                                                                     : "D_D (DiscriminatorSettings::demonstration is false)"));
  }
  return network;
}

std::uint64_t fnv1a(std::uint64_t hash, const void* data, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) hash = (hash ^ p[i]) * 1099511628211ull;
  return hash;
}

NetworkFingerprint fingerprint(const ModuleList& roots) {
  NetworkFingerprint f;
  f.parameters = f.gradients = 14695981039346656037ull;
  const ModuleList modules = all_modules(roots);
  for (std::size_t i = 0; i < modules.size(); ++i) {
    if (modules[i]->is_training()) f.training_modes |= std::uint64_t{1} << (i % 64);
    for (const auto& p : modules[i]->parameters(/*recurse=*/false)) {
      const auto values = p.detach().contiguous();
      f.parameters = fnv1a(f.parameters, values.data_ptr(), values.nbytes());
      if (p.grad().defined()) {
        const auto g = p.grad().contiguous();
        f.gradients = fnv1a(f.gradients, g.data_ptr(), g.nbytes());
        ++f.parameters_with_gradient;
      }
    }
  }
  return f;
}

}  // namespace

GradCam grad_cam(const Generator& generator, const Observation& observation, int action) {
  const int count = generator.action_count();
  if (action != kBestAction && (action < 0 || action >= count)) {
    throw std::invalid_argument("grad_cam: action " + std::to_string(action) + " is outside the generator's actions 0.." +
                                std::to_string(count - 1) + " (or kBestAction for the best one)");
  }
  detail::ValueNet net = detail::NetworkAccess::online(generator);
  const Explained e = explain({net.ptr()}, net->conv, net->head, observation, action);
  GradCam cam;
  cam.cells = e.cells;
  cam.peak = e.peak;
  cam.action = e.index;
  cam.output = e.outputs[static_cast<std::size_t>(e.index)];
  cam.best_action = static_cast<int>(std::max_element(e.outputs.begin(), e.outputs.end()) - e.outputs.begin());
  std::vector<float> pi(static_cast<std::size_t>(count));
  const Observation* one[] = {&observation};
  generator.policy(one, pi);  // the behaviour policy exactly as the trainer samples it
  cam.probability = pi[static_cast<std::size_t>(e.index)];
  return cam;
}

GradCam grad_cam(const Discriminators& discriminators, DiscriminatorOutput which, const Observation& observation,
                 int action) {
  const auto [conv, head] = discriminator_network(discriminators, which, "grad_cam");
  const int pairs = which == DiscriminatorOutput::kDemonstration ? discriminators.settings().demonstration_action_count : 0;
  if (pairs == 0 && action != kBestAction) {
    throw std::invalid_argument("grad_cam: " + std::string(which == DiscriminatorOutput::kGoal ? "D_G(s)" : "D_D(s)") +
                                " has a single output, so there is no action " + std::to_string(action) +
                                " to explain (pass kBestAction)");
  }
  if (pairs > 0 && action != kBestAction && (action < 0 || action >= pairs)) {
    throw std::invalid_argument("grad_cam: action " + std::to_string(action) + " is outside D_D(s,a)'s actions 0.." +
                                std::to_string(pairs - 1) + " (or kBestAction for the highest logit)");
  }
  const Explained e = explain({conv.ptr(), head.ptr()}, conv, head, observation, pairs > 0 ? action : 0);
  GradCam cam;
  cam.cells = e.cells;
  cam.peak = e.peak;
  cam.action = pairs > 0 ? e.index : -1;
  cam.output = e.outputs[static_cast<std::size_t>(e.index)];
  cam.probability = sigmoid(cam.output);
  if (pairs > 0) {
    cam.best_action = static_cast<int>(std::max_element(e.outputs.begin(), e.outputs.end()) - e.outputs.begin());
  }
  return cam;
}

std::vector<float> grad_cam_on_observation(const GradCam& cam) {
  if (cam.cells.size() != static_cast<std::size_t>(kGradCamRows * kGradCamCols)) {
    throw std::invalid_argument("grad_cam_on_observation: the map has " + std::to_string(cam.cells.size()) +
                                " cells, not " + std::to_string(kGradCamRows) + " x " + std::to_string(kGradCamCols));
  }
  // Pixel p's centre p + 0.5 in cell coordinates, clamped to the outermost cells.
  const auto cell_coordinate = [](int p, int cells) {
    const double c = (p + 0.5 - kGradCamFirstCellCentre_px) / kGradCamCellStride_px;
    return std::clamp(c, 0.0, static_cast<double>(cells - 1));
  };
  const auto at = [&cam](int row, int col) {
    return static_cast<double>(cam.cells[static_cast<std::size_t>(row * kGradCamCols + col)]);
  };
  std::vector<float> out(static_cast<std::size_t>(kObservationHeight_px) * kObservationWidth_px);
  for (int row = 0; row < kObservationHeight_px; ++row) {
    const double r = cell_coordinate(row, kGradCamRows);
    const int r0 = std::min(static_cast<int>(r), kGradCamRows - 2);
    const double fr = r - r0;
    for (int col = 0; col < kObservationWidth_px; ++col) {
      const double c = cell_coordinate(col, kGradCamCols);
      const int c0 = std::min(static_cast<int>(c), kGradCamCols - 2);
      const double fc = c - c0;
      const double v = (1 - fr) * ((1 - fc) * at(r0, c0) + fc * at(r0, c0 + 1)) +
                       fr * ((1 - fc) * at(r0 + 1, c0) + fc * at(r0 + 1, c0 + 1));
      out[static_cast<std::size_t>(row * kObservationWidth_px + col)] = static_cast<float>(std::clamp(v, 0.0, 1.0));
    }
  }
  return out;
}

NetworkFingerprint network_fingerprint(const Generator& generator) {
  return fingerprint({detail::NetworkAccess::online(generator).ptr()});
}

NetworkFingerprint network_fingerprint(const Discriminators& discriminators, DiscriminatorOutput which) {
  const auto [conv, head] = discriminator_network(discriminators, which, "network_fingerprint");
  return fingerprint({conv.ptr(), head.ptr()});
}

}  // namespace nuno::learner
