// nuno-skills and nuno-hal (simulation, fast clock) as real processes on a private DDS
// domain, driven through the skill topics: a pick-and-place that reaches its points, bad
// requests refused with a reason and no motion, random resets from perception's
// candidates (published here), and bad configs. A second pair of processes, whose nuno-hal
// the test freezes (SIGSTOP), pins what happens on a step timeout and on shutdown.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>

#include <signal.h>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "nuno/common/time.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/hal/kinematics.hpp"
#include "nuno/skills/skill_client.hpp"
#include "nuno_msgs/msg/GraspCandidatesPubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"
#include "robot_client.hpp"

namespace nuno {
namespace {

using namespace std::chrono_literals;
namespace SR = nuno_msgs::msg::SkillRequest_Constants;
namespace GS = nuno_msgs::msg::GripperState_Constants;

constexpr const char* kHalBinary = NUNO_BIN_DIR "/nuno-hal";
constexpr const char* kSkillsBinary = NUNO_BIN_DIR "/nuno-skills";
constexpr double kTable_m = 0.80;

std::string skills_config(double candidates_timeout_s = 1.0, double step_timeout_margin_s = 20) {
  return "[skills]\nrobot = nextage\nsettle_s = 0.2\ncandidates_timeout_s = " + std::to_string(candidates_timeout_s) +
         "\nstep_timeout_margin_s = " + std::to_string(step_timeout_margin_s) + "\n[planner]\n";
}

constexpr const char* kHalConfig =
    "[hal]\nrobot = nextage\ndriver = sim\njoint_states_rate_hz = 200\ncamera_rate_hz = 0\n[sim]\nclock = fast\n";

nuno_msgs::msg::SkillRequest pick_place(double px, double py, double dx, double dy, std::uint8_t arm = SR::ARM_AUTO) {
  nuno_msgs::msg::SkillRequest r;
  r.skill(SR::PICK_PLACE);
  r.arm(arm);
  r.pick().x(px);
  r.pick().y(py);
  r.pick().z(kTable_m);
  r.drop().x(dx);
  r.drop().y(dy);
  r.drop().z(kTable_m);
  return r;
}

/// Where the tool frame was each time the hand's gripper reported a new state.
// The tool frame within 1 cm of (x, y, z), each coordinate on its own line of the report.
void expect_tool_near(const Eigen::Vector3d& tool, double x, double y, double z) {
  EXPECT_NEAR(tool.x(), x, 0.01);
  EXPECT_NEAR(tool.y(), y, 0.01);
  EXPECT_NEAR(tool.z(), z, 0.01);
}

struct GripperTrace {
  struct Event {
    std::uint8_t state;
    Eigen::Vector3d tool;
  };
  std::mutex mutex;
  std::vector<Event> events;

  /// The first `first` event and the first `then` event after it (nullptr where none), under mutex.
  std::pair<const Event*, const Event*> first_then(std::uint8_t first, std::uint8_t then) {
    const Event* a = nullptr;
    const Event* b = nullptr;
    for (const auto& e : events) {
      if (e.state == first && !a) a = &e;
      else if (e.state == then && a && !b) b = &e;
    }
    return {a, b};
  }
};

class SkillsServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    domain_ = testing::test_domain(6);
    const std::map<std::string, std::string> env{{"ROS_DOMAIN_ID", std::to_string(domain_)}};
    hal_config_ = testing::write_temp_file("skills-hal.conf", kHalConfig);
    skills_config_ = testing::write_temp_file("skills.conf", skills_config());
    hal_ = new testing::ChildProcess(kHalBinary, {"--config", hal_config_.string()}, env);
    skills_ = new testing::ChildProcess(kSkillsBinary, {"--config", skills_config_.string()}, env);
    node_ = new common::DdsNode("skills-test", domain_);
    robot_ = new cli::RobotClient(*node_, "nextage");
    connect_error_ = robot_->connect(30s);
    skill_ = new skills::SkillClient(*node_, "nextage");
    candidates_ = new common::Writer<nuno_msgs::msg::GraspCandidates, nuno_msgs::msg::GraspCandidatesPubSubType>(
        *node_, common::topics::grasp_candidates("nextage"), common::topics::kLatest);
  }
  static void TearDownTestSuite() {
    delete candidates_;
    delete skill_;
    delete robot_;
    delete node_;
    EXPECT_EQ(skills_->stop(), 0) << "nuno-skills did not shut down cleanly:\n" << skills_->stderr_text();
    EXPECT_EQ(hal_->stop(), 0) << "nuno-hal did not shut down cleanly:\n" << hal_->stderr_text();
    delete skills_;
    delete hal_;
  }
  void SetUp() override {
    ASSERT_EQ(connect_error_, "") << hal_->stderr_text();
    ASSERT_TRUE(skills_->running()) << skills_->stderr_text();
  }

