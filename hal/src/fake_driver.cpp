// The fake driver: an ideal robot. Joints are exactly Trajectory::sample on the wall
// clock, grippers move linearly over their motion time, cameras see flat grey.

#include "nuno/hal/fake_driver.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <thread>

#include "nuno/hal/kinematics.hpp"
#include "nuno/hal/registry.hpp"
#include "nuno/hal/timed_gripper.hpp"

namespace nuno::hal {
namespace {

using Clock = std::chrono::steady_clock;

// A fault to inject, for nuno-hal's own tests: reading the joint states hangs once.
struct FakeFaults {
  double stall_joint_states_at_s = 0;   // wall time after construction
  double stall_joint_states_for_s = 0;  // 0: never
};

class FakeDriver final : public Driver {
 public:
  explicit FakeDriver(std::shared_ptr<const RobotModel> model, FakeFaults faults = {})
      : Driver(std::move(model)), faults_(faults) {
    const RobotModel& m = this->model();
    for (const auto& g : m.groups()) {
      GroupState state;
      state.sample_position_rad.resize(g.joint_indices.size());
      state.sample_velocity_rad_s.resize(g.joint_indices.size());
      groups_.push_back(std::move(state));
    }
    reset_locked();
  }

  ~FakeDriver() override { shutdown_from_destructor(); }

  std::string name() const override { return "fake"; }

 private:
  struct GroupState {
    std::optional<Trajectory> trajectory;  // the latest accepted one
    double start_s = 0;                    // robot time it started
    TrajectoryProgress progress;
    std::vector<double> sample_position_rad;  // scratch, group size
    std::vector<double> sample_velocity_rad_s;
  };
  // --- lifecycle -------------------------------------------------------------------------
  Status do_configure() override {
    std::lock_guard lock(mutex_);
    reset_locked();  // the clock keeps its epoch: robot time never goes backwards
    return Status::success();
  }
  Status do_activate() override { return Status::success(); }
  Status do_deactivate() override {
    std::lock_guard lock(mutex_);
    const double now = now_locked();
    advance_locked(now);
    for (auto& g : groups_) {
      if (g.progress.phase == TrajectoryPhase::Executing) {
        g.progress.phase = TrajectoryPhase::Aborted;
        g.progress.reason = "the driver was deactivated during the trajectory";
        g.trajectory.reset();  // hold where advance_locked left the joints
      }
    }
    return Status::success();
  }
  Status do_cleanup() override {
    std::lock_guard lock(mutex_);
    reset_locked();
    return Status::success();
  }
  void do_shutdown() override {}

  // --- state -----------------------------------------------------------------------------
  double do_now_s() const override {
    std::lock_guard lock(mutex_);
    return now_locked();
  }

  Status do_read_joint_states(JointStateSample& out) override {
    if (faults_.stall_joint_states_for_s > 0 && !stalled_ &&
        std::chrono::duration<double>(Clock::now() - created_).count() >= faults_.stall_joint_states_at_s &&
        !stalled_.exchange(true))
      std::this_thread::sleep_for(std::chrono::duration<double>(faults_.stall_joint_states_for_s));
    std::lock_guard lock(mutex_);
    const double now = now_locked();
    advance_locked(now);
    out.stamp_s = now;
    std::copy(position_rad_.begin(), position_rad_.end(), out.position_rad.begin());
    std::copy(velocity_rad_s_.begin(), velocity_rad_s_.end(), out.velocity_rad_s.begin());
    std::fill(out.effort_nm.begin(), out.effort_nm.end(), 0.0);
    return Status::success();
  }

  Status do_read_gripper(const Gripper& gripper, GripperStateSample& out) override {
    std::lock_guard lock(mutex_);
    out = gripper_state(gripper).sample(now_locked());
    return Status::success();
  }

  Status do_capture_image(const CameraSpec& camera, CameraImage& out) override {
    std::lock_guard lock(mutex_);
    const double now = now_locked();
    advance_locked(now);
    out.stamp_s = now;
    out.width_px = camera.width_px;
    out.height_px = camera.height_px;
    out.rgb.assign(static_cast<std::size_t>(camera.width_px) * camera.height_px * 3, 128);
    out.world_from_optical = link_pose(model(), camera.optical_frame, position_rad_);
    return Status::success();
  }

  TrajectoryProgress do_trajectory_progress(const JointGroup& group) const override {
    std::lock_guard lock(mutex_);
    advance_locked(now_locked());
    return groups_[group_index(group)].progress;
  }

