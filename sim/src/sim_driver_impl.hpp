#pragma once
// The "sim" driver's class. Internal to the sim module: others use make_sim_driver(), and
// the module's tests and benchmark reach the diagnostics here.

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "nuno/hal/simulation_control.hpp"
#include "nuno/sim/cloth.hpp"
#include "nuno/sim/cloth_view.hpp"
#include "nuno/sim/garment.hpp"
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

  // The cloth (docs/simulation.md).
  double cloth_rate_hz = 60;             // cloth steps per simulated second (every round(physics_rate / this) physics steps)
  double grasp_radius_m = 0.02;          // closing grasps the particles this close to the point between the fingertips
  // ... on a garment: a pinch of its folded layers. The held particles keep their places in
  // the hand while the fold turns the layers over, so a smaller pinch lets the cloth beside
  // it turn (docs/simulation.md, "Garments").
  double garment_grasp_radius_m = 0.012;
  // The cloth falls asleep (stops being stepped) once no particle has moved more than
  // cloth_rest_motion_m over the last cloth_rest_time_s (net: a few particles jittering in
  // place at cm/s, as the solver's contacts do, do not keep it awake), or at the latest
  // cloth_settle_timeout_s after a hand last took, moved or let go of it.
  double cloth_rest_motion_m = 0.002;
  double cloth_rest_time_s = 0.25;
  double cloth_settle_timeout_s = 5.0;
  /// Flat scenes: the cloth's centre on the table top (world x, y). x = 0.43 puts its near edge
  /// 5 mm inside the table's near edge (x = 0.25) and most of it within the arms' reach.
  Eigen::Vector2d flat_scene_center_m{0.43, 0.0};
  /// The garment scenes (shirt, shorts): where each garment's centre lies, straight (seed 0),
  /// and how far other seeds turn it and shift it across (y: either way; x: only away from
  /// the robot, so the hem stays on the table). x = 0.385 puts the hem at x = 0.268, 18 mm
  /// inside the table's near edge at x = 0.25, and the collar at x = 0.50, within the arms' reach
  /// (docs/skills.md, "Reach on the table").
  Eigen::Vector2d shirt_center_m{0.385, 0.0};
  /// The shorts lie 7 cm to the robot's left: their centre fold lays the left leg on the
  /// right one, and the folded shorts then lie in the middle, within both hands' reach for
  /// the next fold (centred, the folded shorts lay where the left hand could not reach).
  Eigen::Vector2d shorts_center_m{0.385, 0.07};
  double garment_max_yaw_rad = 0.10;      // about 6 degrees
  double garment_max_shift_y_m = 0.02;
  double garment_max_shift_x_m = 0.015;
  /// Fallen off the table (SimSettings::put_back_fallen_cloth): at rest with fewer than half
  /// its particles over the table top and less than this far below it.
  double fallen_cloth_drop_m = 0.05;
};

/// The cloth's world from the URDF: the table top from the collision (or visual) box of a
/// link named "table", fixed to the root without rotation about x or y; ClothSettings'
/// defaults when there is none.
ClothSettings cloth_settings_from_urdf(const hal::RobotModel& model);

/// Table-top area covered by the cloth seen from above (square metres): the union of the
/// triangles projected on the table plane, clipped to the table's rectangle, sampled on a
/// grid of `cell_m` cells. `grid` is scratch, reused between calls.
double covered_area_m2(std::span<const double> positions_xyz_m, std::span<const std::array<std::uint32_t, 3>> triangles,
                       const ClothSettings& table, double cell_m, std::vector<std::uint8_t>& grid);

/// The simulated NEXTAGE. One physics thread owns the Simbody state; every other thread
/// sees it through a snapshot taken under mutex_ after each step.
class SimDriver final : public hal::Driver, public hal::SimulationControl {
 public:
  /// `cloth`: the cloth's settings; by default ClothSettings' with the URDF's table
  /// (cloth_settings_from_urdf).
  SimDriver(std::shared_ptr<const hal::RobotModel> model, SimSettings settings, SimTuning tuning = {},
            std::optional<ClothSettings> cloth = std::nullopt);
  ~SimDriver() override;

  std::string name() const override { return "sim"; }
  std::string clock_mode() const override { return settings_.clock; }
  /// In realtime the physics steps at a steady rate and says when it has; the fast clock
  /// steps far faster than anyone should publish, so the HAL keeps its own timer there.
  bool notifies_new_states() const override { return settings_.clock == "realtime"; }

  hal::Status reset_robot() override;
  hal::Status reset_scene(const hal::SceneReset& reset) override;
  bool read_cloth_state(hal::ClothStateSample& out) override;
  double real_time_factor() override;

