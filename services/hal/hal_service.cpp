#include "hal_service.hpp"

#include "loop_timing.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <pthread.h>
#include <sched.h>

#include "builtin_interfaces/msg/TimePubSubTypes.h"
#include "geometry_msgs/msg/PoseStampedPubSubTypes.h"
#include "nuno_msgs/msg/ClothStatePubSubTypes.h"
#include "nuno_msgs/msg/GripperCommandPubSubTypes.h"
#include "nuno_msgs/msg/GripperStatePubSubTypes.h"
#include "nuno_msgs/msg/HalCommandPubSubTypes.h"
#include "std_msgs/msg/BoolPubSubTypes.h"
#include "nuno_msgs/msg/HalStatePubSubTypes.h"
#include "nuno_msgs/msg/SimControlPubSubTypes.h"
#include "nuno_msgs/msg/TrajectoryStatusPubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"
#include "sensor_msgs/msg/CameraInfoPubSubTypes.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "std_msgs/msg/StringPubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

#include <urdf_model/model.h>

#include "nuno/common/logging.hpp"
#include "nuno/common/paths.hpp"
#include "nuno/common/time.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/common/trajectory_request.hpp"
#include "nuno/hal/simulation_control.hpp"
#include "nuno/hal/text.hpp"
#include "nuno/learner/files.hpp"

namespace nuno::services {

namespace topics = common::topics;
using common::Reader;
using common::Writer;
using Clock = std::chrono::steady_clock;
namespace TS = nuno_msgs::msg::TrajectoryStatus_Constants;

HalSettings parse_hal_settings(common::ConfigFile& file, const std::vector<std::string>& known_drivers) {
  auto& section = file.section("hal");
  HalSettings s;
  s.robot = section.take_name("robot", s.robot);
  s.driver = section.take_string("driver", s.driver);
  s.urdf = section.take_string("urdf", "urdf/nextage.urdf");
  if (s.urdf.is_relative()) s.urdf = common::deploy_path(s.urdf.string());
  s.domain_id = static_cast<std::uint32_t>(section.take_int("domain_id", s.domain_id, 0, 232));
  s.joint_states_rate_hz = section.take_double("joint_states_rate_hz", s.joint_states_rate_hz, 1, 1000);
  s.camera_rate_hz = section.take_double("camera_rate_hz", s.camera_rate_hz, 0, 60);
  s.gripper_state_rate_hz = section.take_double("gripper_state_rate_hz", s.gripper_state_rate_hz, 1, 100);
  s.activate_at_start = section.take_bool("activate_at_start", s.activate_at_start);
  s.realtime_priority = static_cast<int>(section.take_int("realtime_priority", s.realtime_priority, 0, 99));
  s.sim_state_rate_hz = section.take_double("sim_state_rate_hz", s.sim_state_rate_hz, 0, 100);
  section.finish();
  std::vector<std::string> sections{"hal", s.driver};
  sections.insert(sections.end(), known_drivers.begin(), known_drivers.end());
  file.check_sections(sections);
  return s;
}

// ---------------------------------------------------------------------------------------

struct HalService::GroupChannel {
  const hal::JointGroup* group = nullptr;
  std::unique_ptr<Writer<nuno_msgs::msg::TrajectoryStatus, nuno_msgs::msg::TrajectoryStatusPubSubType>> status;
  std::unique_ptr<Reader<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType>>
      trajectories;
  std::mutex mutex;  // guards the fields below and `status`
  std::map<std::uint64_t, builtin_interfaces::msg::Time> stamps;  // trajectory id -> its header stamp
  std::uint64_t current_id = 0;
  common::Sender current_sender;  // the writer of the current trajectory
  hal::TrajectoryPhase last_phase = hal::TrajectoryPhase::Idle;
  Clock::time_point last_progress_report{};
  nuno_msgs::msg::TrajectoryStatus msg;
};

struct HalService::HandChannel {
  const hal::Gripper* gripper = nullptr;
  std::unique_ptr<Writer<nuno_msgs::msg::GripperState, nuno_msgs::msg::GripperStatePubSubType>> state;
  std::unique_ptr<Reader<nuno_msgs::msg::GripperCommand, nuno_msgs::msg::GripperCommandPubSubType>> commands;
  std::mutex mutex;
  nuno_msgs::msg::GripperState msg;
  hal::GripperPhase last_phase = hal::GripperPhase::Open;
  Clock::time_point last_report{};
};

struct HalService::CameraChannel {
  const hal::CameraSpec* camera = nullptr;
  std::unique_ptr<Writer<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>> image;
  std::unique_ptr<Writer<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType>> info;
  std::unique_ptr<Writer<geometry_msgs::msg::PoseStamped, geometry_msgs::msg::PoseStampedPubSubType>> pose;
  hal::CameraImage frame;
  sensor_msgs::msg::Image msg;
  geometry_msgs::msg::PoseStamped pose_msg;
};

struct HalService::Writers {
  std::unique_ptr<Writer<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>> joint_states;
  std::unique_ptr<Writer<std_msgs::msg::String, std_msgs::msg::StringPubSubType>> robot_description;
  std::unique_ptr<Writer<rosgraph_msgs::msg::Clock, rosgraph_msgs::msg::ClockPubSubType>> clock;
  std::unique_ptr<Writer<nuno_msgs::msg::HalState, nuno_msgs::msg::HalStatePubSubType>> hal_state;
  std::mutex hal_state_mutex;
  std::unique_ptr<Writer<nuno_msgs::msg::ClothState, nuno_msgs::msg::ClothStatePubSubType>> cloth_state;  // sim only
};

struct HalService::Readers {
  std::unique_ptr<Reader<nuno_msgs::msg::HalCommand, nuno_msgs::msg::HalCommandPubSubType>> hal_command;
  std::unique_ptr<Reader<std_msgs::msg::Bool, std_msgs::msg::BoolPubSubType>> emergency_stop;
  std::unique_ptr<Reader<nuno_msgs::msg::SimControl, nuno_msgs::msg::SimControlPubSubType>> sim_control;
};

// ---------------------------------------------------------------------------------------

class HalService::ParticipantWatch : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  explicit ParticipantWatch(HalService& hal) : hal_(hal) {}
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    // DROPPED: the lease ran out; REMOVED: it left cleanly, and what it sent may run to its end.
    if (info.status == eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT)
      hal_.on_participant_dropped(info.info.m_guid.guidPrefix);
  }

 private:
  HalService& hal_;
};

