// The nextage-ros1 driver: HAL semantics on top of RobotLink (the robot's ROS 1 bridge).
//
// Time: the robot's clock, estimated as this machine's wall clock plus the offset of the
// latest joint_states stamp from its arrival, never going backwards. Trajectory progress
// is measured on this machine's clock from the moment a goal was sent.
// Threads: the HAL's (reads and commands), RobotLink's spinner (goal results), and the
// watchdog here, which turns a silent robot, a lost master, an unserved action or servos
// off into a fault, clears it when all is well again, re-registers after a master
// restart, and aborts goals whose result never comes.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <mutex>
#include <thread>

#include "nuno/hal/kinematics.hpp"
#include "nuno/hal/text.hpp"
#include "nuno/hal/timed_gripper.hpp"
#include "nuno/nextage_ros1/driver.hpp"
#include "robot_link.hpp"

namespace nuno::nextage_ros1 {
namespace {

using hal::Status;

std::string seconds_text(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", s);
  return text;
}

class NextageRos1Driver final : public hal::Driver {
 public:
  NextageRos1Driver(std::shared_ptr<const hal::RobotModel> model, Ros1Settings settings)
      : Driver(std::move(model)), settings_(std::move(settings)) {
    const auto& m = this->model();
    groups_.resize(m.groups().size());
    link_settings_.master_uri = settings_.master_uri;
    link_settings_.ros_ip = settings_.ros_ip;
    link_settings_.node_name = settings_.node_name;
    link_settings_.joint_states_topic = settings_.joint_states_topic;
    link_settings_.motor_states_topic = settings_.motor_states_topic;
    for (const auto& g : m.groups()) {
      std::string action = settings_.trajectory_action;
      action.replace(action.find("{group}"), 7, g.name);
      link_settings_.trajectory_actions.push_back(action);
    }
    for (const auto& camera : m.cameras()) {
      std::string topic;
      for (const auto& [name, t] : settings_.image_topics) {
        if (name == camera.name) topic = t;
      }
      link_settings_.image_topics.push_back(topic);
    }
    for (const auto& gripper : m.grippers()) {
      for (const auto& h : settings_.hands) {
        if (h.hand != gripper.hand) continue;
        link_settings_.hand_routes.push_back(h.open);   // route 2 i: open
        link_settings_.hand_routes.push_back(h.close);  // route 2 i + 1: close
      }
    }
  }

  ~NextageRos1Driver() override { shutdown_from_destructor(); }

  std::string name() const override { return "nextage-ros1"; }
  bool notifies_new_states() const override { return true; }

 private:
  struct GroupState {
    std::uint64_t token = 0;  // of the goal in flight (RobotLink's token)
    hal::TrajectoryProgress progress;
    double sent_wall_s = 0;
    double duration_s = 0;
  };

