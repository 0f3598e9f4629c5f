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
    for (const auto& g : m.groups()) link_settings_.trajectory_actions.push_back(trajectory_action_of(settings_, g.name));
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
      auto link = std::make_shared<RobotLink>(link_settings_, [this](std::size_t a, std::uint64_t token, const GoalOutcome& o) {
        on_goal_done(a, token, o);
      });
      std::lock_guard lock(link_mutex_);
      link_ = std::move(link);
    } catch (const std::exception& e) {
      return Status::failure(e.what());
    }
    const double deadline = wall_now_s() + settings_.connect_timeout_s;
    std::string missing;
    while (true) {
      missing = link_problem(false);
      if (missing.empty() || wall_now_s() > deadline) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (!missing.empty()) {
      std::lock_guard lock(link_mutex_);
      link_.reset();
      return Status::failure("the robot is not reachable within " + seconds_text(settings_.connect_timeout_s) +
                             " s (connect_timeout_s): " + missing);
    }
    reset_state();
    watchdog_stop_ = false;
    watchdog_ = std::thread([this] { watchdog_loop(); });
    return Status::success();
  }

  Status do_activate() override {
    if (std::string problem = link_problem(true); !problem.empty()) return Status::failure(problem);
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
    const auto robot = link();
    const double deadline = wall_now_s() + 1.0;
    while (!robot || !robot->image(c, image_)) {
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
    const auto robot = link();
    if (!robot) return false;
    const double deadline = wall_now_s() + timeout_s;
    while (true) {
      double received = 0, stamp = 0;
      robot->joint_states_times(stamp, received);
      if (stamp > stamp_s) return true;
      const double left = deadline - wall_now_s();
      if (left <= 0) return false;
      robot->wait_for_joint_states_after(received, left);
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
      end_locked(groups_[a], hal::TrajectoryPhase::Aborted, error);
      return Status::failure(group.name + ": " + error);
    }
    return Status::success();
  }

  Status do_stop_trajectory(const hal::JointGroup& group, const std::string& reason) override {
    const std::size_t a = group_index(group);
    std::uint64_t running = 0;
    {
      std::lock_guard lock(mutex_);
      GroupState& g = groups_[a];
      if (g.progress.phase == hal::TrajectoryPhase::Executing) {
        end_locked(g, hal::TrajectoryPhase::Aborted, reason);
        running = g.token;
      }
    }
    if (running != 0) link_->cancel_goal(a, running);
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
    const std::string code = " (error_code " + std::to_string(outcome.error_code) + "): " + outcome.text;
    switch (outcome.kind) {
      case GoalOutcome::Kind::Succeeded: end_locked(g, hal::TrajectoryPhase::Succeeded, ""); break;
      case GoalOutcome::Kind::Preempted:
        end_locked(g, hal::TrajectoryPhase::Preempted, "the robot preempted the trajectory: " + outcome.text);
        break;
      case GoalOutcome::Kind::Aborted: end_locked(g, hal::TrajectoryPhase::Aborted, "the robot aborted the trajectory" + code); break;
      case GoalOutcome::Kind::Rejected: end_locked(g, hal::TrajectoryPhase::Aborted, "the robot rejected the trajectory" + code); break;
      case GoalOutcome::Kind::Lost:
        end_locked(g, hal::TrajectoryPhase::Aborted,
                   "the robot's action server lost track of the goal (actionlib LOST): is its bridge still running?");
        break;
    }
  }

  // What keeps the robot from being commanded now, or empty. The local checks first: a
  // master that does not answer may take a while to say so. Servos off are a fault, not a
  // reason to fail configure (a robot just switched on has its servos off).
  std::string link_problem(bool with_servos) {
    if (!link_) return "no link to the robot";
    double stamp_s = 0, received_wall_s = 0;
    if (!link_->joint_states_times(stamp_s, received_wall_s)) {
      return "no joint_states from the robot on " + settings_.joint_states_topic + " yet";
    }
    // The text stays the same while the silence lasts: it is the fault, reported once.
    if (wall_now_s() - received_wall_s > settings_.state_timeout_s) {
      return "no joint_states from the robot on " + settings_.joint_states_topic + " for more than " +
             seconds_text(settings_.state_timeout_s) + " s (state_timeout_s): the link to the robot is lost";
    }
    for (std::size_t a = 0; a < link_settings_.trajectory_actions.size(); ++a) {
      if (!link_->action_server_connected(a)) return "the robot does not serve " + link_settings_.trajectory_actions[a];
    }
    MotorStates motors;
    if (with_servos && link_->motor_states(motors) && wall_now_s() - motors.received_wall_s < 2.0) {
      std::size_t off = 0;
      for (bool on : motors.servo_on) off += on ? 0 : 1;
      if (off > 0) {
        return "the servos are off (" + std::to_string(off) + " of " + std::to_string(motors.servo_on.size()) +
               " motors on " + settings_.motor_states_topic + "); turn them on at the robot (servoOn)";
      }
    }
    if (master_identity_cached().empty()) return "the ROS master at " + settings_.master_uri + " does not answer";
    return {};
  }

  // Who the master is, asked at most once a second (an XML-RPC call).
  std::string master_identity_cached() {
    std::lock_guard lock(master_mutex_);
    const double now = wall_now_s();
    if (now - master_checked_wall_s_ > 1.0) {
      master_checked_wall_s_ = now;
      master_identity_ = link_->master_identity();
    }
    return master_identity_;
  }

  void watchdog_loop() {
    std::string known_master = master_identity_cached();
    double last_reconnect_s = wall_now_s();
    double problem_since_s = 0;
    while (!watchdog_stop_) {
      {
        std::unique_lock lock(watchdog_mutex_);
        watchdog_wake_.wait_for(lock, std::chrono::milliseconds(50), [this] { return watchdog_stop_.load(); });
      }
      if (watchdog_stop_) break;
      const std::string problem = link_problem(true);
      const double now = wall_now_s();
      problem_since_s = problem.empty() ? 0 : (problem_since_s == 0 ? now : problem_since_s);
      // A restarted master (another process) knows nothing of us; a link that stays down may
      // have lost a registration to a master that did not answer in time. Either way:
      // register everything again, and look again next time.
      const std::string master = master_identity_cached();
      const bool new_master = !master.empty() && !known_master.empty() && master != known_master;
      const bool stuck = problem_since_s != 0 && now - problem_since_s > 5 && now - last_reconnect_s > 5 &&
                         problem.find("servos are off") == std::string::npos;
      if (!master.empty()) known_master = master;
      if (new_master || stuck) {
        abort_all(new_master ? "the ROS master restarted" : "the link to the robot was lost");
        report_fault(problem.empty() ? "the ROS master restarted: registering with it again" : with_advice(problem));
        link_->reconnect();
        last_reconnect_s = now;
        continue;
      }
      if (!problem.empty()) {
        report_fault(with_advice(problem));
      } else if (!fault().empty()) {
        clear_fault();
      }
      abort_overdue_goals();
    }
  }

  static std::string with_advice(const std::string& problem) {
    return problem + " — nuno-hal reconnects by itself; then activate again (nuno robot activate)";
  }

  // Leaves Executing with `phase`, the progress frozen where the robot was. Under mutex_.
  static void end_locked(GroupState& g, hal::TrajectoryPhase phase, std::string reason) {
    if (g.duration_s > 0) g.progress.progress = std::clamp((wall_now_s() - g.sent_wall_s) / g.duration_s, 0.0, 1.0);
    if (phase == hal::TrajectoryPhase::Succeeded) g.progress.progress = 1.0;
    g.progress.phase = phase;
    g.progress.reason = std::move(reason);
  }

  void abort_overdue_goals() {
    const double now = wall_now_s();
    for (std::size_t a = 0; a < groups_.size(); ++a) {
      std::uint64_t overdue = 0;
      {
        std::lock_guard lock(mutex_);
        GroupState& g = groups_[a];
        if (g.progress.phase == hal::TrajectoryPhase::Executing &&
            now > g.sent_wall_s + g.duration_s + settings_.result_timeout_s) {
          end_locked(g, hal::TrajectoryPhase::Aborted,
                     "the robot did not report the end of the trajectory within " +
                         seconds_text(settings_.result_timeout_s) + " s of its end (result_timeout_s)");
          overdue = g.token;
        }
      }
      if (overdue != 0) link_->cancel_goal(a, overdue);
    }
  }

  void abort_all(const std::string& reason) {
    std::vector<std::pair<std::size_t, std::uint64_t>> running;
    {
      std::lock_guard lock(mutex_);
      for (std::size_t a = 0; a < groups_.size(); ++a) {
        if (groups_[a].progress.phase != hal::TrajectoryPhase::Executing) continue;
        end_locked(groups_[a], hal::TrajectoryPhase::Aborted, reason);
        running.emplace_back(a, groups_[a].token);
      }
    }
    if (link_) {
      for (const auto& [a, token] : running) link_->cancel_goal(a, token);
    }
  }

  void stop_link() {
    if (watchdog_.joinable()) {
      watchdog_stop_ = true;
      watchdog_wake_.notify_all();
      watchdog_.join();
    }
    abort_all("the driver was shut down during the trajectory");
    std::lock_guard lock(link_mutex_);
    link_.reset();
    clear_fault();
  }

  void reset_state() {
    std::lock_guard lock(mutex_);
    for (auto& g : groups_) g = GroupState{};
    grippers_.clear();
    for (const hal::Gripper& gripper : model().grippers()) grippers_.emplace_back(gripper);
    positions_.assign(model().joints().size(), 0.0);
  }

  // Copies the latest joint_states into scratch_ and checks it names every model joint
  // and is fresh. Under read_mutex_.
  Status fresh_joint_states_locked() {
    const auto robot = link();
    if (!robot || !robot->joint_states(scratch_)) {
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

  double robot_stamp_locked() const { return scratch_.stamp_s; }

  std::shared_ptr<RobotLink> link() const {
    std::lock_guard lock(link_mutex_);
    return link_;
  }

  std::size_t group_index(const hal::JointGroup& group) const {
    return static_cast<std::size_t>(&group - model().groups().data());
  }
  std::size_t gripper_index(const hal::Gripper& gripper) const {
    return static_cast<std::size_t>(&gripper - model().grippers().data());
  }

  const Ros1Settings settings_;
  LinkSettings link_settings_;
  // Made by configure, dropped by cleanup and shutdown (under the lifecycle lock, like every
  // command); readers on other threads take their own reference (link()).
  std::shared_ptr<RobotLink> link_;
  mutable std::mutex link_mutex_;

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
  std::string master_identity_;  // empty: the master did not answer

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