  static std::vector<double> joints() {
    const auto& model = robot_->model();
    std::vector<double> q(model.joints().size(), std::numeric_limits<double>::quiet_NaN());
    const auto state = robot_->joint_state();
    for (std::size_t i = 0; i < state->name().size(); ++i)
      if (const auto index = model.joint_index(state->name()[i])) q[*index] = state->position()[i];
    return q;
  }
  using GripperStateReader = common::Reader<nuno_msgs::msg::GripperState, nuno_msgs::msg::GripperStatePubSubType>;
  /// Records, at each change of the left gripper's state, where the left tool frame was.
  static std::unique_ptr<GripperStateReader> trace_left_hand(GripperTrace& trace) {
    return std::make_unique<GripperStateReader>(
        *node_, common::topics::gripper_state("nextage", "lhand"), common::topics::kCommand,
        [&trace](const nuno_msgs::msg::GripperState& msg) {
          std::lock_guard lock(trace.mutex);
          if (!trace.events.empty() && trace.events.back().state == msg.state()) return;
          trace.events.push_back(
              {msg.state(), hal::link_pose(robot_->model(), "LHAND_TOOL_FRAME", joints()).translation()});
        });
  }


  /// Sends `request`, expects a failure whose reason contains `word`, and that nothing moved.
  static void expect_refused_without_motion(const nuno_msgs::msg::SkillRequest& request, const std::string& word) {
    const auto before = joints();
    const auto lhand = robot_->gripper_state("lhand"), rhand = robot_->gripper_state("rhand");
    const auto call = skill_->call(request, 30s);
    ASSERT_TRUE(call.answered) << call.error << "\n" << skills_->stderr_text();
    EXPECT_FALSE(call.result.success());
    EXPECT_NE(call.result.reason().find(word), std::string::npos) << call.result.reason();
    EXPECT_NE(call.result.reason().find("did not move"), std::string::npos) << call.result.reason();
    EXPECT_EQ(call.result.actions_done(), 0u);
    std::this_thread::sleep_for(100ms);
    const auto after = joints();
    for (std::size_t i = 0; i < before.size(); ++i)
      EXPECT_NEAR(after[i], before[i], 1e-3) << robot_->model().joints()[i].name;
    EXPECT_TRUE(robot_->gripper_state("lhand")->command_stamp() == lhand->command_stamp());
    EXPECT_TRUE(robot_->gripper_state("rhand")->command_stamp() == rhand->command_stamp());
  }

  /// Publishes candidates stamped with the robot's clock every 20 ms while alive.
  class CandidatePublisher {
   public:
    CandidatePublisher(std::vector<Eigen::Vector2d> picks, std::vector<Eigen::Vector2d> drops)
        : thread_([this, picks, drops] {
            nuno_msgs::msg::GraspCandidates msg;
            msg.cloth_found(true);
            for (const auto& p : picks) {
              nuno_msgs::msg::GraspPoint g;
              g.position().x(p.x());
              g.position().y(p.y());
              g.position().z(kTable_m);
              msg.picks().push_back(g);
            }
            for (const auto& d : drops) {
              nuno_msgs::msg::GraspPoint g;
              g.position().x(d.x());
              g.position().y(d.y());
              g.position().z(kTable_m);
              msg.drops().push_back(g);
            }
            while (!stop_) {
              msg.header().stamp(robot_->joint_state()->header().stamp());
              candidates_->write(msg);
              ++published_;
              std::this_thread::sleep_for(20ms);
            }
          }) {}
    ~CandidatePublisher() {
      stop_ = true;
      thread_.join();
    }

   private:
    std::atomic<bool> stop_{false};
    std::atomic<int> published_{0};
    std::thread thread_;
  };

  static inline std::uint32_t domain_ = 0;
  static inline std::filesystem::path hal_config_, skills_config_;
  static inline testing::ChildProcess* hal_ = nullptr;
  static inline testing::ChildProcess* skills_ = nullptr;
  static inline common::DdsNode* node_ = nullptr;
  static inline cli::RobotClient* robot_ = nullptr;
  static inline skills::SkillClient* skill_ = nullptr;
  static inline common::Writer<nuno_msgs::msg::GraspCandidates, nuno_msgs::msg::GraspCandidatesPubSubType>*
      candidates_ = nullptr;
  static inline std::string connect_error_;
};

