#include "robot_client.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <ranges>
#include <thread>

#include "nuno/common/time.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/hal/text.hpp"

namespace nuno::cli {

namespace topics = common::topics;
using common::Reader;
using common::Writer;

struct RobotClient::Group {
  std::unique_ptr<Writer<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType>>
      trajectories;
  std::unique_ptr<Reader<nuno_msgs::msg::TrajectoryStatus, nuno_msgs::msg::TrajectoryStatusPubSubType>> status;
  std::vector<nuno_msgs::msg::TrajectoryStatus> received;  // under RobotClient::mutex_
};

struct RobotClient::Hand {
  std::unique_ptr<Writer<nuno_msgs::msg::GripperCommand, nuno_msgs::msg::GripperCommandPubSubType>> commands;
  std::unique_ptr<Reader<nuno_msgs::msg::GripperState, nuno_msgs::msg::GripperStatePubSubType>> state_reader;
  std::optional<nuno_msgs::msg::GripperState> state;
};

struct RobotClient::Camera {
  std::unique_ptr<Reader<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>> images;
  std::optional<sensor_msgs::msg::Image> latest;
  std::uint64_t count = 0;
};

std::optional<double> parse_angle_rad(const std::string& text) {
  double scale = 1.0;
  std::string number = text;
  auto ends_with = [&](const std::string& suffix) {
    return number.size() > suffix.size() && number.compare(number.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (ends_with("deg")) {
    scale = std::numbers::pi / 180.0;
    number.resize(number.size() - 3);
  } else if (ends_with("rad")) {
    number.resize(number.size() - 3);
  }
  double value = 0;
  const auto [ptr, ec] = std::from_chars(number.data(), number.data() + number.size(), value);
  if (ec != std::errc() || ptr != number.data() + number.size() || !std::isfinite(value)) return std::nullopt;
  return value * scale;
}

RobotClient::RobotClient(common::DdsNode& node, std::string robot, common::ShutdownSignal* shutdown)
    : node_(node), robot_(std::move(robot)), shutdown_(shutdown) {
  description_reader_ = std::make_unique<decltype(description_reader_)::element_type>(
      node_, topics::robot_description(robot_), topics::kLatched, [this](const std_msgs::msg::String& msg) {
        std::lock_guard lock(mutex_);
        description_ = msg.data();
        changed_.notify_all();
      });
  joint_state_reader_ = std::make_unique<decltype(joint_state_reader_)::element_type>(
      node_, topics::joint_states(robot_), topics::kSensorData, [this](const sensor_msgs::msg::JointState& msg) {
        std::lock_guard lock(mutex_);
        joint_state_ = msg;
        changed_.notify_all();
      });
  hal_state_reader_ = std::make_unique<decltype(hal_state_reader_)::element_type>(
      node_, topics::hal_state(robot_), topics::kLatched, [this](const nuno_msgs::msg::HalState& msg) {
        std::lock_guard lock(mutex_);
        hal_state_ = msg;
        changed_.notify_all();
      });
  hal_command_writer_ = std::make_unique<decltype(hal_command_writer_)::element_type>(
      node_, topics::hal_command(robot_), topics::kCommand);
  emergency_stop_writer_ = std::make_unique<decltype(emergency_stop_writer_)::element_type>(
      node_, topics::emergency_stop(robot_), topics::kLatched);
}

RobotClient::~RobotClient() {
  // Readers call back into this object: remove them before anything else goes.
  for (auto& [name, group] : groups_) group->status.reset();
  for (auto& [name, hand] : hands_) hand->state_reader.reset();
  for (auto& [name, camera] : cameras_) camera->images.reset();
  description_reader_.reset();
  joint_state_reader_.reset();
  hal_state_reader_.reset();
}

bool RobotClient::sleep(Duration timeout) {
  if (shutdown_) return !shutdown_->wait(timeout);
  std::this_thread::sleep_for(timeout);
  return true;
}

bool RobotClient::wait_until(const std::function<bool()>& condition, Duration timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    {
      std::unique_lock lock(mutex_);
      if (condition()) return true;
      // Short waits so that a shutdown signal is noticed promptly.
      changed_.wait_for(lock, std::chrono::milliseconds(20));
      if (condition()) return true;
    }
    if (shutdown_ && shutdown_->wait(Duration(0))) return false;
    if (std::chrono::steady_clock::now() >= deadline) return false;
  }
}

bool RobotClient::wait_until_matched(const std::function<bool()>& matched, Duration timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!matched()) {  // without mutex_: see the header
    if (shutdown_ ? shutdown_->wait(Duration(5)) : (std::this_thread::sleep_for(Duration(5)), false)) return false;
    if (std::chrono::steady_clock::now() >= deadline) return false;
  }
  return true;
}

std::string RobotClient::connect(Duration timeout) {
  const std::string where = " on DDS domain " + std::to_string(node_.domain_id()) +
                            " (is nuno-hal running? same --domain / ROS_DOMAIN_ID and --robot?)";
  if (!wait_until([&] { return description_.has_value(); }, timeout))
    return "no robot description on " + topics::robot_description(robot_) + where;
  try {
    std::lock_guard lock(mutex_);
    model_ = hal::RobotModel::from_urdf_string(*description_, topics::robot_description(robot_));
  } catch (const std::exception& e) {
    return std::string("the robot description cannot be used: ") + e.what();
  }
  if (!wait_until([&] { return joint_state_.has_value(); }, timeout))
    return "no joint states on " + topics::joint_states(robot_) + where;

  for (const auto& group : model_->groups()) {
    auto g = std::make_unique<Group>();
    Group* raw = g.get();
    g->trajectories = std::make_unique<decltype(g->trajectories)::element_type>(
        node_, topics::joint_trajectory(robot_, group.name), topics::kCommand);
    g->status = std::make_unique<decltype(g->status)::element_type>(
        node_, topics::trajectory_status(robot_, group.name), topics::kCommand,
        [this, raw](const nuno_msgs::msg::TrajectoryStatus& msg) {
          std::lock_guard lock(mutex_);
          raw->received.push_back(msg);
          if (raw->received.size() > 100) raw->received.erase(raw->received.begin());
          changed_.notify_all();
        });
    groups_[group.name] = std::move(g);
  }
  for (const auto& gripper : model_->grippers()) {
    auto h = std::make_unique<Hand>();
    Hand* raw = h.get();
    h->commands = std::make_unique<decltype(h->commands)::element_type>(
        node_, topics::gripper_command(robot_, gripper.hand), topics::kCommand);
    h->state_reader = std::make_unique<decltype(h->state_reader)::element_type>(
        node_, topics::gripper_state(robot_, gripper.hand), topics::kCommand,
        [this, raw](const nuno_msgs::msg::GripperState& msg) {
          std::lock_guard lock(mutex_);
          raw->state = msg;
          changed_.notify_all();
        });
    hands_[gripper.hand] = std::move(h);
  }
  for (const auto& camera : model_->cameras()) {
    auto c = std::make_unique<Camera>();
    Camera* raw = c.get();
    c->images = std::make_unique<decltype(c->images)::element_type>(
        node_, topics::image_raw(robot_, camera.name), topics::kSensorData,
        [this, raw](const sensor_msgs::msg::Image& msg) {
          std::lock_guard lock(mutex_);
          raw->latest = msg;
          ++raw->count;
          changed_.notify_all();
        });
    cameras_[camera.name] = std::move(c);
  }
  return "";
}

std::optional<sensor_msgs::msg::JointState> RobotClient::joint_state() const {
  std::lock_guard lock(mutex_);
  return joint_state_;
}

std::optional<nuno_msgs::msg::GripperState> RobotClient::gripper_state(const std::string& hand) const {
  std::lock_guard lock(mutex_);
  const auto it = hands_.find(hand);
  return it == hands_.end() ? std::nullopt : it->second->state;
}

std::optional<nuno_msgs::msg::HalState> RobotClient::hal_state() const {
  std::lock_guard lock(mutex_);
  return hal_state_;
}

std::uint64_t RobotClient::image_count(const std::string& camera) const {
  std::lock_guard lock(mutex_);
  const auto it = cameras_.find(camera);
  return it == cameras_.end() ? 0 : it->second->count;
}

std::optional<sensor_msgs::msg::Image> RobotClient::wait_for_image(const std::string& camera,
                                                                   std::uint64_t after_count, Duration timeout) {
  const auto it = cameras_.find(camera);
  if (it == cameras_.end()) return std::nullopt;
  Camera& c = *it->second;
  if (!wait_until([&] { return c.count > after_count && c.latest.has_value(); }, timeout)) return std::nullopt;
  std::lock_guard lock(mutex_);
  return c.latest;
}

CommandResult RobotClient::execute(const std::string& group, trajectory_msgs::msg::JointTrajectory trajectory,
                                   Duration timeout) {
  const auto it = groups_.find(group);
  if (it == groups_.end()) {
    return {false, "REJECTED", "unknown group '" + group + "' (fix: one of " + hal::text::join(std::views::keys(groups_)) + ")"};
  }
  Group& g = *it->second;
  // A volatile reliable sample reaches only readers matched when it is written.
  if (!wait_until_matched([&] { return g.trajectories->matched_readers() > 0 && g.status->matched_writers() > 0; },
                          timeout))
    return {false, "TIMEOUT", "nuno-hal does not serve " + topics::joint_trajectory(robot_, group)};
  const auto stamp = common::to_time_msg(common::wall_time_s());
  trajectory.header().stamp(stamp);
  g.trajectories->write(trajectory);
  namespace TS = nuno_msgs::msg::TrajectoryStatus_Constants;
  CommandResult result{false, "TIMEOUT", "no final status within the timeout"};
  wait_until(
      [&] {
        for (const auto& status : g.received) {
          if (!(status.trajectory_stamp() == stamp)) continue;
          switch (status.status()) {
            case TS::SUCCEEDED: result = {true, "SUCCEEDED", ""}; return true;
            case TS::REJECTED: result = {false, "REJECTED", status.reason()}; return true;
            case TS::ABORTED: result = {false, "ABORTED", status.reason()}; return true;
            case TS::PREEMPTED: result = {false, "PREEMPTED", status.reason()}; return true;
            default: break;
          }
        }
        return false;
      },
      timeout);
  if (shutdown_ && shutdown_->received()) result = {false, "INTERRUPTED", "interrupted"};
  return result;
}

CommandResult RobotClient::move(const std::string& group, const std::vector<std::string>& joints,
                                const std::vector<double>& positions_rad, double duration_s, Duration timeout) {
  const auto state = joint_state();
  if (duration_s <= 0) {
    // Half the velocity limit keeps the interpolated peak speed (1.5x the mean) inside it.
    duration_s = 1.0;
    for (std::size_t i = 0; i < joints.size() && state; ++i) {
      const auto index = model_->joint_index(joints[i]);
      if (!index) continue;
      const auto name_it = std::find(state->name().begin(), state->name().end(), joints[i]);
      if (name_it == state->name().end()) continue;
      const double from = state->position()[name_it - state->name().begin()];
      const double limit = model_->joints()[*index].limits.velocity_rad_s;
      if (limit > 0) duration_s = std::max(duration_s, std::abs(positions_rad[i] - from) / (0.5 * limit));
    }
  }
  trajectory_msgs::msg::JointTrajectory trajectory;
  trajectory.joint_names(joints);
  trajectory_msgs::msg::JointTrajectoryPoint point;
  point.positions(positions_rad);
  point.time_from_start(common::to_duration_msg(duration_s));
  trajectory.points().push_back(point);
  return execute(group, trajectory, timeout + Duration(static_cast<long>(duration_s * 1000)));
}

CommandResult RobotClient::gripper(const std::string& hand, bool close, Duration timeout) {
  const auto it = hands_.find(hand);
  if (it == hands_.end()) {
    return {false, "REJECTED", "unknown hand '" + hand + "' (fix: one of " + hal::text::join(std::views::keys(hands_)) + ")"};
  }
  Hand& h = *it->second;
  if (!wait_until_matched([&] { return h.commands->matched_readers() > 0 && h.state_reader->matched_writers() > 0; },
                          timeout))
    return {false, "TIMEOUT", "nuno-hal does not serve " + topics::gripper_command(robot_, hand)};
  const std::uint32_t rejected_before = [&] {
    std::lock_guard lock(mutex_);
    return h.state ? h.state->rejected_commands() : 0u;
  }();
  namespace GC = nuno_msgs::msg::GripperCommand_Constants;
  namespace GS = nuno_msgs::msg::GripperState_Constants;
  nuno_msgs::msg::GripperCommand command;
  const auto stamp = common::to_time_msg(common::wall_time_s());
  command.header().stamp(stamp);
  command.action(close ? GC::CLOSE : GC::OPEN);
  h.commands->write(command);
  CommandResult result{false, "TIMEOUT", "the gripper did not finish within the timeout"};
  wait_until(
      [&] {
        if (!h.state) return false;
        if (h.state->rejected_commands() > rejected_before) {
          result = {false, "REJECTED", h.state->last_rejection()};
          return true;
        }
        if (!(h.state->command_stamp() == stamp)) return false;
        if (close && h.state->state() == GS::CLOSED) result = {true, "CLOSED", ""};
        if (!close && h.state->state() == GS::OPEN) result = {true, "OPEN", ""};
        return result.ok;
      },
      timeout);
  return result;
}

CommandResult RobotClient::set_active(bool active, Duration timeout) {
  namespace HC = nuno_msgs::msg::HalCommand_Constants;
  namespace HS = nuno_msgs::msg::HalState_Constants;
  if (!wait_until_matched([&] { return hal_command_writer_->matched_readers() > 0; }, timeout))
    return {false, "TIMEOUT", "nuno-hal does not serve " + topics::hal_command(robot_)};
  nuno_msgs::msg::HalCommand command;
  command.header().stamp(common::to_time_msg(common::wall_time_s()));
  command.command(active ? HC::ACTIVATE : HC::DEACTIVATE);
  if (active && hal_state() && hal_state()->emergency_stop())
    return {false, "REFUSED",
            "the emergency stop on " + topics::emergency_stop(robot_) + " is engaged (nuno robot estop --release first)"};
  hal_command_writer_->write(command);
  const std::uint8_t wanted = active ? HS::ACTIVE : HS::INACTIVE;
  if (!wait_until([&] { return hal_state_ && hal_state_->lifecycle_state() == wanted; }, timeout))
    return {false, "TIMEOUT", "the driver did not become " + std::string(active ? "active" : "inactive")};
  return {true, active ? "ACTIVE" : "INACTIVE", ""};
}

CommandResult RobotClient::set_emergency_stop(bool engaged, Duration timeout) {
  namespace HS = nuno_msgs::msg::HalState_Constants;
  if (!wait_until_matched([&] { return emergency_stop_writer_->matched_readers() > 0; }, timeout))
    return {false, "TIMEOUT", "nuno-hal does not serve " + topics::emergency_stop(robot_)};
  std_msgs::msg::Bool stop;
  stop.data(engaged);
  emergency_stop_writer_->write(stop);
  if (!wait_until(
          [&] {
            return hal_state_ && hal_state_->emergency_stop() == engaged &&
                   (!engaged || hal_state_->lifecycle_state() != HS::ACTIVE);
          },
          timeout))
    return {false, "TIMEOUT", std::string("nuno-hal did not report the emergency stop ") + (engaged ? "engaged" : "released")};
  return {true, engaged ? "ENGAGED" : "RELEASED", ""};
}

}  // namespace nuno::cli
