#include "sim_driver_impl.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <pthread.h>
#include <sched.h>

namespace nuno::sim {
namespace {

double seconds(std::chrono::steady_clock::duration d) { return std::chrono::duration<double>(d).count(); }

bool is_final(hal::GripperPhase p) { return p == hal::GripperPhase::Open || p == hal::GripperPhase::Closed; }

}  // namespace

SimDriver::SimDriver(std::shared_ptr<const hal::RobotModel> model, SimSettings settings, SimTuning tuning)
    : hal::Driver(model),
      settings_(std::move(settings)),
      tuning_(tuning),
      step_s_(1.0 / settings_.physics_rate_hz),
      kp_(0),
      kd_(0),
      mb_(*model),
      inverse_dynamics_(mb_) {
  // Keep the servo well inside what an explicit step can follow at low physics rates.
  const double wn = std::min(tuning_.natural_frequency_rad_s, 0.2 * settings_.physics_rate_hz);
  kp_ = wn * wn;
  kd_ = 2 * wn;

  state_ = mb_.default_state();
  const int nu = state_.getNU();
  udot_desired_.resize(nu);
  applied_mobility_.resize(nu);
  residual_.resize(nu);
  effort_.resize(nu);
  udot_.resize(nu);
  qdot_.resize(state_.getNQ());
  effort_ = 0;
  const std::size_t nj = mb_.joints().size();
  q_ref_.assign(nj, 0.0);
  qd_ref_.assign(nj, 0.0);
  qdd_ref_.assign(nj, 0.0);

  for (const hal::JointGroup& group : this->model().groups()) {
    GroupSlot slot;
    slot.group = &group;
    for (const std::string& name : group.joint_names) slot.joints.push_back(mb_.joint_index(name));
    const std::size_t n = group.joint_names.size();
    slot.hold.assign(n, 0.0);
    slot.position.assign(n, 0.0);
    slot.velocity.assign(n, 0.0);
    slot.velocity_next.assign(n, 0.0);
    slot.position_next.assign(n, 0.0);
    slot.reason.reserve(256);  // so that the physics thread never allocates a reason
    groups_.push_back(std::move(slot));
  }
  for (const hal::Gripper& gripper : this->model().grippers()) {
    GripperSlot slot;
    slot.gripper = &gripper;
    for (const std::string& name : gripper.finger_joints) {
      const int index = mb_.joint_index(name);
      if (index < 0) throw hal::ModelError("gripper '" + gripper.hand + "': finger joint '" + name + "' not found");
      slot.fingers.push_back(index);
    }
    grippers_.push_back(std::move(slot));
  }
  snapshot_.position.assign(nj, 0.0);
  snapshot_.velocity.assign(nj, 0.0);
  snapshot_.effort.assign(nj, 0.0);
  snapshot_.link_pose.assign(mb_.links().size(), Eigen::Isometry3d::Identity());
  render_poses_ = snapshot_.link_pose;

  std::vector<std::string> link_names;
  for (const LinkBody& link : mb_.links()) link_names.push_back(link.name);
  renderer_.add_urdf_visuals(this->model().urdf(), link_names);

  std::lock_guard lock(mutex_);
  apply_reset_locked();
  rtf_wall_ = WallClock::now();
  rtf_sim_s_ = 0;
}

SimDriver::~SimDriver() {
  shutdown_from_destructor();
  stop_physics();
}

// --- lifecycle ------------------------------------------------------------------------------

hal::Status SimDriver::do_configure() {
  start_physics();
  return hal::Status::success();
}

hal::Status SimDriver::do_activate() { return hal::Status::success(); }

hal::Status SimDriver::do_deactivate() {
  std::lock_guard lock(mutex_);
  abort_all_locked("deactivated: the driver left Active, holding position");
  wake_requested_ = true;
  wake_.notify_all();
  return hal::Status::success();
}

hal::Status SimDriver::do_cleanup() {
  stop_physics();
  return hal::Status::success();
}

void SimDriver::do_shutdown() { stop_physics(); }

void SimDriver::start_physics() {
  std::lock_guard lock(mutex_);
  if (running_) return;
  stop_ = false;
  running_ = true;
  physics_ = std::thread([this] { run_physics(); });
}

void SimDriver::stop_physics() {
  {
    std::lock_guard lock(mutex_);
    if (!running_) return;
    stop_ = true;
    wake_.notify_all();
    stepped_.notify_all();
  }
  physics_.join();
  std::lock_guard lock(mutex_);
  running_ = false;
  if (resting_) {
    // The clock stops with the thread; resume from where it stood.
    state_.updTime() = now_locked();
    snapshot_.time_s = state_.getTime();
    resting_ = false;
  }
}

// --- the physics thread ---------------------------------------------------------------------

void SimDriver::run_physics() {
  const bool fast = settings_.clock == "fast";
  if (!fast && settings_.realtime_priority > 0) {
    sched_param param{};
    param.sched_priority = settings_.realtime_priority;
    // Refused without root or an rtprio limit: the simulation then runs at normal priority
    // (the HAL's own thread reports the same refusal in its log).
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  }
  std::unique_lock lock(mutex_);
  WallClock::time_point anchor_wall = WallClock::now();
  double anchor_sim = state_.getTime();
  WallClock::time_point last_sleep_wall = anchor_wall;
  while (!stop_) {
    if (reset_requested_) {
      apply_reset_locked();
      reset_requested_ = false;
      ++reset_generation_;
      reset_done_.notify_all();
    }
    if (resting_) {
      wake_.wait(lock, [this] { return stop_ || wake_requested_ || reset_requested_; });
      if (stop_) break;
      // The robot stood still meanwhile; its time went on with the wall clock.
      state_.updTime() = now_locked();
      snapshot_.time_s = state_.getTime();
      resting_ = false;
      anchor_wall = WallClock::now();
      anchor_sim = state_.getTime();
      continue;
    }
    // A command came in while pacing: step now and pace from here, so that the command
    // takes effect within one step's computation rather than up to a whole period later.
    const bool commanded = !fast && wake_requested_;
    lock.unlock();
    const bool moving = step();
    lock.lock();
    stepped_.notify_all();
    if (commanded) {
      anchor_wall = WallClock::now();
      anchor_sim = state_.getTime();
    }
    if (fast) {
      if (!moving && !wake_requested_ && !reset_requested_) {
        // Nothing moves: stop integrating. Zero the residual speeds so the pose is exact.
        for (int i = 0; i < state_.getNU(); ++i) state_.updU()[i] = 0;
        std::fill(snapshot_.velocity.begin(), snapshot_.velocity.end(), 0.0);
        rest_sim_s_ = state_.getTime();
        rest_wall_ = WallClock::now();
        resting_ = true;
      }
      continue;
    }
    // Realtime: step while simulation time is behind the wall clock, then sleep.
    const WallClock::time_point now = WallClock::now();
    const double t = state_.getTime();
    const double target = anchor_sim + seconds(now - anchor_wall);
    if (target - t > tuning_.realtime_max_lag_s) {
      anchor_sim = t;  // too slow to keep up: drop the debt rather than race to repay it
      anchor_wall = now;
      continue;
    }
    if (t + step_s_ <= target) {
      // Catching up. At SCHED_FIFO a thread that never sleeps starves the core: when steps
      // cost more than real time (a heavy scene), give the core away now and then.
      if (now - last_sleep_wall > std::chrono::milliseconds(20)) {
        wake_.wait_for(lock, std::chrono::milliseconds(1), [this] { return stop_ || reset_requested_; });
        last_sleep_wall = WallClock::now();
      }
      continue;
    }
    const auto due = anchor_wall + std::chrono::duration_cast<WallClock::duration>(
                                       std::chrono::duration<double>(t + step_s_ - anchor_sim));
    wake_.wait_until(lock, due, [this] { return stop_ || reset_requested_ || wake_requested_; });
    last_sleep_wall = WallClock::now();
  }
}

bool SimDriver::step() {
  mb_.system().realize(state_, SimTK::Stage::Velocity);
  bool moving = false;
  {
    std::lock_guard lock(mutex_);
    moving = control_locked();
  }
  integrate();
  step_count_.fetch_add(1, std::memory_order_relaxed);
  return moving;
}

bool SimDriver::control_locked() {
  const double t = state_.getTime();
  const std::vector<ActuatedJoint>& joints = mb_.joints();
  bool moving = false;
  wake_requested_ = false;

  // References of the arm groups: the running trajectory, or the held position.
  for (GroupSlot& slot : groups_) {
    const std::size_t n = slot.joints.size();
    if (slot.phase == hal::TrajectoryPhase::Executing && slot.trajectory) {
      moving = true;
      const hal::Trajectory& trajectory = *slot.trajectory;
      if (!slot.started) {
        slot.started = true;
        slot.start_s = t;
      }
      const double tau = t - slot.start_s;
      const double duration = trajectory.duration_s();
      trajectory.sample(tau, slot.position, slot.velocity);
      trajectory.sample(tau + step_s_, slot.position_next, slot.velocity_next);
      for (std::size_t k = 0; k < n; ++k) {
        const auto j = static_cast<std::size_t>(slot.joints[k]);
        q_ref_[j] = slot.position[k];
        qd_ref_[j] = slot.velocity[k];
        qdd_ref_[j] = (slot.velocity_next[k] - slot.velocity[k]) / step_s_;
      }
      slot.progress = duration > 0 ? std::min(1.0, tau / duration) : 1.0;
      if (tau >= duration) {
        const std::vector<double>& goal = trajectory.points.back().position_rad;
        double worst = 0;
        for (std::size_t k = 0; k < n; ++k) {
          const auto j = static_cast<std::size_t>(slot.joints[k]);
          worst = std::max(worst, std::abs(state_.getQ()[joints[j].q_index] - goal[k]));
        }
        if (worst <= tuning_.goal_tolerance_rad) {
          slot.phase = hal::TrajectoryPhase::Succeeded;
          slot.hold = goal;  // same size: no allocation
        } else if (tau > duration + tuning_.settle_timeout_s) {
          slot.phase = hal::TrajectoryPhase::Aborted;
          slot.reason = "goal tolerance not reached after the settle time";  // fits the reserved capacity
          for (std::size_t k = 0; k < n; ++k) {
            slot.hold[k] = state_.getQ()[joints[static_cast<std::size_t>(slot.joints[k])].q_index];
          }
        }
      }
    } else {
      for (std::size_t k = 0; k < n; ++k) {
        const auto j = static_cast<std::size_t>(slot.joints[k]);
        q_ref_[j] = slot.hold[k];
        qd_ref_[j] = 0;
        qdd_ref_[j] = 0;
      }
    }
  }

  // Grippers: a smooth (cubic) width profile over the motion time; fingers share the width.
  for (GripperSlot& slot : grippers_) {
    if (!slot.started) {
      slot.started = true;
      slot.start_s = t;
    }
    const double elapsed = t - slot.start_s;
    const double s = slot.duration_s > 0 ? std::clamp(elapsed / slot.duration_s, 0.0, 1.0) : 1.0;
    const double delta = slot.target_width_m - slot.from_width_m;
    const double width = slot.from_width_m + delta * (3 * s * s - 2 * s * s * s);
    const double width_dot = s < 1 && slot.duration_s > 0 ? delta * (6 * s - 6 * s * s) / slot.duration_s : 0.0;
    const double width_ddot =
        s < 1 && slot.duration_s > 0 ? delta * (6 - 12 * s) / (slot.duration_s * slot.duration_s) : 0.0;
    const double share = 1.0 / static_cast<double>(slot.fingers.size());
    for (int f : slot.fingers) {
      q_ref_[static_cast<std::size_t>(f)] = width * share;
      qd_ref_[static_cast<std::size_t>(f)] = width_dot * share;
      qdd_ref_[static_cast<std::size_t>(f)] = width_ddot * share;
    }
    if (!is_final(slot.phase)) {
      moving = true;
      const bool there = std::abs(gripper_width_locked(slot) - slot.target_width_m) <= tuning_.gripper_tolerance_m;
      if (s >= 1 && (there || elapsed > slot.duration_s + tuning_.settle_timeout_s)) {
        // The real hand reports only open/closed (DIO), so a blocked finger ends the motion too.
        slot.phase = slot.target_width_m >= slot.gripper->open_width_m - 1e-9 ? hal::GripperPhase::Open
                                                                              : hal::GripperPhase::Closed;
      }
    }
  }
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const ActuatedJoint& joint = joints[j];
    if (joint.mimic_of < 0) continue;
    const auto m = static_cast<std::size_t>(joint.mimic_of);
    q_ref_[j] = joint.mimic_multiplier * q_ref_[m] + joint.mimic_offset;
    qd_ref_[j] = joint.mimic_multiplier * qd_ref_[m];
    qdd_ref_[j] = joint.mimic_multiplier * qdd_ref_[m];
  }

