// TimedGripper: width linear in time between the last command and its target.

#include "nuno/hal/timed_gripper.hpp"

#include <algorithm>
#include <cmath>

namespace nuno::hal {

TimedGripper::TimedGripper(const Gripper& gripper)
    : gripper_(&gripper), from_width_m_(gripper.open_width_m), to_width_m_(gripper.open_width_m) {}

void TimedGripper::command(GripperAction action, double now_s) {
  (void)sample(now_s);  // settle a finished motion first
  const double target = action == GripperAction::Open ? gripper_->open_width_m : gripper_->closed_width_m;
  const double current = width_at(now_s);
  from_width_m_ = current;
  to_width_m_ = target;
  start_s_ = now_s;
  duration_s_ = gripper_->motion_time_s * std::abs(target - current) / (gripper_->open_width_m - gripper_->closed_width_m);
  const bool there = duration_s_ <= 0;
  if (action == GripperAction::Open) {
    phase_ = there ? GripperPhase::Open : GripperPhase::Opening;
  } else {
    phase_ = there ? GripperPhase::Closed : GripperPhase::Closing;
  }
}

GripperStateSample TimedGripper::sample(double now_s) {
  if ((phase_ == GripperPhase::Opening || phase_ == GripperPhase::Closing) && now_s - start_s_ >= duration_s_) {
    phase_ = phase_ == GripperPhase::Opening ? GripperPhase::Open : GripperPhase::Closed;
    from_width_m_ = to_width_m_;
  }
  return {now_s, phase_, width_at(now_s)};
}

double TimedGripper::width_at(double now_s) const {
  if (duration_s_ <= 0 || now_s - start_s_ >= duration_s_) return to_width_m_;
  const double s = std::clamp((now_s - start_s_) / duration_s_, 0.0, 1.0);
  return from_width_m_ + s * (to_width_m_ - from_width_m_);
}

}  // namespace nuno::hal