  // --- commands --------------------------------------------------------------------------
  Status do_execute_trajectory(const Trajectory& trajectory, std::uint64_t trajectory_id) override {
    std::lock_guard lock(mutex_);
    const double now = now_locked();
    advance_locked(now);
    const JointGroup* group = model().group(trajectory.group);
    GroupState& g = groups_[group_index(*group)];
    g.trajectory = trajectory;
    g.start_s = now;
    g.progress = TrajectoryProgress{TrajectoryPhase::Executing, trajectory_id, 0.0, {}};
    return Status::success();
  }

  Status do_stop_trajectory(const JointGroup& group, const std::string& reason) override {
    std::lock_guard lock(mutex_);
    advance_locked(now_locked());
    GroupState& g = groups_[group_index(group)];
    if (g.progress.phase == TrajectoryPhase::Executing) {
      g.progress.phase = TrajectoryPhase::Aborted;
      g.progress.reason = reason;
      g.trajectory.reset();  // hold where advance_locked left the joints
    }
    return Status::success();
  }

  Status do_command_gripper(const Gripper& gripper, GripperAction action) override {
    std::lock_guard lock(mutex_);
    gripper_state(gripper).command(action, now_locked());
    return Status::success();
  }

  // --- helpers (mutex_ held) -------------------------------------------------------------
  double now_locked() const { return std::chrono::duration<double>(Clock::now() - epoch_).count(); }

  void reset_locked() {
    const RobotModel& m = model();
    position_rad_ = m.initial_positions_rad();
    velocity_rad_s_.assign(position_rad_.size(), 0.0);
    for (auto& g : groups_) {
      g.trajectory.reset();
      g.progress = TrajectoryProgress{};
    }
    grippers_.clear();
    for (const Gripper& gripper : m.grippers()) grippers_.emplace_back(gripper);
  }

  // Moves every executing group to time `now` (no allocation).
  void advance_locked(double now) const {
    const auto& model_groups = model().groups();
    for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
      GroupState& g = groups_[gi];
      const JointGroup& group = model_groups[gi];
      if (!g.trajectory) {
        for (std::size_t idx : group.joint_indices) velocity_rad_s_[idx] = 0;
        continue;
      }
      const double elapsed = now - g.start_s;
      const double duration = g.trajectory->duration_s();
      g.trajectory->sample(elapsed, g.sample_position_rad, g.sample_velocity_rad_s);
      const bool done = elapsed >= duration;
      for (std::size_t k = 0; k < group.joint_indices.size(); ++k) {
        position_rad_[group.joint_indices[k]] = g.sample_position_rad[k];
        velocity_rad_s_[group.joint_indices[k]] = done ? 0.0 : g.sample_velocity_rad_s[k];
      }
      g.progress.progress = duration > 0 ? std::clamp(elapsed / duration, 0.0, 1.0) : 1.0;
      if (done) {
        g.progress.phase = TrajectoryPhase::Succeeded;
        g.trajectory.reset();
      }
    }
  }

  std::size_t group_index(const JointGroup& group) const {
    return static_cast<std::size_t>(&group - model().groups().data());
  }

  TimedGripper& gripper_state(const Gripper& gripper) {
    return grippers_[static_cast<std::size_t>(&gripper - model().grippers().data())];
  }

  mutable std::mutex mutex_;
  const Clock::time_point epoch_ = Clock::now();  // robot time 0
  const FakeFaults faults_;
  const Clock::time_point created_ = Clock::now();
  std::atomic<bool> stalled_{false};
  // Mutable: reading the state advances the ideal robot to the present.
  mutable std::vector<double> position_rad_;    // every model joint
  mutable std::vector<double> velocity_rad_s_;  // every model joint
  mutable std::vector<GroupState> groups_;      // RobotModel::groups() order
  std::vector<TimedGripper> grippers_;          // RobotModel::grippers() order
};

}  // namespace

std::unique_ptr<Driver> make_fake_driver(std::shared_ptr<const RobotModel> model, const DriverConfig& config) {
  FakeFaults faults;
  for (const auto& [key, entry] : config.entries) {
    const std::string where = entry.source.empty() ? std::string("driver config") : entry.source;
    double* value = key == "stall_joint_states_at_s"    ? &faults.stall_joint_states_at_s
                    : key == "stall_joint_states_for_s" ? &faults.stall_joint_states_for_s
                                                        : nullptr;
    if (!value)
      throw DriverConfigError(where + ": unknown setting '" + key +
                              "' for driver fake; it takes only stall_joint_states_at_s and stall_joint_states_for_s "
                              "(a hang to test nuno-hal with), remove it");
    std::size_t used = 0;
    try {
      *value = std::stod(entry.value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != entry.value.size() || !(*value >= 0) || !(*value <= 3600))
      throw DriverConfigError(where + ": " + key + " = '" + entry.value + "': give seconds from 0 to 3600");
  }
  return std::make_unique<FakeDriver>(std::move(model), faults);
}

}  // namespace nuno::hal
