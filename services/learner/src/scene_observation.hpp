#pragma once
// What the DDS environments share: the learner's observation of a perceived scene.

#include <cstring>
#include <optional>
#include <string>

#include <opencv2/core/mat.hpp>

#include "nuno/learner/dataset.hpp"
#include "nuno/learner/environment.hpp"
#include "nuno/perception/scene_watch.hpp"

namespace nuno::learner_service::detail {

/// Writes the 84 x 84 observation of `scene`'s image into `out`; the reason, with the fix,
/// when the image is not usable rgb8 (then `out` is untouched).
inline std::optional<std::string> observe(const perception::PerceivedScene& scene, learner::Observation& out) {
  if (const std::string problem = perception::rgb8_problem(scene.image); !problem.empty())
    return problem + ": the learner needs rgb8 (check nuno-hal's camera settings)";
  const cv::Mat small = learner::observation_from_image(perception::rgb8_view(scene.image));
  std::memcpy(out.data(), small.data, learner::kObservationBytes);
  return std::nullopt;
}

}  // namespace nuno::learner_service::detail
