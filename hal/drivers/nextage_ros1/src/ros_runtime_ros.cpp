// roscpp's process-wide start (C++17: includes ROS headers).

#include <mutex>
#include <stdexcept>

#include <ros/ros.h>

#include "nuno/nextage_ros1/ros1_types.hpp"
#include "ros_runtime.hpp"

namespace nuno::nextage_ros1 {

double wall_now_s() { return ros::WallTime::now().toSec(); }

void start_ros_once(const std::string& master_uri, const std::string& ros_ip, const std::string& node_name,
                    double master_retry_s) {
  static std::mutex mutex;
  static std::string started_master;
  std::lock_guard lock(mutex);
  if (!started_master.empty()) {
    if (started_master != master_uri) {
      throw std::runtime_error("this process already talks to the ROS master at " + started_master +
                               "; it cannot also use " + master_uri + " (one master per process)");
    }
    return;
  }
  ros::M_string remappings{{"__master", master_uri}};
  if (!ros_ip.empty()) remappings["__ip"] = ros_ip;
  ros::init(remappings, node_name,
            ros::init_options::NoSigintHandler | ros::init_options::AnonymousName | ros::init_options::NoRosout);
  // The driver's calls to a master that is down fail instead of retrying for ever: its
  // watchdog says so and registers again when the master is back.
  if (master_retry_s > 0) ros::master::setRetryTimeout(ros::WallDuration(master_retry_s));
  ros::start();
  started_master = master_uri;
}

}  // namespace nuno::nextage_ros1
