# hrpsys_ros_bridge/MotorStates, as HrpsysSeqStateROSBridge publishes it on /motor_states
# (start-jsk/rtmros_common). The driver reads servo_state: one bool per motor.
Header header
string[] name
bool[] calib_state
bool[] servo_state
bool[] power_state
int32[] servo_alarm
int16[] driver_temp
float64[] temperature
