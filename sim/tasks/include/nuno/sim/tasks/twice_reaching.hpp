#pragma once
// The paper's 2-DoF manipulator twice-reaching task (section "Simulation", Table
// "Parameter setting of 2-DoF manipulator twice-reaching task") as an in-process
// learner::Environment with 84 x 84 RGB observations.
//
// A planar two-link arm with its first joint at the origin, both joints at 0 rad at the
// start (the table's "Initial state"). Each step moves one joint by one of the table's
// increments {-0.0875, -0.0175, 0, 0.0175, 0.0875} rad: action a moves joint a / 5 by
// increment a % 5 (2 x 5 = 10 actions). The arm first has to reach a "switch" target; when
// the tip comes within switch_radius of it, the background lights up and the true target,
// the table's (X, Y) = (0.6830, 0), appears (the paper's figure: "background image and
// target position change when manipulator tip is close to first target").
//
// The table gives the true target, the reward and the 0.2 radius; it gives neither the
// link lengths nor where the first target is. Here: links of 0.5, so the arm reaches 1.0
// and starts with its tip at (1, 0); the first target is where the tip is at distance
// 0.6830 from the base with the elbow bent and the shoulder at 0 (about (0.4665, 0.4989)),
// so both targets lie at the true target's distance from the base and the shortest
// solution, bend the elbow then turn the shoulder, takes about 25 steps: the paper's
// demonstrations are 30 steps long. docs/learner.md lists these choices.

#include <array>
#include <cstdint>

#include "nuno/learner/demonstrations.hpp"
#include "nuno/learner/environment.hpp"

namespace nuno::sim::tasks {

/// The task's geometry; defaults as described in the file comment.
struct TwiceReachingSettings {
  double link1_length = 0.5;    // shoulder to elbow
  double link2_length = 0.5;    // elbow to tip
  double target_x = 0.6830;     // the true target (the table's X_target), base frame
  double target_y = 0.0;        // the table's Y_target
  double switch_x = 0.466489;   // the first target ("light switch")
  double switch_y = 0.498876;
  double switch_radius = 0.2;   // the tip within this of the first target switches the scene
  double goal_radius = 0.2;     // the table's "smaller than 0.2": +5 reward and the goal test
  double goal_bonus = 5.0;      // the table's "+5"
  double joint_limit_rad = 3.14159265358979323846;  // both joints stay in [-limit, limit]
  /// Draw the steps since the reset in the upper-left corner, as the paper's task figure
  /// does ("Number in upper left corner indicates steps"; its tables do not say whether the
  /// learner sees it). Off by default: the view our published twice-reaching runs learned on.
  bool draw_step_count = false;

  /// Throws std::invalid_argument naming the field unless lengths and radii are > 0 and
  /// both targets lie within the arm's reach.
  void validate() const;
};

/// The twice-reaching task. Never terminal (episodes end at the learner's T).
///
/// Evaluation reward of the current state (the table's "Reward for evaluation"):
/// -(|X_t - X| + |Y_t - Y|) with (X_t, Y_t) the first target before the switch and the true
/// target after it, plus goal_bonus when, after the switch, the tip is within goal_radius
/// of the true target. Goal test: switched and within goal_radius of the true target (the
/// table's "Goal state" rule).
class TwiceReaching final : public learner::Environment {
 public:
  /// The 10 joint increments' values, rad: action a moves joint a / 5 by kIncrements[a % 5].
  static constexpr std::array<double, 5> kIncrements = {-0.0875, -0.0175, 0.0, 0.0175, 0.0875};
  static constexpr int kJoints = 2;

  /// Throws std::invalid_argument for bad settings.
  explicit TwiceReaching(TwiceReachingSettings settings = {});

  double joint_rad(int joint) const { return q_[static_cast<std::size_t>(joint)]; }
  /// The tip in the base frame.
  double tip_x() const;
  double tip_y() const;
  /// Whether the tip has come near the first target in this episode.
  bool switched() const { return switched_; }
  /// Steps since the reset.
  int step_count() const { return step_count_; }
  const TwiceReachingSettings& settings() const { return settings_; }

  /// The action a scripted demonstrator takes now: it moves the joint with the larger
  /// error towards the joint angles that put the tip on the current target (elbow bent
  /// positive), by the increment that best closes that error. Reaches the goal in about
  /// 25 steps from the initial state.
  int scripted_action() const;

  /// The simulator's state as a key for the RL demonstrator (rl_demonstrator.hpp): both
  /// joints in multiples of the smallest increment (every action keeps to that lattice but
  /// at a joint limit), and whether the scene has switched.
  std::uint64_t state_key() const;

 private:
  int do_action_count() const override { return 2 * static_cast<int>(kIncrements.size()); }
  void do_reset(std::uint64_t seed) override;
  learner::StepResult do_step(int action) override;
  const learner::Observation& do_observation() const override { return image_; }
  bool do_is_goal() const override;
  double do_evaluation_reward() const override;
  void render();

  TwiceReachingSettings settings_;
  std::array<double, kJoints> q_{};
  bool switched_ = false;
  int step_count_ = 0;
  learner::Observation background_off_{}, background_on_{};  // static parts, drawn once
  learner::Observation image_{};
};

/// Demonstrations of the twice-reaching task as the table describes them (5 trajectories
/// of 30 steps). The paper samples them from an RL policy on the evaluation reward, mid-
/// training for imperfect ones and converged for perfect ones; here the demonstrator is
/// TwiceReaching::scripted_action() that takes a uniformly random action instead with
/// probability `mistake_probability` (0: perfect), seeded.
learner::Demonstrations twice_reaching_demonstrations(double mistake_probability, int count = 5, int steps = 30,
                                                      std::uint64_t seed = 1, TwiceReachingSettings settings = {});

}  // namespace nuno::sim::tasks
