#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "nuno/learner/ga_gail.hpp"
#include "nuno/learner/runtime.hpp"
#include "nuno/learner/toy_corridor.hpp"
#include "error_message.hpp"

namespace nuno::learner {
namespace {

using testing::message_of;

constexpr int kCells = 5;
constexpr int kSteps = 12;  // T of the toy runs

// The toy corridor's perfect demonstrator walks right and then stays against the wall.
Demonstrations corridor_demonstrations() {
  ToyCorridor env({.cell_count = kCells});
  return record_demonstrations(env, [](const Environment&) { return 2; }, 3, kSteps, 1);
}

// A tiny Algorithm 1: 4 episodes of 12 steps, minibatches of 16 (3 per epoch), J = K = 2.
// eta and the learning rates are larger than the paper's so that the policy moves within a
// few iterations (with these, seeds 1-4 all reach the demonstrations' return by iteration 16).
GaGailSettings tiny(Method method, unsigned long long seed = 1) {
  GaGailSettings s;
  s.method = method;
  s.episodes_per_iteration = 4;
  s.steps_per_episode = kSteps;
  s.minibatch_size = 16;
  s.discriminator_epochs = 2;
  s.generator_epochs = 2;
  s.temperature = {.eta = 2.0, .sigma = 0.04};
  s.discount = 0.9;
  s.discriminator_optimiser.learning_rate = 0.001;
  s.generator_optimiser.learning_rate = 0.001;
  s.random_seed = seed;
  return s;
}

bool verbose() { return std::getenv("NUNO_TEST_VERBOSE") != nullptr; }

// The corridor with a robot's failures: in episode k the step numbered abort_at[k % size]
// (0-based; -1 never) does not happen and reports why.
class AbortingCorridor final : public Environment {
 public:
  explicit AbortingCorridor(std::vector<int> abort_at) : abort_at_(std::move(abort_at)) {}
  int episodes() const { return episode_; }

 private:
  int do_action_count() const override { return corridor_.action_count(); }
  void do_reset(std::uint64_t seed) override {
    corridor_.reset(seed);
    ++episode_;
    step_ = 0;
  }
  StepResult do_step(int action) override {
    if (step_++ == abort_at_[static_cast<std::size_t>(episode_ - 1) % abort_at_.size()]) {
      return {.aborted = true, .abort_reason = "no skill result within 30 s (episode " + std::to_string(episode_) + ")"};
    }
    return corridor_.step(action);
  }
  const Observation& do_observation() const override { return corridor_.observation(); }
  bool do_is_goal() const override { return corridor_.is_goal(); }
  double do_evaluation_reward() const override { return corridor_.evaluation_reward(); }

  ToyCorridor corridor_{{.cell_count = kCells}};
  std::vector<int> abort_at_;
  int episode_ = 0;
  int step_ = 0;
};

// The corridor counting for itself, from its cell after every step, what IterationLog's
// goal columns count through the goal test: episodes that reach the far wall, and steps there.
class GoalCountingCorridor final : public Environment {
 public:
  int goal_episodes() const { return goal_episodes_ + (goal_steps_this_episode_ > 0 ? 1 : 0); }
  int goal_steps() const { return goal_steps_; }

 private:
  int do_action_count() const override { return corridor_.action_count(); }
  void do_reset(std::uint64_t seed) override {
    goal_episodes_ += goal_steps_this_episode_ > 0 ? 1 : 0;
    goal_steps_this_episode_ = 0;
    corridor_.reset(seed);
  }
  StepResult do_step(int action) override {
    const StepResult r = corridor_.step(action);
    if (corridor_.cell() == kCells - 1) ++goal_steps_this_episode_, ++goal_steps_;
    return r;
  }
  const Observation& do_observation() const override { return corridor_.observation(); }
  bool do_is_goal() const override { return corridor_.is_goal(); }
  double do_evaluation_reward() const override { return corridor_.evaluation_reward(); }

