#pragma once
// roscpp once per process, for the driver and the emulator alike. C++17, no ROS type.

#include <string>

namespace nuno::nextage_ros1 {

/// Calls ros::init and ros::start the first time (node `node_name`, made unique, no
/// SIGINT handler: the service has its own); later calls check that they name the same
/// master and throw std::runtime_error otherwise. `ros_ip` empty: ROS_IP or ROS_HOSTNAME
/// from the environment, as any ROS 1 node. `master_retry_s`: how long a call to a master that
/// is down keeps retrying (0: for ever, as roscpp does by default).
void start_ros_once(const std::string& master_uri, const std::string& ros_ip, const std::string& node_name,
                    double master_retry_s);

}  // namespace nuno::nextage_ros1