TEST_F(SkillsServiceTest, PickPlaceClosesAtThePickOpensAtTheDropAndReturnsHome) {
  const auto& model = robot_->model();
  GripperTrace trace;
  const auto reader = trace_left_hand(trace);
  std::this_thread::sleep_for(300ms);  // matched, and the first periodic state is in

  const auto call = skill_->call(pick_place(0.40, 0.15, 0.45, 0.05), 60s);
  ASSERT_TRUE(call.answered) << call.error << "\n" << skills_->stderr_text();
  ASSERT_TRUE(call.result.success()) << call.result.reason();
  EXPECT_EQ(call.result.reason(), "");
  EXPECT_EQ(call.result.arm(), SR::ARM_LEFT);  // y > 0: the left arm is nearer
  EXPECT_EQ(call.result.actions_done(), 1u);
  EXPECT_GT(call.result.planning_s(), 0.0);
  EXPECT_GT(call.result.execution_s(), 0.2);  // the motion plus the settle wait, robot time

  std::lock_guard lock(trace.mutex);
  const auto [closed, opened] = trace.first_then(GS::CLOSED, GS::OPEN);
  ASSERT_NE(closed, nullptr) << "the left gripper never closed";
  ASSERT_NE(opened, nullptr) << "the left gripper never opened after closing";
  // Tool frame between the fingertips: at the pick, 1 cm above the table; at the drop, 5 cm above.
  expect_tool_near(closed->tool, 0.40, 0.15, kTable_m + 0.01);
  expect_tool_near(opened->tool, 0.45, 0.05, kTable_m + 0.05);
  // home again
  const auto q = joints();
  const auto initial = model.initial_positions_rad();
  for (auto i : model.group("larm")->joint_indices) EXPECT_NEAR(q[i], initial[i], 0.02) << model.joints()[i].name;
}

TEST_F(SkillsServiceTest, ARepeatedRequestIdIsAnsweredAgainWithoutMovingTheRobotTwice) {
  // What SkillClient does until it hears back: the same request id sent more than once.
  auto request = pick_place(0.40, 0.15, 0.45, 0.05);
  request.request_id(skills::SkillClient::fresh_request_id());
  const auto first = skill_->call(request, 60s);
  ASSERT_TRUE(first.answered) << first.error << "\n" << skills_->stderr_text();
  ASSERT_TRUE(first.result.success()) << first.result.reason();
  const auto lhand = robot_->gripper_state("lhand");
  const auto again = skill_->call(request, 30s);
  ASSERT_TRUE(again.answered) << again.error;
  EXPECT_EQ(again.result.request_id(), first.result.request_id());
  EXPECT_EQ(again.result.execution_s(), first.result.execution_s());  // the stored result, not a new run
  EXPECT_TRUE(again.result.header().stamp() == first.result.header().stamp());
  std::this_thread::sleep_for(100ms);
  EXPECT_TRUE(robot_->gripper_state("lhand")->command_stamp() == lhand->command_stamp()) << "the gripper moved again";
}

TEST_F(SkillsServiceTest, RightArmPickPlaceOnTheRightSide) {
  const auto call = skill_->call(pick_place(0.38, -0.18, 0.44, -0.08), 60s);
  ASSERT_TRUE(call.answered) << call.error;
  ASSERT_TRUE(call.result.success()) << call.result.reason();
  EXPECT_EQ(call.result.arm(), SR::ARM_RIGHT);
}

TEST_F(SkillsServiceTest, UnreachablePickFailsWithItsReasonAndNothingMoves) {
  expect_refused_without_motion(pick_place(0.80, 0.0, 0.40, 0.0), "out of reach");
}

TEST_F(SkillsServiceTest, ForcedArmThatCannotReachFailsWithItsReason) {
  expect_refused_without_motion(pick_place(0.40, -0.45, 0.40, -0.40, SR::ARM_LEFT), "out of reach of larm");
}

TEST_F(SkillsServiceTest, NaNPointFailsWithItsReasonAndNothingMoves) {
  auto request = pick_place(0.40, 0.1, 0.40, 0.0);
  request.pick().y(std::numeric_limits<double>::quiet_NaN());
  expect_refused_without_motion(request, "pick.y is NaN");
}

