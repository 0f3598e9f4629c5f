#include "perception_service.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include <opencv2/core/mat.hpp>

#include "geometry_msgs/msg/PoseStampedPubSubTypes.h"
#include "nuno_msgs/msg/FoldLinesPubSubTypes.h"
#include "nuno_msgs/msg/GraspCandidatesPubSubTypes.h"
#include "sensor_msgs/msg/CameraInfoPubSubTypes.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"

#include "nuno/common/logging.hpp"
#include "nuno/common/rejections.hpp"
#include "nuno/common/topics.hpp"

namespace nuno::services {

namespace topics = common::topics;
using common::Reader;
using common::Writer;
using Clock = std::chrono::steady_clock;

namespace {

// How long the worker waits for the pose stamped like the image (nuno-hal sends it right
// after the image) before it takes the newest pose instead.
constexpr auto kPoseWait = std::chrono::milliseconds(50);
constexpr auto kStatsPeriod = std::chrono::seconds(30);
constexpr auto kWarningPeriod = std::chrono::seconds(5);
// The worker turns at least every 500 ms and an image takes it tens of milliseconds: quiet
// for this long (beyond a max_rate_hz wait), it is stuck.
constexpr auto kWorkerQuiet = std::chrono::seconds(5);

/// `key` as exactly N comma-separated numbers in [min, max], or `fallback` when absent.
template <std::size_t N>
std::array<double, N> take_list(common::ConfigSection& section, const std::string& key, std::array<double, N> fallback,
                                double min, double max, const std::string& example) {
  const auto text = section.take(key);
  if (!text) return fallback;
  std::string where = section.source();
  for (const auto& entry : section.entries())
    if (entry.key == key) where = entry.source;
  std::array<double, N> values{};
  std::size_t count = 0;
  bool ok = true;
  std::stringstream items(*text);
  for (std::string item; std::getline(items, item, ',');) {
    char* end = nullptr;
    const double value = std::strtod(item.c_str(), &end);
    while (end && (*end == ' ' || *end == '\t')) ++end;
    if (end == item.c_str() || (end && *end != '\0') || !std::isfinite(value) || value < min || value > max ||
        count == N) {
      ok = false;
      break;
    }
    values[count++] = value;
  }
  if (!ok || count != N) {
    std::ostringstream problem;
    problem << where << ": [" << section.name() << "] key '" << key << "': '" << *text << "' must be " << N
            << " numbers separated by commas, each in [" << min << ", " << max << "] (fix: e.g. " << key << " = "
            << example << ")";
    throw common::ConfigError(problem.str());
  }
  return values;
}

}  // namespace

PerceptionSettings parse_perception_settings(common::ConfigFile& file) {
  auto& section = file.section("perception");
  PerceptionSettings s;
  s.robot = section.take_name("robot", s.robot);
  s.camera = section.take_name("camera", s.camera);
  s.domain_id = static_cast<std::uint32_t>(section.take_int("domain_id", s.domain_id, 0, 232));
  s.max_rate_hz = section.take_double("max_rate_hz", s.max_rate_hz, 0, 1000);

  auto& d = s.detector;
  auto& c = d.colors;
  c.min_saturation = section.take_double("min_saturation", c.min_saturation, 0.01, 1);
  c.min_value = section.take_double("min_value", c.min_value, 0, 1);
  c.red_hue_half_width_deg = section.take_double("red_hue_half_width_deg", c.red_hue_half_width_deg, 0, 59);
  c.green_hue_min_deg = section.take_double("green_hue_min_deg", c.green_hue_min_deg, 61, 179);
  c.green_hue_max_deg = section.take_double("green_hue_max_deg", c.green_hue_max_deg, 61, 179);
  d.min_cloth_pixels = static_cast<int>(section.take_int("min_cloth_pixels", d.min_cloth_pixels, 1, 100000000));
  d.min_line_pixels = static_cast<int>(section.take_int("min_line_pixels", d.min_line_pixels, 1, 100000));
  d.table_z_m = section.take_double("table_z_m", d.table_z_m, -10, 10);
  d.drop_row_x_m = take_list(section, "drop_row_x_m", d.drop_row_x_m, -10, 10, "0.35, 0.45");
  d.drop_column_y_m = take_list(section, "drop_column_y_m", d.drop_column_y_m, -10, 10, "0.20, 0.0, -0.20");
  if (const std::string problem = perception::check_settings(d); !problem.empty())
    throw common::ConfigError(section.source() + ": [perception] " + problem + " (fix: see docs/perception.md)");
  auto& f = s.fold;
  f.colors = d.colors;
  f.table_z_m = d.table_z_m;
  f.min_garment_pixels = static_cast<int>(section.take_int("min_garment_pixels", f.min_garment_pixels, 1, 100000000));
  f.side_fold_of_length = section.take_double("fold_side_of_length", f.side_fold_of_length, 0.01, 0.99);
  f.quarter_of_length = section.take_double("fold_quarter_of_length", f.quarter_of_length, 0.01, 0.49);
  f.grasp_along = take_list(section, "fold_grasp_along", f.grasp_along, 0.01, 0.99, "0.25, 0.75");
  f.grasp_inset_m = section.take_double("fold_grasp_inset_m", f.grasp_inset_m, 0, 0.099);
  if (const std::string problem = perception::check_settings(f); !problem.empty())
    throw common::ConfigError(section.source() + ": [perception] " + problem + " (fix: see docs/perception.md, \"Fold lines\")");
  section.finish();
  file.check_sections({"perception"});
  return s;
}

// ---------------------------------------------------------------------------------------

struct PerceptionService::Endpoints {
  std::unique_ptr<Writer<nuno_msgs::msg::GraspCandidates, nuno_msgs::msg::GraspCandidatesPubSubType>> candidates;
  std::unique_ptr<Reader<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType>> info;
  std::unique_ptr<Reader<geometry_msgs::msg::PoseStamped, geometry_msgs::msg::PoseStampedPubSubType>> pose;
  std::unique_ptr<Reader<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>> image;
  std::unique_ptr<Writer<nuno_msgs::msg::FoldLines, nuno_msgs::msg::FoldLinesPubSubType>> fold_lines;
  nuno_msgs::msg::GraspCandidates msg;  // worker thread only; reused
  nuno_msgs::msg::FoldLines fold_msg;   // ... likewise
};

PerceptionService::PerceptionService(const PerceptionSettings& settings)
    : settings_(settings), detector_(settings.detector) {
  poses_.resize(kPoseHistory);
  node_ = std::make_unique<common::DdsNode>("nuno-perception", common::effective_domain_id(settings_.domain_id));
  const std::string& robot = settings_.robot;
  endpoints_ = std::make_unique<Endpoints>();
  auto& e = *endpoints_;
  e.candidates = std::make_unique<decltype(e.candidates)::element_type>(*node_, topics::grasp_candidates(robot),
                                                                       topics::kLatest);
  e.fold_lines = std::make_unique<decltype(e.fold_lines)::element_type>(*node_, topics::fold_lines(robot), topics::kLatest);
  e.msg.picks().reserve(perception::kPickCount);
  e.msg.drops().reserve(perception::kDropCount);
  // Readers last: their callbacks may fire at once.
  e.info = std::make_unique<decltype(e.info)::element_type>(
      *node_, topics::camera_info(robot, settings_.camera), topics::kLatched,
      [this](const sensor_msgs::msg::CameraInfo& msg) { on_camera_info(msg); });
  // nuno-hal publishes the pose with the sensor-data profile, right after each image.
  e.pose = std::make_unique<decltype(e.pose)::element_type>(
      *node_, topics::camera_pose(robot, settings_.camera), topics::kSensorData,
      [this](const geometry_msgs::msg::PoseStamped& msg) { on_pose(msg); });
  e.image = std::make_unique<decltype(e.image)::element_type>(
      *node_, topics::image_raw(robot, settings_.camera), topics::kSensorData,
      [this](const sensor_msgs::msg::Image& msg) { on_image(msg); });
}

PerceptionService::~PerceptionService() {
  stop();
  endpoints_.reset();
  node_.reset();
}

void PerceptionService::run() {
  if (running_.exchange(true)) return;
  worker_ = std::thread([this] { worker_loop(); });
}

void PerceptionService::stop() {
  if (endpoints_) {
    // No more callbacks, then no more work.
    endpoints_->image.reset();
    endpoints_->pose.reset();
    endpoints_->info.reset();
  }
  {
    std::lock_guard lock(mutex_);
    running_ = false;
  }
  changed_.notify_all();
  if (worker_.joinable()) worker_.join();
  worker_beat_.rest();
}

std::string PerceptionService::health_problem() const {
  if (std::string overdue = worker_beat_.overdue(); !overdue.empty())
    return overdue + ": stuck on one image (a detector call that does not return?)";
  return "";
}

PerceptionStats PerceptionService::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

// ---- DDS callbacks: copy and return; never process or throw here (Rejections logs rate-limited) ----

void PerceptionService::on_image(const sensor_msgs::msg::Image& msg) {
  // common::Reader has checked the image's shape (check_message): what is left is ours.
  std::string problem;
  const bool rgb = msg.encoding() == "rgb8", bgr = msg.encoding() == "bgr8";
  if (!rgb && !bgr) problem = "encoding '" + msg.encoding() + "' (fix: publish rgb8 or bgr8)";
  std::unique_lock lock(mutex_);
  ++stats_.received;
  if (problem.empty() && has_info_ &&
      (static_cast<int>(msg.width()) != intrinsics_.width_px || static_cast<int>(msg.height()) != intrinsics_.height_px)) {
    problem = std::to_string(msg.width()) + "x" + std::to_string(msg.height()) + " but camera_info says " +
              std::to_string(intrinsics_.width_px) + "x" + std::to_string(intrinsics_.height_px) +
              " (fix: publish images of the calibrated size)";
  }
  if (!problem.empty()) {
    ++stats_.malformed;
    lock.unlock();
    common::Rejections::of_process().reject(topics::image_raw(settings_.robot, settings_.camera), problem);
    return;
  }
  if (has_pending_) ++stats_.dropped;  // the worker never saw the previous one
  pending_.stamp = msg.header().stamp();
  pending_.width_px = static_cast<int>(msg.width());
  pending_.height_px = static_cast<int>(msg.height());
  pending_.step = msg.step();
  pending_.order = rgb ? perception::ChannelOrder::kRgb : perception::ChannelOrder::kBgr;
  pending_.data = msg.data();  // reuses the buffer once it has the size
  has_pending_ = true;
  changed_.notify_one();
}

void PerceptionService::on_camera_info(const sensor_msgs::msg::CameraInfo& msg) {
  std::lock_guard lock(mutex_);
  perception::set_intrinsics(intrinsics_, static_cast<int>(msg.width()), static_cast<int>(msg.height()), msg.k());
  has_info_ = intrinsics_.valid();
  camera_info_problem_ =
      has_info_ ? std::string()
                : fmt::format("camera_info {}x{} K[0]={} K[2]={} K[4]={} K[5]={} cannot project (fix: publish the "
                              "camera's calibration: positive size and focal lengths, finite principal point)",
                              msg.width(), msg.height(), msg.k()[0], msg.k()[2], msg.k()[4], msg.k()[5]);
  changed_.notify_all();
}

void PerceptionService::on_pose(const geometry_msgs::msg::PoseStamped& msg) {
  const auto& p = msg.pose();
  const Eigen::Quaterniond q(p.orientation().w(), p.orientation().x(), p.orientation().y(), p.orientation().z());
  if (!(q.norm() > 0.5) || !std::isfinite(p.position().x()) || !std::isfinite(p.position().y()) ||
      !std::isfinite(p.position().z()))
    return;  // not a pose: ignored (an image without its pose falls back to the newest)
  std::lock_guard lock(mutex_);
  Pose& slot = poses_[next_pose_];
  slot.stamp = msg.header().stamp();
  slot.world_from_optical.linear() = q.normalized().toRotationMatrix();
  slot.world_from_optical.translation() = Eigen::Vector3d(p.position().x(), p.position().y(), p.position().z());
  slot.frame_id = msg.header().frame_id();
  next_pose_ = (next_pose_ + 1) % kPoseHistory;
  pose_count_ = std::min(pose_count_ + 1, kPoseHistory);
  changed_.notify_all();
}

// ---- the worker ----------------------------------------------------------------------

bool PerceptionService::pose_for(const builtin_interfaces::msg::Time& stamp, std::unique_lock<std::mutex>& lock,
                                 Pose& out) {
  auto find = [&]() -> const Pose* {
    for (std::size_t i = 0; i < pose_count_; ++i) {
      const Pose& p = poses_[(next_pose_ + kPoseHistory - 1 - i) % kPoseHistory];
      if (p.stamp == stamp) return &p;
    }
    return nullptr;
  };
  const Pose* exact = nullptr;
  changed_.wait_for(lock, kPoseWait, [&] { return (exact = find()) != nullptr || !running_; });
  if (exact) {
    out = *exact;
    return true;
  }
  if (pose_count_ == 0) return false;
  out = poses_[(next_pose_ + kPoseHistory - 1) % kPoseHistory];  // the newest
  ++stats_.pose_fallbacks;
  return true;
}

void PerceptionService::worker_loop() {
  auto log = common::logger("svc.perception");
  Frame frame;
  Pose pose;
  perception::CameraModel camera;
  auto last_stats = Clock::now();
  auto last_warning = Clock::now() - kWarningPeriod;
  auto next_allowed = Clock::now();
  std::uint64_t pose_fallbacks_logged = 0;
  bool waiting_logged = false, first_published = false;
  double busy_s = 0;
  std::uint64_t busy_count = 0;
  const auto min_period = settings_.max_rate_hz > 0
                              ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / settings_.max_rate_hz))
                              : Clock::duration::zero();

  while (true) {
    worker_beat_.beat(kWorkerQuiet + min_period);
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, std::chrono::milliseconds(500), [&] { return has_pending_ || !running_; });
    if (!running_) break;
    const auto now = Clock::now();

    // Rate-limited reports, from this thread (never from DDS's).
    if (stats_.pose_fallbacks > pose_fallbacks_logged && now - last_warning >= kWarningPeriod) {
      log->warn("{} image(s) came without their own pose on {} within {} ms and were projected with the newest "
                "pose instead (fix: the driver must publish the pose with each image's stamp; check the network)",
                stats_.pose_fallbacks - pose_fallbacks_logged, topics::camera_pose(settings_.robot, settings_.camera),
                std::chrono::duration_cast<std::chrono::milliseconds>(kPoseWait).count());
      pose_fallbacks_logged = stats_.pose_fallbacks;
      last_warning = now;
    }
    if (now - last_stats >= kStatsPeriod) {
      log->debug("received {} processed {} dropped {} malformed {} without camera {}; mean {:.2f} ms per image",
                 stats_.received, stats_.processed, stats_.dropped, stats_.malformed, stats_.no_camera,
                 busy_count ? 1e3 * busy_s / static_cast<double>(busy_count) : 0.0);
      last_stats = now;
    }
    if (!has_pending_) continue;
    if (now < next_allowed) {
      // Over max_rate_hz: wait for the period to pass, then take the newest image.
      changed_.wait_until(lock, next_allowed, [&] { return !running_; });
      if (!running_) break;
    }
    std::swap(frame, pending_);  // both keep their buffers: no allocation once warm
    has_pending_ = false;

    if (!has_info_ || !pose_for(frame.stamp, lock, pose)) {
      ++stats_.no_camera;
      if (!waiting_logged) {
        log->info("waiting for {} and {} before processing images", topics::camera_info(settings_.robot, settings_.camera),
                  topics::camera_pose(settings_.robot, settings_.camera));
        waiting_logged = true;
      }
      if (!camera_info_problem_.empty() && now - last_warning >= kWarningPeriod) {
        log->warn("{}", camera_info_problem_);
        last_warning = now;
      }
      continue;
    }
    camera = intrinsics_;
    camera.world_from_optical = pose.world_from_optical;
    if (frame.width_px != camera.width_px || frame.height_px != camera.height_px) {
      ++stats_.malformed;  // camera_info changed after the image was taken
      common::Rejections::of_process().reject(
          topics::image_raw(settings_.robot, settings_.camera),
          fmt::format("image {}x{} but camera_info says {}x{} (fix: publish the camera_info of the images sent)",
                      frame.width_px, frame.height_px, camera.width_px, camera.height_px));
      continue;
    }
    lock.unlock();

    const auto start = Clock::now();
    bool published = false;
    try {
      process(frame, camera, pose.frame_id);
      published = true;
    } catch (const std::exception& e) {
      if (Clock::now() - last_warning >= kWarningPeriod) {
        log->error("processing an image failed: {}", e.what());
        last_warning = Clock::now();
      }
    }
    const auto end = Clock::now();
    busy_s += std::chrono::duration<double>(end - start).count();
    ++busy_count;
    if (min_period > Clock::duration::zero()) next_allowed = start + min_period;

    lock.lock();
    if (published) ++stats_.processed;
    if (published && !first_published) {
      const auto& msg = endpoints_->msg;
      log->info("first grasp candidates published: cloth_found={} picks={} red_share_of_cloth={:.3f} in {:.2f} ms",
                msg.cloth_found(), msg.picks().size(), msg.red_share_of_cloth(),
                1e3 * std::chrono::duration<double>(end - start).count());
      first_published = true;
    }
  }
}

