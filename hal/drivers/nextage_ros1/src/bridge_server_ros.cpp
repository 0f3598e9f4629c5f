// BridgeServer on roscpp and actionlib (C++17: includes ROS headers).
//
// The trajectory actions behave as hrpsys_ros_bridge's do for a client: a new goal on an
// action preempts the running one, a cancel stops the group where it is. Callbacks run
// on one AsyncSpinner thread; finish_goal may come from any thread (actionlib's server
// goal handles lock the server).

#include "bridge_server.hpp"

#include <map>
#include <mutex>
#include <optional>

#include <actionlib/server/action_server.h>
#include <control_msgs/FollowJointTrajectoryAction.h>
#include <hrpsys_ros_bridge/MotorStates.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_srvs/SetBool.h>
#include <std_srvs/Trigger.h>

#include "ros_runtime.hpp"

namespace nuno::nextage_ros1 {
namespace {

using Action = control_msgs::FollowJointTrajectoryAction;
using ActionServer = actionlib::ActionServer<Action>;
using ServerGoalHandle = ActionServer::GoalHandle;
using Result = control_msgs::FollowJointTrajectoryResult;

Result result_of(std::int32_t code, const std::string& text) {
  Result r;
  r.error_code = code;
  r.error_string = text;
  return r;
}

}  // namespace

struct BridgeServer::Impl {
  ServerSettings settings;
  Handlers handlers;
  ros::CallbackQueue queue;
  std::optional<ros::NodeHandle> node;
  std::optional<ros::AsyncSpinner> spinner;
  ros::Publisher joint_states_pub, motor_states_pub;
  std::vector<ros::Publisher> image_pubs, info_pubs;
  std::vector<std::unique_ptr<ActionServer>> servers;
  std::vector<ros::ServiceServer> hand_servers;
  ros::ServiceServer servo_server;

  std::mutex mutex;  // the goal tables
  std::uint64_t next_token = 1;
  struct Active {
    std::uint64_t token = 0;
    ServerGoalHandle handle;
  };
  std::vector<std::optional<Active>> active;  // the running goal of each action

  void on_goal(std::size_t action, ServerGoalHandle handle) {
    const auto goal = handle.getGoal();
    TrajectoryGoal g;
    g.joint_names = goal->trajectory.joint_names;
    for (const auto& p : goal->trajectory.points) {
      g.points.push_back({p.positions, p.velocities, p.time_from_start.toSec()});
    }
    std::lock_guard lock(mutex);
    const std::uint64_t token = next_token++;
    const std::string refusal = handlers.on_goal(action, g, token);
    if (!refusal.empty()) {
      handle.setRejected(result_of(Result::INVALID_GOAL, refusal), refusal);
      return;
    }
    if (auto& previous = active[action]) {
      previous->handle.setCanceled(result_of(Result::SUCCESSFUL, ""), "preempted by a newer goal");
    }
    handle.setAccepted();
    active[action] = Active{token, handle};
  }

  void on_cancel(std::size_t action, ServerGoalHandle handle) {
    std::lock_guard lock(mutex);
    auto& current = active[action];
    if (!current || current->handle != handle) return;
    handlers.on_cancel(action, current->token);
    current->handle.setCanceled(result_of(Result::SUCCESSFUL, ""), "cancelled by the client");
    current.reset();
  }
};

BridgeServer::BridgeServer(const ServerSettings& settings, Handlers handlers) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.settings = settings;
  s.handlers = std::move(handlers);
  s.active.resize(settings.trajectory_actions.size());
  start_ros_once(settings.master_uri, "", settings.node_name, 0);  // a test's robot waits for its master
  s.node.emplace();
  s.node->setCallbackQueue(&s.queue);
  s.joint_states_pub = s.node->advertise<sensor_msgs::JointState>(settings.joint_states_topic, 10);
  if (!settings.motor_states_topic.empty()) {
    s.motor_states_pub = s.node->advertise<hrpsys_ros_bridge::MotorStates>(settings.motor_states_topic, 10);
  }
  for (std::size_t c = 0; c < settings.image_topics.size(); ++c) {
    s.image_pubs.push_back(s.node->advertise<sensor_msgs::Image>(settings.image_topics[c], 2));
    s.info_pubs.push_back(s.node->advertise<sensor_msgs::CameraInfo>(settings.camera_info_topics[c], 2));
  }
  for (std::size_t a = 0; a < settings.trajectory_actions.size(); ++a) {
    auto server = std::make_unique<ActionServer>(
        *s.node, settings.trajectory_actions[a], [impl = &s, a](ServerGoalHandle h) { impl->on_goal(a, h); },
        [impl = &s, a](ServerGoalHandle h) { impl->on_cancel(a, h); }, false);
    server->start();
    s.servers.push_back(std::move(server));
  }
  for (std::size_t h = 0; h < settings.hand_services.size(); ++h) {
    s.hand_servers.push_back(s.node->advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(
        settings.hand_services[h], [impl = &s, h](std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
          const std::string refusal = impl->handlers.on_hand(h);
          res.success = refusal.empty();
          res.message = refusal.empty() ? "done" : refusal;
          return true;
        }));
  }
  s.servo_server = s.node->advertiseService<std_srvs::SetBool::Request, std_srvs::SetBool::Response>(
      settings.servo_service, [impl = &s](std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res) {
        const std::string refusal = impl->handlers.on_servo(req.data);
        res.success = refusal.empty();
        res.message = refusal.empty() ? (req.data ? "servo on" : "servo off") : refusal;
        return true;
      });
  s.spinner.emplace(1, &s.queue);
  s.spinner->start();
}