HalService::HalService(const HalSettings& settings, std::unique_ptr<hal::Driver> driver)
    : settings_(settings), driver_(std::move(driver)) {
  auto log = common::logger("svc.hal");
  const auto& model = driver_->model();
  participant_watch_ = std::make_unique<ParticipantWatch>(*this);
  node_ = std::make_unique<common::DdsNode>("nuno-hal", common::effective_domain_id(settings_.domain_id),
                                            common::default_qos_profiles_path(), participant_watch_.get());
  const std::string& robot = settings_.robot;

  writers_ = std::make_unique<Writers>();
  writers_->joint_states = std::make_unique<decltype(writers_->joint_states)::element_type>(
      *node_, topics::joint_states(robot), topics::kSensorData);
  writers_->robot_description = std::make_unique<decltype(writers_->robot_description)::element_type>(
      *node_, topics::robot_description(robot), topics::kLatched);
  writers_->hal_state = std::make_unique<decltype(writers_->hal_state)::element_type>(
      *node_, topics::hal_state(robot), topics::kLatched);
  if (dynamic_cast<hal::SimulationControl*>(driver_.get())) {
    writers_->clock = std::make_unique<decltype(writers_->clock)::element_type>(*node_, topics::clock(),
                                                                               topics::kSensorData);
    if (settings_.sim_state_rate_hz > 0)
      writers_->cloth_state = std::make_unique<decltype(writers_->cloth_state)::element_type>(
          *node_, topics::sim_cloth_state(robot), topics::kLatest);
  }

  for (const auto& group : model.groups()) {
    auto channel = std::make_unique<GroupChannel>();
    channel->group = &group;
    channel->status = std::make_unique<decltype(channel->status)::element_type>(
        *node_, topics::trajectory_status(robot, group.name), topics::kCommand);
    channel->msg.group(group.name);
    groups_.push_back(std::move(channel));
  }
  for (const auto& gripper : model.grippers()) {
    auto channel = std::make_unique<HandChannel>();
    channel->gripper = &gripper;
    channel->state = std::make_unique<decltype(channel->state)::element_type>(
        *node_, topics::gripper_state(robot, gripper.hand), topics::kCommand);
    channel->msg.hand(gripper.hand);
    hands_.push_back(std::move(channel));
  }
  if (settings_.camera_rate_hz > 0) {
    for (const auto& camera : model.cameras()) {
      auto channel = std::make_unique<CameraChannel>();
      channel->camera = &camera;
      channel->image = std::make_unique<decltype(channel->image)::element_type>(
          *node_, topics::image_raw(robot, camera.name), topics::kSensorData);
      channel->info = std::make_unique<decltype(channel->info)::element_type>(
          *node_, topics::camera_info(robot, camera.name), topics::kLatched);
      channel->pose = std::make_unique<decltype(channel->pose)::element_type>(
          *node_, topics::camera_pose(robot, camera.name), topics::kSensorData);
      cameras_.push_back(std::move(channel));
    }
  }

  // An emergency stop engaged before a restart is still engaged: the process that sent it
  // may be gone, and with it the latched sample.
  if (const char* dirs = std::getenv("STATE_DIRECTORY"); dirs && *dirs) {
    const std::string first(dirs, std::strcspn(dirs, ":"));  // systemd lists one per StateDirectory=
    emergency_stop_file_ = std::filesystem::path(first) / "emergency_stop";
    if (std::filesystem::exists(emergency_stop_file_)) {
      emergency_stop_ = true;
      log->warn("EMERGENCY STOP still engaged from before this start ({}): the driver stays inactive and commands "
                "are refused until it is released (nuno robot estop --release) and the driver activated",
                emergency_stop_file_.string());
    }
  }

  // Bring the driver up before accepting commands, as ros2_control does at start.
  if (auto status = driver_->configure(); !status.ok)
    throw std::runtime_error("driver '" + driver_->name() + "' failed to configure: " + status.reason);
  if (settings_.activate_at_start && !emergency_stop_) {
    if (auto status = driver_->activate(); !status.ok)
      throw std::runtime_error("driver '" + driver_->name() + "' failed to activate: " + status.reason);
  }

  std_msgs::msg::String description;
  description.data(model.urdf_xml());
  writers_->robot_description->write(description);
  for (auto& channel : cameras_) {
    hal::CameraIntrinsics k;
    driver_->camera_intrinsics(channel->camera->name, k);
    sensor_msgs::msg::CameraInfo info;
    info.header().stamp(common::to_time_msg(driver_->now_s()));
    info.header().frame_id(k.optical_frame);
    info.width(static_cast<std::uint32_t>(k.width_px));
    info.height(static_cast<std::uint32_t>(k.height_px));
    info.distortion_model("plumb_bob");
    info.d({0, 0, 0, 0, 0});
    info.k({k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1});
    info.r({1, 0, 0, 0, 1, 0, 0, 0, 1});
    info.p({k.fx_px, 0, k.cx_px, 0, 0, k.fy_px, k.cy_px, 0, 0, 0, 1, 0});
    channel->info->write(info);
  }

  // Readers last: their callbacks may fire at once and use everything above.
  for (auto& channel : groups_) {
    GroupChannel* g = channel.get();
    g->trajectories = std::make_unique<decltype(g->trajectories)::element_type>(
        *node_, topics::joint_trajectory(robot, g->group->name), topics::kCommand,
        [this, g](const trajectory_msgs::msg::JointTrajectory& msg) { on_trajectory(*g, msg, g->trajectories->sender()); });
  }
  for (auto& channel : hands_) {
    HandChannel* h = channel.get();
    h->commands = std::make_unique<decltype(h->commands)::element_type>(
        *node_, topics::gripper_command(robot, h->gripper->hand), topics::kCommand,
        [this, h](const nuno_msgs::msg::GripperCommand& msg) { on_gripper_command(*h, msg); });
  }
  readers_ = std::make_unique<Readers>();
  readers_->hal_command = std::make_unique<decltype(readers_->hal_command)::element_type>(
      *node_, topics::hal_command(robot), topics::kCommand,
      [this](const nuno_msgs::msg::HalCommand& msg) { on_hal_command(msg); });
  // Latched: a HAL that starts while a stop is engaged (and its writer alive) stops at once.
  readers_->emergency_stop = std::make_unique<decltype(readers_->emergency_stop)::element_type>(
      *node_, topics::emergency_stop(robot), topics::kLatched,
      [this](const std_msgs::msg::Bool& msg) { on_emergency_stop(msg.data()); });
  if (dynamic_cast<hal::SimulationControl*>(driver_.get()))
    readers_->sim_control = std::make_unique<decltype(readers_->sim_control)::element_type>(
        *node_, topics::sim_control(robot), topics::kCommand,
        [this](const nuno_msgs::msg::SimControl& msg) { on_sim_control(msg); });

  publish_hal_state();
  log->info("serving driver '{}' ({}) for robot '{}' on DDS domain {}: {} joints, {} groups, {} hands, {} cameras",
            driver_->name(), hal::to_string(driver_->state()), robot, node_->domain_id(), model.joints().size(),
            groups_.size(), hands_.size(), cameras_.size());
}

