#pragma once
// A gripper with no feedback, moved by time: the fake driver's ideal hands and the real
// NEXTAGE's, whose digital I/O says nothing back over ROS. Width goes linearly between
// open and closed over the gripper's motion time; a reversal midway takes only the time
// of the distance left.

#include "nuno/hal/driver.hpp"

namespace nuno::hal {

class TimedGripper {
 public:
  /// Open, at rest.
  explicit TimedGripper(const Gripper& gripper);
  /// Starts moving towards `action`'s width at robot time `now_s`.
  void command(GripperAction action, double now_s);
  /// The state at `now_s` (not before the last command).
  GripperStateSample sample(double now_s);

 private:
  double width_at(double now_s) const;

  const Gripper* gripper_;
  GripperPhase phase_ = GripperPhase::Open;
  double from_width_m_ = 0;
  double to_width_m_ = 0;
  double start_s_ = 0;
  double duration_s_ = 0;
};

}  // namespace nuno::hal