TEST_F(SkillsServiceTest, UnknownArmAndSkillFailWithTheirReason) {
  expect_refused_without_motion(pick_place(0.40, 0.1, 0.40, 0.0, 7), "arm 7 is unknown");
  auto request = pick_place(0.40, 0.1, 0.40, 0.0);
  request.skill(9);
  const auto call = skill_->call(request, 30s);
  ASSERT_TRUE(call.answered) << call.error;
  EXPECT_FALSE(call.result.success());
  EXPECT_NE(call.result.reason().find("skill 9 is unknown"), std::string::npos) << call.result.reason();
}

TEST_F(SkillsServiceTest, RandomResetWithoutPerceptionFailsWithThatReason) {
  nuno_msgs::msg::SkillRequest request;
  request.skill(SR::RANDOM_PICK_PLACE);
  request.count(3);
  request.seed(1);
  const auto call = skill_->call(request, 30s);
  ASSERT_TRUE(call.answered) << call.error;
  EXPECT_FALSE(call.result.success());
  EXPECT_NE(call.result.reason().find("no grasp candidates"), std::string::npos) << call.result.reason();
  EXPECT_EQ(call.result.actions_done(), 0u);
}

TEST_F(SkillsServiceTest, RandomResetDoesCountPickPlacesFromFreshCandidates) {
  // One pick out of reach: the reset draws again rather than failing.
  CandidatePublisher publisher({{0.40, 0.12}, {0.36, -0.15}, {0.80, 0.0}}, {{0.42, 0.10}, {0.42, -0.10}});
  nuno_msgs::msg::SkillRequest request;
  request.skill(SR::RANDOM_PICK_PLACE);
  request.count(2);
  request.seed(5);
  const auto call = skill_->call(request, 120s);
  ASSERT_TRUE(call.answered) << call.error << "\n" << skills_->stderr_text();
  EXPECT_TRUE(call.result.success()) << call.result.reason();
  EXPECT_EQ(call.result.actions_done(), 2u);
  EXPECT_NE(call.result.arm(), SR::ARM_AUTO);
}

TEST_F(SkillsServiceTest, RandomResetRefusesACountOfZero) {
  nuno_msgs::msg::SkillRequest request;
  request.skill(SR::RANDOM_PICK_PLACE);
  request.count(0);
  const auto call = skill_->call(request, 30s);
  ASSERT_TRUE(call.answered) << call.error;
  EXPECT_FALSE(call.result.success());
  EXPECT_NE(call.result.reason().find("count = 0"), std::string::npos) << call.result.reason();
}

TEST_F(SkillsServiceTest, PickPlaceOpensAClosedHandBeforeTheApproach) {
  // As if an earlier request had failed between close and open.
  const auto closed = robot_->gripper("lhand", true, 20s);
  ASSERT_TRUE(closed.ok) << closed.outcome << ": " << closed.reason;
  GripperTrace trace;
  const auto reader = trace_left_hand(trace);
  std::this_thread::sleep_for(300ms);

  const auto call = skill_->call(pick_place(0.40, 0.15, 0.45, 0.05, SR::ARM_LEFT), 60s);
  ASSERT_TRUE(call.answered) << call.error << "\n" << skills_->stderr_text();
  ASSERT_TRUE(call.result.success()) << call.result.reason();
  std::lock_guard lock(trace.mutex);
  // Open first (still near home, high above the pick), then closed at the pick.
  const auto [opened, closed_at_pick] = trace.first_then(GS::OPEN, GS::CLOSED);
  ASSERT_NE(opened, nullptr) << "the left gripper never opened";
  ASSERT_NE(closed_at_pick, nullptr) << "the left gripper did not close after opening";
  expect_tool_near(closed_at_pick->tool, 0.40, 0.15, kTable_m + 0.01);
}