  // Computed torque: the efforts that give every joint the reference acceleration plus a
  // critically damped PD correction, by inverse dynamics with gravity and the URDF
  // damping; then the actuators' effort limits. (Our own Newton-Euler: Simbody's
  // calcResidualForceIgnoringConstraints allocates on every call.)
  const SimTK::Vector& q = state_.getQ();
  const SimTK::Vector& u = state_.getU();
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const ActuatedJoint& joint = joints[j];
    const double error = q_ref_[j] - q[joint.q_index];
    const double error_dot = qd_ref_[j] - u[joint.u_index];
    udot_desired_[joint.u_index] = qdd_ref_[j] + kp_ * error + kd_ * error_dot;
    applied_mobility_[joint.u_index] = -joint.damping * u[joint.u_index];
    if (std::abs(u[joint.u_index]) > tuning_.rest_speed || std::abs(error) > tuning_.rest_error) moving = true;
  }
  inverse_dynamics_.calc(state_, udot_desired_, applied_mobility_, residual_);
  efforts_clamped_ = false;
  for (const ActuatedJoint& joint : joints) {
    const double limit = joint.effort_limit > 0 ? joint.effort_limit : SimTK::Infinity;
    effort_[joint.u_index] = std::clamp(residual_[joint.u_index], -limit, limit);
    efforts_clamped_ = efforts_clamped_ || effort_[joint.u_index] != residual_[joint.u_index];
  }
  mb_.efforts().setAllMobilityForces(state_, effort_);

  write_snapshot_locked();
  return moving;
}

