// RobotLink on roscpp and actionlib (C++17: includes ROS headers).
//
// Threads: one AsyncSpinner on the link's own callback queue runs every subscription and
// actionlib callback; callers' threads only read the latest messages under mutex_ and
// send. A goal's handle is replaced and cancelled from callers' threads, never from inside
// its own callback (actionlib deadlocks on that).

#include "robot_link.hpp"

#include <condition_variable>
#include <future>
#include <mutex>
#include <optional>
#include <thread>

#include <actionlib/client/action_client.h>
#include <control_msgs/FollowJointTrajectoryAction.h>
#include <hrpsys_ros_bridge/MotorStates.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>

#include "ros_runtime.hpp"

namespace nuno::nextage_ros1 {
namespace {

using Action = control_msgs::FollowJointTrajectoryAction;
using ActionClient = actionlib::ActionClient<Action>;
using GoalHandle = actionlib::ClientGoalHandle<Action>;

GoalOutcome outcome_of(GoalHandle& handle) {
  GoalOutcome out;
  const actionlib::TerminalState terminal = handle.getTerminalState();
  switch (terminal.state_) {
    case actionlib::TerminalState::SUCCEEDED: out.kind = GoalOutcome::Kind::Succeeded; break;
    case actionlib::TerminalState::ABORTED: out.kind = GoalOutcome::Kind::Aborted; break;
    case actionlib::TerminalState::REJECTED: out.kind = GoalOutcome::Kind::Rejected; break;
    case actionlib::TerminalState::PREEMPTED:
    case actionlib::TerminalState::RECALLED: out.kind = GoalOutcome::Kind::Preempted; break;
    case actionlib::TerminalState::LOST: out.kind = GoalOutcome::Kind::Lost; break;
  }
  out.text = terminal.getText();
  if (const auto result = handle.getResult()) {
    out.error_code = result->error_code;
    if (!result->error_string.empty()) out.text = result->error_string;
  }
  return out;
}

}  // namespace

struct RobotLink::Impl {
  LinkSettings settings;
  GoalDone on_goal_done;
  ros::CallbackQueue queue;
  std::optional<ros::NodeHandle> node;
  std::optional<ros::AsyncSpinner> spinner;

  // ROS entities: dropped and made again by connect().
  ros::Subscriber joint_states_sub, motor_states_sub;
  std::vector<ros::Subscriber> image_subs;
  std::vector<std::unique_ptr<ActionClient>> action_clients;
  std::vector<ros::Publisher> hand_publishers;        // Topic routes; empty publisher for services
  std::vector<ros::ServiceClient> hand_services;      // Service routes

  mutable std::mutex mutex;  // the latest messages and the goal handles
  mutable std::condition_variable joint_states_arrived;
  std::optional<JointStates> joint_states;
  std::optional<MotorStates> motor_states;
  std::vector<std::optional<Image>> images;
  std::vector<GoalHandle> goals;                // the latest goal of each action
  std::vector<std::uint64_t> goal_tokens;
  std::mutex send_mutex;                        // orders send_goal/cancel_goal/connect
  std::mutex hand_mutex;                        // the hand routes (taken after send_mutex by connect)

