// roscpp's process-wide start (C++17: includes ROS headers).

#include <mutex>
#include <stdexcept>

#include <ros/ros.h>

#include "nuno/nextage_ros1/ros1_types.hpp"
#include "ros_runtime.hpp"

namespace nuno::nextage_ros1 {

double wall_now_s() { return ros::WallTime::now().toSec(); }

void start_ros_once(const std::string& master_uri, const std::string& ros_ip, const std::string& node_name) {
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
  // Without this a call to a master that is down retries for ever; with it, it fails and the
  // driver's watchdog says so and tries again.
  ros::master::setRetryTimeout(ros::WallDuration(0.5));
  ros::start();
  started_master = master_uri;
}

}  // namespace nuno::nextage_ros1