void PerceptionService::process(const Frame& frame, const perception::CameraModel& camera, const std::string& frame_id) {
  const cv::Mat image(frame.height_px, frame.width_px, CV_8UC3, const_cast<std::uint8_t*>(frame.data.data()), frame.step);
  const perception::Detection& d = detector_.detect(image, frame.order, camera);

  auto& msg = endpoints_->msg;
  msg.header().stamp(frame.stamp);
  msg.header().frame_id(frame_id);
  msg.cloth_found(d.cloth_found);
  auto fill = [](nuno_msgs::msg::GraspPoint& out, const perception::TablePoint& p) {
    out.u_px(static_cast<float>(p.u_px));
    out.v_px(static_cast<float>(p.v_px));
    out.position().x(p.position_m.x());
    out.position().y(p.position_m.y());
    out.position().z(p.position_m.z());
  };
  msg.picks().resize(d.cloth_found ? perception::kPickCount : 0);
  for (std::size_t k = 0; k < msg.picks().size(); ++k) fill(msg.picks()[k], d.picks[k]);
  msg.drops().resize(perception::kDropCount);
  for (std::size_t k = 0; k < msg.drops().size(); ++k) fill(msg.drops()[k], d.drops[k]);
  msg.red_share_of_cloth(static_cast<float>(d.red_share_of_cloth()));
  msg.red_share_of_image(static_cast<float>(d.red_share_of_image()));
  msg.cloth_pixels(static_cast<std::uint32_t>(d.extent.red_px + d.extent.green_px));
  msg.square_u_px(static_cast<float>(d.square.u_px));
  msg.square_v_px(static_cast<float>(d.square.v_px));
  msg.square_side_px(static_cast<float>(d.square.side_px));
  endpoints_->candidates->write(msg);

  // The folding task's actions, from the same image.
  const perception::FoldDetection folds = perception::detect_fold_lines(image, frame.order, camera, settings_.fold);
  auto& fm = endpoints_->fold_msg;
  fm.header(msg.header());
  fm.garment_found(folds.garment_found);
  fm.garment_pixels(static_cast<std::uint32_t>(folds.garment_px));
  fm.length_m(static_cast<float>(folds.length_m));
  fm.width_m(static_cast<float>(folds.width_m));
  fm.yaw_rad(static_cast<float>(folds.yaw_rad));
  fm.lines().resize(folds.garment_found ? perception::kFoldLineCount : 0);
  // An invalid line's points may be unset (NaN): sent as zeros, so the message stays finite.
  auto fill_point = [&fill](nuno_msgs::msg::GraspPoint& out, const perception::TablePoint& p, bool valid) {
    if (valid && p.on_table) {
      fill(out, p);
    } else {
      out = nuno_msgs::msg::GraspPoint{};
    }
  };
  for (std::size_t k = 0; k < fm.lines().size(); ++k) {
    const perception::FoldLineProposal& line = folds.lines[k];
    auto& out = fm.lines()[k];
    out.name(std::string(line.name));
    out.valid(line.valid);
    const bool crosses = line.start.on_table && line.end.on_table;
    fill_point(out.start(), line.start, crosses);
    fill_point(out.end(), line.end, crosses);
    out.direction().x(line.direction.x());
    out.direction().y(line.direction.y());
    out.direction().z(0.0);
    out.picks().resize(line.valid ? 2 : 0);
    out.drops().resize(line.valid ? 2 : 0);
    for (std::size_t g = 0; g < out.picks().size(); ++g) {
      fill_point(out.picks()[g], line.picks[g], true);
      fill_point(out.drops()[g], line.drops[g], true);
    }
  }
  endpoints_->fold_lines->write(fm);
}

}  // namespace nuno::services