HalService::~HalService() { stop(); }

void HalService::run() {
  if (running_.exchange(true)) return;
  const auto allow = [](LoopBeat& loop, double rate_hz) {
    loop.allowed = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(std::max(5.0, 10.0 / rate_hz)));
    loop.beat();  // from the start: a loop that never turns is caught too
  };
  allow(joint_states_beat_, settings_.joint_states_rate_hz);
  threads_.emplace_back([this] { joint_states_loop(); });
  allow(status_beat_, 100);  // its 10 ms tick
  threads_.emplace_back([this] { status_loop(); });
  if (!cameras_.empty()) {
    allow(camera_beat_, settings_.camera_rate_hz);
    threads_.emplace_back([this] { camera_loop(); });
  }
  if (writers_->cloth_state) {
    allow(sim_state_beat_, settings_.sim_state_rate_hz);
    threads_.emplace_back([this] { sim_state_loop(); });
  }
  if (dynamic_cast<hal::SimulationControl*>(driver_.get())) threads_.emplace_back([this] { scene_reset_loop(); });
}

void HalService::stop() {
  const bool was_running = running_.exchange(false);
  {
    std::lock_guard lock(scene_mutex_);  // the scene thread sees running_ false when it wakes
    scene_wake_.notify_all();
  }
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
  // Readers first, so that no callback runs while the rest is torn down.
  for (auto& g : groups_) g->trajectories.reset();
  for (auto& h : hands_) h->commands.reset();
  readers_.reset();
  if (driver_ && driver_->state() != hal::LifecycleState::Finalized) {
    driver_->shutdown();
    if (was_running) common::logger("svc.hal")->info("driver '{}' shut down", driver_->name());
  }
}

