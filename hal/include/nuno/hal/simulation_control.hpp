#pragma once
// What only a simulation can do. A driver that is a simulation also implements this
// interface; the HAL service serves rt/<robot>/sim/... topics only for such a driver, so
// nothing else ever depends on the simulation being there.

#include <cstdint>
#include <string>

#include "nuno/hal/driver.hpp"

namespace nuno::hal {

class SimulationControl {
 public:
  virtual ~SimulationControl() = default;
  /// Robot back to its initial pose at rest, trajectories aborted ("reset"), grippers open.
  virtual Status reset_robot() = 0;
  /// Simulated seconds per wall second since the last call (for HalState and benchmarks).
  virtual double real_time_factor() = 0;
};

}  // namespace nuno::hal
