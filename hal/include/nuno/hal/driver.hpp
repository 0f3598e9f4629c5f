#pragma once
// The hardware abstraction every robot backend implements: the simulation, the real
// NEXTAGE, and the fake driver of the contract tests. Shaped like ros2_control's
// SystemInterface: a lifecycle with defined power semantics, state reads, and commands
// that are checked here before a driver ever sees them.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "nuno/hal/robot_model.hpp"
#include "nuno/hal/trajectory.hpp"

namespace nuno::hal {

/// Lifecycle states, as ros2_control's hardware components have them.
enum class LifecycleState {
  Unconfigured,  // created, no link to the hardware
  Inactive,      // link up, state readable, commands refused
  Active,        // commands accepted
  Finalized,     // shut down; cannot come back
};
const char* to_string(LifecycleState state);

/// Outcome of a driver call, like hardware_interface::return_type, with a reason.
struct Status {
  bool ok = true;
  std::string reason;  // empty when ok
  static Status success() { return {}; }
  static Status failure(std::string why) { return {false, std::move(why)}; }
};

/// Joint states of every model joint, RobotModel::joints() order.
struct JointStateSample {
  double stamp_s = 0;                   // robot time (simulation time in the simulation)
  std::vector<double> position_rad;
  std::vector<double> velocity_rad_s;
  std::vector<double> effort_nm;
};

enum class TrajectoryPhase { Idle, Executing, Succeeded, Aborted, Preempted };
const char* to_string(TrajectoryPhase phase);

/// Where a group is with its latest trajectory.
struct TrajectoryProgress {
  TrajectoryPhase phase = TrajectoryPhase::Idle;
  std::uint64_t trajectory_id = 0;  // the id given to execute_trajectory; 0 when none yet
  double progress = 0;              // fraction of the duration done, [0, 1]
  std::string reason;               // why Aborted/Preempted
};

enum class GripperAction { Open, Close };
enum class GripperPhase { Open, Closed, Opening, Closing };
const char* to_string(GripperPhase phase);

struct GripperStateSample {
  double stamp_s = 0;
  GripperPhase phase = GripperPhase::Open;
  double width_m = 0;
};

/// Pinhole intrinsics of a camera, no distortion (the simulation renders an ideal camera).
struct CameraIntrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;
  std::string optical_frame;
};

/// One rgb8 image: row-major, 3 bytes a pixel, no padding (step = 3 * width).
struct CameraImage {
  double stamp_s = 0;  // robot time of acquisition
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> rgb;
  Eigen::Isometry3d world_from_optical = Eigen::Isometry3d::Identity();  // camera pose, metres
};

/// A driver's settings: the keys of its section of the service config, with where each came
/// from so that errors can name the file and line.
struct DriverConfig {
  struct Entry {
    std::string value;
    std::string source;  // "deploy/config/hal-sim.conf:12"
  };
  std::vector<std::pair<std::string, Entry>> entries;  // in file order
};

/// The base of every driver. Public methods check the lifecycle and their arguments and
/// then call the private do_* hooks, so a driver only ever sees valid, permitted calls.
/// Every public method may be called from any thread.
class Driver {
 public:
  explicit Driver(std::shared_ptr<const RobotModel> model);
  virtual ~Driver();
  Driver(const Driver&) = delete;
  Driver& operator=(const Driver&) = delete;

  const RobotModel& model() const { return *model_; }
  std::shared_ptr<const RobotModel> model_ptr() const { return model_; }
  /// The registry name of this driver ("sim", "fake", "nextage-ros1").
  virtual std::string name() const = 0;

  // --- lifecycle ------------------------------------------------------------------------
  Status configure();   // Unconfigured -> Inactive
  Status activate();    // Inactive -> Active
  Status deactivate();  // Active -> Inactive: trajectories abort, every group holds position
  Status cleanup();     // Inactive -> Unconfigured
  void shutdown();      // any -> Finalized (also done by the destructor of a subclass)
  LifecycleState state() const;
  /// Why the robot cannot be commanded now, said by the driver itself (a lost link, servos
  /// off), or empty. While there is a fault, commands and activate() are refused, naming it,
  /// and the driver deactivates itself as soon as no transition holds the lifecycle lock.
  std::string fault() const;