BridgeServer::~BridgeServer() {
  impl_->spinner->stop();
  {
    std::lock_guard lock(impl_->mutex);
    for (auto& a : impl_->active) a.reset();
  }
  impl_->servers.clear();
  impl_->hand_servers.clear();
  impl_->servo_server.shutdown();
  impl_->node.reset();
}

void BridgeServer::publish_joint_states(const JointStates& states) {
  sensor_msgs::JointState msg;
  msg.header.stamp = ros::Time::now();
  msg.name = states.names;
  msg.position = states.position;
  msg.velocity = states.velocity;
  msg.effort = states.effort;
  impl_->joint_states_pub.publish(msg);
}

void BridgeServer::publish_motor_states(const MotorStates& states) {
  if (impl_->settings.motor_states_topic.empty()) return;
  hrpsys_ros_bridge::MotorStates msg;
  msg.header.stamp = ros::Time::now();
  msg.name = states.names;
  msg.servo_state.assign(states.servo_on.begin(), states.servo_on.end());
  msg.calib_state.assign(states.names.size(), 1);
  msg.power_state.assign(states.servo_on.begin(), states.servo_on.end());
  impl_->motor_states_pub.publish(msg);
}

void BridgeServer::publish_image(std::size_t camera, const Image& image, const CameraInfo& info) {
  if (camera >= impl_->image_pubs.size()) return;
  const ros::Time stamp = ros::Time::now();
  sensor_msgs::Image msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = info.frame_id;
  msg.width = static_cast<std::uint32_t>(image.width);
  msg.height = static_cast<std::uint32_t>(image.height);
  msg.encoding = image.encoding;
  msg.step = image.step;
  msg.data = image.data;
  impl_->image_pubs[camera].publish(msg);
  sensor_msgs::CameraInfo ci;
  ci.header = msg.header;
  ci.width = msg.width;
  ci.height = msg.height;
  ci.distortion_model = "plumb_bob";
  ci.D.assign(5, 0.0);
  ci.K = {info.fx, 0, info.cx, 0, info.fy, info.cy, 0, 0, 1};
  ci.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  ci.P = {info.fx, 0, info.cx, 0, 0, info.fy, info.cy, 0, 0, 0, 1, 0};
  impl_->info_pubs[camera].publish(ci);
}

void BridgeServer::finish_goal(std::size_t action, std::uint64_t token, const GoalOutcome& outcome) {
  std::lock_guard lock(impl_->mutex);
  auto& current = impl_->active[action];
  if (!current || current->token != token) return;
  if (outcome.kind == GoalOutcome::Kind::Succeeded) {
    current->handle.setSucceeded(result_of(Result::SUCCESSFUL, ""), "");
  } else {
    current->handle.setAborted(result_of(outcome.error_code, outcome.text), outcome.text);
  }
  current.reset();
}

void BridgeServer::abort_all(const std::string& reason) {
  std::lock_guard lock(impl_->mutex);
  for (auto& current : impl_->active) {
    if (!current) continue;
    current->handle.setAborted(result_of(Result::PATH_TOLERANCE_VIOLATED, reason), reason);
    current.reset();
  }
}

}  // namespace nuno::nextage_ros1