  // --- lifecycle -------------------------------------------------------------------------
  Status do_configure() override {
    try {
      link_ = std::make_unique<RobotLink>(link_settings_, [this](std::size_t a, std::uint64_t token, const GoalOutcome& o) {
        on_goal_done(a, token, o);
      });
    } catch (const std::exception& e) {
      return Status::failure(e.what());
    }
    const double deadline = wall_now_s() + settings_.connect_timeout_s;
    std::string missing;
    while (true) {
      missing = link_problem();
      if (missing.empty() || wall_now_s() > deadline) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (!missing.empty()) {
      link_.reset();
      return Status::failure("the robot is not reachable within " + seconds_text(settings_.connect_timeout_s) +
                             " s (connect_timeout_s): " + missing);
    }
    reset_locked();
    watchdog_stop_ = false;
    watchdog_ = std::thread([this] { watchdog_loop(); });
    return Status::success();
  }

  Status do_activate() override {
    if (std::string problem = link_problem(); !problem.empty()) return Status::failure(problem);
    return Status::success();
  }

  Status do_deactivate() override {
    abort_all("the driver was deactivated during the trajectory");
    return Status::success();
  }

  Status do_cleanup() override {
    stop_link();
    return Status::success();
  }

  void do_shutdown() override { stop_link(); }

  // --- state -----------------------------------------------------------------------------
  double do_now_s() const override {
    std::lock_guard lock(clock_mutex_);
    const double estimate = wall_now_s() + clock_offset_s_;
    last_now_s_ = std::max(last_now_s_, estimate);
    return last_now_s_;
  }

  Status do_read_joint_states(hal::JointStateSample& out) override {
    std::lock_guard lock(read_mutex_);
    if (Status s = fresh_joint_states_locked(); !s.ok) return s;
    const std::size_t n = model().joints().size();
    for (std::size_t i = 0; i < n; ++i) {
      const int k = name_to_message_[i];
      out.position_rad[i] = scratch_.position[k];
      out.velocity_rad_s[i] = k < static_cast<int>(scratch_.velocity.size()) ? scratch_.velocity[k] : 0.0;
      out.effort_nm[i] = k < static_cast<int>(scratch_.effort.size()) ? scratch_.effort[k] : 0.0;
    }
    out.stamp_s = robot_stamp_locked();
    return Status::success();
  }

  Status do_read_gripper(const hal::Gripper& gripper, hal::GripperStateSample& out) override {
    std::lock_guard lock(mutex_);
    out = grippers_[gripper_index(gripper)].sample(do_now_s());
    return Status::success();
  }

  Status do_capture_image(const hal::CameraSpec& camera, hal::CameraImage& out) override {
    const std::size_t c = static_cast<std::size_t>(&camera - model().cameras().data());
    const std::string& topic = link_settings_.image_topics[c];
    if (topic.empty()) return Status::failure(camera.name + ": no image topic is configured (" + camera.name + "_image_topic)");
    // The first image may be on its way: wait a little for it, not for later ones.
    const double deadline = wall_now_s() + 1.0;
    while (!link_->image(c, image_)) {
      if (wall_now_s() > deadline) return Status::failure(camera.name + ": no image on " + topic + " from the robot yet");
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const double age_s = wall_now_s() - image_.received_wall_s;
    if (age_s > settings_.image_timeout_s) {
      return Status::failure(camera.name + ": the latest image on " + topic + " is " + seconds_text(age_s) +
                             " s old (image_timeout_s " + seconds_text(settings_.image_timeout_s) + ")");
    }
    if (image_.width != camera.width_px || image_.height != camera.height_px) {
      return Status::failure(camera.name + ": the robot's " + topic + " is " + std::to_string(image_.width) + "x" +
                             std::to_string(image_.height) + ", the model's camera is " + std::to_string(camera.width_px) +
                             "x" + std::to_string(camera.height_px) +
                             " (fix: set the camera's resolution, or the <camera> width and height in the URDF)");
    }
    const bool bgr = image_.encoding == "bgr8";
    if (!bgr && image_.encoding != "rgb8") {
      return Status::failure(camera.name + ": " + topic + " is " + image_.encoding + "; the driver takes rgb8 or bgr8");
    }
    const std::size_t row = static_cast<std::size_t>(3 * image_.width);
    if (image_.step < row || image_.data.size() < static_cast<std::size_t>(image_.step) * image_.height) {
      return Status::failure(camera.name + ": an image on " + topic + " is shorter than its size says");
    }
    out.width_px = image_.width;
    out.height_px = image_.height;
    out.rgb.resize(row * image_.height);
    for (int y = 0; y < image_.height; ++y) {
      const std::uint8_t* src = image_.data.data() + static_cast<std::size_t>(y) * image_.step;
      std::uint8_t* dst = out.rgb.data() + static_cast<std::size_t>(y) * row;
      if (!bgr) {
        std::copy(src, src + row, dst);
      } else {
        for (std::size_t x = 0; x < row; x += 3) {
          dst[x] = src[x + 2];
          dst[x + 1] = src[x + 1];
          dst[x + 2] = src[x];
        }
      }
    }
    out.stamp_s = image_.stamp_s;
    {
      std::lock_guard lock(read_mutex_);
      if (Status s = fresh_joint_states_locked(); !s.ok) return s;
      for (std::size_t i = 0; i < positions_.size(); ++i) positions_[i] = scratch_.position[name_to_message_[i]];
      out.world_from_optical = hal::link_pose(model(), camera.optical_frame, positions_);
    }
    return Status::success();
  }

  hal::TrajectoryProgress do_trajectory_progress(const hal::JointGroup& group) const override {
    std::lock_guard lock(mutex_);
    const GroupState& g = groups_[group_index(group)];
    hal::TrajectoryProgress p = g.progress;
    if (p.phase == hal::TrajectoryPhase::Executing && g.duration_s > 0) {
      p.progress = std::clamp((wall_now_s() - g.sent_wall_s) / g.duration_s, 0.0, 1.0);
    }
    return p;
  }

  bool do_wait_for_state_after(double stamp_s, double timeout_s) override {
    const double deadline = wall_now_s() + timeout_s;
    while (true) {
      double received = 0, stamp = 0;
      {
        std::lock_guard lock(read_mutex_);
        if (link_ && link_->joint_states(scratch_)) {
          received = scratch_.received_wall_s;
          stamp = robot_stamp_of(scratch_);
        }
      }
      if (stamp > stamp_s) return true;
      const double left = deadline - wall_now_s();
      if (left <= 0 || !link_) return false;
      link_->wait_for_joint_states_after(received, left);
    }
  }

  // --- commands --------------------------------------------------------------------------
  Status do_execute_trajectory(const hal::Trajectory& trajectory, std::uint64_t trajectory_id) override {
    const hal::JointGroup& group = *model().group(trajectory.group);
    const std::size_t a = group_index(group);
    {
      std::lock_guard lock(read_mutex_);
      if (Status s = fresh_joint_states_locked(); !s.ok) return s;
      for (std::size_t i = 0; i < positions_.size(); ++i) positions_[i] = scratch_.position[name_to_message_[i]];
      if (std::string why = check_before_forwarding(model(), trajectory, positions_); !why.empty()) {
        return Status::failure(group.name + ": not sent to the robot: " + why);
      }
    }
    TrajectoryGoal goal;
    goal.joint_names = group.joint_names;
    for (const auto& point : trajectory.points) {
      goal.points.push_back({point.position_rad, point.velocity_rad_s, point.time_from_start_s});
    }
    const std::uint64_t token = ++next_token_;
    {
      std::lock_guard lock(mutex_);
      GroupState& g = groups_[a];
      g.token = token;
      g.sent_wall_s = wall_now_s();
      g.duration_s = trajectory.duration_s();
      g.progress = {hal::TrajectoryPhase::Executing, trajectory_id, 0.0, {}};
    }
    if (std::string error = link_->send_goal(a, goal, token); !error.empty()) {
      std::lock_guard lock(mutex_);
      groups_[a].progress.phase = hal::TrajectoryPhase::Aborted;
      groups_[a].progress.reason = error;
      return Status::failure(group.name + ": " + error);
    }
    return Status::success();
  }

  Status do_stop_trajectory(const hal::JointGroup& group, const std::string& reason) override {
    const std::size_t a = group_index(group);
    bool running = false;
    {
      std::lock_guard lock(mutex_);
      GroupState& g = groups_[a];
      running = g.progress.phase == hal::TrajectoryPhase::Executing;
      if (running) {
        g.progress.phase = hal::TrajectoryPhase::Aborted;
        g.progress.reason = reason;
      }
    }
    if (running) link_->cancel_goal(a);
    return Status::success();
  }

  Status do_command_gripper(const hal::Gripper& gripper, hal::GripperAction action) override {
    const std::size_t i = gripper_index(gripper);
    const std::size_t route = 2 * i + (action == hal::GripperAction::Close ? 1 : 0);
    if (route >= link_settings_.hand_routes.size()) return Status::failure(gripper.hand + ": no hand command route");
    if (std::string error = link_->send_hand_command(route, 1.0); !error.empty()) {
      return Status::failure(gripper.hand + ": " + error);
    }
    // The hands say nothing back over ROS: their state is timed from the command.
    std::lock_guard lock(mutex_);
    grippers_[i].command(action, do_now_s());
    return Status::success();
  }

  // --- the robot link --------------------------------------------------------------------
  void on_goal_done(std::size_t a, std::uint64_t token, const GoalOutcome& outcome) {
    std::lock_guard lock(mutex_);
    GroupState& g = groups_[a];
    if (g.token != token || g.progress.phase != hal::TrajectoryPhase::Executing) return;
    switch (outcome.kind) {
      case GoalOutcome::Kind::Succeeded:
        g.progress.phase = hal::TrajectoryPhase::Succeeded;
        g.progress.progress = 1.0;
        break;
      case GoalOutcome::Kind::Preempted:
        g.progress.phase = hal::TrajectoryPhase::Preempted;
        g.progress.reason = "the robot preempted the trajectory: " + outcome.text;
        break;
      case GoalOutcome::Kind::Aborted:
      case GoalOutcome::Kind::Rejected:
      case GoalOutcome::Kind::Lost:
        g.progress.phase = hal::TrajectoryPhase::Aborted;
        g.progress.reason = std::string("the robot ") +
                            (outcome.kind == GoalOutcome::Kind::Rejected ? "rejected" : "aborted") +
                            " the trajectory (error_code " + std::to_string(outcome.error_code) + "): " + outcome.text;
        break;
    }
  }

  // What keeps the robot from being commanded now, or empty.
  std::string link_problem() {
    if (!link_) return "no link to the robot";
    if (!master_up_cached()) return "the ROS master at " + settings_.master_uri + " does not answer";
    JointStates states;
    if (!link_->joint_states(states)) return "no joint_states from the robot on " + settings_.joint_states_topic + " yet";
    const double silent_s = wall_now_s() - states.received_wall_s;
    if (silent_s > settings_.state_timeout_s) {
      return "no joint_states from the robot on " + settings_.joint_states_topic + " for " +
             seconds_text(silent_s) + " s (state_timeout_s " + seconds_text(settings_.state_timeout_s) +
             ")";
    }
    for (std::size_t a = 0; a < link_settings_.trajectory_actions.size(); ++a) {
      if (!link_->action_server_connected(a)) return "the robot does not serve " + link_settings_.trajectory_actions[a];
    }
    MotorStates motors;
    if (link_->motor_states(motors) && wall_now_s() - motors.received_wall_s < 2.0) {
      std::size_t off = 0;
      for (bool on : motors.servo_on) off += on ? 0 : 1;
      if (off > 0) {
        return "the servos are off (" + std::to_string(off) + " of " + std::to_string(motors.servo_on.size()) +
               " motors on " + settings_.motor_states_topic + "); turn them on at the robot (servoOn)";
      }
    }
    return {};
  }

  bool master_up_cached() {
    std::lock_guard lock(master_mutex_);
    const double now = wall_now_s();
    if (now - master_checked_wall_s_ > 1.0) {
      master_checked_wall_s_ = now;
      master_up_ = link_->master_reachable();
    }
    return master_up_;
  }

  void watchdog_loop() {
    bool master_was_up = true;
    while (!watchdog_stop_) {
      {
        std::unique_lock lock(watchdog_mutex_);
        watchdog_wake_.wait_for(lock, std::chrono::milliseconds(50), [this] { return watchdog_stop_.load(); });
      }
      if (watchdog_stop_) break;
      const std::string problem = link_problem();
      if (!master_up_ && master_was_up) master_was_up = false;
      if (master_up_ && !master_was_up) {
        // A new master knows nothing of us: register everything again.
        master_was_up = true;
        abort_all("the ROS master restarted");
        link_->reconnect();
      }
      if (!problem.empty()) {
        report_fault(problem + " — nuno-hal reconnects by itself; then activate again (nuno robot activate)");
      } else if (!fault().empty()) {
        clear_fault();
      }
      abort_overdue_goals();
    }
  }

  void abort_overdue_goals() {
    const double now = wall_now_s();
    for (std::size_t a = 0; a < groups_.size(); ++a) {
      bool overdue = false;
      {
        std::lock_guard lock(mutex_);
        GroupState& g = groups_[a];
        if (g.progress.phase == hal::TrajectoryPhase::Executing &&
            now > g.sent_wall_s + g.duration_s + settings_.result_timeout_s) {
          g.progress.phase = hal::TrajectoryPhase::Aborted;
          g.progress.reason = "the robot did not report the end of the trajectory within " +
                              seconds_text(settings_.result_timeout_s) + " s of its end (result_timeout_s)";
          overdue = true;
        }
      }
      if (overdue) link_->cancel_goal(a);
    }
  }

  void abort_all(const std::string& reason) {
    std::vector<std::size_t> running;
    {
      std::lock_guard lock(mutex_);
      for (std::size_t a = 0; a < groups_.size(); ++a) {
        if (groups_[a].progress.phase != hal::TrajectoryPhase::Executing) continue;
        groups_[a].progress.phase = hal::TrajectoryPhase::Aborted;
        groups_[a].progress.reason = reason;
        running.push_back(a);
      }
    }
    if (link_) {
      for (std::size_t a : running) link_->cancel_goal(a);
    }
  }

  void stop_link() {
    if (watchdog_.joinable()) {
      watchdog_stop_ = true;
      watchdog_wake_.notify_all();
      watchdog_.join();
    }
    abort_all("the driver was shut down during the trajectory");
    link_.reset();
    clear_fault();
  }

  void reset_locked() {
    std::lock_guard lock(mutex_);
    for (auto& g : groups_) g = GroupState{};
    grippers_.clear();
    for (const hal::Gripper& gripper : model().grippers()) grippers_.emplace_back(gripper);
    positions_.assign(model().joints().size(), 0.0);
  }

  // Copies the latest joint_states into scratch_ and checks it names every model joint
  // and is fresh. Under read_mutex_.
  Status fresh_joint_states_locked() {
    if (!link_ || !link_->joint_states(scratch_)) {
      return Status::failure("no joint_states from the robot on " + settings_.joint_states_topic + " yet");
    }
    const double silent_s = wall_now_s() - scratch_.received_wall_s;
    if (silent_s > settings_.state_timeout_s) {
      return Status::failure("no joint_states from the robot on " + settings_.joint_states_topic + " for " +
                             seconds_text(silent_s) + " s: the link to the robot is lost");
    }
    if (scratch_.names != mapped_names_) {
      const auto& joints = model().joints();
      name_to_message_.assign(joints.size(), -1);
      for (std::size_t i = 0; i < joints.size(); ++i) {
        const auto it = std::find(scratch_.names.begin(), scratch_.names.end(), joints[i].name);
        if (it == scratch_.names.end() || static_cast<std::size_t>(it - scratch_.names.begin()) >= scratch_.position.size()) {
          mapped_names_.clear();
          return Status::failure("the robot's " + settings_.joint_states_topic + " has no position of " + joints[i].name +
                                 " (it names " + hal::text::join(scratch_.names) +
                                 "); the URDF must describe the robot's joints");
        }
        name_to_message_[i] = static_cast<int>(it - scratch_.names.begin());
      }
      mapped_names_ = scratch_.names;
    }
    if (scratch_.position.size() != scratch_.names.size()) {
      return Status::failure("the robot's " + settings_.joint_states_topic + " has " +
                             std::to_string(scratch_.names.size()) + " names but " +
                             std::to_string(scratch_.position.size()) + " positions");
    }
    std::lock_guard lock(clock_mutex_);
    clock_offset_s_ = scratch_.stamp_s - scratch_.received_wall_s;
    return Status::success();
  }

  double robot_stamp_locked() const { return robot_stamp_of(scratch_); }
  static double robot_stamp_of(const JointStates& s) { return s.stamp_s; }

  std::size_t group_index(const hal::JointGroup& group) const {
    return static_cast<std::size_t>(&group - model().groups().data());
  }
  std::size_t gripper_index(const hal::Gripper& gripper) const {
    return static_cast<std::size_t>(&gripper - model().grippers().data());
  }

  const Ros1Settings settings_;
  LinkSettings link_settings_;
  std::unique_ptr<RobotLink> link_;  // made by configure, dropped by cleanup

  mutable std::mutex mutex_;  // groups_, grippers_
  std::vector<GroupState> groups_;
  std::vector<hal::TimedGripper> grippers_;
  std::atomic<std::uint64_t> next_token_{0};

  std::mutex read_mutex_;                  // the scratch below
  JointStates scratch_;                    // the latest joint_states, copied
  std::vector<std::string> mapped_names_;  // the names name_to_message_ was made for
  std::vector<int> name_to_message_;       // model joint -> index in the message
  std::vector<double> positions_;          // model order, scratch
  Image image_;                            // scratch of capture_image (the HAL's camera thread)

  mutable std::mutex clock_mutex_;
  double clock_offset_s_ = 0;   // robot stamp - arrival on this machine's wall clock
  mutable double last_now_s_ = 0;

  std::mutex master_mutex_;  // the watchdog and the HAL's thread both ask
  double master_checked_wall_s_ = -1e9;
  std::atomic<bool> master_up_{false};

  std::thread watchdog_;
  std::atomic<bool> watchdog_stop_{false};
  std::mutex watchdog_mutex_;
  std::condition_variable watchdog_wake_;
};

}  // namespace

std::unique_ptr<hal::Driver> make_nextage_ros1_driver(std::shared_ptr<const hal::RobotModel> model,
                                                      const Ros1Settings& settings) {
  return std::make_unique<NextageRos1Driver>(std::move(model), settings);
}

void register_nextage_ros1_driver(hal::DriverRegistry& registry) {
  registry.add("nextage-ros1", [](std::shared_ptr<const hal::RobotModel> model, const hal::DriverConfig& config) {
    Ros1Settings settings = parse_ros1_settings(config, *model);
    return make_nextage_ros1_driver(std::move(model), settings);
  });
}

}  // namespace nuno::nextage_ros1
