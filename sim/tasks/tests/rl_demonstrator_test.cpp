#include "nuno/sim/tasks/rl_demonstrator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "nuno/sim/tasks/pick_and_place.hpp"
#include "nuno/sim/tasks/task_run.hpp"
#include "nuno/sim/tasks/twice_reaching.hpp"

namespace nuno::sim::tasks {
namespace {

int reaching_goal(const learner::Demonstrations& d) {
  return static_cast<int>(std::count_if(d.trajectories.begin(), d.trajectories.end(), [](const auto& t) {
    return std::any_of(t.goal.begin(), t.goal.end(), [](auto g) { return g != 0; });
  }));
}

// Both demonstrators of a task as the paper describes them: the imperfect one a snapshot
// from during learning that sometimes reaches the goal, the perfect one after learning.
void expect_paper_demonstrators(const std::string& task) {
  const RlDemonstrator& d = rl_demonstrator(task);
  const auto& imperfect = d.snapshots()[d.imperfect_snapshot()];
  EXPECT_GE(imperfect.success_rate, d.settings().imperfect_min_success);
  EXPECT_LE(imperfect.success_rate, d.settings().imperfect_max_success);
  EXPECT_LT(d.imperfect_snapshot(), d.perfect_snapshot());
  EXPECT_GE(d.perfect_success_rate(), d.settings().perfect_min_success);
  // Recorded as the runs record them (5 x 30 steps), over 20 seeds: 100 demonstrations each.
  int imperfect_reaching = 0, perfect_reaching = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    imperfect_reaching += reaching_goal(d.record(false, 5, 30, seed));
    perfect_reaching += reaching_goal(d.record(true, 5, 30, seed));
  }
  EXPECT_GT(imperfect_reaching, 10) << task;
  EXPECT_LT(imperfect_reaching, 75) << task;
  EXPECT_GE(perfect_reaching, 80) << task;
  // Better demonstrations, higher T-step return (the 1 of the normalised curves).
  EXPECT_GT(d.mean_return(true, 5, 150, 7), d.mean_return(false, 5, 150, 7)) << task;
}

TEST(RlDemonstratorTest, TwiceReachingGivesAnImperfectSnapshotAndAPerfectPolicy) {
  expect_paper_demonstrators("twice-reaching");
}

TEST(RlDemonstratorTest, PickAndPlaceGivesAnImperfectSnapshotAndAPerfectPolicy) {
  expect_paper_demonstrators("pick-and-place");
}

TEST(RlDemonstratorTest, IsDeterministicForASeed) {
  const PaperTask& task = paper_task("pick-and-place");
  const RlDemonstrator a(task.factory(), task.state_key, task.demonstrator_settings, 2);
  const RlDemonstrator b(task.factory(), task.state_key, task.demonstrator_settings, 2);
  ASSERT_EQ(a.snapshots().size(), b.snapshots().size());
  for (std::size_t i = 0; i < a.snapshots().size(); ++i) {
    EXPECT_EQ(a.snapshots()[i].success_rate, b.snapshots()[i].success_rate);
    EXPECT_EQ(a.snapshots()[i].mean_return, b.snapshots()[i].mean_return);
  }
  EXPECT_EQ(a.record(false, 5, 30, 3).trajectories[4].actions, b.record(false, 5, 30, 3).trajectories[4].actions);
}

// Greedy from a fixed initial state, the perfect demonstrator records one trajectory five
// times; at an epsilon it explores as the paper's "exploring policies" do and still mostly
// reaches the goal.
TEST(RlDemonstratorTest, APerfectDemonstratorAtAnEpsilonRecordsDifferentTrajectories) {
  const RlDemonstrator& d = rl_demonstrator("pick-and-place");
  const auto distinct = [](const learner::Demonstrations& demos) {
    std::vector<std::vector<int>> actions;
    for (const auto& t : demos.trajectories) actions.push_back(t.actions);
    std::sort(actions.begin(), actions.end());
    return std::unique(actions.begin(), actions.end()) - actions.begin();
  };
  EXPECT_EQ(distinct(d.record(true, 5, 30, 1001)), 1);
  const auto exploring = d.record(true, 5, 30, 1001, 0.1);
  EXPECT_GT(distinct(exploring), 1);
  EXPECT_GE(reaching_goal(exploring), 3);
  EXPECT_EQ(d.record(true, 5, 30, 1001, 0.1).trajectories[2].actions, exploring.trajectories[2].actions);  // seeded
  // An epsilon of exploration costs return, and stays above the imperfect demonstrator's.
  const double greedy = d.mean_return(true, 20, 150, 7), explores = d.mean_return(true, 20, 150, 7, 0.1);
  EXPECT_LT(explores, greedy);
  EXPECT_GT(explores, d.mean_return(false, 20, 150, 7));
  EXPECT_THROW(d.record(true, 5, 30, 1, 1.5), std::invalid_argument);
}

TEST(RlDemonstratorTest, BadSettingsNameTheField) {
  const PaperTask& task = paper_task("pick-and-place");
  QLearningSettings s;
  s.discount = 1.0;
  try {
    RlDemonstrator(task.factory(), task.state_key, s, 1);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("discount = 1"), std::string::npos) << e.what();
  }
}

TEST(RlDemonstratorTest, TooShortALearnerSaysWhatToChange) {
  const PaperTask& task = paper_task("pick-and-place");
  QLearningSettings s = task.demonstrator_settings;
  s.episodes = 10;  // never reaches the goal
  try {
    RlDemonstrator(task.factory(), task.state_key, s, 1);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no snapshot's success rate lies in [0.2, 0.8] (10 snapshots, one every episode: success rates "
                        "up to 0 (after "),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("fix: a lower imperfect_min_success"), std::string::npos) << what;
  }
}

TEST(RlDemonstratorTest, RunsRecordTheirDemonstrationsWithIt) {
  RunSpec spec;
  spec.task = "pick-and-place";
  spec.settings = paper_task("pick-and-place").table_settings;
  spec.settings.random_seed = 2;
  EXPECT_EQ(spec.demonstrations().trajectories[0].actions,
            rl_demonstrator("pick-and-place").record(false, 5, 30, 1002).trajectories[0].actions);
  EXPECT_NE(spec.describe().find("demonstrator = rl\n"), std::string::npos);
  const Normalisation n = normalisation_for(spec);
  EXPECT_DOUBLE_EQ(n.demonstrator_return, rl_demonstrator("pick-and-place").mean_return(false, 20, 150, 7));
  EXPECT_GT(n.demonstrator_return, n.random_return);
}

}  // namespace
}  // namespace nuno::sim::tasks
