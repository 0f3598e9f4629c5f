#pragma once
// The consumer's side of nuno-perception (the CLI, the learner's DDS environment, nuno
// teach): the newest head-camera image together with the GraspCandidates made from it, and
// on request its FoldLines, paired by stamp (perception stamps both with the image's stamp).

#include <opencv2/core/mat.hpp>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "nuno/common/dds.hpp"
#include "nuno/common/signals.hpp"
#include "nuno_msgs/msg/FoldLinesPubSubTypes.h"
#include "nuno_msgs/msg/GraspCandidatesPubSubTypes.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"

namespace nuno::perception {

/// What makes `image` unusable as an rgb8 image (encoding, step, data size), or "" when
/// nothing does.
std::string rgb8_problem(const sensor_msgs::msg::Image& image);
/// The image's pixels as a CV_8UC3 matrix in RGB order, without a copy: valid while `image`
/// is. Throws std::invalid_argument with rgb8_problem() when it is not a usable rgb8 image.
cv::Mat rgb8_view(const sensor_msgs::msg::Image& image);

/// A stamp in the unit wait_for_scene() takes: nanoseconds of the robot's clock.
std::int64_t stamp_ns(const builtin_interfaces::msg::Time& stamp);

/// One image and what perception found in it.
struct PerceivedScene {
  sensor_msgs::msg::Image image;
  nuno_msgs::msg::GraspCandidates candidates;
  std::optional<nuno_msgs::msg::FoldLines> fold_lines;  // when the watch pairs fold lines
  /// The shared stamp, nanoseconds of the robot's clock.
  std::int64_t stamp_ns() const;
};

class SceneWatch {
 public:
  /// Subscribes to rt/<robot>/<camera>/image_raw and rt/<robot>/perception/grasp_candidates,
  /// and with `fold_lines` to rt/<robot>/perception/fold_lines too: then a scene is complete
  /// only with the FoldLines of its image.
  SceneWatch(common::DdsNode& node, const std::string& robot, const std::string& camera = "head_camera",
             common::ShutdownSignal* shutdown = nullptr, bool fold_lines = false);
  ~SceneWatch();

  /// The newest pair whose stamp is after `after_ns` (robot clock, nanoseconds), waiting up
  /// to `timeout`; nullopt on timeout or Ctrl-C.
  std::optional<PerceivedScene> wait_for_scene(std::int64_t after_ns, std::chrono::milliseconds timeout);
  /// How many GraspCandidates arrived, and images: to say which of the two is missing.
  std::uint64_t candidates_seen() const;
  std::uint64_t images_seen() const;
  std::uint64_t fold_lines_seen() const;
  /// The newest image's stamp (robot clock, nanoseconds); 0 before any image.
  std::int64_t newest_image_stamp_ns() const;
  const std::string& image_topic() const { return image_topic_; }
  const std::string& candidates_topic() const { return candidates_topic_; }
  const std::string& fold_lines_topic() const { return fold_lines_topic_; }

 private:
  std::optional<PerceivedScene> newest_pair_after(std::int64_t after_ns) const;  // with mutex_ held

  static constexpr std::size_t kKeep = 16;  // half a second of images at 30 Hz: perception answers within a frame or two
  std::string image_topic_, candidates_topic_, fold_lines_topic_;
  common::ShutdownSignal* shutdown_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<sensor_msgs::msg::Image> images_;
  std::deque<nuno_msgs::msg::GraspCandidates> candidates_;
  std::deque<nuno_msgs::msg::FoldLines> fold_lines_;
  std::uint64_t images_seen_ = 0, candidates_seen_ = 0, fold_lines_seen_ = 0;
  std::unique_ptr<common::Reader<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>> image_reader_;
  std::unique_ptr<common::Reader<nuno_msgs::msg::GraspCandidates, nuno_msgs::msg::GraspCandidatesPubSubType>>
      candidates_reader_;
  std::unique_ptr<common::Reader<nuno_msgs::msg::FoldLines, nuno_msgs::msg::FoldLinesPubSubType>> fold_lines_reader_;
};

}  // namespace nuno::perception