// --- publishing loops ----------------------------------------------------------------

std::string HalService::health_problem() const {
  if (!running_) return "";
  for (const LoopBeat* loop : {&joint_states_beat_, &status_beat_, &camera_beat_, &sim_state_beat_})
    if (std::string overdue = loop->heartbeat.overdue(); !overdue.empty())
      return overdue + ": a driver call that does not return?";
  return "";
}

void HalService::joint_states_loop() {
  // As ros2_control's controller manager: a SCHED_FIFO thread keeps the period steady while
  // the simulation and the renderer share the cores. Needs root or an rtprio limit.
  if (settings_.realtime_priority > 0) {
    sched_param param{};
    param.sched_priority = settings_.realtime_priority;
    if (const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); error != 0)
      common::logger("svc.hal")->warn("joint_states thread stays at normal priority: SCHED_FIFO {} refused ({}; fix: "
                                      "run as root, raise `ulimit -r`, or set realtime_priority = 0)",
                                      settings_.realtime_priority, std::strerror(error));
  }
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / settings_.joint_states_rate_hz));
  const auto& joints = driver_->model().joints();
  sensor_msgs::msg::JointState msg;
  for (const auto& joint : joints) msg.name().push_back(joint.name);
  hal::JointStateSample sample;
  rosgraph_msgs::msg::Clock clock;
  const double period_s = 1.0 / settings_.joint_states_rate_hz;
  LoopTiming timing(period_s);
  // With a driver that says when it has a new state, publish each state as soon as it exists,
  // one per period of robot time: a command's effect goes out within one physics step. Other
  // drivers are sampled on this thread's own timer.
  const bool follow_driver = driver_->notifies_new_states();
  double last_stamp_s = -1e300;
  auto next = Clock::now();
  while (running_) {
    joint_states_beat_.beat();
    if (follow_driver) {
      // Half a physics step of slack: a state due at the period boundary counts as due.
      if (!driver_->wait_for_state_after(last_stamp_s + period_s * 0.999, 2 * period_s)) {
        if (Clock::now() - next < 2 * period) continue;  // no new state yet: keep waiting
      }
      const auto now = Clock::now();
      timing.add_lateness(std::max(0.0, std::chrono::duration<double>(now - next).count()));
      next = now + period;
    } else {
      next += period;
      std::this_thread::sleep_until(next);
      timing.add_lateness(std::chrono::duration<double>(Clock::now() - next).count());
      if (Clock::now() - next > 10 * period) next = Clock::now();  // fell far behind: do not burst
    }
    if (!driver_->read_joint_states(sample).ok) continue;
    last_stamp_s = sample.stamp_s;
    msg.header().stamp(common::to_time_msg(sample.stamp_s));
    msg.position() = sample.position_rad;  // same size every cycle: no allocation after the first
    msg.velocity() = sample.velocity_rad_s;
    msg.effort() = sample.effort_nm;
    writers_->joint_states->write(msg);
    if (writers_->clock) {
      clock.clock(msg.header().stamp());
      writers_->clock->write(clock);
    }
  }
  common::logger("svc.hal")->info("joint_states loop: {}", timing.summary());
}

bool HalService::sleep_while_running_until(Clock::time_point until) const {
  // In slices, so that stop() is never kept waiting for a slow rate's whole period.
  constexpr auto kSlice = std::chrono::milliseconds(50);
  while (running_) {
    const auto now = Clock::now();
    if (now >= until) return true;
    std::this_thread::sleep_until(std::min(until, now + kSlice));
  }
  return false;
}

void HalService::camera_loop() {
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / settings_.camera_rate_hz));
  auto next = Clock::now();
  while (running_) {
    camera_beat_.beat();
    next += period;
    if (!sleep_while_running_until(next)) break;
    if (Clock::now() - next > 3 * period) next = Clock::now();
    for (auto& channel : cameras_) {
      if (!driver_->capture_image(channel->camera->name, channel->frame).ok) continue;
      auto& msg = channel->msg;
      msg.header().stamp(common::to_time_msg(channel->frame.stamp_s));
      msg.header().frame_id(channel->camera->optical_frame);
      msg.width(static_cast<std::uint32_t>(channel->frame.width_px));
      msg.height(static_cast<std::uint32_t>(channel->frame.height_px));
      msg.encoding("rgb8");
      msg.is_bigendian(0);
      msg.step(static_cast<std::uint32_t>(3 * channel->frame.width_px));
      msg.data() = channel->frame.rgb;
      channel->image->write(msg);
      // The optical frame's pose at acquisition, in the URDF root frame, so that a reader can
      // map pixels to table coordinates without computing the robot's kinematics itself.
      auto& pose = channel->pose_msg;
      const Eigen::Isometry3d& world_from_optical = channel->frame.world_from_optical;
      const Eigen::Quaterniond q(world_from_optical.rotation());
      pose.header().stamp(msg.header().stamp());
      pose.header().frame_id(driver_->model().urdf().getRoot()->name);
      pose.pose().position().x(world_from_optical.translation().x());
      pose.pose().position().y(world_from_optical.translation().y());
      pose.pose().position().z(world_from_optical.translation().z());
      pose.pose().orientation().x(q.x());
      pose.pose().orientation().y(q.y());
      pose.pose().orientation().z(q.z());
      pose.pose().orientation().w(q.w());
      channel->pose->write(pose);
    }
  }
}