  ToyCorridor corridor_{{.cell_count = kCells}};
  int goal_episodes_ = 0, goal_steps_this_episode_ = 0, goal_steps_ = 0;
};

// The corridor as a robot over DDS would be: it steps_concurrently(), and each of its
// steps waits until `expected` corridors of its group are inside a step at once (or 10 s,
// after which nobody waits again), so overlapping steps are seen, not timed.
class MeetingCorridor final : public Environment {
 public:
  struct Group {
    int expected = 2;
    std::mutex mutex;
    std::condition_variable changed;
    int inside = 0, most_inside = 0, arrived = 0;
    bool gave_up = false;
  };
  explicit MeetingCorridor(Group& group) : group_(group) {}

 private:
  int do_action_count() const override { return corridor_.action_count(); }
  void do_reset(std::uint64_t seed) override { corridor_.reset(seed); }
  StepResult do_step(int action) override {
    std::unique_lock lock(group_.mutex);
    group_.most_inside = std::max(group_.most_inside, ++group_.inside);
    // Arrivals in rounds of `expected`: this step's round is full once that many have come.
    const int round_full = (group_.arrived++ / group_.expected + 1) * group_.expected;
    group_.changed.notify_all();
    if (!group_.gave_up &&
        !group_.changed.wait_for(lock, std::chrono::seconds(10), [&] { return group_.arrived >= round_full; }))
      group_.gave_up = true;
    lock.unlock();
    const StepResult r = corridor_.step(action);
    lock.lock();
    --group_.inside;
    return r;
  }
  const Observation& do_observation() const override { return corridor_.observation(); }
  bool do_is_goal() const override { return corridor_.is_goal(); }
  double do_evaluation_reward() const override { return corridor_.evaluation_reward(); }
  bool do_steps_concurrently() const override { return true; }

  Group& group_;
  ToyCorridor corridor_{{.cell_count = kCells}};
};

class GaGailTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { set_compute_threads(1, 1); }
  void SetUp() override { std::filesystem::create_directories(dir); }
  void TearDown() override { std::filesystem::remove_all(dir); }

