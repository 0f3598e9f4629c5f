// The Driver base: lifecycle, argument and permission checks in front of the do_* hooks.
//
// Locking: lifecycle_mutex_ is held across every transition and every command, so a
// command can never reach a driver that is being deactivated; reads take no lock and
// look at the atomic state only, so a hook may call the public readers.

#include "nuno/hal/driver.hpp"

#include <cmath>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "nuno/hal/text.hpp"

namespace nuno::hal {
namespace {

using text::join;

std::string known_groups(const RobotModel& model) {
  std::vector<std::string> names;
  for (const auto& g : model.groups()) names.push_back(g.name);
  return join(names);
}

std::string known_hands(const RobotModel& model) {
  std::vector<std::string> names;
  for (const auto& g : model.grippers()) names.push_back(g.hand);
  return join(names);
}

std::string known_cameras(const RobotModel& model) {
  std::vector<std::string> names;
  for (const auto& c : model.cameras()) names.push_back(c.name);
  return join(names);
}

// What to call to get out of `state` towards being able to do things.
const char* next_step(LifecycleState state) {
  switch (state) {
    case LifecycleState::Unconfigured: return "configure it first (nuno robot configure)";
    case LifecycleState::Inactive: return "activate it first (nuno robot activate)";
    case LifecycleState::Active: return "deactivate it first (nuno robot deactivate)";
    case LifecycleState::Finalized: return "it is shut down for good; start a new driver";
  }
  return "";
}

Status not_allowed(const char* action, LifecycleState state, const char* needs) {
  return Status::failure(std::string("cannot ") + action + ": driver is " + to_string(state) + "; " + needs);
}

}  // namespace

const char* to_string(LifecycleState state) {
  switch (state) {
    case LifecycleState::Unconfigured: return "unconfigured";
    case LifecycleState::Inactive: return "inactive";
    case LifecycleState::Active: return "active";
    case LifecycleState::Finalized: return "finalized";
  }
  return "unknown";
}

const char* to_string(TrajectoryPhase phase) {
  switch (phase) {
    case TrajectoryPhase::Idle: return "idle";
    case TrajectoryPhase::Executing: return "executing";
    case TrajectoryPhase::Succeeded: return "succeeded";
    case TrajectoryPhase::Aborted: return "aborted";
    case TrajectoryPhase::Preempted: return "preempted";
  }
  return "unknown";
}

const char* to_string(GripperPhase phase) {
  switch (phase) {
    case GripperPhase::Open: return "open";
    case GripperPhase::Closed: return "closed";
    case GripperPhase::Opening: return "opening";
    case GripperPhase::Closing: return "closing";
  }
  return "unknown";
}

Driver::Driver(std::shared_ptr<const RobotModel> model) : model_(std::move(model)) {
  if (!model_) throw std::invalid_argument("Driver: the robot model must not be null");
}

Driver::~Driver() = default;

// --- lifecycle --------------------------------------------------------------------------

Status Driver::configure() {
  std::lock_guard lock(lifecycle_mutex_);
  const LifecycleState s = state_;
  if (s != LifecycleState::Unconfigured) {
    return not_allowed("configure", s,
                       s == LifecycleState::Finalized ? next_step(s)
                                                      : "configure works from unconfigured only (call cleanup first)");
  }
  Status status = do_configure();
  if (!status.ok) return Status::failure("configure failed: " + status.reason);
  state_ = LifecycleState::Inactive;
  return Status::success();
}

Status Driver::activate() {
  std::lock_guard lock(lifecycle_mutex_);
  const LifecycleState s = state_;
  if (s != LifecycleState::Inactive) {
    return not_allowed("activate", s,
                       s == LifecycleState::Active ? "it is already active" : next_step(s));
  }
  if (const std::string why = fault(); !why.empty()) return Status::failure("cannot activate: " + why);
  Status status = do_activate();
  if (!status.ok) return Status::failure("activate failed: " + status.reason);
  state_ = LifecycleState::Active;
  return Status::success();
}

Status Driver::deactivate() {
  std::lock_guard lock(lifecycle_mutex_);
  const LifecycleState s = state_;
  if (s != LifecycleState::Active) {
    return not_allowed("deactivate", s,
                       s == LifecycleState::Inactive ? "it is already inactive"
                                                     : "only an active driver can be deactivated");
  }
  Status status = do_deactivate();
  if (!status.ok) return Status::failure("deactivate failed: " + status.reason);
  state_ = LifecycleState::Inactive;
  return Status::success();
}

Status Driver::cleanup() {
  std::lock_guard lock(lifecycle_mutex_);
  const LifecycleState s = state_;
  if (s != LifecycleState::Inactive) {
    return not_allowed("clean up", s,
                       s == LifecycleState::Active ? next_step(s)
                       : s == LifecycleState::Unconfigured ? "it is already unconfigured"
                                                           : next_step(s));
  }
  Status status = do_cleanup();
  if (!status.ok) return Status::failure("cleanup failed: " + status.reason);
  state_ = LifecycleState::Unconfigured;
  return Status::success();
}

void Driver::shutdown() {
  std::lock_guard lock(lifecycle_mutex_);
  if (state_ == LifecycleState::Finalized) return;
  // An active robot stops and holds before it shuts down, whatever the driver does next.
  if (state_ == LifecycleState::Active) (void)do_deactivate();
  do_shutdown();
  state_ = LifecycleState::Finalized;
}

void Driver::shutdown_from_destructor() { shutdown(); }

std::string Driver::fault() const {
  std::lock_guard lock(fault_mutex_);
  return fault_;
}

bool Driver::report_fault(const std::string& reason) {
  {
    std::lock_guard fault_lock(fault_mutex_);
    fault_ = reason.empty() ? "the driver reported a fault" : reason;
  }
  // try_lock: a transition in progress (say, a cleanup joining the caller's thread) must not
  // wait for us. The fault already refuses new commands; the caller reports again.
  std::unique_lock lock(lifecycle_mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return state_ != LifecycleState::Active;
  if (state_ == LifecycleState::Active) {
    (void)do_deactivate();  // the robot may be unreachable: holding is best effort
    state_ = LifecycleState::Inactive;
  }
  return true;
}

void Driver::clear_fault() {
  std::lock_guard lock(fault_mutex_);
  fault_.clear();
}

LifecycleState Driver::state() const { return state_; }

bool Driver::readable() const {
  const LifecycleState s = state_;
  return s == LifecycleState::Inactive || s == LifecycleState::Active;
}

// --- state ------------------------------------------------------------------------------

double Driver::now_s() const { return readable() ? do_now_s() : 0.0; }

Status Driver::read_joint_states(JointStateSample& out) {
  if (!readable()) return not_allowed("read joint states", state_, next_step(state_));
  const std::size_t n = model_->joints().size();
  if (out.position_rad.size() != n) out.position_rad.assign(n, 0.0);
  if (out.velocity_rad_s.size() != n) out.velocity_rad_s.assign(n, 0.0);
  if (out.effort_nm.size() != n) out.effort_nm.assign(n, 0.0);
  return do_read_joint_states(out);
}

Status Driver::read_gripper(const std::string& hand, GripperStateSample& out) {
  const Gripper* gripper = model_->gripper(hand);
  if (gripper == nullptr) {
    return Status::failure("unknown hand '" + hand + "'; known hands: " + known_hands(*model_));
  }
  if (!readable()) return not_allowed("read the gripper", state_, next_step(state_));
  return do_read_gripper(*gripper, out);
}

Status Driver::capture_image(const std::string& camera, CameraImage& out) {
  const CameraSpec* spec = model_->camera(camera);
  if (spec == nullptr) {
    return Status::failure("unknown camera '" + camera + "'; known cameras: " + known_cameras(*model_));
  }
  if (!readable()) return not_allowed("capture an image", state_, next_step(state_));
  return do_capture_image(*spec, out);
}

Status Driver::camera_intrinsics(const std::string& camera, CameraIntrinsics& out) const {
  const CameraSpec* spec = model_->camera(camera);
  if (spec == nullptr) {
    return Status::failure("unknown camera '" + camera + "'; known cameras: " + known_cameras(*model_));
  }
  out = intrinsics_of(*spec);
  return Status::success();
}

bool Driver::wait_for_state_after(double stamp_s, double timeout_s) {
  if (!readable()) {
    std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
    return false;
  }
  return do_wait_for_state_after(stamp_s, timeout_s);
}

bool Driver::do_wait_for_state_after(double, double timeout_s) {
  std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
  return false;
}

TrajectoryProgress Driver::trajectory_progress(const std::string& group) const {
  const JointGroup* g = model_->group(group);
  TrajectoryProgress none;
  if (g == nullptr) {
    none.reason = "unknown group '" + group + "'; known groups: " + known_groups(*model_);
    return none;
  }
  if (!readable()) {
    none.reason = std::string("driver is ") + to_string(state_) + "; " + next_step(state_);
    return none;
  }
  return do_trajectory_progress(*g);
}

// --- commands ---------------------------------------------------------------------------

Status Driver::execute_trajectory(const std::string& group, const TrajectoryRequest& request,
                                  std::uint64_t trajectory_id) {
  std::lock_guard lifecycle(lifecycle_mutex_);
  std::lock_guard command(command_mutex_);
  if (model_->group(group) == nullptr) {
    return Status::failure("unknown group '" + group + "'; known groups: " + known_groups(*model_));
  }
  const LifecycleState s = state_;
  if (s != LifecycleState::Active) {
    return Status::failure(group + ": driver is " + to_string(s) + "; " +
                           (s == LifecycleState::Inactive ? next_step(s)
                            : s == LifecycleState::Unconfigured
                                ? "configure and activate it first (nuno robot configure, nuno robot activate)"
                                : next_step(s)));
  }
  if (const std::string why = fault(); !why.empty()) return Status::failure(group + ": " + why);
  const std::size_t n = model_->joints().size();
  if (validation_state_.position_rad.size() != n) {
    validation_state_.position_rad.assign(n, 0.0);
    validation_state_.velocity_rad_s.assign(n, 0.0);
    validation_state_.effort_nm.assign(n, 0.0);
  }
  Status read = do_read_joint_states(validation_state_);
  if (!read.ok) return Status::failure(group + ": cannot read the current joint states: " + read.reason);
  TrajectoryValidation validation =
      validate_trajectory(*model_, group, request, validation_state_.position_rad);
  if (!validation.ok()) return Status::failure(validation.error);
  return do_execute_trajectory(*validation.trajectory, trajectory_id);
}

Status Driver::command_gripper(const std::string& hand, GripperAction action) {
  std::lock_guard lifecycle(lifecycle_mutex_);
  std::lock_guard command(command_mutex_);
  const Gripper* gripper = model_->gripper(hand);
  if (gripper == nullptr) {
    return Status::failure("unknown hand '" + hand + "'; known hands: " + known_hands(*model_));
  }
  const LifecycleState s = state_;
  if (s != LifecycleState::Active) {
    return Status::failure(hand + ": driver is " + to_string(s) + "; " +
                           (s == LifecycleState::Unconfigured
                                ? "configure and activate it first (nuno robot configure, nuno robot activate)"
                                : next_step(s)));
  }
  if (const std::string why = fault(); !why.empty()) return Status::failure(hand + ": " + why);
  return do_command_gripper(*gripper, action);
}

Status Driver::stop_trajectory(const std::string& group, const std::string& reason) {
  std::lock_guard lifecycle(lifecycle_mutex_);
  std::lock_guard command(command_mutex_);
  const JointGroup* g = model_->group(group);
  if (g == nullptr) return Status::failure("unknown group '" + group + "'; known groups: " + known_groups(*model_));
  if (state_ != LifecycleState::Active) return Status::success();
  return do_stop_trajectory(*g, reason);
}

CameraIntrinsics intrinsics_of(const CameraSpec& camera) {
  CameraIntrinsics k;
  k.width_px = camera.width_px;
  k.height_px = camera.height_px;
  k.fx_px = 0.5 * camera.width_px / std::tan(0.5 * camera.horizontal_fov_rad);
  k.fy_px = k.fx_px;
  k.cx_px = 0.5 * (camera.width_px - 1);
  k.cy_px = 0.5 * (camera.height_px - 1);
  k.optical_frame = camera.optical_frame;
  return k;
}

}  // namespace nuno::hal