void HalService::status_loop() {
  using namespace std::chrono_literals;
  const auto gripper_period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / settings_.gripper_state_rate_hz));
  auto last_hal_state = Clock::now();
  std::string last_fault;
  auto last_lifecycle = driver_->state();
  while (running_) {
    status_beat_.beat();
    std::this_thread::sleep_for(10ms);
    // A driver's own fault (lost link, servos off) changes its state without a command:
    // said at once on hal/state and in the log, not at the next 1 Hz report.
    if (std::string fault = driver_->fault(); fault != last_fault || driver_->state() != last_lifecycle) {
      if (fault != last_fault) {
        if (fault.empty()) {
          common::logger("svc.hal")->info("driver '{}': fault cleared (activate to command: nuno robot activate)",
                                          driver_->name());
        } else {
          common::logger("svc.hal")->error("driver '{}' is {}: {}", driver_->name(),
                                           hal::to_string(driver_->state()), fault);
        }
      }
      last_fault = std::move(fault);
      last_lifecycle = driver_->state();
      publish_hal_state();
    }
    if (reset_requested_.exchange(false)) {
      if (const auto status = dynamic_cast<hal::SimulationControl&>(*driver_).reset_robot(); !status.ok)
        common::logger("svc.hal")->warn("sim reset failed: {}", status.reason);
    }
    const auto now = Clock::now();
    for (auto& channel : groups_) {
      auto& g = *channel;
      const auto progress = driver_->trajectory_progress(g.group->name);
      std::lock_guard lock(g.mutex);
      if (progress.trajectory_id == 0 || progress.trajectory_id != g.current_id) continue;
      const auto it = g.stamps.find(progress.trajectory_id);
      if (it == g.stamps.end()) continue;
      const bool changed = progress.phase != g.last_phase;
      const bool report_progress =
          progress.phase == hal::TrajectoryPhase::Executing && now - g.last_progress_report > 100ms;
      if (!changed && !report_progress) continue;
      g.last_phase = progress.phase;
      g.last_progress_report = now;
      std::uint8_t status = TS::EXECUTING;
      switch (progress.phase) {
        case hal::TrajectoryPhase::Idle: continue;
        case hal::TrajectoryPhase::Executing: status = TS::EXECUTING; break;
        case hal::TrajectoryPhase::Succeeded: status = TS::SUCCEEDED; break;
        case hal::TrajectoryPhase::Aborted: status = TS::ABORTED; break;
        case hal::TrajectoryPhase::Preempted: status = TS::PREEMPTED; break;
      }
      publish_trajectory_status(g, it->second, status, progress.reason, progress.progress);
      if (progress.phase != hal::TrajectoryPhase::Executing) g.stamps.erase(g.stamps.begin(), std::next(it));
    }
    for (auto& channel : hands_) {
      hal::GripperStateSample sample;
      if (!driver_->read_gripper(channel->gripper->hand, sample).ok) continue;
      std::lock_guard lock(channel->mutex);
      if (sample.phase != channel->last_phase || now - channel->last_report > gripper_period) {
        channel->last_phase = sample.phase;
        channel->last_report = now;
        publish_gripper_state(*channel);
      }
    }
    if (now - last_hal_state > 1s) {
      last_hal_state = now;
      // Measured here only, once a second: the simulation reports the factor since it was last asked.
      if (auto* sim = dynamic_cast<hal::SimulationControl*>(driver_.get())) real_time_factor_ = sim->real_time_factor();
      publish_hal_state();
    }
  }
}