TEST_F(SkillsServiceTest, UnknownArmGroupExitsWithTheReasonInsteadOfWaiting) {
  const auto path = testing::write_temp_file("bad-group.conf", skills_config() + "left_group = xarm\n");
  const auto result = testing::run(kSkillsBinary, {"--config", path.string()},
                                   {{"ROS_DOMAIN_ID", std::to_string(domain_)}}, 60s);
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_NE(result.err.find("left_group = xarm"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("no joint group 'xarm'"), std::string::npos) << result.err;
  EXPECT_EQ(result.err.find("waiting for nuno-hal"), std::string::npos) << result.err;
}

/// nuno-hal and nuno-skills of their own (short step timeouts), for tests that freeze
/// nuno-hal with SIGSTOP or stop nuno-skills. The tests run in order; the last stops nuno-skills.
class SkillsStopTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    domain_ = testing::test_domain(8);
    const std::map<std::string, std::string> env{{"ROS_DOMAIN_ID", std::to_string(domain_)}};
    hal_ = new testing::ChildProcess(
        kHalBinary, {"--config", testing::write_temp_file("stop-hal.conf", kHalConfig).string()}, env);
    skills_ = new testing::ChildProcess(
        kSkillsBinary, {"--config", testing::write_temp_file("stop-skills.conf", skills_config(1.0, 2.0)).string()},
        env);
    node_ = new common::DdsNode("skills-stop-test", domain_);
    robot_ = new cli::RobotClient(*node_, "nextage");
    connect_error_ = robot_->connect(30s);
    skill_ = new skills::SkillClient(*node_, "nextage");
    trajectories_ = new common::Reader<trajectory_msgs::msg::JointTrajectory,
                                       trajectory_msgs::msg::JointTrajectoryPubSubType>(
        *node_, common::topics::joint_trajectory("nextage", "larm"), common::topics::kCommand,
        [](const trajectory_msgs::msg::JointTrajectory&) { ++larm_trajectories_; });
  }
  static void TearDownTestSuite() {
    kill(hal_->pid(), SIGCONT);
    delete trajectories_;
    delete skill_;
    delete robot_;
    delete node_;
    skills_->stop();
    EXPECT_EQ(hal_->stop(), 0) << "nuno-hal did not shut down cleanly:\n" << hal_->stderr_text();
    delete skills_;
    delete hal_;
  }
  void SetUp() override {
    ASSERT_EQ(connect_error_, "") << hal_->stderr_text();
    ASSERT_TRUE(skills_->running()) << skills_->stderr_text();
    // nuno-skills connected, serving, and holding the hands' 10 Hz states (frozen, nuno-hal
    // would answer no OPEN for a hand nuno-skills does not yet know to be open).
    std::this_thread::sleep_for(1500ms);
  }
  void TearDown() override { kill(hal_->pid(), SIGCONT); }

  static std::vector<double> larm() {
    const auto& model = robot_->model();
    const auto state = robot_->joint_state();
    std::vector<double> q;
    for (const auto& name : model.group("larm")->joint_names) {
      const auto it = std::find(state->name().begin(), state->name().end(), name);
      q.push_back(state->position()[it - state->name().begin()]);
    }
    return q;
  }
  /// Waits (wall, bounded) until nuno-skills has sent `count` larm trajectories in all.
  static bool wait_for_trajectories(int count) {
    for (int i = 0; i < 6000 && larm_trajectories_ < count; ++i) std::this_thread::sleep_for(10ms);
    return larm_trajectories_ >= count;
  }

  static inline std::uint32_t domain_ = 0;
  static inline testing::ChildProcess* hal_ = nullptr;
  static inline testing::ChildProcess* skills_ = nullptr;
  static inline common::DdsNode* node_ = nullptr;
  static inline cli::RobotClient* robot_ = nullptr;
  static inline skills::SkillClient* skill_ = nullptr;
  static inline common::Reader<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType>*
      trajectories_ = nullptr;
  static inline std::atomic<int> larm_trajectories_{0};
  static inline std::string connect_error_;
};

TEST_F(SkillsStopTest, StepTimeoutStopsTheArmBeforeAnswering) {
  const auto before = larm();
  const int sent = larm_trajectories_;
  // Frozen, nuno-hal answers nothing: the first step times out (2 x its duration + 2 s).
  ASSERT_EQ(kill(hal_->pid(), SIGSTOP), 0);
  skills::SkillCall call;
  std::thread requester([&] {
    call = skill_->call(pick_place(0.40, 0.15, 0.45, 0.05, SR::ARM_LEFT), 120s);
  });
  // The approach, then the stop that preempts it: thawed, nuno-hal gets both.
  const bool stop_sent = wait_for_trajectories(sent + 2);
  kill(hal_->pid(), SIGCONT);
  requester.join();
  EXPECT_TRUE(stop_sent) << "nuno-skills sent no stop after the timeout\n" << skills_->stderr_text();
  ASSERT_TRUE(call.answered) << call.error;
  EXPECT_FALSE(call.result.success());
  EXPECT_NE(call.result.reason().find("step 'approach and descend' (larm): TIMEOUT"), std::string::npos)
      << call.result.reason();
  EXPECT_NE(call.result.reason().find("stopped larm where it was"), std::string::npos) << call.result.reason();
  // The arm rests where it was when the step timed out; it did not go on with the approach.
  std::this_thread::sleep_for(500ms);
  const auto rest = larm();
  std::this_thread::sleep_for(300ms);
  const auto later = larm();
  for (std::size_t k = 0; k < before.size(); ++k) {
    EXPECT_NEAR(rest[k], before[k], 0.02) << "joint " << k;
    EXPECT_NEAR(later[k], rest[k], 1e-3) << "joint " << k;
  }
}