  std::filesystem::path dir = std::filesystem::temp_directory_path() / ("nuno_ga_gail_test_" + std::to_string(::getpid()));
  ToyCorridor env{{.cell_count = kCells}};
  Demonstrations demos = corridor_demonstrations();
  std::vector<Observation> goals = select_goal_labels(demos, GoalLabelSelection::kAllGoalStates);
};

TEST_F(GaGailTest, TinyRunOnTheToyCorridorBeatsTheRandomPolicy) {
  const double random = random_policy_return(env, 50, kSteps, 3);
  const double demonstrated = demos.mean_evaluation_return();
  GaGailTrainer trainer(env, demos, goals, tiny(Method::kGaGail));
  double last = 0;
  for (int i = 0; i < 20; ++i) {
    const auto log = trainer.run_iteration();
    if (verbose()) std::cout << log.csv_row() << "\n";
    last = log.mean_evaluation_return;
  }
  if (verbose()) std::cout << "random " << random << " demonstrations " << demonstrated << "\n";
  // The last iteration's episodes against the random policy, on the paper's normalised scale.
  EXPECT_GT((last - random) / (demonstrated - random), 0.5) << "last " << last << ", random " << random;
}

TEST_F(GaGailTest, LogsEveryDiscriminatorFigureInRangeAndOneCsvColumnEach) {
  GaGailTrainer trainer(env, demos, goals, tiny(Method::kGaGail));
  const auto log = trainer.run_iteration();
  EXPECT_EQ(log.iteration, 1);
  EXPECT_EQ(log.environment_steps, 4 * kSteps);
  EXPECT_EQ(log.memory_transitions, 4 * kSteps);
  for (double a : {log.demonstration_accuracy, log.demonstration_generated_accuracy, log.goal_accuracy,
                   log.goal_generated_accuracy}) {
    EXPECT_GE(a, 0.0);
    EXPECT_LE(a, 1.0);
  }
  EXPECT_GT(log.demonstration_loss, 0.0);
  EXPECT_GT(log.goal_loss, 0.0);
  EXPECT_GT(log.mean_reward, 0.0);  // softplus terms are positive
  // An untrained P-network's softmax is close to uniform, and no policy is above uniform.
  const double uniform = std::log(static_cast<double>(env.action_count()));
  EXPECT_GT(log.mean_policy_entropy, 0.9 * uniform);
  EXPECT_LE(log.mean_policy_entropy, uniform + 1e-6);
  auto columns = [](const std::string& s) { return std::count(s.begin(), s.end(), ',') + 1; };
  EXPECT_EQ(columns(IterationLog::csv_header()), columns(log.csv_row()));
  EXPECT_EQ(trainer.iteration(), 1);
}

TEST_F(GaGailTest, LogsTheGeneratedEpisodesThatReachAGoalState) {
  GoalCountingCorridor counting;
  GaGailTrainer trainer(counting, demos, goals, tiny(Method::kGaGail));
  int goal_episodes = 0, goal_steps = 0, episodes = 0;
  for (int i = 0; i < 4; ++i) {
    const auto log = trainer.run_iteration();
    EXPECT_GE(log.goal_episodes, 0);
    EXPECT_LE(log.goal_episodes, log.episodes);
    EXPECT_GE(log.goal_steps, log.goal_episodes);  // an episode counted has a step at the goal
    goal_episodes += log.goal_episodes, goal_steps += log.goal_steps, episodes += log.episodes;
  }
  EXPECT_EQ(goal_episodes, counting.goal_episodes());
  EXPECT_EQ(goal_steps, counting.goal_steps());
  EXPECT_GT(goal_episodes, 0);          // the toy policy reaches the wall in some episodes ...
  EXPECT_LT(goal_steps, episodes * kSteps);  // ... not in every step
}

TEST_F(GaGailTest, AnAbortedStepEndsOnlyItsEpisodeAndIsReported) {
  // Of the 4 episodes: one aborted at step 5, one at its first step, two whole.
  AbortingCorridor env({5, -1, 0, -1});
  GaGailTrainer trainer(env, demos, goals, tiny(Method::kGaGail));
  const auto log = trainer.run_iteration();
  EXPECT_EQ(env.episodes(), 4);
  EXPECT_EQ(log.aborted_episodes, 2);
  ASSERT_EQ(log.abort_reasons.size(), 2u);
  EXPECT_EQ(log.abort_reasons[0], "no skill result within 30 s (episode 1)");
  // Steps 0-4 of the first, none of the third (nothing is stored for it), 12 of the others.
  EXPECT_EQ(log.memory_transitions, 5 + 2 * kSteps);
  EXPECT_EQ(log.environment_steps, 5 + 2 * kSteps);
  // The mean entropy is per stored step: the aborted steps' policies are not in it (they
  // were, and an untrained, near-uniform policy then logged more than ln(actions)).
  EXPECT_GT(log.mean_policy_entropy, 0.0);
  EXPECT_LE(log.mean_policy_entropy, std::log(static_cast<double>(env.action_count())) + 1e-9);
  EXPECT_EQ(trainer.run_iteration().iteration, 2);  // and the trainer goes on

  AbortingCorridor recording({3, 0});
  const auto d = record_demonstrations(recording, [](const Environment&) { return 2; }, 2, kSteps, 1);
  ASSERT_EQ(d.trajectories.size(), 1u);  // the one aborted at its first step is left out
  EXPECT_EQ(d.trajectories[0].step_count(), 3u);
  EXPECT_FALSE(d.trajectories[0].terminal);
}

TEST_F(GaGailTest, EveryVariantRunsAnIterationWithTheDiscriminatorsItNames) {
  for (Method m : {Method::kGailEdpn, Method::kGaGailDqn, Method::kGailDqn, Method::kBehaviouralCloning,
                   Method::kGaGailWithoutDd, Method::kGaGailFixedDg, Method::kGaGailStateActionDd, Method::kDqfd,
                   Method::kNac, Method::kEdpnTaskReward}) {
    auto settings = tiny(m);
    settings.fixed_goal_random_states = 48;
    settings.fixed_goal_epochs = 1;
    settings.demonstration_pretraining_updates = 8;
    GaGailTrainer trainer(env, demos, goals, settings);
    const auto log = trainer.run_iteration();
    EXPECT_EQ(log.demonstration_loss > 0, uses_demonstration_discriminator(m)) << method_name(m);
    // The fixed D_G is never trained by the iterations (no J_G), but its accuracy is watched.
    EXPECT_EQ(log.goal_loss > 0, uses_goal_discriminator(m) && m != Method::kGaGailFixedDg) << method_name(m);
    EXPECT_EQ(log.goal_accuracy + log.goal_generated_accuracy > 0, uses_goal_discriminator(m)) << method_name(m);
    EXPECT_EQ(trainer.discriminators() == nullptr, m == Method::kBehaviouralCloning || uses_task_reward(m))
        << method_name(m);
    EXPECT_EQ(learns_from_demonstrations(m), m != Method::kEdpnTaskReward) << method_name(m);
    EXPECT_GT(log.generator_loss, 0.0) << method_name(m);
    EXPECT_EQ(parse_method(method_key(m)), m);
    EXPECT_EQ(parse_method(method_name(m)), m);
  }
}

// The fixed D_G's accuracies are its own: the trained goal discriminator it stands in for has
// none to add (logging both averaged the fixed one's with zeros: at most 0.5 on goals).
TEST_F(GaGailTest, AFixedGoalDiscriminatorLogsItsOwnAccuracy) {
  auto settings = tiny(Method::kGaGailFixedDg);
  settings.fixed_goal_random_states = 48;
  settings.fixed_goal_epochs = 20;  // pre-trained until it knows the goal labels
  GaGailTrainer trainer(env, demos, goals, settings);
  const auto log = trainer.run_iteration();
  EXPECT_GT(log.goal_accuracy, 0.5);
  EXPECT_EQ(log.goal_loss, 0.0);  // never trained by the iterations
}

TEST_F(GaGailTest, CheckpointContinuesExactlyAsWithoutStopping) {
  auto settings = tiny(Method::kGaGail, 5);
  settings.memory_transitions = 2 * 4 * kSteps;  // two iterations' episodes: the memory must travel too
  GaGailTrainer straight(env, demos, goals, settings);
  straight.run_iteration();
  straight.save_checkpoint(dir / "ckpt");  // replaced by the next save
  straight.run_iteration();
  straight.save_checkpoint(dir / "ckpt");
  EXPECT_TRUE(std::filesystem::exists(dir / "ckpt" / "iteration-2" / "generator.pt"));
  EXPECT_FALSE(std::filesystem::exists(dir / "ckpt" / "iteration-1"));
  // A save killed half-way (its files partly written, trainer.txt not yet replaced) leaves
  // the checkpoint before it whole.
  std::filesystem::create_directories(dir / "ckpt" / "iteration-3");
  std::ofstream(dir / "ckpt" / "iteration-3" / "generator.pt") << "half a torch archive";
  std::ofstream(dir / "ckpt" / ("trainer.txt.partial-" + std::to_string(::getpid()))) << "nuno-ga-gail-checkpoint 2\nmethod";
  const auto expected = straight.run_iteration();

  ToyCorridor env2({.cell_count = kCells});
  GaGailTrainer resumed(env2, demos, goals, settings);
  resumed.load_checkpoint(dir / "ckpt");
  EXPECT_EQ(resumed.iteration(), 2);
  const auto got = resumed.run_iteration();
  EXPECT_EQ(got.iteration, 3);
  EXPECT_EQ(got.environment_steps, expected.environment_steps);
  EXPECT_EQ(got.mean_evaluation_return, expected.mean_evaluation_return);
  EXPECT_EQ(got.memory_transitions, expected.memory_transitions);
  EXPECT_DOUBLE_EQ(got.demonstration_loss, expected.demonstration_loss);
  EXPECT_DOUBLE_EQ(got.goal_loss, expected.goal_loss);
  EXPECT_DOUBLE_EQ(got.mean_reward, expected.mean_reward);
  EXPECT_DOUBLE_EQ(got.generator_loss, expected.generator_loss);

  // And the networks agree afterwards, output for output.
  env.reset(0);
  const Observation* probe[] = {&env.observation(), &goals.front()};
  std::vector<float> a(2 * 3), b(2 * 3);
  straight.generator().values(probe, a);
  resumed.generator().values(probe, b);
  EXPECT_EQ(a, b);
  std::vector<float> rd_a(2), rg_a(2), rd_b(2), rg_b(2);
  straight.discriminators()->logits(probe, rd_a, rg_a);
  resumed.discriminators()->logits(probe, rd_b, rg_b);
  EXPECT_EQ(rd_a, rd_b);
  EXPECT_EQ(rg_a, rg_b);
}

// The RL-from-demonstrations baselines train on the task's reward: their reward is the
// corridor's evaluation reward of s', and from the demonstrations and that reward they learn
// to walk right (the demonstrator's return) within a few iterations.
TEST_F(GaGailTest, DqfdAndNacTrainOnTheTaskRewardAndLearnTheCorridor) {
  const double random = random_policy_return(env, 50, kSteps, 3);
  const double demonstrated = demos.mean_evaluation_return();
  for (Method m : {Method::kDqfd, Method::kNac}) {
    auto settings = tiny(m);
    settings.demonstration_pretraining_updates = 100;
    settings.dqfd.exploration_epsilon = 0.05;
    GaGailTrainer trainer(env, demos, {}, settings);
    IterationLog log;
    double best = -1e9;
    for (int i = 0; i < 8; ++i) {
      log = trainer.run_iteration();
      if (verbose()) std::cout << method_name(m) << ' ' << log.csv_row() << "\n";
      best = std::max(best, (log.mean_evaluation_return - random) / (demonstrated - random));
      // Each step's reward is the evaluation reward of the state reached: their mean over
      // the memory is the episodes' mean return over T.
      EXPECT_NEAR(log.mean_reward, log.mean_evaluation_return / kSteps, 1e-6) << method_name(m);
    }
    EXPECT_GT(best, 0.5) << method_name(m) << ": random " << random << ", demonstrations " << demonstrated;
  }
}

// EDPN (task reward) is the generator alone on the task's reward: no demonstrations are
// needed or read, and from the reward alone it learns to walk right.
TEST_F(GaGailTest, EdpnOnTheTaskRewardLearnsTheCorridorWithoutDemonstrations) {
  const double random = random_policy_return(env, 50, kSteps, 3);
  const double demonstrated = demos.mean_evaluation_return();
  auto settings = tiny(Method::kEdpnTaskReward);
  settings.demonstration_pretraining_updates = -1;  // not read: nothing to pre-train on
  GaGailTrainer trainer(env, Demonstrations{}, {}, settings);
  EXPECT_EQ(trainer.discriminators(), nullptr);
  double best = -1e9;
  for (int i = 0; i < 8; ++i) {
    const IterationLog log = trainer.run_iteration();
    if (verbose()) std::cout << log.csv_row() << "\n";
    best = std::max(best, (log.mean_evaluation_return - random) / (demonstrated - random));
    EXPECT_NEAR(log.mean_reward, log.mean_evaluation_return / kSteps, 1e-6);
  }
  EXPECT_GT(best, 0.5) << "random " << random << ", demonstrations " << demonstrated;
}

TEST_F(GaGailTest, NewVariantsContinueFromACheckpointExactly) {
  for (Method m : {Method::kGaGailStateActionDd, Method::kDqfd, Method::kNac, Method::kEdpnTaskReward}) {
    auto settings = tiny(m, 3);
    settings.demonstration_pretraining_updates = 8;
    const auto goal_labels = uses_goal_discriminator(m) ? goals : std::vector<Observation>{};
    GaGailTrainer straight(env, demos, goal_labels, settings);
    straight.run_iteration();
    straight.save_checkpoint(dir / method_key(m));
    const auto expected = straight.run_iteration();
    ToyCorridor env2({.cell_count = kCells});
    GaGailTrainer resumed(env2, demos, goal_labels, settings);
    resumed.load_checkpoint(dir / method_key(m));
    const auto got = resumed.run_iteration();  // no second pre-training
    EXPECT_EQ(got.mean_evaluation_return, expected.mean_evaluation_return) << method_name(m);
    EXPECT_DOUBLE_EQ(got.mean_reward, expected.mean_reward) << method_name(m);
    EXPECT_DOUBLE_EQ(got.generator_loss, expected.generator_loss) << method_name(m);
    EXPECT_DOUBLE_EQ(got.demonstration_loss, expected.demonstration_loss) << method_name(m);
  }
}

TEST_F(GaGailTest, RlFromDemonstrationsRefusesANegativePretrainingCount) {
  auto settings = tiny(Method::kDqfd);
  settings.demonstration_pretraining_updates = -1;
  EXPECT_NE(message_of([&] { GaGailTrainer(env, demos, {}, settings); }).find("demonstration_pretraining_updates = -1"),
            std::string::npos);
}

TEST_F(GaGailTest, EnvironmentsThatWaitOnARobotStepAtOnceReproducibly) {
  auto run = [&](MeetingCorridor::Group& group) {
    MeetingCorridor c(group), d(group);
    GaGailTrainer trainer(std::vector<Environment*>{&c, &d}, demos, goals, tiny(Method::kGaGail));
    std::vector<IterationLog> logs;
    for (int i = 0; i < 2; ++i) logs.push_back(trainer.run_iteration());
    return logs;
  };
  MeetingCorridor::Group first_group, second_group;
  const auto first = run(first_group), second = run(second_group);
  for (std::size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].episodes, 4);
    EXPECT_EQ(first[i].environment_steps, static_cast<std::int64_t>(i + 1) * 4 * kSteps);
    EXPECT_EQ(first[i].mean_evaluation_return, second[i].mean_evaluation_return);
    EXPECT_DOUBLE_EQ(first[i].mean_policy_entropy, second[i].mean_policy_entropy);
    EXPECT_DOUBLE_EQ(first[i].generator_loss, second[i].generator_loss);
  }
  // Two episodes on each corridor, their steps inside each other's.
  EXPECT_EQ(first_group.most_inside, 2);
  EXPECT_FALSE(first_group.gave_up) << "a step waited 10 s for the other environment's";
}