void HalService::scene_reset_loop() {
  // Its own thread: a crumple takes about a second per action, and the status loop must go
  // on reporting trajectories and grippers meanwhile.
  auto log = common::logger("svc.hal");
  auto& sim = dynamic_cast<hal::SimulationControl&>(*driver_);
  std::unique_lock lock(scene_mutex_);
  while (true) {
    scene_wake_.wait(lock, [this] { return !running_ || scene_requested_; });
    if (!running_) return;
    const hal::SceneReset reset = *scene_requested_;
    scene_requested_.reset();
    lock.unlock();
    const auto start = Clock::now();
    const hal::Status status = sim.reset_scene(reset);
    const double took_ms = 1e3 * std::chrono::duration<double>(Clock::now() - start).count();
    lock.lock();
    if (!status.ok) {
      refuse_scene_reset_locked("sim scene reset to " + std::string(hal::to_string(reset.kind)) +
                                " failed: " + status.reason);
      continue;
    }
    scene_name_ = hal::to_string(reset.kind);
    scene_resets_.fetch_add(1);  // after the cloth changed: a state carrying the new count shows the new scene
    log->info("sim scene reset to {} (seed {}, count {}) in {:.0f} ms", scene_name_, reset.seed, reset.count, took_ms);
  }
}

void HalService::refuse_scene_reset_locked(const std::string& reason) {
  common::Rejections::of_process().reject(topics::sim_control(settings_.robot), reason);
  scene_reset_error_ = reason;
  scene_reset_failures_.fetch_add(1);
}

void HalService::sim_state_loop() {
  auto& sim = dynamic_cast<hal::SimulationControl&>(*driver_);
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / settings_.sim_state_rate_hz));
  const std::string frame = driver_->model().urdf().getRoot()->name;
  hal::ClothStateSample sample;
  nuno_msgs::msg::ClothState msg;
  auto next = Clock::now();
  while (running_) {
    sim_state_beat_.beat();
    next += period;
    if (!sleep_while_running_until(next)) break;
    if (Clock::now() - next > 3 * period) next = Clock::now();
    const std::uint32_t resets = scene_resets_.load();  // before the sample, so the sample is at least that new
    if (!sim.read_cloth_state(sample)) continue;
    msg.header().stamp(common::to_time_msg(sample.stamp_s));
    msg.header().frame_id(frame);
    {
      std::lock_guard lock(scene_mutex_);
      msg.scene(scene_name_);
      msg.scene_reset_error(scene_reset_error_);
    }
    msg.scene_resets(resets);
    msg.scene_reset_failures(scene_reset_failures_.load());
    msg.red_share_of_cloth(static_cast<float>(sample.red_share_of_cloth));
    msg.red_share_of_image(static_cast<float>(sample.red_share_of_image));
    msg.front_up_share(static_cast<float>(sample.front_up_share));
    msg.covered_area_m2(static_cast<float>(sample.covered_area_m2));
    msg.max_speed_mps(static_cast<float>(sample.max_speed_mps));
    msg.settled(sample.settled);
    msg.grasped(sample.grasped);
    msg.grasped_by(sample.grasped_by);
    msg.fallen_cloth_put_back(sample.fallen_cloth_put_back);
    msg.particles_per_side(static_cast<std::uint32_t>(sample.particles_per_side));
    msg.particle_count(static_cast<std::uint32_t>(sample.positions_m.size() / 3));
    auto& positions = msg.positions_m();
    positions.resize(sample.positions_m.size());  // same size every cycle of a scene: no allocation after the first
    for (std::size_t k = 0; k < positions.size(); ++k) positions[k] = static_cast<float>(sample.positions_m[k]);
    msg.fold_names(sample.fold_names);
    auto& distances = msg.fold_distances_m();
    distances.resize(sample.fold_distances_m.size());
    for (std::size_t k = 0; k < distances.size(); ++k) distances[k] = static_cast<float>(sample.fold_distances_m[k]);
    msg.goal_silhouette_iou(static_cast<float>(sample.goal_silhouette_iou));
    msg.folded(sample.folded);
    writers_->cloth_state->write(msg);
  }
}

// --- commands ------------------------------------------------------------------------

void HalService::publish_trajectory_status(GroupChannel& g, const builtin_interfaces::msg::Time& stamp,
                                           std::uint8_t status, const std::string& reason, double progress) {
  g.msg.header().stamp(common::to_time_msg(driver_->now_s()));
  g.msg.trajectory_stamp(stamp);
  g.msg.status(status);
  g.msg.reason(reason);
  g.msg.progress(progress);
  g.status->write(g.msg);
}

void HalService::on_trajectory(GroupChannel& g, const trajectory_msgs::msg::JointTrajectory& msg,
                               const common::Sender& sender) {
  const hal::TrajectoryRequest request = common::to_trajectory_request(msg);
  const std::uint64_t id = next_trajectory_id_.fetch_add(1);
  std::lock_guard lock(g.mutex);
  const std::uint64_t previous_id = g.current_id;
  // A trajectory keeps its stamp until its final status is out: then it is still running
  // (or about to), even if the status loop has not yet seen it execute.
  const bool previous_running = previous_id != 0 && g.stamps.contains(previous_id);
  const auto status = driver_->execute_trajectory(g.group->name, request, id);
  if (!status.ok) {
    publish_trajectory_status(g, msg.header().stamp(), TS::REJECTED, status.reason, 0);
    common::Rejections::of_process().reject(topics::joint_trajectory(settings_.robot, g.group->name), status.reason);
    return;
  }
  if (previous_running) {
    if (auto it = g.stamps.find(previous_id); it != g.stamps.end())
      publish_trajectory_status(g, it->second, TS::PREEMPTED, "replaced by a newer trajectory", 0);
  }
  g.stamps.clear();
  g.stamps[id] = msg.header().stamp();
  g.current_id = id;
  g.current_sender = sender;
  g.last_phase = hal::TrajectoryPhase::Idle;
  publish_trajectory_status(g, msg.header().stamp(), TS::ACCEPTED, "", 0);
}