TEST_F(SkillsStopTest, ShutdownAnswersEveryWaitingRequest) {
  const auto queued = [&] {  // requests nuno-skills logged as queued behind another
    const std::string log = skills_->stderr_text();
    std::size_t n = 0;
    for (auto at = log.find(": queued behind"); at != std::string::npos; at = log.find(": queued behind", at + 1)) ++n;
    return n;
  };
  const std::size_t queued_before = queued();
  const int sent = larm_trajectories_;
  ASSERT_EQ(kill(hal_->pid(), SIGSTOP), 0);  // the first request stays in its first step
  std::vector<skills::SkillCall> calls(3);
  std::vector<std::thread> requesters;
  for (int i = 0; i < 3; ++i)
    requesters.emplace_back([&, i] {
      calls[i] = skill_->call(pick_place(0.40, 0.15, 0.45, 0.05, SR::ARM_LEFT), 60s);
    });
  EXPECT_TRUE(wait_for_trajectories(sent + 1));
  // The other two are queued behind it.
  for (auto deadline = std::chrono::steady_clock::now() + 30s;
       queued() < queued_before + 2 && std::chrono::steady_clock::now() < deadline;)
    std::this_thread::sleep_for(10ms);
  EXPECT_EQ(queued(), queued_before + 2) << skills_->stderr_text();
  EXPECT_EQ(skills_->stop(), 0) << skills_->stderr_text();
  kill(hal_->pid(), SIGCONT);
  for (auto& t : requesters) t.join();
  int not_started = 0;
  for (const auto& call : calls) {
    ASSERT_TRUE(call.answered) << call.error << "\n" << skills_->stderr_text();
    EXPECT_FALSE(call.result.success());
    if (call.result.reason() == "nuno-skills is shutting down; request not started; the robot did not move")
      ++not_started;
  }
  EXPECT_EQ(not_started, 2) << calls[0].result.reason() << " | " << calls[1].result.reason() << " | "
                            << calls[2].result.reason();
}

TEST(SkillsServiceConfig, CheckConfigPrintsTheEffectiveSettings) {
  const auto result = testing::run(kSkillsBinary, {"--check-config", "--config",
                                                   testing::write_temp_file("ok.conf", skills_config()).string()});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.err.find("settle_s=0.2"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("lift_height_m=0.15"), std::string::npos) << result.err;
}

TEST(SkillsServiceConfig, RefusesAnUnknownKeyNamingFileAndLine) {
  const auto path = testing::write_temp_file("bad.conf", "[skills]\nrobot = nextage\nsetle_s = 1\n");
  const auto result = testing::run(kSkillsBinary, {"--check-config", "--config", path.string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("setle_s"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find(":3"), std::string::npos) << result.err;
}

TEST(SkillsServiceConfig, RefusesHeightsThatCannotWork) {
  const auto path = testing::write_temp_file("heights.conf", "[planner]\nlift_height_m = 0.005\n");
  const auto result = testing::run(kSkillsBinary, {"--check-config", "--config", path.string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("lift_height_m"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find(".conf:2"), std::string::npos) << result.err;
}

TEST(SkillsServiceConfig, RefusesSettingsThePlannerWouldRefuseNamingTheLine) {
  // Approach below the release: the planner refuses it, so the parser does, at once.
  const auto path = testing::write_temp_file("approach.conf",
                                             "[skills]\nrobot = nextage\n[planner]\napproach_height_m = 0.04\n");
  const auto result = testing::run(kSkillsBinary, {"--check-config", "--config", path.string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("approach.conf:4: [planner] approach_height_m"), std::string::npos) << result.err;
  const auto same = testing::write_temp_file("same.conf", "[planner]\nleft_group = rarm\n");
  const auto both = testing::run(kSkillsBinary, {"--check-config", "--config", same.string()});
  EXPECT_EQ(both.exit_code, 1);
  EXPECT_NE(both.err.find("two different arm groups"), std::string::npos) << both.err;
}

}  // namespace
}  // namespace nuno