void SimDriver::integrate() {
  // Semi-explicit (symplectic) Euler, as SimTK::SemiExplicitEulerIntegrator does it:
  // u1 = u0 + h udot(q0, u0), q1 = q0 + h N(q0) u1. Written out so that efforts set
  // between steps and jumps of time at rest need no integrator reinitialisation.
  // With every effort within its limit, the efforts are the exact inverse dynamics of the
  // desired accelerations, so forward dynamics would return those (to round-off: the inverse
  // dynamics agrees with Simbody's to 1e-9). Simbody's forward dynamics is needed only when a
  // limit cut an effort; skipping it otherwise more than halves the cost of a step.
  const int nu = state_.getNU();
  if (efforts_clamped_) {
    mb_.system().realize(state_, SimTK::Stage::Acceleration);
    const SimTK::Vector& udot = state_.getUDot();
    for (int i = 0; i < nu; ++i) udot_[i] = udot[i];
  } else {
    for (int i = 0; i < nu; ++i) udot_[i] = udot_desired_[i];
  }
  SimTK::Vector& u = state_.updU();
  for (int i = 0; i < nu; ++i) u[i] += step_s_ * udot_[i];
  mb_.matter().multiplyByN(state_, false, state_.getU(), qdot_);
  SimTK::Vector& q = state_.updQ();
  for (int i = 0; i < state_.getNQ(); ++i) q[i] += step_s_ * qdot_[i];
  state_.updTime() += step_s_;
}

