#pragma once
// nuno-skills: turns SkillRequests (rt/<robot>/skills/request) into arm motions executed by
// nuno-hal, one request at a time, and answers each with a SkillResult
// (rt/<robot>/skills/result). It sees the robot only through nuno-hal's topics (through
// cli::RobotClient), so it cannot tell the simulation from the real robot.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "nuno_msgs/msg/GraspCandidatesPubSubTypes.h"
#include "nuno_msgs/msg/SkillRequestPubSubTypes.h"
#include "nuno_msgs/msg/SkillResultPubSubTypes.h"

#include "nuno/common/config.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/heartbeat.hpp"
#include "nuno/common/signals.hpp"
#include "nuno/skills/fold_planner.hpp"
#include "nuno/skills/pick_place_planner.hpp"

namespace nuno::cli {
class RobotClient;
}

namespace nuno::services {

/// The [skills] section (the service) and [planner] section (the motion) of the config,
/// with their defaults (docs/skills.md).
struct SkillsSettings {
  std::string robot = "nextage";       // topic namespace: rt/<robot>/...
  std::uint32_t domain_id = 0;         // overridden by ROS_DOMAIN_ID
  double settle_s = 1.0;               // robot-clock wait after the last motion, for the cloth to settle
  double step_timeout_margin_s = 10;   // wall timeout of a step: 2 x its planned duration + this
  double candidates_timeout_s = 10;    // RANDOM_PICK_PLACE: wall wait for fresh grasp candidates
  std::uint32_t random_attempts = 20;  // RANDOM_PICK_PLACE: random (pick, drop) pairs tried per action
  std::uint32_t max_count = 100;       // RANDOM_PICK_PLACE: largest `count` accepted
  std::uint32_t max_queued = 8;        // requests waiting behind the running one; more are refused
  skills::PlannerSettings planner;
};

/// Reads [skills] and [planner] from `file`. Throws common::ConfigError naming file, line and key.
SkillsSettings parse_skills_settings(common::ConfigFile& file);

class SkillsService {
 public:
  /// Creates the DDS node and endpoints. Throws on a DDS failure.
  SkillsService(const SkillsSettings& settings, common::ShutdownSignal* shutdown);
  ~SkillsService();

  /// What connect() found: connected; nothing yet from nuno-hal (try again); or a robot
  /// description the planner cannot use with these settings (waiting will not help: exit).
  struct Connection {
    enum class Kind { Connected, NotYet, Unusable };
    Kind kind = Kind::NotYet;
    std::string reason;  // NotYet: what did not arrive; Unusable: why, and the fix
  };
  /// Waits (up to `timeout`) for nuno-hal's robot description and joint states, builds the
  /// planner from the description.
  Connection connect(std::chrono::milliseconds timeout);
  /// Starts serving requests (a worker thread); returns at once. Call after connect().
  void run();
  /// Stops the worker after the step it is in (a motion in progress finishes on the robot)
  /// and answers every request still waiting as not started. Idempotent.
  void stop();
  /// "" while the worker turns or waits within its bounds; else what is wrong (for the
  /// watchdog: service_main.hpp).
  std::string health_problem() const;
  /// Its participant (run_service_main publishes rt/diagnostics from it).
  common::DdsNode& node() { return *node_; }

 private:
  struct Outcome;
  void worker_loop();
  void on_request(const nuno_msgs::msg::SkillRequest& msg);
  nuno_msgs::msg::SkillResult serve(const nuno_msgs::msg::SkillRequest& msg);
  Outcome pick_place(const skills::PickPlaceRequest& request, nuno_msgs::msg::SkillResult& result);
  Outcome random_pick_place(const nuno_msgs::msg::SkillRequest& msg, nuno_msgs::msg::SkillResult& result);
  Outcome fold(const nuno_msgs::msg::SkillRequest& msg, nuno_msgs::msg::SkillResult& result);
  /// Runs `phases` in order, the steps of a phase at once (one per arm), then waits for the
  /// cloth to settle. The hands start open.
  Outcome execute(const std::vector<skills::PlanPhase>& phases);
  /// execute(), its robot time added to `result`'s execution_s.
  Outcome execute_timed(const std::vector<skills::PlanPhase>& phases, nuno_msgs::msg::SkillResult& result);
  /// Preempts whatever `group` is executing with a hold where it is, and waits for it;
  /// returns what became of the arm, for the failure reason. `step_end_rad` is where the
  /// interrupted step was going (group order): the arm cannot have gone past it.
  std::string stop_arm(const std::string& group, const std::vector<double>& step_end_rad);
  /// How long one step may take before it is a TIMEOUT: twice its plan, plus the margin.
  std::chrono::milliseconds step_timeout(const skills::PlanStep& step) const;
  /// The worker is about to wait up to `wait`: it beats, allowed that wait and a little more.
  void expect_within(std::chrono::milliseconds wait);
  std::optional<std::vector<double>> joint_positions() const;
  std::optional<double> robot_now_s() const;
  void publish(nuno_msgs::msg::SkillResult& result);

  SkillsSettings settings_;
  common::ShutdownSignal* shutdown_;
  std::unique_ptr<common::DdsNode> node_;
  std::unique_ptr<cli::RobotClient> client_;
  std::shared_ptr<const hal::RobotModel> model_;
  std::unique_ptr<skills::PickPlacePlanner> planner_;
  std::unique_ptr<skills::FoldPlanner> fold_planner_;
  std::unique_ptr<common::Writer<nuno_msgs::msg::SkillResult, nuno_msgs::msg::SkillResultPubSubType>> results_;
  std::mutex results_mutex_;  // guards results_ and answered_
  // The latest results by request id: a repeated request (requesters re-send until they
  // hear back, SkillClient::call) is answered again from here, never executed twice.
  std::deque<nuno_msgs::msg::SkillResult> answered_;
  static constexpr std::size_t kAnsweredKept = 64;

  std::mutex mutex_;  // guards the queue, busy_ and candidates_
  std::condition_variable wake_;
  std::deque<nuno_msgs::msg::SkillRequest> queue_;
  bool busy_ = false;
  std::uint64_t running_id_ = 0;  // the request being served (0: none)
  std::optional<nuno_msgs::msg::GraspCandidates> candidates_;

  std::atomic<bool> running_{false};
  common::Heartbeat worker_beat_{"request worker"};
  std::thread worker_;
  // Readers last: their callbacks use everything above.
  std::unique_ptr<common::Reader<nuno_msgs::msg::GraspCandidates, nuno_msgs::msg::GraspCandidatesPubSubType>>
      candidates_reader_;
  std::unique_ptr<common::Reader<nuno_msgs::msg::SkillRequest, nuno_msgs::msg::SkillRequestPubSubType>>
      requests_reader_;
};

}  // namespace nuno::services
