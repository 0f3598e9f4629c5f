#include "skills_service.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <random>

#include "nuno/common/logging.hpp"
#include "nuno/common/time.hpp"
#include "nuno/common/topics.hpp"
#include "robot_client.hpp"

namespace nuno::services {

namespace topics = common::topics;
namespace SR = nuno_msgs::msg::SkillRequest_Constants;
namespace GS = nuno_msgs::msg::GripperState_Constants;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

namespace {

milliseconds to_ms(double s) { return milliseconds(static_cast<long>(std::ceil(std::max(0.0, s) * 1000))); }

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string fmt(double value, const char* format = "%.3f") {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

static_assert(static_cast<int>(skills::ArmChoice::Auto) == SR::ARM_AUTO &&
                  static_cast<int>(skills::ArmChoice::Left) == SR::ARM_LEFT &&
                  static_cast<int>(skills::ArmChoice::Right) == SR::ARM_RIGHT,
              "ArmChoice values are the SkillRequest ARM_* values");

// Beyond each bounded wait, what the worker may spend between two (planning takes
// milliseconds): quiet for longer, it is stuck in a call that does not return.
constexpr auto kWorkerQuiet = std::chrono::seconds(5);

const char* kShuttingDownNotStarted = "nuno-skills is shutting down; request not started; the robot did not move";

// How long stop() waits for clients to acknowledge the last results: ample on a loaded
// machine, short enough that a client that vanished (still matched until its lease ends)
// cannot hold the shutdown up.
constexpr double kShutdownAcknowledgment_s = 2.0;

}  // namespace

struct SkillsService::Outcome {
  bool ok = false;
  bool moved = false;  // a command went to the robot
  std::string reason;
};

SkillsSettings parse_skills_settings(common::ConfigFile& file) {
  SkillsSettings s;
  auto& section = file.section("skills");
  s.robot = section.take_name("robot", s.robot);
  s.domain_id = static_cast<std::uint32_t>(section.take_int("domain_id", s.domain_id, 0, 232));
  s.settle_s = section.take_double("settle_s", s.settle_s, 0, 60);
  s.step_timeout_margin_s = section.take_double("step_timeout_margin_s", s.step_timeout_margin_s, 0.1, 600);
  s.candidates_timeout_s = section.take_double("candidates_timeout_s", s.candidates_timeout_s, 0.1, 600);
  s.random_attempts = static_cast<std::uint32_t>(section.take_int("random_attempts", s.random_attempts, 1, 1000));
  s.max_count = static_cast<std::uint32_t>(section.take_int("max_count", s.max_count, 1, 10000));
  s.max_queued = static_cast<std::uint32_t>(section.take_int("max_queued", s.max_queued, 0, 1000));
  section.finish();

  auto& p = file.section("planner");
  auto& m = s.planner;
  m.left_group = p.take_string("left_group", m.left_group);
  m.right_group = p.take_string("right_group", m.right_group);
  m.approach_height_m = p.take_double("approach_height_m", m.approach_height_m, 0.01, 0.5);
  m.grasp_height_m = p.take_double("grasp_height_m", m.grasp_height_m, 0, 0.2);
  m.lift_height_m = p.take_double("lift_height_m", m.lift_height_m, 0.01, 0.5);
  m.release_height_m = p.take_double("release_height_m", m.release_height_m, 0, 0.5);
  m.velocity_scale = p.take_double("velocity_scale", m.velocity_scale, 0.01, 1);
  m.tool_speed_m_s = p.take_double("tool_speed_m_s", m.tool_speed_m_s, 0.01, 2);
  m.min_segment_s = p.take_double("min_segment_s", m.min_segment_s, 0.01, 10);
  m.waypoint_spacing_m = p.take_double("waypoint_spacing_m", m.waypoint_spacing_m, 0.002, 0.2);
  m.return_home = p.take_bool("return_home", m.return_home);
  m.ik.restarts = static_cast<int>(p.take_int("ik_restarts", m.ik.restarts, 0, 100));
  m.ik.max_iterations = static_cast<int>(p.take_int("ik_max_iterations", m.ik.max_iterations, 10, 10000));
  m.ik.yaw_samples = static_cast<int>(p.take_int("yaw_samples", m.ik.yaw_samples, 1, 360));
  m.ik.max_tilt_rad = p.take_double("max_tilt_deg", m.ik.max_tilt_rad * 180 / M_PI, 0, 80) * M_PI / 180;
  m.ik.tilt_step_rad = p.take_double("tilt_step_deg", m.ik.tilt_step_rad * 180 / M_PI, 1, 80) * M_PI / 180;
  p.finish();
  if (const skills::SettingsProblem problem = skills::check_settings(m); !problem.ok()) {
    // The line of the key to change, or the section's when it is left at its default.
    std::string where = p.source();
    for (const auto& entry : p.entries())
      if (entry.key == problem.key) where = entry.source;
    throw common::ConfigError(where + ": [planner] " + problem.key + ": " + problem.problem);
  }
  file.check_sections({"skills", "planner"});
  return s;
}

// ---------------------------------------------------------------------------------------

SkillsService::SkillsService(const SkillsSettings& settings, common::ShutdownSignal* shutdown)
    : settings_(settings), shutdown_(shutdown) {
  node_ = std::make_unique<common::DdsNode>("nuno-skills", common::effective_domain_id(settings_.domain_id));
  client_ = std::make_unique<cli::RobotClient>(*node_, settings_.robot, shutdown_);
  results_ = std::make_unique<decltype(results_)::element_type>(*node_, topics::skill_result(settings_.robot),
                                                                topics::kCommand);
  candidates_reader_ = std::make_unique<decltype(candidates_reader_)::element_type>(
      *node_, topics::grasp_candidates(settings_.robot), topics::kLatest,
      [this](const nuno_msgs::msg::GraspCandidates& msg) {
        std::lock_guard lock(mutex_);
        candidates_ = msg;
        wake_.notify_all();
      });
}

SkillsService::~SkillsService() {
  stop();
  requests_reader_.reset();
  candidates_reader_.reset();
  client_.reset();
}

SkillsService::Connection SkillsService::connect(milliseconds timeout) {
  if (std::string error = client_->connect(timeout); !error.empty()) return {Connection::Kind::NotYet, error};
  try {
    // Our own copy of the model: the planner keeps it beyond the client's lifetime.
    model_ = hal::RobotModel::from_urdf_string(client_->model().urdf_xml(),
                                               topics::robot_description(settings_.robot));
    planner_ = std::make_unique<skills::PickPlacePlanner>(model_, settings_.planner);
    fold_planner_ = std::make_unique<skills::FoldPlanner>(*planner_);
  } catch (const std::exception& e) {
    // The description is there and will not change by waiting: the config (or the URDF) must.
    return {Connection::Kind::Unusable,
            "cannot plan for the robot description on " + topics::robot_description(settings_.robot) +
                " with [planner] left_group = " + settings_.planner.left_group +
                ", right_group = " + settings_.planner.right_group + ": " + e.what()};
  }
  common::logger("svc.skills")
      ->info("connected to robot '{}' on DDS domain {}: arms {} ({}) and {} ({}), reach bound {:.3f} m",
             settings_.robot, node_->domain_id(), planner_->arm(skills::ArmChoice::Left).group(),
             planner_->arm(skills::ArmChoice::Left).tool_frame(), planner_->arm(skills::ArmChoice::Right).group(),
             planner_->arm(skills::ArmChoice::Right).tool_frame(), planner_->arm(skills::ArmChoice::Left).reach_m());
  return {Connection::Kind::Connected, ""};
}

void SkillsService::run() {
  if (!planner_) throw std::logic_error("SkillsService::run before a successful connect()");
  if (running_.exchange(true)) return;
  worker_ = std::thread([this] { worker_loop(); });
  requests_reader_ = std::make_unique<decltype(requests_reader_)::element_type>(
      *node_, topics::skill_request(settings_.robot), topics::kCommand,
      [this](const nuno_msgs::msg::SkillRequest& msg) { on_request(msg); });
}

void SkillsService::stop() {
  if (!running_.exchange(false)) return;
  requests_reader_.reset();
  wake_.notify_all();
  if (worker_.joinable()) worker_.join();
  worker_beat_.rest();
  // Every request gets its one result, also those that never started.
  std::deque<nuno_msgs::msg::SkillRequest> waiting;
  {
    std::lock_guard lock(mutex_);
    waiting.swap(queue_);
  }
  for (const auto& request : waiting) {
    nuno_msgs::msg::SkillResult result;
    result.request_id(request.request_id());
    result.arm(SR::ARM_AUTO);
    result.success(false);
    result.reason(kShuttingDownNotStarted);
    publish(result);
  }
  if (!waiting.empty())
    common::logger("svc.skills")->warn("shutting down: answered {} waiting requests as not started", waiting.size());
  // The process ends next: a result its client has not acknowledged would be lost with the
  // writer (seen once under load: SkillsStopTest.ShutdownAnswersEveryWaitingRequest).
  std::lock_guard lock(results_mutex_);
  if (!results_->wait_for_acknowledgments(kShutdownAcknowledgment_s))
    common::logger("svc.skills")->warn("shutting down: a client did not acknowledge its result within {} s",
                                        kShutdownAcknowledgment_s);
}

void SkillsService::on_request(const nuno_msgs::msg::SkillRequest& msg) {
  // A repeat of a request already answered gets the same answer again; one queued or
  // running is already on its way.
  {
    std::lock_guard lock(results_mutex_);
    const auto it = std::find_if(answered_.begin(), answered_.end(),
                                 [&](const auto& r) { return r.request_id() == msg.request_id(); });
    if (it != answered_.end()) {
      results_->write(*it);
      return;
    }
  }
  // Queued, not refused, while busy: the learner and the CLI send one request after the
  // other's result, so a queue only ever holds a few; beyond max_queued it is refused.
  {
    std::unique_lock lock(mutex_);
    if (running_id_ == msg.request_id() ||
        std::any_of(queue_.begin(), queue_.end(), [&](const auto& q) { return q.request_id() == msg.request_id(); }))
      return;
    if (queue_.size() < settings_.max_queued || (!busy_ && queue_.empty())) {
      const std::size_t ahead = queue_.size() + (busy_ ? 1 : 0);
      queue_.push_back(msg);
      wake_.notify_all();
      lock.unlock();
      if (ahead > 0) common::logger("svc.skills")->info("request {}: queued behind {}", msg.request_id(), ahead);
      return;
    }
  }
  nuno_msgs::msg::SkillResult result;
  result.request_id(msg.request_id());
  result.success(false);
  result.reason("refused: " + std::to_string(settings_.max_queued) +
                " requests are already waiting behind the running one (fix: wait for their results, or raise "
                "[skills] max_queued)");
  publish(result);
}

void SkillsService::publish(nuno_msgs::msg::SkillResult& result) {
  result.header().stamp(common::to_time_msg(robot_now_s().value_or(0.0)));
  std::lock_guard lock(results_mutex_);
  answered_.push_back(result);
  if (answered_.size() > kAnsweredKept) answered_.pop_front();
  results_->write(result);
}

void SkillsService::worker_loop() {
  auto log = common::logger("svc.skills");
  while (running_) {
    worker_beat_.beat(kWorkerQuiet);
    nuno_msgs::msg::SkillRequest request;
    {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, milliseconds(200), [this] { return !queue_.empty() || !running_; });
      if (!running_) break;
      if (queue_.empty()) continue;
      request = queue_.front();
      queue_.pop_front();
      busy_ = true;
      running_id_ = request.request_id();
    }
    nuno_msgs::msg::SkillResult result = serve(request);
    publish(result);  // into answered_ before running_id_ is cleared: a repeat meanwhile is never lost
    if (result.success())
      log->info("request {}: done ({} arm, {} actions, planning {:.1f} ms, execution {:.2f} s robot time)",
                result.request_id(), skills::to_string(static_cast<skills::ArmChoice>(result.arm())), result.actions_done(),
                1e3 * result.planning_s(), result.execution_s());
    else
      log->warn("request {}: failed after {} actions: {}", result.request_id(), result.actions_done(), result.reason());
    std::lock_guard lock(mutex_);
    busy_ = false;
    running_id_ = 0;
  }
}

milliseconds SkillsService::step_timeout(const skills::PlanStep& step) const {
  return to_ms(2 * step.duration_s + settings_.step_timeout_margin_s);
}

void SkillsService::expect_within(milliseconds wait) { worker_beat_.beat(wait + kWorkerQuiet); }

std::string SkillsService::health_problem() const {
  if (std::string overdue = worker_beat_.overdue(); !overdue.empty())
    return overdue + ": a wait on nuno-hal or nuno-perception that does not end?";
  return "";
}

std::optional<std::vector<double>> SkillsService::joint_positions() const {
  const auto state = client_->joint_state();
  if (!state) return std::nullopt;
  std::vector<double> q = model_->initial_positions_rad();
  std::vector<bool> seen(q.size(), false);
  for (std::size_t i = 0; i < state->name().size() && i < state->position().size(); ++i) {
    if (const auto index = model_->joint_index(state->name()[i])) {
      q[*index] = state->position()[i];
      seen[*index] = true;
    }
  }
  if (std::find(seen.begin(), seen.end(), false) != seen.end()) return std::nullopt;
  return q;
}

std::optional<double> SkillsService::robot_now_s() const {
  const auto state = client_->joint_state();
  if (!state) return std::nullopt;
  return common::to_seconds(state->header().stamp());
}

nuno_msgs::msg::SkillResult SkillsService::serve(const nuno_msgs::msg::SkillRequest& msg) {
  nuno_msgs::msg::SkillResult result;
  result.request_id(msg.request_id());
  result.arm(SR::ARM_AUTO);
  Outcome outcome;
  if (msg.skill() == SR::PICK_PLACE) {
    skills::PickPlaceRequest request;
    request.pick = {msg.pick().x(), msg.pick().y(), msg.pick().z()};
    request.drop = {msg.drop().x(), msg.drop().y(), msg.drop().z()};
    if (std::string unknown = skills::check_arm(msg.arm()); !unknown.empty()) {
      outcome.reason = std::move(unknown);
    } else {
      request.arm = static_cast<skills::ArmChoice>(msg.arm());
      outcome = pick_place(request, result);
      if (outcome.ok) result.actions_done(1);
    }
  } else if (msg.skill() == SR::RANDOM_PICK_PLACE) {
    outcome = random_pick_place(msg, result);
  } else if (msg.skill() == SR::FOLD) {
    outcome = fold(msg, result);
    if (outcome.ok) result.actions_done(1);
  } else {
    outcome.reason = "skill " + std::to_string(msg.skill()) +
                     " is unknown; send PICK_PLACE (0), RANDOM_PICK_PLACE (1) or FOLD (2)";
  }
  if (!outcome.ok && !outcome.moved) outcome.reason += "; the robot did not move";
  result.success(outcome.ok);
  result.reason(outcome.ok ? "" : outcome.reason);
  return result;
}

SkillsService::Outcome SkillsService::pick_place(const skills::PickPlaceRequest& request,
                                                 nuno_msgs::msg::SkillResult& result) {
  Outcome outcome;
  const auto q = joint_positions();
  if (!q) {
    outcome.reason = "no complete joint state from nuno-hal on " + topics::joint_states(settings_.robot);
    return outcome;
  }
  const auto t0 = Clock::now();
  const skills::PickPlacePlan plan = planner_->plan(request, *q);
  result.planning_s(result.planning_s() + seconds_since(t0));
  if (!plan.ok) {
    outcome.reason = plan.reason;
    return outcome;
  }
  result.arm(static_cast<std::uint8_t>(plan.arm));
  return execute_timed(skills::phases_of(plan), result);
}

SkillsService::Outcome SkillsService::fold(const nuno_msgs::msg::SkillRequest& msg, nuno_msgs::msg::SkillResult& result) {
  Outcome outcome;
  const auto q = joint_positions();
  if (!q) {
    outcome.reason = "no complete joint state from nuno-hal on " + topics::joint_states(settings_.robot);
    return outcome;
  }
  skills::FoldRequest request;
  for (const auto& p : msg.fold_picks()) request.picks.emplace_back(p.x(), p.y(), p.z());
  for (const auto& p : msg.fold_drops()) request.drops.emplace_back(p.x(), p.y(), p.z());
  const auto t0 = Clock::now();
  const skills::FoldPlan plan = fold_planner_->plan(request, *q);
  result.planning_s(result.planning_s() + seconds_since(t0));
  if (!plan.ok) {
    outcome.reason = plan.reason;
    return outcome;
  }
  // One hand: that arm; two: ARM_AUTO stands for both.
  result.arm(plan.arms.size() == 1 ? static_cast<std::uint8_t>(plan.arms[0]) : SR::ARM_AUTO);
  return execute_timed(plan.phases, result);
}

SkillsService::Outcome SkillsService::execute_timed(const std::vector<skills::PlanPhase>& phases,
                                                    nuno_msgs::msg::SkillResult& result) {
  const double start_s = robot_now_s().value_or(0.0);
  Outcome outcome = execute(phases);
  result.execution_s(result.execution_s() + std::max(0.0, robot_now_s().value_or(start_s) - start_s));
  return outcome;
}

SkillsService::Outcome SkillsService::execute(const std::vector<skills::PlanPhase>& phases) {
  Outcome outcome;
  auto log = common::logger("svc.skills");
  const auto shutting_down = [&] { return !running_ || (shutdown_ && shutdown_->received()); };
  // The plan starts with its hands open: an earlier request that failed between close and
  // open (or a client) may have left one closed, and closing on the cloth again needs it open.
  std::vector<std::string> hands;
  for (const auto& phase : phases)
    for (const auto& s : phase.steps)
      if (std::find(hands.begin(), hands.end(), s.hand) == hands.end()) hands.push_back(s.hand);
  for (const std::string& hand : hands) {
    if (const auto state = client_->gripper_state(hand); state && state->state() == GS::OPEN) continue;
    const double motion_s = model_->gripper(hand) ? model_->gripper(hand)->motion_time_s : 0.0;
    const milliseconds timeout = to_ms(2 * motion_s + settings_.step_timeout_margin_s);
    expect_within(timeout);
    const cli::CommandResult done = client_->gripper(hand, false, timeout);
    outcome.moved = true;
    log->info("{} was not open before the plan: opened it first ({})", hand, done.outcome);
    if (!done.ok) {
      outcome.reason = "opening " + hand + " before the plan: " + done.outcome +
                       (done.reason.empty() ? "" : ": " + done.reason) +
                       (done.outcome == "TIMEOUT" ? " after " + fmt(timeout.count() / 1000.0, "%.1f") +
                                                        " s (check nuno-hal and the gripper)"
                                                  : "");
      return outcome;
    }
  }
  // One step on its arm or hand; the same for every step of a phase, each on its own thread
  // but the first.
  const auto run_step = [&](const skills::PlanPhase::ArmStep& s) {
    const skills::PlanStep& step = s.step;
    const milliseconds timeout = step_timeout(step);
    if (step.kind == skills::PlanStep::Kind::Trajectory) {
      trajectory_msgs::msg::JointTrajectory msg;
      msg.joint_names(step.trajectory.joint_names);
      for (const auto& p : step.trajectory.points) {
        trajectory_msgs::msg::JointTrajectoryPoint point;
        point.positions(p.positions);
        point.velocities(p.velocities);
        point.time_from_start(common::to_duration_msg(p.time_from_start_s));
        msg.points().push_back(std::move(point));
      }
      return std::pair{client_->execute(s.group, msg, timeout), timeout};
    }
    return std::pair{client_->gripper(s.hand, step.kind == skills::PlanStep::Kind::CloseGripper, timeout), timeout};
  };
  for (const skills::PlanPhase& phase : phases) {
    if (shutting_down()) {
      outcome.reason = "nuno-skills is shutting down; stopped before '" + phase.name + "'";
      return outcome;
    }
    milliseconds longest{0};
    for (const auto& s : phase.steps) longest = std::max(longest, step_timeout(s.step));
    expect_within(longest);
    const auto step_wall = Clock::now();
    const double step_robot_s = robot_now_s().value_or(0.0);
    std::vector<std::future<std::pair<cli::CommandResult, milliseconds>>> others;
    for (std::size_t k = 1; k < phase.steps.size(); ++k)
      others.push_back(std::async(std::launch::async, run_step, std::cref(phase.steps[k])));
    std::vector<std::pair<cli::CommandResult, milliseconds>> done;
    if (!phase.steps.empty()) done.push_back(run_step(phase.steps[0]));
    for (auto& f : others) done.push_back(f.get());
    outcome.moved = true;
    log->debug("phase '{}' in {:.1f} ms wall, {:.3f} s robot time (planned {:.3f} s)", phase.name,
               1e3 * seconds_since(step_wall), robot_now_s().value_or(0.0) - step_robot_s, phase.duration_s());
    // Every step of the phase has ended by now (a hand whose partner failed finished its own
    // step: docs/skills.md, "FOLD"); each failure is reported, each timed-out arm stopped.
    std::string reasons;
    for (std::size_t k = 0; k < done.size(); ++k) {
      const auto& [result, timeout] = done[k];
      if (result.ok) continue;
      const auto& s = phase.steps[k];
      const bool arm_step = s.step.kind == skills::PlanStep::Kind::Trajectory;
      std::string reason = "step '" + phase.name + "' (" + (arm_step ? s.group : s.hand) + "): " + result.outcome +
                           (result.reason.empty() ? "" : ": " + result.reason);
      if (result.outcome == "TIMEOUT") {
        reason += " after " + fmt(timeout.count() / 1000.0, "%.1f") + " s";
        if (arm_step && !shutting_down()) reason += "; " + stop_arm(s.group, s.step.trajectory.points.back().positions);
        if (!arm_step) reason += "; the gripper may still be moving (check nuno-hal)";
      }
      reasons += (reasons.empty() ? "" : "; and ") + reason;
    }
    if (!reasons.empty()) {
      outcome.reason = reasons;
      return outcome;
    }
  }
  // Let the cloth settle, on the robot's clock (the simulation's in fast mode).
  const auto end_s = robot_now_s();
  if (!end_s) {
    outcome.reason = "joint states stopped after the motion (check nuno-hal: is it running and publishing " +
                     topics::joint_states(settings_.robot) + "?)";
    return outcome;
  }
  // Polled every 10 ms: the settle wait is 50 ms of wall time at the fast clock's rest speed
  // and a second on the real robot, so a finer poll buys nothing.
  const auto deadline = Clock::now() + to_ms(settings_.settle_s + settings_.step_timeout_margin_s);
  expect_within(to_ms(settings_.settle_s + settings_.step_timeout_margin_s));
  while (robot_now_s().value_or(*end_s) < *end_s + settings_.settle_s) {
    if (Clock::now() > deadline) {
      outcome.reason = "the robot clock did not advance " + fmt(settings_.settle_s, "%.2f") +
                       " s (the settle wait) within " +
                       fmt(settings_.settle_s + settings_.step_timeout_margin_s, "%.1f") +
                       " s (check nuno-hal: are its joint_states stamps advancing?)";
      return outcome;
    }
    if (shutdown_ ? shutdown_->wait(milliseconds(10)) : (std::this_thread::sleep_for(milliseconds(10)), false)) {
      outcome.reason = "nuno-skills is shutting down (during the settle wait)";
      return outcome;
    }
  }
  outcome.ok = true;
  return outcome;
}

std::string SkillsService::stop_arm(const std::string& group, const std::vector<double>& step_end_rad) {
  // nuno-hal has no cancel: a new trajectory preempts the running one (docs/topics.md), so
  // "stop" is one point where the arm is now, held. Its SUCCEEDED means the old one is over.
  const hal::JointGroup* g = model_->group(group);
  const auto q = joint_positions();
  if (g == nullptr || !q) return "could not stop " + group + " (no joint state); it may still be moving";
  trajectory_msgs::msg::JointTrajectory hold;
  hold.joint_names(g->joint_names);
  trajectory_msgs::msg::JointTrajectoryPoint point;
  // The arm goes on moving until the hold arrives (on the fast clock, for many robot
  // milliseconds), at most to the step's end: the hold takes long enough to come back from
  // there within the velocity limits, twice the straight-line time for a cubic's peak.
  double duration_s = settings_.planner.min_segment_s;
  for (std::size_t k = 0; k < g->joint_indices.size(); ++k) {
    const std::size_t i = g->joint_indices[k];
    point.positions().push_back((*q)[i]);
    const double limit = model_->joints()[i].limits.velocity_rad_s;
    if (k < step_end_rad.size() && limit > 0)
      duration_s = std::max(duration_s, 2.0 * std::fabs(step_end_rad[k] - (*q)[i]) / limit);
  }
  point.velocities(std::vector<double>(g->joint_indices.size(), 0.0));
  point.time_from_start(common::to_duration_msg(duration_s));
  hold.points().push_back(std::move(point));
  const milliseconds timeout = to_ms(2 * duration_s + settings_.step_timeout_margin_s);
  expect_within(timeout);
  const cli::CommandResult held = client_->execute(group, hold, timeout);
  common::logger("svc.skills")->warn("stopping {} after a step timeout: {} {}", group, held.outcome, held.reason);
  if (held.ok) return "stopped " + group + " where it was";
  return "could not stop " + group + " (" + held.outcome + (held.reason.empty() ? "" : ": " + held.reason) +
         "); it may still be moving (check nuno-hal)";
}

SkillsService::Outcome SkillsService::random_pick_place(const nuno_msgs::msg::SkillRequest& msg,
                                                        nuno_msgs::msg::SkillResult& result) {
  Outcome outcome;
  if (msg.count() == 0 || msg.count() > settings_.max_count) {
    outcome.reason = "count = " + std::to_string(msg.count()) + " is outside 1.." +
                     std::to_string(settings_.max_count) + " (fix: ask for 1 or more, e.g. 3 for an episode reset)";
    return outcome;
  }
  if (std::string unknown = skills::check_arm(msg.arm()); !unknown.empty()) {
    outcome.reason = std::move(unknown);
    return outcome;
  }
  std::mt19937_64 random(msg.seed());
  double after_s = robot_now_s().value_or(0.0);
  for (std::uint32_t action = 0; action < msg.count(); ++action) {
    // The newest candidates from an image taken after the previous action ended.
    std::optional<nuno_msgs::msg::GraspCandidates> candidates;
    {
      expect_within(to_ms(settings_.candidates_timeout_s));
      std::unique_lock lock(mutex_);
      const bool fresh = wake_.wait_for(lock, to_ms(settings_.candidates_timeout_s), [&] {
        return !running_ || (candidates_ && common::to_seconds(candidates_->header().stamp()) > after_s);
      });
      if (fresh && running_) candidates = candidates_;
    }
    const std::string which = "action " + std::to_string(action + 1) + " of " + std::to_string(msg.count());
    if (!candidates) {
      outcome.reason = which + ": no grasp candidates stamped after " + fmt(after_s) + " s arrived on " +
                       topics::grasp_candidates(settings_.robot) + " within " +
                       fmt(settings_.candidates_timeout_s, "%.1f") + " s (is nuno-perception running?)";
      return outcome;
    }
    if (!candidates->cloth_found() || candidates->picks().empty() || candidates->drops().empty()) {
      outcome.reason = which + ": perception sees no cloth (" + std::to_string(candidates->picks().size()) +
                       " picks, " + std::to_string(candidates->drops().size()) + " drops)";
      return outcome;
    }
    // Random pairs until one plans: the image's candidates need not all be within reach.
    std::uniform_int_distribution<std::size_t> pick_index(0, candidates->picks().size() - 1);
    std::uniform_int_distribution<std::size_t> drop_index(0, candidates->drops().size() - 1);
    std::string last_reason;
    bool done = false;
    for (std::uint32_t attempt = 0; attempt < settings_.random_attempts && !done; ++attempt) {
      const auto& pick = candidates->picks()[pick_index(random)].position();
      const auto& drop = candidates->drops()[drop_index(random)].position();
      skills::PickPlaceRequest request;
      request.pick = {pick.x(), pick.y(), pick.z()};
      request.drop = {drop.x(), drop.y(), drop.z()};
      request.arm = static_cast<skills::ArmChoice>(msg.arm());
      Outcome one = pick_place(request, result);
      if (one.ok) {
        done = true;
      } else if (one.moved) {
        outcome.moved = true;
        outcome.reason = which + ": " + one.reason;
        return outcome;
      } else {
        last_reason = one.reason;
      }
    }
    if (!done) {
      outcome.reason = which + ": none of " + std::to_string(settings_.random_attempts) +
                       " random (pick, drop) pairs could be planned; the last: " + last_reason;
      return outcome;
    }
    result.actions_done(action + 1);
    outcome.moved = true;
    after_s = robot_now_s().value_or(after_s);
  }
  outcome.ok = true;
  return outcome;
}

}  // namespace nuno::services