  // --- state: readable when Inactive or Active ------------------------------------------
  /// Robot time in seconds: simulation time for the simulation, the robot's clock otherwise.
  double now_s() const;
  /// Fills `out` with every model joint. Sizes `out` on first use and does not allocate after.
  Status read_joint_states(JointStateSample& out);
  Status read_gripper(const std::string& hand, GripperStateSample& out);
  Status capture_image(const std::string& camera, CameraImage& out);
  Status camera_intrinsics(const std::string& camera, CameraIntrinsics& out) const;
  TrajectoryProgress trajectory_progress(const std::string& group) const;
  /// How the robot's time advances ("realtime", "fast", or "robot" for real hardware).
  virtual std::string clock_mode() const { return "robot"; }
  /// True when the driver can say when a new state exists (wait_for_state_after), so that
  /// the HAL publishes each state as soon as it is computed instead of on its own timer.
  virtual bool notifies_new_states() const { return false; }
  /// Blocks until the robot's state is newer than `stamp_s` (robot time) or `timeout_s` of
  /// wall time passed; true when it is newer. Without notifications: sleeps `timeout_s`, false.
  bool wait_for_state_after(double stamp_s, double timeout_s);

  // --- commands: accepted only when Active ----------------------------------------------
  /// Validates `request` for `group` (validate_trajectory) against the current joint states
  /// and starts it, replacing (preempting) the group's running trajectory. `trajectory_id`
  /// identifies it in trajectory_progress(). On refusal the robot does not move.
  Status execute_trajectory(const std::string& group, const TrajectoryRequest& request,
                            std::uint64_t trajectory_id);
  Status command_gripper(const std::string& hand, GripperAction action);
  /// Stops `group`'s running trajectory (Aborted, with `reason`) and holds the group where it
  /// is, as cancelling a FollowJointTrajectory goal does. Nothing to do when none runs (or the
  /// driver is not Active, which has stopped them all already).
  Status stop_trajectory(const std::string& group, const std::string& reason);

 protected:
  /// Subclasses call this first in their destructor, so that hooks never run on a
  /// half-destroyed object.
  void shutdown_from_destructor();
  /// The robot can no longer be commanded (`reason` says why and what to do): commands are
  /// refused at once, and an active driver deactivates (do_deactivate: trajectories abort,
  /// groups hold) and stays inactive. Call it from the driver's own thread, again while the
  /// fault lasts: when a transition holds the lifecycle lock, it does not wait for it and
  /// returns false if the driver is still active.
  bool report_fault(const std::string& reason);
  /// The cause is gone (the link is back, the servos are on): activate() works again. The
  /// driver stays inactive until someone activates it, as ros2_control leaves a component.
  void clear_fault();

 private:
  virtual Status do_configure() = 0;
  virtual Status do_activate() = 0;
  /// Must abort running trajectories and hold every group at its current position.
  virtual Status do_deactivate() = 0;
  virtual Status do_cleanup() = 0;
  virtual void do_shutdown() = 0;

  virtual double do_now_s() const = 0;
  virtual Status do_read_joint_states(JointStateSample& out) = 0;
  virtual Status do_read_gripper(const Gripper& gripper, GripperStateSample& out) = 0;
  virtual Status do_capture_image(const CameraSpec& camera, CameraImage& out) = 0;
  virtual TrajectoryProgress do_trajectory_progress(const JointGroup& group) const = 0;

  virtual Status do_execute_trajectory(const Trajectory& trajectory,
                                       std::uint64_t trajectory_id) = 0;
  virtual Status do_command_gripper(const Gripper& gripper, GripperAction action) = 0;
  /// Must abort the group's running trajectory, if any, and hold the group where it is.
  virtual Status do_stop_trajectory(const JointGroup& group, const std::string& reason) = 0;
  virtual bool do_wait_for_state_after(double stamp_s, double timeout_s);

  bool readable() const;  // Inactive or Active

  std::shared_ptr<const RobotModel> model_;
  mutable std::mutex lifecycle_mutex_;  // held by transitions and commands, not by reads
  // Atomic so that reads never wait for a transition and a hook may call public readers.
  std::atomic<LifecycleState> state_{LifecycleState::Unconfigured};
  mutable std::mutex fault_mutex_;
  std::string fault_;  // under fault_mutex_; empty when none
  JointStateSample validation_state_;  // scratch for execute_trajectory (under command_mutex_)
  std::mutex command_mutex_;
};

/// Pinhole intrinsics of a camera spec: square pixels, principal point at the centre.
CameraIntrinsics intrinsics_of(const CameraSpec& camera);

}  // namespace nuno::hal
