// The MD5 sums of the generated messages, as roscpp compares them with the robot's
// (C++17: includes ROS headers).

#include <map>
#include <string>

#include <control_msgs/FollowJointTrajectoryAction.h>
#include <hrpsys_ros_bridge/MotorStates.h>

std::map<std::string, std::string> nuno_ros1_md5_sums() {
  using namespace ros::message_traits;
  return {
      {"control_msgs/FollowJointTrajectoryActionGoal", md5sum<control_msgs::FollowJointTrajectoryActionGoal>()},
      {"control_msgs/FollowJointTrajectoryActionResult", md5sum<control_msgs::FollowJointTrajectoryActionResult>()},
      {"control_msgs/FollowJointTrajectoryActionFeedback", md5sum<control_msgs::FollowJointTrajectoryActionFeedback>()},
      {"control_msgs/FollowJointTrajectoryGoal", md5sum<control_msgs::FollowJointTrajectoryGoal>()},
      {"control_msgs/FollowJointTrajectoryResult", md5sum<control_msgs::FollowJointTrajectoryResult>()},
      {"control_msgs/FollowJointTrajectoryFeedback", md5sum<control_msgs::FollowJointTrajectoryFeedback>()},
      {"hrpsys_ros_bridge/MotorStates", md5sum<hrpsys_ros_bridge::MotorStates>()},
  };
}