TEST_F(GaGailTest, SeveralEnvironmentsRunTheEpisodesInLockstepReproducibly) {
  auto run = [&] {
    ToyCorridor a({.cell_count = kCells}), b({.cell_count = kCells}), c({.cell_count = kCells});
    GaGailTrainer trainer(std::vector<Environment*>{&a, &b, &c}, demos, goals, tiny(Method::kGaGail));
    trainer.run_iteration();
    return trainer.run_iteration();
  };
  const auto first = run(), second = run();
  EXPECT_EQ(first.episodes, 4);  // 3 in lockstep, then 1
  EXPECT_EQ(first.environment_steps, 2 * 4 * kSteps);
  EXPECT_EQ(first.mean_evaluation_return, second.mean_evaluation_return);
  EXPECT_DOUBLE_EQ(first.generator_loss, second.generator_loss);

  ToyCorridor corridor({.cell_count = kCells});
  struct FourActions final : Environment {
    int do_action_count() const override { return 4; }
    void do_reset(std::uint64_t) override {}
    StepResult do_step(int) override { return {}; }
    const Observation& do_observation() const override { return image; }
    bool do_is_goal() const override { return false; }
    double do_evaluation_reward() const override { return 0; }
    Observation image{};
  } other;
  const auto msg = message_of([&] { GaGailTrainer{std::vector<Environment*>{&corridor, &other}, demos, goals, tiny(Method::kGaGail)}; });
  EXPECT_NE(msg.find("differ in action count"), std::string::npos) << msg;
  EXPECT_NE(message_of([&] { GaGailTrainer{std::vector<Environment*>{}, demos, goals, tiny(Method::kGaGail)}; }).find("at least one"),
            std::string::npos);
}

