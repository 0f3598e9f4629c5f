#include "nuno/perception/scene_watch.hpp"

#include <stdexcept>
#include <string>

#include "nuno/common/topics.hpp"

namespace nuno::perception {
std::string rgb8_problem(const sensor_msgs::msg::Image& image) {
  if (image.encoding() != "rgb8") return "the image is " + image.encoding() + ", not rgb8";
  if (image.width() == 0 || image.height() == 0) return "the image is empty";
  if (image.step() < 3 * image.width() || image.data().size() != static_cast<std::size_t>(image.step()) * image.height())
    return "the image's data (" + std::to_string(image.data().size()) + " bytes) does not match step x height (" +
           std::to_string(image.step()) + " x " + std::to_string(image.height()) + ")";
  return "";
}

cv::Mat rgb8_view(const sensor_msgs::msg::Image& image) {
  if (const std::string problem = rgb8_problem(image); !problem.empty()) throw std::invalid_argument(problem);
  return cv::Mat(static_cast<int>(image.height()), static_cast<int>(image.width()), CV_8UC3,
                 const_cast<std::uint8_t*>(image.data().data()), image.step());
}

std::int64_t stamp_ns(const builtin_interfaces::msg::Time& stamp) {
  return static_cast<std::int64_t>(stamp.sec()) * 1000000000 + stamp.nanosec();
}

std::int64_t PerceivedScene::stamp_ns() const { return perception::stamp_ns(candidates.header().stamp()); }

SceneWatch::SceneWatch(common::DdsNode& node, const std::string& robot, const std::string& camera,
                       common::ShutdownSignal* shutdown, bool fold_lines)
    : image_topic_(common::topics::image_raw(robot, camera)),
      candidates_topic_(common::topics::grasp_candidates(robot)),
      fold_lines_topic_(common::topics::fold_lines(robot)),
      shutdown_(shutdown) {
  image_reader_ = std::make_unique<common::Reader<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>>(
      node, image_topic_, common::topics::kSensorData, [this](const sensor_msgs::msg::Image& m) {
        std::lock_guard lock(mutex_);
        images_.push_back(m);
        if (images_.size() > kKeep) images_.pop_front();
        ++images_seen_;
        changed_.notify_all();
      });
  candidates_reader_ = std::make_unique<
      common::Reader<nuno_msgs::msg::GraspCandidates, nuno_msgs::msg::GraspCandidatesPubSubType>>(
      node, candidates_topic_, common::topics::kLatest, [this](const nuno_msgs::msg::GraspCandidates& m) {
        std::lock_guard lock(mutex_);
        candidates_.push_back(m);
        if (candidates_.size() > kKeep) candidates_.pop_front();
        ++candidates_seen_;
        changed_.notify_all();
      });
  if (fold_lines)
    fold_lines_reader_ = std::make_unique<common::Reader<nuno_msgs::msg::FoldLines, nuno_msgs::msg::FoldLinesPubSubType>>(
        node, fold_lines_topic_, common::topics::kLatest, [this](const nuno_msgs::msg::FoldLines& m) {
          std::lock_guard lock(mutex_);
          fold_lines_.push_back(m);
          if (fold_lines_.size() > kKeep) fold_lines_.pop_front();
          ++fold_lines_seen_;
          changed_.notify_all();
        });
}

SceneWatch::~SceneWatch() {
  // The readers first: their callbacks use the members below.
  fold_lines_reader_.reset();
  candidates_reader_.reset();
  image_reader_.reset();
}

std::optional<PerceivedScene> SceneWatch::newest_pair_after(std::int64_t after_ns) const {
  for (auto c = candidates_.rbegin(); c != candidates_.rend(); ++c) {
    if (stamp_ns(c->header().stamp()) <= after_ns) break;  // older ones are older still
    for (const auto& image : images_) {
      if (!(image.header().stamp() == c->header().stamp())) continue;
      if (!fold_lines_reader_) return PerceivedScene{image, *c, std::nullopt};
      for (const auto& f : fold_lines_)
        if (f.header().stamp() == c->header().stamp()) return PerceivedScene{image, *c, f};
    }
  }
  return std::nullopt;
}

std::optional<PerceivedScene> SceneWatch::wait_for_scene(std::int64_t after_ns, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    {
      std::unique_lock lock(mutex_);
      if (auto scene = newest_pair_after(after_ns)) return scene;
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      if (!shutdown_) {
        changed_.wait_for(lock, std::chrono::milliseconds(20));
        continue;
      }
    }
    // Signals are blocked in every thread: Ctrl-C is seen only by waiting for it.
    if (shutdown_->wait(std::chrono::milliseconds(20))) return std::nullopt;
  }
}

std::int64_t SceneWatch::newest_image_stamp_ns() const {
  std::lock_guard lock(mutex_);
  return images_.empty() ? 0 : stamp_ns(images_.back().header().stamp());
}

std::uint64_t SceneWatch::candidates_seen() const {
  std::lock_guard lock(mutex_);
  return candidates_seen_;
}

std::uint64_t SceneWatch::fold_lines_seen() const {
  std::lock_guard lock(mutex_);
  return fold_lines_seen_;
}

std::uint64_t SceneWatch::images_seen() const {
  std::lock_guard lock(mutex_);
  return images_seen_;
}

}  // namespace nuno::perception
