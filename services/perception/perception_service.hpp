#pragma once
// nuno-perception: reads the head camera's image_raw, camera_info and pose, runs the
// GraspDetector and the fold lines on the newest image in a worker thread, and publishes
// GraspCandidates and FoldLines stamped with the image's stamp (docs/perception.md). It sees only topics: the same
// binary serves the simulation and the real robot.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "builtin_interfaces/msg/Time.h"
#include "geometry_msgs/msg/PoseStamped.h"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"

#include "nuno/common/config.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/heartbeat.hpp"
#include "nuno/perception/fold_lines.hpp"
#include "nuno/perception/grasp_detector.hpp"

namespace nuno::services {

/// The [perception] section of the service config, with its defaults (docs/perception.md).
struct PerceptionSettings {
  std::string robot = "nextage";       // topic namespace: rt/<robot>/...
  std::string camera = "head_camera";  // which camera's image_raw, camera_info and pose
  std::uint32_t domain_id = 0;         // overridden by ROS_DOMAIN_ID
  double max_rate_hz = 0;              // at most this many images a second (wall clock); 0 = every image it can
  perception::DetectorSettings detector;
  perception::FoldSettings fold;  // its colours and table plane are the detector's
};

/// Reads [perception] from `file`. Throws common::ConfigError naming file, line and key.
PerceptionSettings parse_perception_settings(common::ConfigFile& file);

/// Counters of what the service did, for logs and tests.
struct PerceptionStats {
  std::uint64_t received = 0;    // images that arrived
  std::uint64_t processed = 0;   // images turned into GraspCandidates and FoldLines
  std::uint64_t dropped = 0;     // images replaced by a newer one before the worker got to them, or over max_rate_hz
  std::uint64_t malformed = 0;   // images refused here (encoding, size against camera_info; the rest: Rejections)
  std::uint64_t no_camera = 0;   // images skipped while camera_info or the pose was missing
  std::uint64_t pose_fallbacks = 0;  // images whose own pose did not come within 50 ms: the newest pose was used
};

class PerceptionService {
 public:
  /// Creates the DDS entities. Throws on a DDS failure or bad settings.
  explicit PerceptionService(const PerceptionSettings& settings);
  ~PerceptionService();
  PerceptionService(const PerceptionService&) = delete;
  PerceptionService& operator=(const PerceptionService&) = delete;

  /// Starts the worker thread; returns at once.
  void run();
  /// Stops reading and joins the worker. Idempotent.
  void stop();

  PerceptionStats stats() const;
  /// "" while the worker turns; else what is wrong (for the watchdog: service_main.hpp).
  std::string health_problem() const;
  /// Its participant (run_service_main publishes rt/diagnostics from it).
  common::DdsNode& node() { return *node_; }

 private:
  struct Frame {
    builtin_interfaces::msg::Time stamp;
    int width_px = 0;
    int height_px = 0;
    std::uint32_t step = 0;
    perception::ChannelOrder order = perception::ChannelOrder::kRgb;
    std::vector<std::uint8_t> data;
  };
  struct Pose {
    builtin_interfaces::msg::Time stamp;
    Eigen::Isometry3d world_from_optical = Eigen::Isometry3d::Identity();
    std::string frame_id;
  };
  struct Endpoints;

  void on_image(const sensor_msgs::msg::Image& msg);
  void on_camera_info(const sensor_msgs::msg::CameraInfo& msg);
  void on_pose(const geometry_msgs::msg::PoseStamped& msg);
  void worker_loop();
  // Under mutex_: the pose of `stamp`, waiting briefly for it; false when there is none at all.
  bool pose_for(const builtin_interfaces::msg::Time& stamp, std::unique_lock<std::mutex>& lock, Pose& out);
  void process(const Frame& frame, const perception::CameraModel& camera, const std::string& frame_id);

  PerceptionSettings settings_;
  std::unique_ptr<common::DdsNode> node_;
  std::unique_ptr<Endpoints> endpoints_;
  perception::GraspDetector detector_;  // worker thread only

  mutable std::mutex mutex_;  // guards everything below up to the worker
  std::condition_variable changed_;
  Frame pending_;               // newest image not yet taken by the worker
  bool has_pending_ = false;
  bool has_info_ = false;
  perception::CameraModel intrinsics_;  // from camera_info (pose unset)
  static constexpr std::size_t kPoseHistory = 16;
  std::vector<Pose> poses_;     // ring of the newest poses
  std::size_t next_pose_ = 0;
  std::size_t pose_count_ = 0;
  std::string camera_info_problem_;  // why the latest camera_info cannot project; empty when it can
  PerceptionStats stats_;

  std::atomic<bool> running_{false};
  common::Heartbeat worker_beat_{"image worker"};
  std::thread worker_;
};

}  // namespace nuno::services