void HalService::on_participant_dropped(const eprosima::fastrtps::rtps::GuidPrefix_t& participant) {
  if (!running_.load()) return;  // groups_ is complete once run() started
  for (auto& channel : groups_) {
    GroupChannel& g = *channel;
    std::lock_guard lock(g.mutex);
    if (g.current_id == 0 || !g.stamps.contains(g.current_id) || !(common::participant_of(g.current_sender) == participant))
      continue;
    const std::string reason = "the client that sent it on " + topics::joint_trajectory(settings_.robot, g.group->name) +
                               " vanished (its DDS participant's lease ran out: the process died or lost the "
                               "network): holding position";
    const auto status = driver_->stop_trajectory(g.group->name, reason);
    common::logger("svc.hal")->warn("{}: stopped the running trajectory: {}{}", g.group->name, reason,
                                    status.ok ? "" : " (the driver refused: " + status.reason + ")");
  }
}


void HalService::publish_gripper_state(HandChannel& h) {
  hal::GripperStateSample sample;
  if (!driver_->read_gripper(h.gripper->hand, sample).ok) return;
  namespace GS = nuno_msgs::msg::GripperState_Constants;
  std::uint8_t state = GS::OPEN;
  switch (sample.phase) {
    case hal::GripperPhase::Open: state = GS::OPEN; break;
    case hal::GripperPhase::Closed: state = GS::CLOSED; break;
    case hal::GripperPhase::Opening: state = GS::OPENING; break;
    case hal::GripperPhase::Closing: state = GS::CLOSING; break;
  }
  h.msg.header().stamp(common::to_time_msg(sample.stamp_s));
  h.msg.state(state);
  h.msg.width_m(sample.width_m);
  h.state->write(h.msg);
}

void HalService::on_gripper_command(HandChannel& h, const nuno_msgs::msg::GripperCommand& msg) {
  namespace GC = nuno_msgs::msg::GripperCommand_Constants;
  std::lock_guard lock(h.mutex);
  hal::Status status;
  if (msg.action() != GC::OPEN && msg.action() != GC::CLOSE) {
    status = hal::Status::failure(h.gripper->hand + ": unknown gripper action " + std::to_string(msg.action()) +
                                  " (fix: OPEN = 0 or CLOSE = 1)");
  } else {
    status = driver_->command_gripper(
        h.gripper->hand, msg.action() == GC::CLOSE ? hal::GripperAction::Close : hal::GripperAction::Open);
  }
  if (status.ok) {
    h.msg.command_stamp(msg.header().stamp());
  } else {
    h.msg.rejected_commands(h.msg.rejected_commands() + 1);
    h.msg.last_rejection(status.reason);
    common::Rejections::of_process().reject(topics::gripper_command(settings_.robot, h.gripper->hand), status.reason);
  }
  publish_gripper_state(h);
}

void HalService::on_hal_command(const nuno_msgs::msg::HalCommand& msg) {
  namespace HC = nuno_msgs::msg::HalCommand_Constants;
  auto log = common::logger("svc.hal");
  std::lock_guard lifecycle(lifecycle_mutex_);
  hal::Status status;
  if (msg.command() == HC::ACTIVATE && emergency_stop_.load()) {
    status = hal::Status::failure("the emergency stop on " + topics::emergency_stop(settings_.robot) +
                                  " is engaged (fix: release it, nuno robot estop --release, then activate)");
  } else if (msg.command() == HC::ACTIVATE) {
    status = driver_->activate();
  } else if (msg.command() == HC::DEACTIVATE) {
    status = driver_->deactivate();
  } else {
    status = hal::Status::failure("unknown HalCommand " + std::to_string(msg.command()));
  }
  if (status.ok)
    log->info("driver '{}' is now {}", driver_->name(), hal::to_string(driver_->state()));
  else
    common::Rejections::of_process().reject(topics::hal_command(settings_.robot), "lifecycle command refused: " + status.reason);
  publish_hal_state();
}