  /// Physics steps integrated since construction (a resting fast clock adds none).
  std::uint64_t step_count() const { return step_count_.load(std::memory_order_relaxed); }
  /// True while the fast clock rests (nothing moves, nothing is integrated).
  bool resting() const;
  const SimSettings& settings() const { return settings_; }
  const UrdfMultibody& multibody() const { return mb_; }
  /// World pose of a URDF link in the latest snapshot; nullopt for an unknown link.
  std::optional<Eigen::Isometry3d> link_pose(const std::string& link) const;
  /// The cloth's settings (its table comes from the URDF).
  const ClothSettings& cloth_settings() const { return cloth_settings_; }
  /// Cloth steps taken since construction (an asleep cloth adds none).
  std::uint64_t cloth_step_count() const { return cloth_step_count_.load(std::memory_order_relaxed); }
  /// Particles held by `hand` in the latest snapshot (grasp order); empty for an unknown hand.
  std::vector<std::uint32_t> grasped_particles(const std::string& hand) const;
  /// Lays the cloth flat as Cloth::reset_flat does (drop_height_m above the table), robot
  /// untouched (tests and benchmarks).
  hal::Status place_cloth_flat(const Eigen::Vector2d& center_xy_m, double yaw_rad, bool front_up, double drop_height_m = 0.0);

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
    int tool_link = -1;        // into mb_.links(): the gripper's link (the point between the fingertips)
    bool grasp_due = false;    // closing finished: the physics thread tries to grasp the cloth
    bool release_due = false;  // opening commanded: the physics thread lets go
  };
  // What one hand holds. Physics thread; capacity reserved for max_grasped.
  struct HandGrasp {
    std::vector<std::uint32_t> particles;
    std::vector<Eigen::Vector3d> offsets_tool_m;  // each particle in the tool frame when grasped
  };
  // The cloth as others see it, under mutex_.
  /// What lies on the table and how it was laid out (the put-back and the fold truth need it).
  struct ClothLayout {
    std::optional<Garment> garment;  // none: the handkerchief
    GarmentLayout placed;            // the garment's flat layout
  };
  struct ClothSnapshot {
    std::vector<Eigen::Vector3d> positions;    // world, metres (one per particle)
    std::vector<std::vector<std::uint32_t>> held;  // per grippers_ slot (capacity reserved)
    double max_speed_mps = 0;
    double front_up_share = 0;
    bool asleep = false;
    bool grasped = false;
    // Of the installed cloth: they change only with a scene reset's new cloth (generation).
    std::uint64_t generation = 0;
    ClothLayout layout;
    std::vector<std::array<std::uint32_t, 3>> triangles;
    std::vector<int> grid_columns, grid_rows;  // each particle's grid place
    int columns = 0, rows = 0;                 // grid places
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
  hal::Status do_stop_trajectory(const hal::JointGroup& group, const std::string& reason) override;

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
  void abort_locked(GroupSlot& slot, const std::string& reason);  // one group: Aborted, holding where it is
  /// Grasps for hands whose fingers just closed, releases for hands told to open. Physics
  /// thread, under mutex_, after control_locked(). Returns whether a hold changed.
  bool grasp_and_release_locked();
  /// The cloth part of step(): a cloth step when one is due and the cloth is awake.
  /// Physics thread, without mutex_. Returns whether the cloth still moves (is awake).
  bool step_cloth(bool robot_moving);
  bool fallen_off_table() const;
  void grasp_with(std::size_t hand, const Eigen::Isometry3d& world_from_tool);
  void regrasp();                  // hands' particles -> cloth_.grasp()
  void release_cloth_locked();     // every hand lets go (reset)
  void write_cloth_snapshot_locked();
  void install_pending_cloth_locked();  // a placed cloth (pending_cloth_) replaces cloth_
  /// Any thread: hands `cloth` to the physics thread (after a robot reset when asked), asleep
  /// when it has settled already.
  hal::Status install_cloth(Cloth cloth, ClothLayout layout, bool reset_robot, bool asleep);
  void write_cloth_shape_locked();  // the snapshot's generation, layout, triangles and grid places

  SimSettings settings_;
  SimTuning tuning_;
  double step_s_;
  double kp_, kd_;

  // Owned by the physics thread (or by whoever holds the driver while it is stopped).
  UrdfMultibody mb_;
  InverseDynamics inverse_dynamics_;
  SimTK::State state_;
  SimTK::Vector udot_desired_, applied_mobility_, residual_, effort_;
  bool efforts_clamped_ = false;  // an effort limit cut this step's computed torque
  std::vector<double> q_ref_, qd_ref_, qdd_ref_;  // every mb_ joint
  std::vector<int> link_body_;                     // every mb_ link: its mobilized body (0: Ground)
  std::vector<Eigen::Isometry3d> body_from_link_;  // every mb_ link: its pose on that body

  // The cloth, owned by the physics thread like state_.
  ClothSettings cloth_settings_;
  Cloth cloth_;
  int cloth_every_ = 1;      // physics steps per cloth step
  double cloth_dt_s_ = 0;    // cloth_every_ physics steps
  int steps_to_cloth_ = 0;   // physics steps until the next cloth step
  bool cloth_awake_ = true;
  double cloth_rest_s_ = -1;  // how long no particle has moved cloth_rest_motion_m from cloth_rest_x_; < 0: no window
  std::vector<Eigen::Vector3d> cloth_rest_x_;  // positions when the current rest window began (one per particle)
  double cloth_free_s_ = 0;  // since the last grasp, release, reset or motion of a holding hand
  std::vector<HandGrasp> hand_grasps_;            // per grippers_ slot
  std::vector<std::uint32_t> grasp_particles_;    // union of the hands' particles (scratch)
  std::vector<Eigen::Vector3d> grasp_targets_m_;  // their targets (scratch)
  std::vector<std::pair<double, std::uint32_t>> nearest_;  // scratch for the grasp search
  bool cloth_changed_ = false;                             // grasp_and_release_locked() changed a hold this step
  std::vector<Eigen::Isometry3d> tool_poses_;              // per gripper, copied from the snapshot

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
  std::optional<Cloth> pending_cloth_;  // a scene reset's cloth, moved in by the physics thread
  ClothLayout pending_layout_;          // ... and how it was laid out
  ClothLayout cloth_layout_;            // the installed cloth's, owned by the physics thread
  bool pending_cloth_asleep_ = false;   // ... settled already
  ClothSnapshot cloth_snapshot_;
  std::uint64_t scene_version_ = 0;     // bumps whenever the robot or the cloth moved
  std::uint64_t reset_generation_ = 0;
  std::condition_variable reset_done_;
  double rtf_sim_s_ = 0;
  WallClock::time_point rtf_wall_;

  std::atomic<std::uint64_t> step_count_{0};
  std::atomic<std::uint64_t> cloth_step_count_{0};
  std::atomic<std::uint32_t> fallen_cloth_put_back_{0};
  std::thread physics_;

  // The camera, under render_mutex_.
  std::mutex render_mutex_;
  Renderer renderer_;
  std::vector<Eigen::Isometry3d> render_poses_;
  TriangleMesh cloth_mesh_;                  // vertices from cloth_snapshot_
  std::uint64_t cloth_mesh_generation_ = 0;  // the snapshot generation cloth_mesh_'s triangles and colours are of
  const hal::CameraSpec* truth_camera_ = nullptr;  // the model's first camera: the red shares are of its image
  std::vector<std::uint8_t> labels_;         // of the truth camera's latest render
  RedShare red_share_;                       // ... counted
  std::uint64_t red_share_version_ = ~0ull;  // ... scene_version_ it showed
  // Each camera's last frame and the scene_version_ it showed: an unchanged scene is not
  // drawn again (an idle nuno-hal spent 10 % of a core redrawing it at 10 Hz).
  struct LastFrame {
    std::string camera;
    std::uint64_t version = ~0ull;
    hal::CameraImage image;
  };
  std::vector<LastFrame> last_frames_;

  // read_cloth_state's scratch, under cloth_state_mutex_ (taken before the others).
  std::mutex cloth_state_mutex_;
  hal::CameraImage truth_image_;             // its own renders, when the camera's are stale
  std::vector<std::uint8_t> area_grid_;      // covered_area_m2 and fold_truth scratch
  std::vector<std::array<std::uint32_t, 3>> cloth_triangles_;  // of cloth_shape_generation_
  std::vector<int> cloth_grid_columns_, cloth_grid_rows_;
  int cloth_columns_ = 0, cloth_rows_ = 0;
  ClothLayout cloth_shape_layout_;
  std::vector<Eigen::Vector2d> fold_goal_xy_;     // the garment's perfectly folded layout
  std::vector<Eigen::Vector3d> truth_positions_;  // fold_truth's input
  FoldTruth fold_truth_;                          // ... its last result
  std::uint64_t cloth_shape_generation_ = ~0ull;
  double covered_area_m2_ = 0;               // ... its last result
  std::uint64_t covered_area_version_ = ~0ull;  // ... and the scene_version_ it was of
};

}  // namespace nuno::sim
