#include "sim_driver_impl.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include <pthread.h>
#include <sched.h>

#include <urdf_model/model.h>

#include "nuno/hal/kinematics.hpp"

namespace nuno::sim {
namespace {

double seconds(std::chrono::steady_clock::duration d) { return std::chrono::duration<double>(d).count(); }

bool is_final(hal::GripperPhase p) { return p == hal::GripperPhase::Open || p == hal::GripperPhase::Closed; }

// 2D cross product of (b - a) and (p - a).
double cross2(double ax, double ay, double bx, double by, double px, double py) {
  return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}

}  // namespace

ClothSettings cloth_settings_from_urdf(const hal::RobotModel& model) {
  ClothSettings settings;
  const urdf::LinkConstSharedPtr link = model.urdf().getLink("table");
  if (!link) return settings;
  urdf::GeometrySharedPtr geometry;
  urdf::Pose origin;
  if (link->collision && link->collision->geometry) {
    geometry = link->collision->geometry;
    origin = link->collision->origin;
  } else if (link->visual && link->visual->geometry) {
    geometry = link->visual->geometry;
    origin = link->visual->origin;
  }
  if (!geometry || geometry->type != urdf::Geometry::BOX) return settings;
  const auto& box = static_cast<const urdf::Box&>(*geometry);
  Eigen::Isometry3d link_from_box = Eigen::Isometry3d::Identity();
  link_from_box.translation() = Eigen::Vector3d(origin.position.x, origin.position.y, origin.position.z);
  link_from_box.linear() =
      Eigen::Quaterniond(origin.rotation.w, origin.rotation.x, origin.rotation.y, origin.rotation.z).toRotationMatrix();
  // The table is fixed to the root: any joint positions give its pose.
  const Eigen::Isometry3d world_from_box =
      hal::link_pose(model, "table", model.initial_positions_rad()) * link_from_box;
  const Eigen::Matrix3d r = world_from_box.linear();
  if (std::abs(r(2, 2) - 1.0) > 1e-6) return settings;  // tilted: not a table top
  // Axis-aligned extent: exact when the box is turned about z by a multiple of 90 degrees.
  const Eigen::Vector3d half = r.cwiseAbs() * Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z) * 0.5;
  const Eigen::Vector3d center = world_from_box.translation();
  settings.table_height_m = center.z() + half.z();
  settings.table_min_xy_m = center.head<2>() - half.head<2>();
  settings.table_max_xy_m = center.head<2>() + half.head<2>();
  return settings;
}

double covered_area_m2(std::span<const double> xyz, std::span<const std::array<std::uint32_t, 3>> triangles,
                       const ClothSettings& table, double cell_m, std::vector<std::uint8_t>& grid) {
  const std::size_t n = xyz.size() / 3;
  if (n == 0 || !(cell_m > 0)) return 0.0;
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (std::size_t p = 0; p < n; ++p) {
    lo = lo.cwiseMin(Eigen::Vector2d(xyz[3 * p], xyz[3 * p + 1]));
    hi = hi.cwiseMax(Eigen::Vector2d(xyz[3 * p], xyz[3 * p + 1]));
  }
  lo = lo.cwiseMax(table.table_min_xy_m);
  hi = hi.cwiseMin(table.table_max_xy_m);
  if (!(lo.x() < hi.x() && lo.y() < hi.y())) return 0.0;
  const auto nx = static_cast<long>(std::ceil((hi.x() - lo.x()) / cell_m));
  const auto ny = static_cast<long>(std::ceil((hi.y() - lo.y()) / cell_m));
  grid.assign(static_cast<std::size_t>(nx * ny), 0);
  std::size_t covered = 0;
  for (const auto& t : triangles) {
    const double ax = xyz[3 * t[0]], ay = xyz[3 * t[0] + 1];
    const double bx = xyz[3 * t[1]], by = xyz[3 * t[1] + 1];
    const double cx = xyz[3 * t[2]], cy = xyz[3 * t[2] + 1];
    const double area = cross2(ax, ay, bx, by, cx, cy);
    if (area == 0) continue;  // seen edge-on from above
    const double sign = area > 0 ? 1.0 : -1.0;
    // Cells whose centre lies inside the projected triangle (either winding).
    const long i0 = std::max(0L, static_cast<long>(std::floor((std::min({ax, bx, cx}) - lo.x()) / cell_m)));
    const long i1 = std::min(nx - 1, static_cast<long>(std::floor((std::max({ax, bx, cx}) - lo.x()) / cell_m)));
    const long j0 = std::max(0L, static_cast<long>(std::floor((std::min({ay, by, cy}) - lo.y()) / cell_m)));
    const long j1 = std::min(ny - 1, static_cast<long>(std::floor((std::max({ay, by, cy}) - lo.y()) / cell_m)));
    for (long j = j0; j <= j1; ++j) {
      const double py = lo.y() + (static_cast<double>(j) + 0.5) * cell_m;
      for (long i = i0; i <= i1; ++i) {
        const double px = lo.x() + (static_cast<double>(i) + 0.5) * cell_m;
        if (sign * cross2(ax, ay, bx, by, px, py) < 0 || sign * cross2(bx, by, cx, cy, px, py) < 0 ||
            sign * cross2(cx, cy, ax, ay, px, py) < 0)
          continue;
        std::uint8_t& cell = grid[static_cast<std::size_t>(j * nx + i)];
        covered += cell == 0;
        cell = 1;
      }
    }
  }
  return static_cast<double>(covered) * cell_m * cell_m;
}