  void connect() {
    node.emplace();
    node->setCallbackQueue(&queue);
    joint_states_sub = node->subscribe<sensor_msgs::JointState>(
        settings.joint_states_topic, 10, [this](const sensor_msgs::JointState::ConstPtr& m) { on_joint_states(*m); },
        ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
    if (!settings.motor_states_topic.empty()) {
      motor_states_sub = node->subscribe<hrpsys_ros_bridge::MotorStates>(
          settings.motor_states_topic, 10,
          [this](const hrpsys_ros_bridge::MotorStates::ConstPtr& m) { on_motor_states(*m); });
    }
    image_subs.clear();
    for (std::size_t c = 0; c < settings.image_topics.size(); ++c) {
      if (settings.image_topics[c].empty()) {
        image_subs.emplace_back();
        continue;
      }
      image_subs.push_back(node->subscribe<sensor_msgs::Image>(
          settings.image_topics[c], 2, [this, c](const sensor_msgs::Image::ConstPtr& m) { on_image(c, *m); }));
    }
    action_clients.clear();
    for (const std::string& name : settings.trajectory_actions) {
      action_clients.push_back(std::make_unique<ActionClient>(*node, name, &queue));
    }
    hand_publishers.clear();
    hand_services.clear();
    for (const HandCommandRoute& route : settings.hand_routes) {
      if (route.kind == HandCommandRoute::Kind::Topic) {
        hand_publishers.push_back(node->advertise<std_msgs::String>(route.name, 10));
        hand_services.emplace_back();
      } else {
        hand_publishers.emplace_back();
        hand_services.push_back(node->serviceClient<std_srvs::Trigger>(route.name));
      }
    }
  }

  void disconnect() {
    {
      std::lock_guard lock(mutex);
      for (auto& g : goals) g.reset();
    }
    joint_states_sub.shutdown();
    motor_states_sub.shutdown();
    image_subs.clear();
    action_clients.clear();
    hand_publishers.clear();
    hand_services.clear();
    node.reset();
  }

  void on_joint_states(const sensor_msgs::JointState& m) {
    {
      std::lock_guard lock(mutex);
      if (!joint_states) joint_states.emplace();
      JointStates& s = *joint_states;
      s.received_wall_s = wall_now_s();
      s.stamp_s = m.header.stamp.isZero() ? ros::Time::now().toSec() : m.header.stamp.toSec();
      s.names.assign(m.name.begin(), m.name.end());
      s.position.assign(m.position.begin(), m.position.end());
      s.velocity.assign(m.velocity.begin(), m.velocity.end());
      s.effort.assign(m.effort.begin(), m.effort.end());
    }
    joint_states_arrived.notify_all();
  }

  void on_motor_states(const hrpsys_ros_bridge::MotorStates& m) {
    std::lock_guard lock(mutex);
    if (!motor_states) motor_states.emplace();
    motor_states->received_wall_s = wall_now_s();
    motor_states->names.assign(m.name.begin(), m.name.end());
    motor_states->servo_on.assign(m.servo_state.begin(), m.servo_state.end());
  }

  void on_image(std::size_t camera, const sensor_msgs::Image& m) {
    std::lock_guard lock(mutex);
    auto& slot = images[camera];
    if (!slot) slot.emplace();
    slot->received_wall_s = wall_now_s();
    slot->stamp_s = m.header.stamp.toSec();
    slot->width = static_cast<int>(m.width);
    slot->height = static_cast<int>(m.height);
    slot->encoding = m.encoding;
    slot->step = m.step;
    slot->data.assign(m.data.begin(), m.data.end());
  }

  void on_transition(std::size_t action, std::uint64_t token, GoalHandle handle) {
    if (handle.getCommState() != actionlib::CommState::DONE) return;
    const GoalOutcome outcome = outcome_of(handle);
    on_goal_done(action, token, outcome);
  }
};

RobotLink::RobotLink(const LinkSettings& settings, GoalDone on_goal_done) : impl_(std::make_unique<Impl>()) {
  impl_->settings = settings;
  impl_->on_goal_done = std::move(on_goal_done);
  impl_->images.resize(settings.image_topics.size());
  impl_->goals.resize(settings.trajectory_actions.size());
  impl_->goal_tokens.assign(settings.trajectory_actions.size(), 0);
  start_ros_once(settings.master_uri, settings.ros_ip, settings.node_name, 0.5);
  std::lock_guard lock(impl_->send_mutex);
  std::lock_guard hands(impl_->hand_mutex);
  impl_->connect();
  impl_->spinner.emplace(1, &impl_->queue);
  impl_->spinner->start();
}

RobotLink::~RobotLink() {
  std::lock_guard lock(impl_->send_mutex);
  std::lock_guard hands(impl_->hand_mutex);
  impl_->spinner->stop();
  impl_->disconnect();
  impl_->queue.clear();
}

std::string RobotLink::master_identity() const {
  // getPid straight to the master, no retry: a restarted master is another process. (Not
  // /run_id: roslaunch sets it, a bare `rosmaster --core` does not.)
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  if (!ros::master::execute("getPid", args, result, payload, false)) return {};
  return payload.getType() == XmlRpc::XmlRpcValue::TypeInt ? "pid " + std::to_string(static_cast<int>(payload))
                                                           : std::string("a master");
}

void RobotLink::reconnect() {
  std::lock_guard lock(impl_->send_mutex);
  std::lock_guard hands(impl_->hand_mutex);
  impl_->spinner->stop();
  impl_->disconnect();
  impl_->queue.clear();
  impl_->connect();
  impl_->spinner->start();
}

bool RobotLink::joint_states(JointStates& out) const {
  std::lock_guard lock(impl_->mutex);
  if (!impl_->joint_states) return false;
  const JointStates& s = *impl_->joint_states;
  out.stamp_s = s.stamp_s;
  out.received_wall_s = s.received_wall_s;
  if (out.names != s.names) out.names = s.names;  // the same names every time: no copy
  out.position.assign(s.position.begin(), s.position.end());
  out.velocity.assign(s.velocity.begin(), s.velocity.end());
  out.effort.assign(s.effort.begin(), s.effort.end());
  return true;
}

bool RobotLink::joint_states_times(double& stamp_s, double& received_wall_s) const {
  std::lock_guard lock(impl_->mutex);
  if (!impl_->joint_states) return false;
  stamp_s = impl_->joint_states->stamp_s;
  received_wall_s = impl_->joint_states->received_wall_s;
  return true;
}

bool RobotLink::motor_states(MotorStates& out) const {
  std::lock_guard lock(impl_->mutex);
  if (!impl_->motor_states) return false;
  out = *impl_->motor_states;
  return true;
}

bool RobotLink::image(std::size_t camera, Image& out) const {
  std::lock_guard lock(impl_->mutex);
  if (camera >= impl_->images.size() || !impl_->images[camera]) return false;
  out = *impl_->images[camera];
  return true;
}

bool RobotLink::wait_for_joint_states_after(double received_wall_s, double timeout_s) const {
  std::unique_lock lock(impl_->mutex);
  return impl_->joint_states_arrived.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] {
    return impl_->joint_states && impl_->joint_states->received_wall_s > received_wall_s;
  });
}