void SimDriver::write_snapshot_locked() {
  // Called with the state realized to at least Velocity stage.
  snapshot_.time_s = state_.getTime();
  const std::vector<ActuatedJoint>& joints = mb_.joints();
  for (std::size_t j = 0; j < joints.size(); ++j) {
    snapshot_.position[j] = state_.getQ()[joints[j].q_index];
    snapshot_.velocity[j] = state_.getU()[joints[j].u_index];
    snapshot_.effort[j] = effort_[joints[j].u_index];
  }
  for (std::size_t l = 0; l < mb_.links().size(); ++l) snapshot_.link_pose[l] = mb_.link_pose(state_, static_cast<int>(l));
}

void SimDriver::apply_reset_locked() {
  const std::vector<ActuatedJoint>& joints = mb_.joints();
  const std::vector<hal::Joint>& model_joints = model().joints();
  SimTK::Vector& q = state_.updQ();
  for (std::size_t j = 0; j < joints.size(); ++j) {
    q_ref_[j] = j < model_joints.size() ? model_joints[j].initial_position_rad : 0.0;
    qd_ref_[j] = 0;
    qdd_ref_[j] = 0;
  }
  for (GripperSlot& slot : grippers_) {
    slot.from_width_m = slot.target_width_m = slot.gripper->open_width_m;
    slot.duration_s = 0;
    slot.started = true;
    slot.phase = hal::GripperPhase::Open;
    for (int f : slot.fingers) q_ref_[static_cast<std::size_t>(f)] = slot.gripper->open_width_m / slot.fingers.size();
  }
  for (std::size_t j = 0; j < joints.size(); ++j) {
    if (joints[j].mimic_of >= 0) {
      q_ref_[j] = joints[j].mimic_multiplier * q_ref_[static_cast<std::size_t>(joints[j].mimic_of)] + joints[j].mimic_offset;
    }
    q[joints[j].q_index] = q_ref_[j];
  }
  state_.updU() = 0;
  for (GroupSlot& slot : groups_) {
    if (slot.phase == hal::TrajectoryPhase::Executing) {
      slot.phase = hal::TrajectoryPhase::Aborted;
      slot.reason = "reset: the simulation put the robot back in its initial pose";
    }
    for (std::size_t k = 0; k < slot.joints.size(); ++k) slot.hold[k] = q_ref_[static_cast<std::size_t>(slot.joints[k])];
  }
  effort_ = 0;
  mb_.system().realize(state_, SimTK::Stage::Velocity);
  write_snapshot_locked();
  std::fill(snapshot_.velocity.begin(), snapshot_.velocity.end(), 0.0);
}