SimDriver::SimDriver(std::shared_ptr<const hal::RobotModel> model, SimSettings settings, SimTuning tuning,
                     std::optional<ClothSettings> cloth)
    : hal::Driver(model),
      settings_(std::move(settings)),
      tuning_(tuning),
      step_s_(1.0 / settings_.physics_rate_hz),
      kp_(0),
      kd_(0),
      mb_(*model),
      inverse_dynamics_(mb_),
      cloth_settings_(cloth ? *cloth : cloth_settings_from_urdf(*model)),
      cloth_(cloth_settings_) {
  // Keep the servo well inside what an explicit step can follow at low physics rates.
  const double wn = std::min(tuning_.natural_frequency_rad_s, 0.2 * settings_.physics_rate_hz);
  kp_ = wn * wn;
  kd_ = 2 * wn;

  state_ = mb_.default_state();
  const int nu = state_.getNU();
  // integrate() takes qdot = u, true of the Pin and Slider mobilizers UrdfMultibody builds.
  if (state_.getNQ() != nu) throw std::logic_error("SimDriver: a mobilizer with qdot != u");
  udot_desired_.resize(nu);
  applied_mobility_.resize(nu);
  residual_.resize(nu);
  effort_.resize(nu);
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
    slot.tool_link = mb_.link_index(gripper.link);
    if (slot.tool_link < 0) throw hal::ModelError("gripper '" + gripper.hand + "': link '" + gripper.link + "' not found");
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
  for (const LinkBody& link : mb_.links()) {
    link_body_.push_back(static_cast<int>(link.mobod.isValid() ? link.mobod : SimTK::MobilizedBodyIndex(0)));
    body_from_link_.push_back(to_eigen(link.body_from_link));
  }
  render_poses_ = snapshot_.link_pose;

  std::vector<std::string> link_names;
  for (const LinkBody& link : mb_.links()) link_names.push_back(link.name);
  renderer_.add_urdf_visuals(this->model().urdf(), link_names);

  // The cloth: stepped every cloth_every_ physics steps, starting flat green-up where the
  // flat scenes put it. Everything its coupling needs is allocated here, once.
  cloth_every_ = std::max(1, static_cast<int>(std::lround(settings_.physics_rate_hz / tuning_.cloth_rate_hz)));
  cloth_every_ = std::min(cloth_every_, std::max(1, static_cast<int>(0.1 / step_s_)));  // Cloth::step takes dt <= 0.1 s
  cloth_dt_s_ = cloth_every_ * step_s_;
  cloth_.reset_flat(tuning_.flat_scene_center_m, 0.0, false);
  const auto capacity = static_cast<std::size_t>(cloth_settings_.max_grasped);
  hand_grasps_.resize(grippers_.size());
  for (HandGrasp& hand : hand_grasps_) {
    hand.particles.reserve(capacity);
    hand.offsets_tool_m.reserve(capacity);
  }
  grasp_particles_.reserve(capacity);
  grasp_targets_m_.reserve(capacity);
  nearest_.reserve(cloth_.positions().size());
  tool_poses_.assign(grippers_.size(), Eigen::Isometry3d::Identity());
  cloth_snapshot_.positions.assign(cloth_.positions().begin(), cloth_.positions().end());
  cloth_rest_x_ = cloth_snapshot_.positions;
  cloth_snapshot_.held.resize(grippers_.size());
  for (auto& held : cloth_snapshot_.held) held.reserve(capacity);
  write_cloth_shape_locked();
  update_cloth_mesh(cloth_, cloth_mesh_);
  cloth_mesh_generation_ = cloth_snapshot_.generation;
  if (!this->model().cameras().empty()) truth_camera_ = &this->model().cameras().front();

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
    if (reset_requested_ || pending_cloth_) {
      if (reset_requested_) apply_reset_locked();
      install_pending_cloth_locked();
      reset_requested_ = false;
      ++reset_generation_;
      reset_done_.notify_all();
    }
    if (resting_) {
      wake_.wait(lock, [this] { return stop_ || wake_requested_ || reset_requested_ || pending_cloth_; });
      if (stop_) break;
      // The robot stood still meanwhile; its time went on at rest_time_scale x the wall clock.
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
      if (!moving && !wake_requested_ && !reset_requested_ && !pending_cloth_) {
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
  // No Simbody realization here: the inverse dynamics computes the kinematics it and the
  // snapshot need (integrate() realizes only when an effort limit needs forward dynamics).
  bool moving = false;
  {
    std::lock_guard lock(mutex_);
    moving = control_locked();
    for (std::size_t k = 0; k < grippers_.size(); ++k)
      tool_poses_[k] = snapshot_.link_pose[static_cast<std::size_t>(grippers_[k].tool_link)];
    // Grasps and releases in the same step as the gripper's phase change, so that whoever
    // sees a hand Closed also sees what it holds.
    cloth_changed_ = grasp_and_release_locked();
    if (moving) ++scene_version_;
  }
  integrate();
  step_count_.fetch_add(1, std::memory_order_relaxed);
  const bool cloth_moving = step_cloth(moving);
  return moving || cloth_moving;
}

// --- the cloth ------------------------------------------------------------------------------

bool SimDriver::grasp_and_release_locked() {
  bool changed = false;  // a hand let go or took hold
  for (std::size_t k = 0; k < grippers_.size(); ++k) {
    GripperSlot& slot = grippers_[k];
    if (slot.release_due && !hand_grasps_[k].particles.empty()) {
      hand_grasps_[k].particles.clear();
      hand_grasps_[k].offsets_tool_m.clear();
      changed = true;
    }
    slot.release_due = false;
  }
  for (std::size_t k = 0; k < grippers_.size(); ++k) {
    GripperSlot& slot = grippers_[k];
    if (slot.grasp_due && hand_grasps_[k].particles.empty()) {
      grasp_with(k, tool_poses_[k]);
      changed = changed || !hand_grasps_[k].particles.empty();
    }
    slot.grasp_due = false;
  }
  if (changed) {
    regrasp();
    write_cloth_snapshot_locked();
  }
  return changed;
}

bool SimDriver::step_cloth(bool robot_moving) {
  const bool changed = cloth_changed_;
  bool grasped = false;
  for (const HandGrasp& hand : hand_grasps_) grasped = grasped || !hand.particles.empty();
  if (changed || (grasped && robot_moving)) {
    // A hand holding the cloth may have moved it: wake it and let it settle anew.
    cloth_awake_ = true;
    cloth_rest_s_ = -1;
    cloth_free_s_ = 0;
  }
  if (!cloth_awake_) return false;
  if (--steps_to_cloth_ > 0) return true;
  steps_to_cloth_ = cloth_every_;
  if (grasped) {
    // The held particles follow their hands rigidly: targets at the tools' latest poses.
    grasp_targets_m_.clear();
    for (std::size_t k = 0; k < hand_grasps_.size(); ++k)
      for (const Eigen::Vector3d& offset : hand_grasps_[k].offsets_tool_m) grasp_targets_m_.push_back(tool_poses_[k] * offset);
    cloth_.move_grasped(grasp_targets_m_);
  }
  cloth_.step(cloth_dt_s_);
  cloth_step_count_.fetch_add(1, std::memory_order_relaxed);
  // Asleep once nothing moved for a while, or some time after the last disturbance (a pile
  // can keep creeping: see Cloth's known limits).
  const auto x = cloth_.positions();
  const double limit2 = tuning_.cloth_rest_motion_m * tuning_.cloth_rest_motion_m;
  bool moved = cloth_rest_s_ < 0;  // no window yet: one starts here
  for (std::size_t p = 0; p < x.size() && !moved; ++p) moved = (x[p] - cloth_rest_x_[p]).squaredNorm() > limit2;
  if (moved) {
    std::copy(x.begin(), x.end(), cloth_rest_x_.begin());
    cloth_rest_s_ = 0;
  } else {
    cloth_rest_s_ += cloth_dt_s_;
  }
  cloth_free_s_ += cloth_dt_s_;
  if (cloth_rest_s_ >= tuning_.cloth_rest_time_s || cloth_free_s_ >= tuning_.cloth_settle_timeout_s) {
    cloth_awake_ = false;
    steps_to_cloth_ = 0;  // step at once when woken
    if (settings_.put_back_fallen_cloth && !grasped && fallen_off_table()) {
      // What an assistant would do: lay it out again where the flat scenes put it (a
      // garment where its scene did, front up).
      if (cloth_layout_.garment)
        cloth_.reset_flat(cloth_layout_.placed.center_xy_m, cloth_layout_.placed.yaw_rad, true);
      else
        cloth_.reset_flat(tuning_.flat_scene_center_m, 0.0, false);
      cloth_awake_ = true;
      cloth_rest_s_ = -1;
      cloth_free_s_ = 0;
      fallen_cloth_put_back_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  std::lock_guard lock(mutex_);
  write_cloth_snapshot_locked();
  return cloth_awake_;
}

bool SimDriver::fallen_off_table() const {
  // Mostly not on the table top: on the floor, or hanging over an edge where the camera
  // cannot see it and the arms cannot reach it.
  const ClothSettings& c = cloth_settings_;
  const double below_z = c.table_height_m - tuning_.fallen_cloth_drop_m;
  const auto x = cloth_.positions();
  std::size_t on_table = 0;
  for (const Eigen::Vector3d& p : x)
    on_table += p.z() >= below_z && p.x() >= c.table_min_xy_m.x() && p.x() <= c.table_max_xy_m.x() &&
                p.y() >= c.table_min_xy_m.y() && p.y() <= c.table_max_xy_m.y();
  return 2 * on_table < x.size();
}

void SimDriver::grasp_with(std::size_t hand, const Eigen::Isometry3d& world_from_tool) {
  // The particles within the grasp radius of the point between the fingertips (the tool
  // frame), nearest first (ties by index), that no other hand holds, up to the capacity left.
  const Eigen::Vector3d point = world_from_tool.translation();
  const double radius = cloth_layout_.garment ? tuning_.garment_grasp_radius_m : tuning_.grasp_radius_m;
  const double r2 = radius * radius;
  const auto x = cloth_.positions();
  nearest_.clear();
  for (std::size_t p = 0; p < x.size(); ++p) {
    const double d2 = (x[p] - point).squaredNorm();
    if (d2 > r2) continue;
    bool taken = false;
    for (const HandGrasp& other : hand_grasps_)
      taken = taken || std::find(other.particles.begin(), other.particles.end(), p) != other.particles.end();
    if (!taken) nearest_.emplace_back(d2, static_cast<std::uint32_t>(p));
  }
  std::sort(nearest_.begin(), nearest_.end());
  std::size_t held = 0;
  for (const HandGrasp& other : hand_grasps_) held += other.particles.size();
  const std::size_t room = static_cast<std::size_t>(cloth_settings_.max_grasped) - held;
  HandGrasp& grasp = hand_grasps_[hand];
  const Eigen::Isometry3d tool_from_world = world_from_tool.inverse();
  for (std::size_t m = 0; m < nearest_.size() && m < room; ++m) {
    grasp.particles.push_back(nearest_[m].second);
    grasp.offsets_tool_m.push_back(tool_from_world * x[nearest_[m].second]);
  }
}

void SimDriver::regrasp() {
  grasp_particles_.clear();
  grasp_targets_m_.clear();
  const auto x = cloth_.positions();
  for (const HandGrasp& hand : hand_grasps_)
    for (std::uint32_t p : hand.particles) {
      grasp_particles_.push_back(p);
      grasp_targets_m_.push_back(x[p]);
    }
  if (grasp_particles_.empty()) {
    cloth_.release();
  } else if (!cloth_.grasp(grasp_particles_, grasp_targets_m_)) {
    // Cannot happen: the particles are distinct, in range and within capacity by construction.
    std::abort();
  }
}

void SimDriver::release_cloth_locked() {
  for (HandGrasp& hand : hand_grasps_) {
    hand.particles.clear();
    hand.offsets_tool_m.clear();
  }
  cloth_.release();
  cloth_awake_ = true;
  cloth_rest_s_ = -1;
  cloth_free_s_ = 0;
  steps_to_cloth_ = 0;
  write_cloth_snapshot_locked();
}

void SimDriver::install_pending_cloth_locked() {
  if (!pending_cloth_) return;
  cloth_ = std::move(*pending_cloth_);
  pending_cloth_.reset();
  cloth_layout_ = pending_layout_;
  // A garment has other particles than the handkerchief: size what follows them (a scene
  // reset is the one time the physics thread allocates).
  cloth_snapshot_.positions.resize(cloth_.particle_count());
  cloth_rest_x_.resize(cloth_.particle_count());
  nearest_.reserve(cloth_.particle_count());  // the grasp search's scratch: no allocation while grasping
  write_cloth_shape_locked();
  release_cloth_locked();  // a placed cloth is held by nobody, and wakes to settle ...
  if (pending_cloth_asleep_) {  // ... unless it already has
    cloth_awake_ = false;
    write_cloth_snapshot_locked();
  }
}

void SimDriver::write_cloth_shape_locked() {
  ClothSnapshot& c = cloth_snapshot_;
  ++c.generation;
  c.layout = cloth_layout_;
  c.triangles.assign(cloth_.triangles().begin(), cloth_.triangles().end());
  c.grid_columns.resize(cloth_.particle_count());
  c.grid_rows.resize(cloth_.particle_count());
  for (std::uint32_t p = 0; p < cloth_.particle_count(); ++p) {
    c.grid_columns[p] = cloth_.grid_column(p);
    c.grid_rows[p] = cloth_.grid_row(p);
  }
  c.columns = cloth_.grid_columns();
  c.rows = cloth_.grid_rows();
}

void SimDriver::write_cloth_snapshot_locked() {
  const auto x = cloth_.positions();
  std::copy(x.begin(), x.end(), cloth_snapshot_.positions.begin());
  bool grasped = false;
  for (std::size_t k = 0; k < hand_grasps_.size(); ++k) {
    cloth_snapshot_.held[k].assign(hand_grasps_[k].particles.begin(), hand_grasps_[k].particles.end());
    grasped = grasped || !hand_grasps_[k].particles.empty();
  }
  cloth_snapshot_.max_speed_mps = cloth_.max_speed_mps();
  cloth_snapshot_.front_up_share = front_up_share(cloth_);
  cloth_snapshot_.asleep = !cloth_awake_;
  cloth_snapshot_.grasped = grasped;
  ++scene_version_;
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
        slot.grasp_due = slot.phase == hal::GripperPhase::Closed;  // the fingers met: pinch what is between them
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
  const double* const q = elements(state_.getQ());
  const double* const u = elements(state_.getU());
  double* const udot_desired = elements(udot_desired_);
  double* const applied_mobility = elements(applied_mobility_);
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const ActuatedJoint& joint = joints[j];
    const double error = q_ref_[j] - q[joint.q_index];
    const double error_dot = qd_ref_[j] - u[joint.u_index];
    udot_desired[joint.u_index] = qdd_ref_[j] + kp_ * error + kd_ * error_dot;
    applied_mobility[joint.u_index] = -joint.damping * u[joint.u_index];
    if (std::abs(u[joint.u_index]) > tuning_.rest_speed || std::abs(error) > tuning_.rest_error) moving = true;
  }
  inverse_dynamics_.calc(state_, udot_desired_, applied_mobility_, residual_);
  efforts_clamped_ = false;
  const double* const residual = elements(residual_);
  double* const effort = elements(effort_);
  for (const ActuatedJoint& joint : joints) {
    const double limit = joint.effort_limit > 0 ? joint.effort_limit : SimTK::Infinity;
    effort[joint.u_index] = std::clamp(residual[joint.u_index], -limit, limit);
    efforts_clamped_ = efforts_clamped_ || effort[joint.u_index] != residual[joint.u_index];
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
  if (efforts_clamped_) mb_.system().realize(state_, SimTK::Stage::Acceleration);
  // Read after updU() below: invalidating a stage keeps the cached udot's storage and values.
  const double* const udot = elements(efforts_clamped_ ? state_.getUDot() : udot_desired_);
  double* const u = elements(state_.updU());
  for (int i = 0; i < nu; ++i) u[i] += step_s_ * udot[i];
  // Pin and Slider mobilizers only (UrdfMultibody): N is the identity, qdot = u, and no
  // realization is needed for it.
  double* const q = elements(state_.updQ());
  for (int i = 0; i < nu; ++i) q[i] += step_s_ * u[i];
  state_.updTime() += step_s_;
}

void SimDriver::write_snapshot_locked() {
  // Called with inverse_dynamics_'s kinematics updated for the state.
  snapshot_.time_s = state_.getTime();
  const std::vector<ActuatedJoint>& joints = mb_.joints();
  const double *const q = elements(state_.getQ()), *const u = elements(state_.getU());
  const double* const effort = elements(effort_);
  for (std::size_t j = 0; j < joints.size(); ++j) {
    snapshot_.position[j] = q[joints[j].q_index];
    snapshot_.velocity[j] = u[joints[j].u_index];
    snapshot_.effort[j] = effort[joints[j].u_index];
  }
  for (std::size_t l = 0; l < mb_.links().size(); ++l)
    snapshot_.link_pose[l] = inverse_dynamics_.body_pose(link_body_[l]) * body_from_link_[l];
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
  ++scene_version_;  // the robot jumped to its initial pose: cameras draw it anew
  inverse_dynamics_.update_kinematics(state_);
  write_snapshot_locked();
  std::fill(snapshot_.velocity.begin(), snapshot_.velocity.end(), 0.0);
  for (GripperSlot& slot : grippers_) slot.grasp_due = slot.release_due = false;
  release_cloth_locked();  // the hands opened: the cloth falls where it is
}

void SimDriver::abort_all_locked(const std::string& reason) {
  for (GroupSlot& slot : groups_) abort_locked(slot, reason);
}

void SimDriver::abort_locked(GroupSlot& slot, const std::string& reason) {
  if (slot.phase == hal::TrajectoryPhase::Executing) {
    slot.phase = hal::TrajectoryPhase::Aborted;
    slot.reason = reason;
  }
  for (std::size_t k = 0; k < slot.joints.size(); ++k) {
    slot.hold[k] = snapshot_.position[static_cast<std::size_t>(slot.joints[k])];
  }
}

hal::Status SimDriver::do_stop_trajectory(const hal::JointGroup& group, const std::string& reason) {
  std::lock_guard lock(mutex_);
  for (GroupSlot& slot : groups_)
    if (slot.group->name == group.name) {
      if (slot.phase == hal::TrajectoryPhase::Executing) abort_locked(slot, reason);
      return hal::Status::success();
    }
  return hal::Status::failure("no group '" + group.name + "' in the simulation");
}

double SimDriver::now_locked() const {
  if (resting_) return rest_sim_s_ + settings_.rest_time_scale * seconds(WallClock::now() - rest_wall_);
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

hal::Status SimDriver::install_cloth(Cloth cloth, ClothLayout layout, bool reset_robot, bool asleep) {
  std::unique_lock lock(mutex_);
  pending_cloth_ = std::move(cloth);
  pending_layout_ = layout;
  pending_cloth_asleep_ = asleep;
  if (!running_) {
    if (reset_robot) apply_reset_locked();
    install_pending_cloth_locked();
    return hal::Status::success();
  }
  const std::uint64_t generation = reset_generation_;
  reset_requested_ = reset_requested_ || reset_robot;
  wake_requested_ = true;
  wake_.notify_all();
  if (!reset_done_.wait_for(lock, std::chrono::seconds(5), [&] { return reset_generation_ != generation; })) {
    return hal::Status::failure("scene reset: the physics thread did not answer within 5 s");
  }
  return hal::Status::success();
}

hal::Status SimDriver::reset_scene(const hal::SceneReset& reset) {
  if (state() == hal::LifecycleState::Finalized) return hal::Status::failure("the sim driver is shut down");
  if (reset.count < 0 || reset.count > hal::SceneReset::kMaxCrumpleActions) {
    return hal::Status::failure("scene reset: count " + std::to_string(reset.count) + " is outside 0.." +
                                std::to_string(hal::SceneReset::kMaxCrumpleActions) +
                                " (fix: ask for at most that many pick-and-drops; the paper's reset is 3)");
  }
  // Computed here, on the caller's thread, so that the physics thread and the readers never
  // wait for a crumple (about a second of wall time per action).
  ClothLayout layout;
  if (reset.kind == hal::SceneKind::Shirt) layout.garment = Garment::Shirt;
  if (reset.kind == hal::SceneKind::Shorts) layout.garment = Garment::Shorts;
  Cloth cloth(layout.garment ? garment_cloth_settings(*layout.garment, cloth_settings_) : cloth_settings_);
  if (layout.garment) {
    // Spread by hand: straight for seed 0, else turned and shifted a little (deterministic).
    layout.placed.center_xy_m = *layout.garment == Garment::Shirt ? tuning_.shirt_center_m : tuning_.shorts_center_m;
    if (reset.seed != 0) {
      std::mt19937_64 rng(reset.seed);
      auto uniform = [&rng] { return 2.0 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1.0; };  // [-1, 1)
      layout.placed.yaw_rad = tuning_.garment_max_yaw_rad * uniform();
      // Drawn y first, then x: the order GCC evaluated them in when the seeds' layouts were
      // measured (docs/folding-task.md); named, so no compiler can swap them.
      const double shift_y = uniform(), shift_x = uniform();
      layout.placed.center_xy_m +=
          Eigen::Vector2d(tuning_.garment_max_shift_x_m * 0.5 * (shift_x + 1), tuning_.garment_max_shift_y_m * shift_y);
    }
    cloth.reset_flat(layout.placed.center_xy_m, layout.placed.yaw_rad, true);
  } else {
    cloth.reset_flat(tuning_.flat_scene_center_m, 0.0, reset.kind == hal::SceneKind::FlatRed);
    if (reset.kind == hal::SceneKind::Crumpled) cloth.crumple(reset.seed, reset.count);
  }
  // Settled here by the driver's own rest rule, so that it arrives asleep: the fast clock
  // rests at once and the first image shows the final scene.
  std::vector<Eigen::Vector3d> window(cloth.positions().begin(), cloth.positions().end());
  const double limit2 = tuning_.cloth_rest_motion_m * tuning_.cloth_rest_motion_m;
  for (double rest_s = 0, t = 0; rest_s < tuning_.cloth_rest_time_s && t < tuning_.cloth_settle_timeout_s;
       t += cloth_dt_s_) {
    cloth.step(cloth_dt_s_);
    const auto x = cloth.positions();
    bool moved = false;
    for (std::size_t p = 0; p < x.size() && !moved; ++p) moved = (x[p] - window[p]).squaredNorm() > limit2;
    if (moved) {
      window.assign(x.begin(), x.end());
      rest_s = 0;
    } else {
      rest_s += cloth_dt_s_;
    }
  }
  return install_cloth(std::move(cloth), layout, true, true);
}

hal::Status SimDriver::place_cloth_flat(const Eigen::Vector2d& center_xy_m, double yaw_rad, bool front_up,
                                        double drop_height_m) {
  if (state() == hal::LifecycleState::Finalized) return hal::Status::failure("the sim driver is shut down");
  Cloth cloth(cloth_settings_);
  cloth.reset_flat(center_xy_m, yaw_rad, front_up, drop_height_m);
  return install_cloth(std::move(cloth), ClothLayout{}, false, false);
}

std::vector<std::uint32_t> SimDriver::grasped_particles(const std::string& hand) const {
  std::lock_guard lock(mutex_);
  for (std::size_t k = 0; k < grippers_.size(); ++k)
    if (grippers_[k].gripper->hand == hand) return cloth_snapshot_.held[k];
  return {};
}

bool SimDriver::read_cloth_state(hal::ClothStateSample& out) {
  std::lock_guard state_lock(cloth_state_mutex_);
  std::uint64_t version = 0;  // of the positions read below
  if (truth_camera_) {
    // The red shares come from the latest labelled render of the truth camera; when the
    // scene moved since, render it anew.
    bool stale = false;
    {
      std::lock_guard render_lock(render_mutex_);
      std::lock_guard lock(mutex_);
      stale = red_share_version_ != scene_version_;
    }
    if (stale) do_capture_image(*truth_camera_, truth_image_);
  }
  {
    std::lock_guard render_lock(render_mutex_);
    std::lock_guard lock(mutex_);
    const ClothSnapshot& c = cloth_snapshot_;
    version = scene_version_;
    out.stamp_s = now_locked();
    out.red_share_of_cloth = red_share_.of_cloth();
    out.red_share_of_image = red_share_.of_image();
    out.front_up_share = c.front_up_share;
    out.max_speed_mps = c.max_speed_mps;
    out.grasped = c.grasped;
    out.settled = c.asleep && !c.grasped;
    out.fallen_cloth_put_back = fallen_cloth_put_back_.load(std::memory_order_relaxed);
    out.grasped_by.clear();
    for (std::size_t k = 0; k < grippers_.size(); ++k)
      if (!c.held[k].empty()) out.grasped_by.push_back(grippers_[k].gripper->hand);
    if (c.generation != cloth_shape_generation_) {
      cloth_triangles_.assign(c.triangles.begin(), c.triangles.end());
      cloth_grid_columns_.assign(c.grid_columns.begin(), c.grid_columns.end());
      cloth_grid_rows_.assign(c.grid_rows.begin(), c.grid_rows.end());
      cloth_columns_ = c.columns;
      cloth_rows_ = c.rows;
      cloth_shape_layout_ = c.layout;
      fold_goal_xy_.clear();
      cloth_shape_generation_ = c.generation;
      covered_area_version_ = ~0ull;
    }
    out.particles_per_side = c.layout.garment ? 0 : cloth_settings_.particles_per_side;
    truth_positions_.assign(c.positions.begin(), c.positions.end());
    out.positions_m.resize(3 * c.positions.size());
    for (std::size_t p = 0; p < c.positions.size(); ++p) {
      out.positions_m[3 * p] = c.positions[p].x();
      out.positions_m[3 * p + 1] = c.positions[p].y();
      out.positions_m[3 * p + 2] = c.positions[p].z();
    }
  }
  // Outside the physics and render locks (the area grid is guarded by cloth_state_mutex_);
  // counted again only when the scene changed.
  if (version != covered_area_version_) {
    covered_area_m2_ = covered_area_m2(out.positions_m, cloth_triangles_, cloth_settings_, 0.0025, area_grid_);
    fold_truth_ = {};
    if (const std::optional<Garment> garment = cloth_shape_layout_.garment) {
      const auto folds = garment_folds(*garment);
      if (fold_goal_xy_.empty()) fold_goal_xy_ = folded_goal_xy(cloth_grid_columns_, cloth_grid_rows_, cloth_columns_, cloth_rows_,
                                                                 cloth_settings_.side_m / (cloth_settings_.particles_per_side - 1),
                                                                 *garment, cloth_shape_layout_.placed);
      fold_truth_ = fold_truth(truth_positions_, cloth_grid_columns_, cloth_grid_rows_, cloth_columns_, cloth_rows_, folds,
                               cloth_triangles_, fold_goal_xy_, area_grid_);
    }
    covered_area_version_ = version;
  }
  out.covered_area_m2 = covered_area_m2_;
  out.fold_names.clear();
  if (cloth_shape_layout_.garment)
    for (const GridFold& f : garment_folds(*cloth_shape_layout_.garment)) out.fold_names.emplace_back(f.name);
  out.fold_distances_m = fold_truth_.fold_distances_m;
  out.goal_silhouette_iou = fold_truth_.goal_silhouette_iou;
  out.folded = fold_truth_.folded;
  return true;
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
  auto last = std::find_if(last_frames_.begin(), last_frames_.end(), [&](const LastFrame& f) { return f.camera == camera.name; });
  if (last == last_frames_.end()) last = last_frames_.insert(last_frames_.end(), LastFrame{camera.name, ~0ull, {}});
  std::uint64_t version = 0;
  double stamp_s = 0;
  {
    std::lock_guard lock(mutex_);
    stamp_s = now_locked();
    version = scene_version_;
    if (version != last->version) {
      std::copy(snapshot_.link_pose.begin(), snapshot_.link_pose.end(), render_poses_.begin());
      const ClothSnapshot& c = cloth_snapshot_;
      if (cloth_mesh_generation_ != c.generation) {
        // Another cloth since the last frame: its triangles and colours.
        const std::optional<Garment> garment = c.layout.garment;
        cloth_mesh_.triangles.assign(c.triangles.begin(), c.triangles.end());
        cloth_mesh_.colors.assign(c.triangles.size(), garment ? garment_front_color(*garment) : kClothFrontColor);
        cloth_mesh_.back_colors.assign(c.triangles.size(), garment ? garment_back_color(*garment) : kClothBackColor);
        cloth_mesh_.vertices.resize(c.positions.size());
        cloth_mesh_generation_ = c.generation;
      }
      const auto& x = cloth_snapshot_.positions;
      for (std::size_t p = 0; p < x.size(); ++p) cloth_mesh_.vertices[p] = x[p].cast<float>();
    }
  }
  if (version == last->version) {
    // Nothing moved since this camera's last frame: the same picture, taken now (the truth
    // camera's red shares are of that frame too).
    out = last->image;
    out.stamp_s = stamp_s;
    return hal::Status::success();
  }
  out.stamp_s = stamp_s;
  const hal::CameraIntrinsics intrinsics = hal::intrinsics_of(camera);
  const PinholeCamera pinhole = pinhole_camera(intrinsics, render_poses_[static_cast<std::size_t>(frame)]);
  // The cloth is world mesh 0: its label image gives the red shares (docs/simulation.md).
  const TriangleMesh* const world_meshes[] = {&cloth_mesh_};
  const bool truth = truth_camera_ && camera.name == truth_camera_->name;
  renderer_.render(pinhole, render_poses_, world_meshes, out.rgb, truth ? &labels_ : nullptr);
  if (truth) {
    red_share_ = red_share(labels_, 0);
    red_share_version_ = version;
  }
  out.width_px = pinhole.width_px;
  out.height_px = pinhole.height_px;
  out.world_from_optical = pinhole.world_from_optical;
  last->version = version;
  last->image = out;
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
      slot.release_due = true;  // the fingers part at once: the cloth is let go now
      slot.grasp_due = false;
    } else {
      slot.phase = there ? hal::GripperPhase::Closed : hal::GripperPhase::Closing;
      slot.grasp_due = there;   // otherwise when the fingers have closed
      slot.release_due = false;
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
