# control_msgs/JointTolerance (ROS 1). 0 = the server's default, -1 = no limit.
string name
float64 position
float64 velocity
float64 acceleration