void SimDriver::abort_all_locked(const std::string& reason) {
  for (GroupSlot& slot : groups_) {
    if (slot.phase == hal::TrajectoryPhase::Executing) {
      slot.phase = hal::TrajectoryPhase::Aborted;
      slot.reason = reason;
    }
    for (std::size_t k = 0; k < slot.joints.size(); ++k) {
      slot.hold[k] = snapshot_.position[static_cast<std::size_t>(slot.joints[k])];
    }
  }
}

double SimDriver::now_locked() const {
  if (resting_) return rest_sim_s_ + seconds(WallClock::now() - rest_wall_);
  return snapshot_.time_s;
}

double SimDriver::gripper_width_locked(const GripperSlot& slot) const {
  double width = 0;
  for (int f : slot.fingers) width += snapshot_.position[static_cast<std::size_t>(f)];
  return width;
}

// --- SimulationControl ----------------------------------------------------------------------

hal::Status SimDriver::reset_robot() {
  if (state() == hal::LifecycleState::Finalized) return hal::Status::failure("the sim driver is shut down");
  std::unique_lock lock(mutex_);
  if (!running_) {
    apply_reset_locked();
    return hal::Status::success();
  }
  const std::uint64_t generation = reset_generation_;
  reset_requested_ = true;
  wake_requested_ = true;
  wake_.notify_all();
  if (!reset_done_.wait_for(lock, std::chrono::seconds(5), [&] { return reset_generation_ != generation; })) {
    return hal::Status::failure("reset: the physics thread did not answer within 5 s");
  }
  return hal::Status::success();
}

