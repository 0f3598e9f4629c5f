#pragma once
// The "sim" driver's class. Internal to the sim module: others use make_sim_driver(), and
// the module's tests and benchmark reach the diagnostics here.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "nuno/hal/simulation_control.hpp"
#include "nuno/sim/renderer.hpp"
#include "nuno/sim/sim_driver.hpp"
#include "inverse_dynamics.hpp"
#include "urdf_multibody.hpp"

namespace nuno::sim {

/// Controller and phase-logic constants (not settings: they shape the simulated robot).
struct SimTuning {
  double natural_frequency_rad_s = 40;   // computed-torque servo bandwidth (critically damped)
  double goal_tolerance_rad = 0.005;     // trajectory succeeds when every joint is this close
  double settle_timeout_s = 1.0;         // after the duration, give up (Aborted) after this
  double gripper_tolerance_m = 0.001;    // gripper Open/Closed when this close to the target
  double rest_speed = 1e-3;              // rad/s or m/s: below this a joint is at rest
  double rest_error = 1e-4;              // rad or m: ... and this close to its reference
  double realtime_max_lag_s = 0.25;      // further behind the wall clock, realtime re-anchors
};

/// The simulated NEXTAGE. One physics thread owns the Simbody state; every other thread
/// sees it through a snapshot taken under mutex_ after each step.
class SimDriver final : public hal::Driver, public hal::SimulationControl {
 public:
  SimDriver(std::shared_ptr<const hal::RobotModel> model, SimSettings settings, SimTuning tuning = {});
  ~SimDriver() override;

  std::string name() const override { return "sim"; }
  std::string clock_mode() const override { return settings_.clock; }
  /// In realtime the physics steps at a steady rate and says when it has; the fast clock
  /// steps far faster than anyone should publish, so the HAL keeps its own timer there.
  bool notifies_new_states() const override { return settings_.clock == "realtime"; }

  hal::Status reset_robot() override;
  double real_time_factor() override;

  /// Physics steps integrated since construction (a resting fast clock adds none).
  std::uint64_t step_count() const { return step_count_.load(std::memory_order_relaxed); }
  /// True while the fast clock rests (nothing moves, nothing is integrated).
  bool resting() const;
  const SimSettings& settings() const { return settings_; }
  const UrdfMultibody& multibody() const { return mb_; }
  /// World pose of a URDF link in the latest snapshot; nullopt for an unknown link.
  std::optional<Eigen::Isometry3d> link_pose(const std::string& link) const;

 private:
  using WallClock = std::chrono::steady_clock;

  struct GroupSlot {
    const hal::JointGroup* group = nullptr;
    std::vector<int> joints;  // into mb_.joints(), group order
    std::optional<hal::Trajectory> trajectory;
    std::uint64_t id = 0;
    hal::TrajectoryPhase phase = hal::TrajectoryPhase::Idle;
    std::string reason;
    bool started = false;       // the physics thread has fixed start_s
    double start_s = 0;
    double progress = 0;
    std::vector<double> hold;   // held position when no trajectory runs, group order
    std::vector<double> position, velocity, position_next, velocity_next;  // sample scratch, group order
  };
  struct GripperSlot {
    const hal::Gripper* gripper = nullptr;
    std::vector<int> fingers;  // into mb_.joints()
    double from_width_m = 0, target_width_m = 0;
    double start_s = 0, duration_s = 0;
    bool started = true;
    hal::GripperPhase phase = hal::GripperPhase::Open;
  };
  struct Snapshot {
    double time_s = 0;
    std::vector<double> position, velocity, effort;  // every mb_ joint
    std::vector<Eigen::Isometry3d> link_pose;        // every mb_ link, world frame
  };

  hal::Status do_configure() override;
  hal::Status do_activate() override;
  hal::Status do_deactivate() override;
  hal::Status do_cleanup() override;
  void do_shutdown() override;
  double do_now_s() const override;
  hal::Status do_read_joint_states(hal::JointStateSample& out) override;
  hal::Status do_read_gripper(const hal::Gripper& gripper, hal::GripperStateSample& out) override;
  hal::Status do_capture_image(const hal::CameraSpec& camera, hal::CameraImage& out) override;
  hal::TrajectoryProgress do_trajectory_progress(const hal::JointGroup& group) const override;
  hal::Status do_execute_trajectory(const hal::Trajectory& trajectory, std::uint64_t trajectory_id) override;
  bool do_wait_for_state_after(double stamp_s, double timeout_s) override;
  hal::Status do_command_gripper(const hal::Gripper& gripper, hal::GripperAction action) override;

  void start_physics();
  void stop_physics();
  void run_physics();
  /// One control step and one integration step. Physics thread only (or no thread).
  /// Returns whether anything still moves.
  bool step();
  /// Under mutex_: phases, references and efforts for the state at its time, and the snapshot.
  bool control_locked();
  void integrate();
  void apply_reset_locked();  // physics thread, or no thread running
  void write_snapshot_locked();
  double now_locked() const;
  double gripper_width_locked(const GripperSlot& slot) const;
  void abort_all_locked(const std::string& reason);

  SimSettings settings_;
  SimTuning tuning_;
  double step_s_;
  double kp_, kd_;

  // Owned by the physics thread (or by whoever holds the driver while it is stopped).
  UrdfMultibody mb_;
  InverseDynamics inverse_dynamics_;
  SimTK::State state_;
  SimTK::Vector udot_desired_, applied_mobility_, residual_, effort_, udot_, qdot_;
  bool efforts_clamped_ = false;  // an effort limit cut this step's computed torque
  std::vector<double> q_ref_, qd_ref_, qdd_ref_;  // every mb_ joint

  // Shared, under mutex_.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable stepped_;  // notified after each step's snapshot
  std::vector<GroupSlot> groups_;
  std::vector<GripperSlot> grippers_;
  Snapshot snapshot_;
  bool resting_ = false;
  double rest_sim_s_ = 0;
  WallClock::time_point rest_wall_;
  bool running_ = false;  // the physics thread exists
  bool stop_ = false;
  bool wake_requested_ = false;
  bool reset_requested_ = false;
  std::uint64_t reset_generation_ = 0;
  std::condition_variable reset_done_;
  double rtf_sim_s_ = 0;
  WallClock::time_point rtf_wall_;

  std::atomic<std::uint64_t> step_count_{0};
  std::thread physics_;

  // The camera, under render_mutex_.
  std::mutex render_mutex_;
  Renderer renderer_;
  std::vector<Eigen::Isometry3d> render_poses_;
};

}  // namespace nuno::sim
