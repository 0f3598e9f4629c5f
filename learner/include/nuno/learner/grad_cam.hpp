#pragma once
// Grad-CAM (Selvaraju et al. 2017) of the learner's networks: which parts of an observation
// one output of a network rests on. The paper's folding section shows such maps of its
// policies ("Grad-CAM visualized ... heat maps, where red/blue colors indicate the high/low
// attention of the agent"); `nuno explain` draws them.
//
// For an output y (a generator's P(s, a) or Q(s, a), a discriminator's logit) and the last
// conv layer's activations A_k (64 maps of 7 x 7, after their ReLU, the DQN trunk of every
// network here):
//   w_k = mean over the 7 x 7 cells of dy / dA_k,   map = ReLU(sum_k w_k A_k) / its maximum.
// The outputs explained are the ones before any softmax or sigmoid, as Grad-CAM prescribes
// (the map of log pi would differ: its gradient subtracts the policy-weighted mean of every
// action's).

#include <cstdint>
#include <vector>

#include "nuno/learner/observation.hpp"

namespace nuno::learner {

class Generator;
class Discriminators;

/// The map's grid: the last conv layer's 7 x 7 cells. Cell (row, col) sees the input pixels
/// [8 row, 8 row + 36) x [8 col, 8 col + 36) (conv 8/4, 4/2, 3/1) and is centred on pixel
/// coordinate 8 row + 18 (pixel k spans [k, k + 1)).
inline constexpr int kGradCamRows = 7;
inline constexpr int kGradCamCols = 7;
inline constexpr int kGradCamCellStride_px = 8;
inline constexpr int kGradCamFirstCellCentre_px = 18;

/// grad_cam()'s `action` for the output the network ranks highest.
inline constexpr int kBestAction = -1;

/// A Grad-CAM map and the output it explains.
struct GradCam {
  /// kGradCamRows x kGradCamCols, row-major, row 0 at the image's top; in [0, 1] with
  /// maximum 1, or all 0 when no cell is positive (never NaN).
  std::vector<float> cells;
  /// The largest cell before the division (units of y x activation): how strong the
  /// evidence is, which the normalised map no longer shows. 0 when all cells are 0.
  double peak = 0;
  int action = -1;         // the explained action; -1 for a discriminator's single output
  double output = 0;       // y: P(s, a), Q(s, a) or the discriminator's logit
  /// Generator: pi(action | s) of its behaviour policy (Generator::policy). Discriminator:
  /// sigmoid(logit), D_D(s) or D_G(s) (or D_D(s, a)).
  double probability = 0;
  /// Generator: the action with the highest output (the greedy action; the first of ties).
  /// D_D(s, a): the action with the highest logit. Other discriminators: -1.
  int best_action = -1;
};

/// The Grad-CAM map of `generator`'s online network for `action` (in [0, action_count())
/// or kBestAction) on one observation. The network is left as it was: no gradient is
/// accumulated into its parameters, its train/eval mode is restored (it runs in eval mode
/// meanwhile) and its parameters are not touched. Throws std::invalid_argument naming the
/// range for an action outside it. Not thread-safe with other calls on the generator.
GradCam grad_cam(const Generator& generator, const Observation& observation, int action = kBestAction);

/// Which discriminator grad_cam() explains.
enum class DiscriminatorOutput {
  kDemonstration,  // D_D(s), or D_D(s, a)
  kGoal,           // D_G(s)
};

/// The Grad-CAM map of one discriminator's logit on one observation, the same way. D_D(s)
/// and D_G(s) have one output: `action` must be kBestAction (std::invalid_argument
/// otherwise). D_D(s, a) takes an action in [0, demonstration_action_count) or kBestAction.
/// Throws std::invalid_argument when `discriminators` lack the one asked for.
GradCam grad_cam(const Discriminators& discriminators, DiscriminatorOutput which, const Observation& observation,
                 int action = kBestAction);

/// `cam`'s cells spread over the observation: 84 x 84 row-major values in [0, 1], each
/// pixel bilinear between the centres of the cells around it (kGradCamFirstCellCentre_px +
/// kGradCamCellStride_px * index), the edge cells' values out to the image's border.
/// Throws std::invalid_argument when `cam` does not hold kGradCamRows x kGradCamCols cells.
std::vector<float> grad_cam_on_observation(const GradCam& cam);

/// What grad_cam() promises to leave as it found it, for tests: 64-bit FNV-1a hashes of the
/// explained network's parameter values and of their gradients, how many parameters have
/// a gradient, and the training flags of the network's modules (1 bit each, in order).
struct NetworkFingerprint {
  std::uint64_t parameters = 0;
  std::uint64_t gradients = 0;
  int parameters_with_gradient = 0;
  std::uint64_t training_modes = 0;
  bool operator==(const NetworkFingerprint&) const = default;
};
/// The fingerprint of `generator`'s online network.
NetworkFingerprint network_fingerprint(const Generator& generator);
/// The fingerprint of the trunk and head grad_cam(discriminators, which, ...) reads;
/// throws std::invalid_argument when that discriminator does not exist.
NetworkFingerprint network_fingerprint(const Discriminators& discriminators, DiscriminatorOutput which);

}  // namespace nuno::learner