double SimDriver::real_time_factor() {
  std::lock_guard lock(mutex_);
  const WallClock::time_point wall = WallClock::now();
  const double sim = now_locked();
  const double wall_s = seconds(wall - rtf_wall_);
  const double factor = wall_s > 0 ? (sim - rtf_sim_s_) / wall_s : 0.0;
  rtf_wall_ = wall;
  rtf_sim_s_ = sim;
  return factor;
}

bool SimDriver::resting() const {
  std::lock_guard lock(mutex_);
  return resting_;
}

std::optional<Eigen::Isometry3d> SimDriver::link_pose(const std::string& link) const {
  const int index = mb_.link_index(link);
  if (index < 0) return std::nullopt;
  std::lock_guard lock(mutex_);
  return snapshot_.link_pose[static_cast<std::size_t>(index)];
}

// --- state ----------------------------------------------------------------------------------

bool SimDriver::do_wait_for_state_after(double stamp_s, double timeout_s) {
  std::unique_lock lock(mutex_);
  return stepped_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                           [&] { return stop_ || snapshot_.time_s > stamp_s; }) &&
         snapshot_.time_s > stamp_s;
}

double SimDriver::do_now_s() const {
  std::lock_guard lock(mutex_);
  return now_locked();
}

hal::Status SimDriver::do_read_joint_states(hal::JointStateSample& out) {
  const std::size_t n = model().joints().size();
  out.position_rad.resize(n);
  out.velocity_rad_s.resize(n);
  out.effort_nm.resize(n);
  std::lock_guard lock(mutex_);
  out.stamp_s = now_locked();
  for (std::size_t j = 0; j < n; ++j) {
    out.position_rad[j] = snapshot_.position[j];
    out.velocity_rad_s[j] = snapshot_.velocity[j];
    out.effort_nm[j] = snapshot_.effort[j];
  }
  return hal::Status::success();
}

hal::Status SimDriver::do_read_gripper(const hal::Gripper& gripper, hal::GripperStateSample& out) {
  std::lock_guard lock(mutex_);
  for (const GripperSlot& slot : grippers_) {
    if (slot.gripper->hand != gripper.hand) continue;
    out.stamp_s = now_locked();
    out.phase = slot.phase;
    out.width_m = gripper_width_locked(slot);
    return hal::Status::success();
  }
  return hal::Status::failure("no gripper '" + gripper.hand + "' in the simulation");
}

