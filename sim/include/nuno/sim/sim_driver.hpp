#pragma once
// The simulated NEXTAGE: a Simbody multibody built from the URDF (no joint hand-coded),
// joint control at the physics rate tracking the HAL's trajectories, prismatic grippers,
// and the head camera rendered with OpenCV from the camera model. Registered as "sim".

#include <memory>

#include "nuno/hal/driver.hpp"
#include "nuno/hal/registry.hpp"

namespace nuno::sim {

/// Settings of the [sim] section of the HAL config, with their defaults.
struct SimSettings {
  /// "realtime": paced to the wall clock. "fast": free-running while anything moves
  /// (a trajectory, a gripper, joints not yet settled), idle otherwise.
  std::string clock = "realtime";
  double physics_rate_hz = 1000;  // control and integration rate
  std::uint64_t random_seed = 0;  // for anything randomised (scene resets, later)
  /// SCHED_FIFO priority of the physics thread with the realtime clock (0: normal). The
  /// physics thread paces joint_states, so it gets real-time scheduling like the HAL's own
  /// thread; never with the fast clock, whose busy loop would starve everything else.
  int realtime_priority = 49;
  /// Fast clock only: simulation seconds per wall second while nothing moves. At rest no
  /// step is computed, so the clock may run ahead for free; a client waiting on the robot
  /// clock for something to settle then waits 1/rest_time_scale of that in wall time.
  double rest_time_scale = 20;
  /// A cloth that came to rest mostly off the table (dropped over an edge, fallen to the
  /// floor) is put back flat, green side up, at the flat scenes' place, as a lab assistant
  /// would: long runs go on without anyone watching. Counted in ClothState.
  bool put_back_fallen_cloth = true;
};

/// Parses the [sim] section; throws hal::DriverConfigError naming file, line, key and fix.
SimSettings parse_sim_settings(const hal::DriverConfig& config);

std::unique_ptr<hal::Driver> make_sim_driver(std::shared_ptr<const hal::RobotModel> model,
                                             const SimSettings& settings);

/// Adds "sim" to the registry.
void register_sim_driver(hal::DriverRegistry& registry);

}  // namespace nuno::sim