TEST_F(GaGailTest, LoadCheckpointRefusesAMissingDirectoryAndAnotherMethod) {
  GaGailTrainer trainer(env, demos, goals, tiny(Method::kGaGail));
  auto msg = message_of([&] { trainer.load_checkpoint(dir / "missing"); });
  EXPECT_NE(msg.find("trainer.txt does not exist"), std::string::npos) << msg;

  GaGailTrainer gail(env, demos, {}, tiny(Method::kGailEdpn));
  gail.save_checkpoint(dir / "gail");
  msg = message_of([&] { trainer.load_checkpoint(dir / "gail"); });
  EXPECT_NE(msg.find("method gail-edpn"), std::string::npos) << msg;
}

TEST_F(GaGailTest, BadSettingsAreRefusedNamingTheFieldAndTheRange) {
  struct Case {
    void (*change)(GaGailSettings&);
    const char* expected;
  };
  const Case cases[] = {
      {[](GaGailSettings& s) { s.episodes_per_iteration = 0; }, "episodes_per_iteration (M) = 0: must be >= 1"},
      {[](GaGailSettings& s) { s.steps_per_episode = -3; }, "steps_per_episode (T) = -3"},
      {[](GaGailSettings& s) { s.discriminator_epochs = 0; }, "discriminator_epochs (J)"},
      {[](GaGailSettings& s) { s.generator_epochs = 0; }, "generator_epochs (K)"},
      {[](GaGailSettings& s) { s.minibatch_size = 0; }, "minibatch_size"},
      {[](GaGailSettings& s) { s.memory_transitions = 5; }, "must hold at least one episode"},
      {[](GaGailSettings& s) { s.temperature.eta = 0; }, "eta"},
      {[](GaGailSettings& s) { s.temperature.sigma = -1; }, "EDPN sigma = -1: must be"},
      {[](GaGailSettings& s) { s.discount = 1.0; }, "GA-GAIL setting discount = 1: must"},
      {[](GaGailSettings& s) { s.dqn_exploration_epsilon = 2; }, "dqn_exploration_epsilon = 2: must"},
      {[](GaGailSettings& s) { s.discriminator_optimiser.learning_rate = 0; }, "learning_rate"},
      {[](GaGailSettings& s) { s.discriminator_input_shift_px = 21; }, "discriminator_input_shift_px = 21: must be in [0, 20]"},
      {[](GaGailSettings& s) { s.discriminator_gradient_penalty = 2e6; }, "discriminator_gradient_penalty = 2e+06: must"},
      {[](GaGailSettings& s) { s.discriminator_gradient_penalty = -1; }, "discriminator_gradient_penalty = -1: must be in [0, 1e+06]"},
      {[](GaGailSettings& s) { s.discriminator_gradient_penalty_on = PenalisedDiscriminators::kGoal; },
       "discriminator_gradient_penalty_on = goal without a penalty"},
      {[](GaGailSettings& s) {
         s.method = Method::kGaGailStateActionDd;
         s.discriminator_gradient_penalty = 1;
         s.discriminator_gradient_penalty_on = PenalisedDiscriminators::kDemonstration;
       },
       "GA-GAIL w/ D_D(s,a) and D_G(s) has no D_D(s) to penalise"},
  };
  for (const auto& c : cases) {
    auto s = tiny(Method::kGaGail);
    c.change(s);
    const auto msg = message_of([&] { GaGailTrainer{env, demos, goals, s}; });
    EXPECT_NE(msg.find(c.expected), std::string::npos) << "got: " << msg;
  }
  const auto msg = message_of([] { parse_method("gaill"); });
  EXPECT_NE(msg.find("'gaill' is unknown"), std::string::npos) << msg;
  EXPECT_NE(msg.find("ga-gail, gail-edpn"), std::string::npos) << msg;
}