hal::Status SimDriver::do_capture_image(const hal::CameraSpec& camera, hal::CameraImage& out) {
  const int frame = mb_.link_index(camera.optical_frame);
  if (frame < 0) {
    return hal::Status::failure("camera '" + camera.name + "': frame '" + camera.optical_frame + "' is not a link");
  }
  std::lock_guard render_lock(render_mutex_);
  {
    std::lock_guard lock(mutex_);
    std::copy(snapshot_.link_pose.begin(), snapshot_.link_pose.end(), render_poses_.begin());
    out.stamp_s = now_locked();
  }
  const hal::CameraIntrinsics intrinsics = hal::intrinsics_of(camera);
  PinholeCamera pinhole;
  pinhole.world_from_optical = render_poses_[static_cast<std::size_t>(frame)];
  pinhole.width_px = intrinsics.width_px;
  pinhole.height_px = intrinsics.height_px;
  pinhole.fx_px = intrinsics.fx_px;
  pinhole.fy_px = intrinsics.fy_px;
  pinhole.cx_px = intrinsics.cx_px;
  pinhole.cy_px = intrinsics.cy_px;
  renderer_.render(pinhole, render_poses_, {}, out.rgb);
  out.width_px = pinhole.width_px;
  out.height_px = pinhole.height_px;
  out.world_from_optical = pinhole.world_from_optical;
  return hal::Status::success();
}

hal::TrajectoryProgress SimDriver::do_trajectory_progress(const hal::JointGroup& group) const {
  std::lock_guard lock(mutex_);
  for (const GroupSlot& slot : groups_) {
    if (slot.group->name != group.name) continue;
    hal::TrajectoryProgress progress;
    progress.phase = slot.phase;
    progress.trajectory_id = slot.id;
    progress.progress = slot.progress;
    progress.reason = slot.reason;
    return progress;
  }
  return {};
}

// --- commands -------------------------------------------------------------------------------

hal::Status SimDriver::do_execute_trajectory(const hal::Trajectory& trajectory, std::uint64_t trajectory_id) {
  std::lock_guard lock(mutex_);
  for (GroupSlot& slot : groups_) {
    if (slot.group->name != trajectory.group) continue;
    // A running trajectory is replaced (preempted): the new one starts from where the
    // group is, which is its start_position_rad.
    slot.trajectory = trajectory;
    slot.id = trajectory_id;
    slot.phase = hal::TrajectoryPhase::Executing;
    slot.reason.clear();
    slot.started = false;
    slot.progress = 0;
    wake_requested_ = true;
    wake_.notify_all();
    return hal::Status::success();
  }
  return hal::Status::failure("no group '" + trajectory.group + "' in the simulation");
}

hal::Status SimDriver::do_command_gripper(const hal::Gripper& gripper, hal::GripperAction action) {
  std::lock_guard lock(mutex_);
  for (GripperSlot& slot : grippers_) {
    if (slot.gripper->hand != gripper.hand) continue;
    const double target = action == hal::GripperAction::Open ? gripper.open_width_m : gripper.closed_width_m;
    const double from = gripper_width_locked(slot);
    const double stroke = std::abs(gripper.open_width_m - gripper.closed_width_m);
    slot.from_width_m = from;
    slot.target_width_m = target;
    slot.duration_s = stroke > 0 ? gripper.motion_time_s * std::abs(target - from) / stroke : 0.0;
    slot.started = false;
    const bool there = slot.duration_s <= 0;
    if (action == hal::GripperAction::Open) {
      slot.phase = there ? hal::GripperPhase::Open : hal::GripperPhase::Opening;
    } else {
      slot.phase = there ? hal::GripperPhase::Closed : hal::GripperPhase::Closing;
    }
    wake_requested_ = true;
    wake_.notify_all();
    return hal::Status::success();
  }
  return hal::Status::failure("no gripper '" + gripper.hand + "' in the simulation");
}

// --- factory --------------------------------------------------------------------------------

std::unique_ptr<hal::Driver> make_sim_driver(std::shared_ptr<const hal::RobotModel> model,
                                             const SimSettings& settings) {
  return std::make_unique<SimDriver>(std::move(model), settings);
}

void register_sim_driver(hal::DriverRegistry& registry) {
  registry.add("sim", [](std::shared_ptr<const hal::RobotModel> model, const hal::DriverConfig& config) {
    return make_sim_driver(std::move(model), parse_sim_settings(config));
  });
}

}  // namespace nuno::sim