bool RobotLink::action_server_connected(std::size_t action) const {
  std::lock_guard lock(impl_->send_mutex);
  return action < impl_->action_clients.size() && impl_->action_clients[action]->isServerConnected();
}

std::string RobotLink::send_goal(std::size_t action, const TrajectoryGoal& goal, std::uint64_t token) {
  std::lock_guard lock(impl_->send_mutex);
  if (action >= impl_->action_clients.size()) return "no such trajectory action";
  ActionClient& client = *impl_->action_clients[action];
  const std::string& name = impl_->settings.trajectory_actions[action];
  if (!client.isServerConnected()) return "the robot does not serve " + name + " (is its bridge running?)";
  control_msgs::FollowJointTrajectoryGoal msg;
  msg.trajectory.header.stamp = ros::Time(0);  // 0: start now, as the robot receives it
  msg.trajectory.joint_names = goal.joint_names;
  msg.trajectory.points.resize(goal.points.size());
  for (std::size_t i = 0; i < goal.points.size(); ++i) {
    auto& p = msg.trajectory.points[i];
    p.positions = goal.points[i].positions;
    p.velocities = goal.points[i].velocities;
    p.time_from_start = ros::Duration(goal.points[i].time_from_start_s);
  }
  GoalHandle previous;
  {
    std::lock_guard state_lock(impl_->mutex);
    previous = impl_->goals[action];
    impl_->goal_tokens[action] = token;
  }
  GoalHandle handle = client.sendGoal(
      msg, [impl = impl_.get(), action, token](GoalHandle h) { impl->on_transition(action, token, h); });
  {
    std::lock_guard state_lock(impl_->mutex);
    impl_->goals[action] = handle;
  }
  if (!previous.isExpired() && previous.getCommState() != actionlib::CommState::DONE) previous.cancel();
  return {};
}

void RobotLink::cancel_goal(std::size_t action, std::uint64_t token) {
  std::lock_guard lock(impl_->send_mutex);
  GoalHandle handle;
  {
    std::lock_guard state_lock(impl_->mutex);
    if (action >= impl_->goals.size() || impl_->goal_tokens[action] != token) return;
    handle = impl_->goals[action];
  }
  if (!handle.isExpired() && handle.getCommState() != actionlib::CommState::DONE) handle.cancel();
}

std::string RobotLink::send_hand_command(std::size_t route_index, double timeout_s) {
  std::unique_lock lock(impl_->hand_mutex);
  if (route_index >= impl_->settings.hand_routes.size()) return "no such hand command";
  const HandCommandRoute& route = impl_->settings.hand_routes[route_index];
  if (route.kind == HandCommandRoute::Kind::Topic) {
    ros::Publisher& pub = impl_->hand_publishers[route_index];
    if (pub.getNumSubscribers() == 0) return "nobody subscribes to " + route.name + " on the robot (is the hand adapter running?)";
    std_msgs::String word;
    word.data = route.word;
    pub.publish(word);
    return {};
  }
  // roscpp's service calls have no timeout: the call runs on a thread of its own, holding its
  // own copy of the client, and a call that hangs (a robot frozen mid-call) is left to it.
  ros::ServiceClient client = impl_->hand_services[route_index];
  const std::string name = route.name;
  lock.unlock();
  auto done = std::make_shared<std::promise<std::string>>();
  auto outcome = done->get_future();
  std::thread([client, name, done, timeout_s]() mutable {
    if (!client.waitForExistence(ros::Duration(timeout_s))) {
      done->set_value("the robot does not serve " + name + " (is the hand adapter running?)");
      return;
    }
    std_srvs::Trigger call;
    if (!client.call(call)) {
      done->set_value("the call of " + name + " failed");
    } else {
      done->set_value(call.response.success ? std::string() : name + " said: " + call.response.message);
    }
  }).detach();
  if (outcome.wait_for(std::chrono::duration<double>(2 * timeout_s)) != std::future_status::ready) {
    return name + " did not answer within " + std::to_string(static_cast<int>(2 * timeout_s)) + " s";
  }
  return outcome.get();
}

}  // namespace nuno::nextage_ros1