TEST_F(GaGailTest, MissingDemonstrationsOrGoalLabelsAreRefusedForTheMethodsThatNeedThem) {
  auto msg = message_of([&] { GaGailTrainer{env, {}, goals, tiny(Method::kGaGail)}; });
  EXPECT_NE(msg.find("GA-GAIL"), std::string::npos) << msg;
  EXPECT_NE(msg.find("record demonstrations first"), std::string::npos) << msg;
  msg = message_of([&] { GaGailTrainer{env, demos, {}, tiny(Method::kGaGail)}; });
  EXPECT_NE(msg.find("no goal labels"), std::string::npos) << msg;
  msg = message_of([&] { GaGailTrainer{env, {}, {}, tiny(Method::kBehaviouralCloning)}; });
  EXPECT_NE(msg.find("BC"), std::string::npos) << msg;
  EXPECT_NO_THROW((GaGailTrainer{env, demos, {}, tiny(Method::kGailEdpn)}));  // GAIL needs no goal labels
  EXPECT_NO_THROW((GaGailTrainer{env, {}, goals, tiny(Method::kGaGailWithoutDd)}));
  msg = message_of([&] { GaGailTrainer{env, demos, {}, tiny(Method::kGaGailFixedDg)}; });
  EXPECT_NE(msg.find("no goal labels"), std::string::npos) << msg;
}

}  // namespace
}  // namespace nuno::learner