void HalService::on_emergency_stop(bool engaged) {
  auto log = common::logger("svc.hal");
  std::lock_guard lifecycle(lifecycle_mutex_);
  const bool was = emergency_stop_.exchange(engaged);
  remember_emergency_stop(engaged);
  if (engaged) {
    // Deactivating aborts every trajectory and holds every group where it is, at once.
    if (driver_->state() == hal::LifecycleState::Active) {
      const auto status = driver_->deactivate();
      if (!status.ok) log->error("EMERGENCY STOP: deactivating the driver failed: {}", status.reason);
    }
    if (!was) log->warn("EMERGENCY STOP engaged on {}: every group holds, commands are refused until it is "
                        "released and the driver activated again", topics::emergency_stop(settings_.robot));
  } else if (was) {
    log->warn("emergency stop released; the driver stays {} until activated (nuno robot activate)",
              hal::to_string(driver_->state()));
  }
  publish_hal_state();
}

void HalService::remember_emergency_stop(bool engaged) {
  if (emergency_stop_file_.empty()) return;
  std::string problem;
  if (engaged) {
    std::error_code error;
    if (std::filesystem::exists(emergency_stop_file_, error)) return;
    try {
      learner::write_file_whole(emergency_stop_file_, "engaged on " + topics::emergency_stop(settings_.robot) + "\n");
    } catch (const std::exception& e) {
      // A restart reads only that the file exists: an empty one, which needs no free blocks, latches too.
      std::ofstream{emergency_stop_file_};
      if (!std::filesystem::exists(emergency_stop_file_, error)) problem = e.what();
    }
  } else {
    std::error_code error;
    std::filesystem::remove(emergency_stop_file_, error);
    if (error) problem = "cannot remove " + emergency_stop_file_.string() + ": " + error.message();
  }
  if (!problem.empty())
    common::logger("svc.hal")->error("{} (a restart will not know of the emergency stop; fix: the unit's "
                                     "StateDirectory= must be writable)", problem);
}

void HalService::on_sim_control(const nuno_msgs::msg::SimControl& msg) {
  namespace SC = nuno_msgs::msg::SimControl_Constants;
  auto* sim = dynamic_cast<hal::SimulationControl*>(driver_.get());
  if (!sim) return;
  if (msg.command() == SC::RESET_ROBOT) {
    if (driver_->state() != hal::LifecycleState::Active) {
      common::Rejections::of_process().reject(topics::sim_control(settings_.robot),
                                              "sim robot reset refused: the driver is " +
                                                  std::string(hal::to_string(driver_->state())) + "; activate it first");
      return;
    }
    reset_requested_ = true;  // done by the status loop: a reset waits for the physics thread
  } else if (msg.command() == SC::RESET_SCENE) {
    // Every refusal is published (ClothState.scene_reset_error), so the requester learns why.
    std::lock_guard lock(scene_mutex_);
    const auto kind = hal::scene_kind_from_string(msg.scene());
    if (!kind) {
      refuse_scene_reset_locked("sim scene reset refused: unknown scene '" + msg.scene() + "' (fix: one of " +
                                hal::text::join(hal::kSceneNames, [](std::string_view n) { return std::string(n); }) +
                                ")");
      return;
    }
    if (driver_->state() != hal::LifecycleState::Active) {
      refuse_scene_reset_locked("sim scene reset refused: the driver is " +
                                std::string(hal::to_string(driver_->state())) + " (fix: nuno robot activate)");
      return;
    }
    hal::SceneReset reset;
    reset.kind = *kind;
    reset.seed = msg.seed();
    if (*kind == hal::SceneKind::Crumpled) {
      if (msg.count() > static_cast<std::uint32_t>(hal::SceneReset::kMaxCrumpleActions)) {
        refuse_scene_reset_locked("sim scene reset refused: count " + std::to_string(msg.count()) + " is above " +
                                  std::to_string(hal::SceneReset::kMaxCrumpleActions) +
                                  " (fix: ask for fewer pick-and-drops; the paper's reset is 3)");
        return;
      }
      reset.count = static_cast<int>(msg.count());
    } else {
      reset.count = 0;  // flat scenes ignore it
    }
    scene_requested_ = reset;  // a newer request replaces one not yet started
    scene_wake_.notify_one();
  } else {
    common::logger("svc.hal")->warn("unknown SimControl command {}", msg.command());
  }
}

void HalService::publish_hal_state() {
  namespace HS = nuno_msgs::msg::HalState_Constants;
  std::lock_guard lock(writers_->hal_state_mutex);
  nuno_msgs::msg::HalState msg;
  msg.header().stamp(common::to_time_msg(driver_->now_s()));
  msg.driver(driver_->name());
  switch (driver_->state()) {
    case hal::LifecycleState::Unconfigured: msg.lifecycle_state(HS::UNCONFIGURED); break;
    case hal::LifecycleState::Inactive: msg.lifecycle_state(HS::INACTIVE); break;
    case hal::LifecycleState::Active: msg.lifecycle_state(HS::ACTIVE); break;
    case hal::LifecycleState::Finalized: msg.lifecycle_state(HS::FINALIZED); break;
  }
  msg.clock_mode(driver_->clock_mode());
  msg.real_time_factor(real_time_factor_);
  msg.emergency_stop(emergency_stop_.load());
  msg.fault(driver_->fault());
  writers_->hal_state->write(msg);
}

}  // namespace nuno::services
