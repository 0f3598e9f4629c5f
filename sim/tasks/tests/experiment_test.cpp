// nuno experiment run: a toy-sized experiment (2 methods x 2 seeds, 2 iterations of 2
// episodes of 8 steps) writes its CSVs, checkpoints and curves; --resume finishes a stopped
// one without redoing finished runs and gives the same numbers; bad configs name FILE:LINE.

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "nuno/common/config.hpp"
#include "nuno/sim/tasks/experiment.hpp"

namespace nuno::sim::tasks {
namespace {

namespace fs = std::filesystem;

fs::path scratch_root() { return fs::temp_directory_path() / ("nuno_experiment_test_" + std::to_string(::getpid())); }

// Checkpoints take about 60 MB a run: the scratch folder goes when the tests end.
class RemoveScratch : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(scratch_root()); }
};
[[maybe_unused]] ::testing::Environment* const remove_scratch = ::testing::AddGlobalTestEnvironment(new RemoveScratch);

fs::path scratch(const std::string& name) {
  const fs::path dir = scratch_root() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Two configs loaded: `head` with `extra` after it, and `head` alone (the paper's settings).
std::pair<ExperimentConfig, ExperimentConfig> with_and_without(const std::string& name, const std::string& head,
                                                               const std::string& extra) {
  const fs::path dir = scratch(name);
  std::ofstream(dir / "with.conf") << head << extra;
  std::ofstream(dir / "without.conf") << head;
  return {load_experiment_config(dir / "with.conf"), load_experiment_config(dir / "without.conf")};
}

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines_of(const fs::path& path) {
  std::vector<std::string> lines;
  std::istringstream in(read(path));
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The columns that do not depend on timing: all but the four seconds columns (fields 16-19).
std::vector<std::string> untimed_rows(const fs::path& csv) {
  std::vector<std::string> rows;
  for (const auto& line : lines_of(csv)) {
    std::string row, field;
    std::stringstream fields(line);
    for (int i = 0; std::getline(fields, field, ','); ++i)
      if (i < 15 || i > 18) row += field + ',';
    rows.push_back(row);
  }
  return rows;
}

fs::path write_config(const fs::path& dir, const std::string& out, const std::string& extra = "") {
  fs::create_directories(dir);
  const fs::path path = dir / "tiny.conf";
  std::ofstream(path) << "# a toy-sized comparison\n"
                         "[experiment]\n"
                         "task = twice-reaching\n"
                         "methods = ga-gail, bc\n"
                         "seeds = 1, 2\n"
                         "demonstrator = scripted\n"  // the RL demonstrator's 10,000 episodes: rl_demonstrator_test
                         "demonstrations = imperfect\n"
                         "iterations = 2\n"
                         "normalisation_episodes = 2\n"
                         "out = " << out << "\n"
                      << extra
                      << "[learner]\n"
                         "M = 2\n"
                         "T = 8\n";
  return path;
}

std::string config_error(const std::string& text) {
  const fs::path dir = scratch("config_error");
  const fs::path path = dir / "bad.conf";
  std::ofstream(path) << text;
  try {
    load_experiment_config(path);
  } catch (const common::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

// One straight experiment shared by the tests that compare against it.
class TinyExperiment : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(scratch("straight"));
    const auto config = load_experiment_config(write_config(*dir_, (*dir_ / "out").string()));
    report_ = run_experiment(config, {});
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path* dir_;
  static ExperimentReport report_;
};
fs::path* TinyExperiment::dir_ = nullptr;
ExperimentReport TinyExperiment::report_;

TEST_F(TinyExperiment, WritesMetricsCheckpointsCurvesAndSummary) {
  EXPECT_EQ(report_.runs, 4);
  EXPECT_EQ(report_.iterations_run, 8);
  const fs::path out = *dir_ / "out";
  for (const char* method : {"ga-gail", "bc"}) {
    for (const char* seed : {"seed-1", "seed-2"}) {
      const fs::path run = out / method / seed;
      const auto rows = lines_of(run / "metrics.csv");
      ASSERT_EQ(rows.size(), 3u) << run;
      EXPECT_EQ(rows[0], metrics_csv_header());
      EXPECT_EQ(rows[1].substr(0, 5), "1,16,");  // iteration 1, 2 x 8 samples
      EXPECT_EQ(rows[2].substr(0, 5), "2,32,");
      const RunCurve curve = read_metrics(run / "metrics.csv");
      ASSERT_EQ(curve.scores.size(), 2u);
      EXPECT_TRUE(std::isfinite(curve.scores[0]) && std::isfinite(curve.scores[1]));
      ASSERT_EQ(curve.goal_episodes.size(), 2u);
      for (int g : curve.goal_episodes) EXPECT_TRUE(g >= 0 && g <= 2) << g;  // of M = 2 episodes
      EXPECT_TRUE(fs::exists(run / "checkpoint" / "trainer.txt"));
      EXPECT_NE(read(run / "run.txt").find("method = " + std::string(method)), std::string::npos);
      const auto demonstrations = learner::load_demonstrations(run / "demonstrations.bin");
      ASSERT_EQ(demonstrations.trajectories.size(), 5u) << run;
      EXPECT_EQ(demonstrations.trajectories[0].step_count(), 30u);
    }
  }
  // Both methods of a seed learn from the same demonstrations; the other seed from others.
  const auto states = [&](const char* method, const char* seed) {
    return learner::load_demonstrations(out / method / seed / "demonstrations.bin").trajectories[0].states;
  };
  EXPECT_EQ(states("ga-gail", "seed-1"), states("bc", "seed-1"));
  EXPECT_NE(states("ga-gail", "seed-1"), states("ga-gail", "seed-2"));
  const cv::Mat png = cv::imread((out / "curves.png").string());
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols, 1200);
  EXPECT_EQ(png.rows, 640);
  EXPECT_EQ(cv::imread((out / "goal-episodes.png").string()).cols, 1200);
  const auto summary = lines_of(out / "summary.csv");
  ASSERT_EQ(summary.size(), 3u);
  EXPECT_EQ(summary[1].substr(0, 22), "ga-gail,\"GA-GAIL\",2,2,");
  EXPECT_EQ(summary[2].substr(0, 14), "bc,\"BC\",2,2,2,");
}

TEST_F(TinyExperiment, SeedsGiveDifferentRunsAndTheSameSeedTheSameRun) {
  const fs::path out = *dir_ / "out";
  EXPECT_NE(untimed_rows(out / "ga-gail" / "seed-1" / "metrics.csv"),
            untimed_rows(out / "ga-gail" / "seed-2" / "metrics.csv"));
  const fs::path again = scratch("again");
  run_experiment(load_experiment_config(write_config(again, (again / "out").string())), {});
  EXPECT_EQ(untimed_rows(out / "ga-gail" / "seed-2" / "metrics.csv"),
            untimed_rows(again / "out" / "ga-gail" / "seed-2" / "metrics.csv"));
}

TEST_F(TinyExperiment, ResumeFinishesAStoppedExperimentWithoutRedoingFinishedRuns) {
  const fs::path dir = scratch("resumed");
  const auto config = load_experiment_config(write_config(dir, (dir / "out").string()));
  int iterations = 0;
  ExperimentOptions stop_early;
  stop_early.keep_going = [&] { return ++iterations < 3; };  // run 1 finished, run 2 at iteration 1
  const auto first = run_experiment(config, stop_early);
  EXPECT_EQ(first.iterations_run, 3);
  const fs::path finished = dir / "out" / "ga-gail" / "seed-1" / "metrics.csv";
  const std::string finished_before = read(finished);
  EXPECT_EQ(lines_of(dir / "out" / "bc" / "seed-1" / "metrics.csv").size(), 2u);

  ExperimentOptions resume;
  resume.resume = true;
  const auto second = run_experiment(config, resume);
  EXPECT_EQ(second.runs_skipped, 1);
  EXPECT_EQ(second.runs_resumed, 1);
  EXPECT_EQ(second.iterations_run, 5);
  EXPECT_EQ(read(finished), finished_before);  // not run again
  for (const char* method : {"ga-gail", "bc"})
    for (const char* seed : {"seed-1", "seed-2"})
      EXPECT_EQ(untimed_rows(dir / "out" / method / seed / "metrics.csv"),
                untimed_rows(*dir_ / "out" / method / seed / "metrics.csv"))
          << method << ' ' << seed;

  const auto third = run_experiment(config, resume);  // nothing left
  EXPECT_EQ(third.runs_skipped, 4);
  EXPECT_EQ(third.iterations_run, 0);
}

// A run folder written before metrics.csv had goal_episodes and goal_steps: read, resumed,
// its rows kept (the new columns empty in them) and the new rows whole.
TEST_F(TinyExperiment, ResumeCarriesOnAMetricsFileFromBeforeTheGoalColumns) {
  const fs::path dir = scratch("previous_columns");
  const auto config = load_experiment_config(write_config(dir, (dir / "out").string()));
  ExperimentOptions stop_early;
  stop_early.keep_going = [] { return false; };  // ga-gail seed 1 at iteration 1
  run_experiment(config, stop_early);
  const fs::path csv = dir / "out" / "ga-gail" / "seed-1" / "metrics.csv";
  auto rows = lines_of(csv);
  ASSERT_EQ(rows.size(), 2u);
  const auto without_goal_columns = [](const std::string& row) {
    return row.substr(0, row.rfind(',', row.rfind(',') - 1));
  };
  const std::string old_row = without_goal_columns(rows[1]);
  std::ofstream(csv, std::ios::trunc) << previous_metrics_csv_header() << '\n' << old_row << '\n';
  const RunCurve before = read_metrics(csv);
  ASSERT_EQ(before.goal_episodes, std::vector<int>{-1});
  EXPECT_EQ(before.scores.size(), 1u);

  ExperimentOptions resume;
  resume.resume = true;
  EXPECT_EQ(run_experiment(config, resume).iterations_run, 7);
  rows = lines_of(csv);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0], metrics_csv_header());
  EXPECT_EQ(rows[1], old_row + ",,");
  EXPECT_EQ(untimed_rows(csv)[2], untimed_rows(*dir_ / "out" / "ga-gail" / "seed-1" / "metrics.csv")[2]);
  const RunCurve after = read_metrics(csv);
  ASSERT_EQ(after.goal_episodes.size(), 2u);
  EXPECT_EQ(after.goal_episodes[0], -1);
  EXPECT_GE(after.goal_episodes[1], 0);
}

TEST_F(TinyExperiment, RefusesAnOutFolderHoldingRunsWithoutResume) {
  const auto config = load_experiment_config(write_config(*dir_ / "cfg", (*dir_ / "out").string()));
  try {
    run_experiment(config, {});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("already holds a run (fix: add --resume"), std::string::npos) << e.what();
  }
}

TEST_F(TinyExperiment, ResumeRefusesARunMadeWithOtherSettings) {
  const fs::path dir = *dir_ / "changed";
  fs::create_directories(dir);
  const std::string text = read(write_config(dir, (*dir_ / "out").string()));
  const fs::path path = dir / "changed.conf";
  std::ofstream(path) << text << "eta = 0.5\n";
  ExperimentOptions resume;
  resume.resume = true;
  try {
    run_experiment(load_experiment_config(path), resume);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("run.txt was made with other settings"), std::string::npos) << e.what();
  }
}

// Two processes on one out folder, each with a share of the config (--seeds 1 / --seeds 2):
// the second's runs are the straight experiment's, and whichever finishes last draws every
// run. Here the second runs to the end inside the first's first iteration, the way another
// process would.
TEST_F(TinyExperiment, SharesOfOneConfigRunTheirRunsAndTheLastDrawsThemAll) {
  const fs::path dir = scratch("shares");
  const auto config = load_experiment_config(write_config(dir, (dir / "out").string()));
  ExperimentOptions first, second;
  first.seeds = {1};
  second.seeds = {2};
  bool second_ran = false;
  ExperimentReport second_report;
  first.keep_going = [&] {
    if (!second_ran) second_report = run_experiment(config, second);  // without --resume: its runs are new
    second_ran = true;
    return true;
  };
  const auto first_report = run_experiment(config, first);
  EXPECT_EQ(first_report.runs, 2);
  EXPECT_EQ(first_report.iterations_run, 4);
  EXPECT_EQ(second_report.runs, 2);
  EXPECT_EQ(second_report.iterations_run, 4);
  for (const char* method : {"ga-gail", "bc"})
    EXPECT_EQ(untimed_rows(dir / "out" / method / "seed-2" / "metrics.csv"),
              untimed_rows(*dir_ / "out" / method / "seed-2" / "metrics.csv"))
        << method;
  // The first finished last and read the second's runs from the folder: all 2 x 2 runs.
  const auto summary = lines_of(dir / "out" / "summary.csv");
  ASSERT_EQ(summary.size(), 3u);
  EXPECT_EQ(summary[1].substr(0, 22), "ga-gail,\"GA-GAIL\",2,2,");
  EXPECT_EQ(summary[2].substr(0, 14), "bc,\"BC\",2,2,2,");
  for (const auto& entry : fs::directory_iterator(dir / "out"))
    EXPECT_EQ(entry.path().string().find(".partial"), std::string::npos) << entry.path();

  ExperimentOptions bc_only;
  bc_only.resume = true;
  bc_only.methods = {learner::Method::kBehaviouralCloning};
  const auto third = run_experiment(config, bc_only);
  EXPECT_EQ(third.runs, 2);
  EXPECT_EQ(third.runs_skipped, 2);
  EXPECT_EQ(third.iterations_run, 0);
}

TEST_F(TinyExperiment, AShareOutsideTheConfigIsRefusedNamingTheConfigsList) {
  const auto config = load_experiment_config(write_config(*dir_ / "share_cfg", (*dir_ / "share_out").string()));
  ExperimentOptions methods, seeds;
  methods.methods = {learner::Method::kGailEdpn};
  seeds.seeds = {7};
  for (const auto& [options, want] : {std::pair{methods, std::string("method gail-edpn is not among the methods of ")},
                                      std::pair{seeds, std::string("seed 7 is not among the seeds of ")}}) {
    try {
      run_experiment(config, options);
      ADD_FAILURE() << "no error for " << want;
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(want), std::string::npos) << what;
      EXPECT_NE(what.find("fix:"), std::string::npos) << what;
      EXPECT_NE(what.find(want[0] == 'm' ? "(ga-gail, bc;" : "(1, 2;"), std::string::npos) << what;
    }
  }
  EXPECT_FALSE(fs::exists(*dir_ / "share_out"));  // refused before anything was written
}

TEST(Experiment, RemovesFinishedCheckpointsWhenAsked) {
  const fs::path dir = scratch("no_checkpoints");
  const fs::path path = write_config(dir, (dir / "out").string(), "keep_checkpoints = false\n");
  const auto config = load_experiment_config(path);
  EXPECT_FALSE(config.keep_checkpoints);
  run_experiment(config, {});
  EXPECT_EQ(lines_of(dir / "out" / "bc" / "seed-2" / "metrics.csv").size(), 3u);
  EXPECT_FALSE(fs::exists(dir / "out" / "bc" / "seed-2" / "checkpoint"));
  ExperimentOptions resume;
  resume.resume = true;
  EXPECT_EQ(run_experiment(config, resume).runs_skipped, 4);  // finished runs need no checkpoint
}

TEST(ExperimentConfig, ReadsTheExampleConfig) {
  const auto config = load_experiment_config(fs::path(NUNO_SOURCE_DIR) / "deploy/config/experiments/twice-reaching.conf");
  EXPECT_EQ(config.base.task, "twice-reaching");
  EXPECT_EQ(config.methods.size(), 4u);
  EXPECT_EQ(config.seeds.size(), 3u);
  EXPECT_EQ(config.base.settings.steps_per_episode, 300);  // the table's T
  EXPECT_DOUBLE_EQ(config.base.settings.temperature.sigma, 0.04);
}

// Every config the docs tell people to run must load (docs/results.md's commands).
TEST(ExperimentConfig, EveryPublishedConfigLoads) {
  int count = 0;
  for (const char* folder : {"docs/results", "deploy/config/experiments"}) {
    for (const auto& entry : fs::directory_iterator(fs::path(NUNO_SOURCE_DIR) / folder)) {
      if (entry.path().extension() != ".conf") continue;
      EXPECT_NO_THROW(load_experiment_config(entry.path())) << entry.path();
      ++count;
    }
  }
  EXPECT_GE(count, 8);
}

TEST(ExperimentConfig, AppliesLearnerOverridesOverTheTaskTable) {
  const fs::path dir = scratch("overrides");
  const auto config = load_experiment_config(write_config(dir, "runs/x"));
  EXPECT_EQ(config.base.settings.episodes_per_iteration, 2);
  EXPECT_EQ(config.base.settings.steps_per_episode, 8);
  EXPECT_DOUBLE_EQ(config.base.settings.temperature.eta, 0.25);  // the table's, not overridden
  const auto spec = config.run_spec(learner::Method::kBehaviouralCloning, 2);
  EXPECT_EQ(spec.settings.method, learner::Method::kBehaviouralCloning);
  EXPECT_EQ(spec.settings.random_seed, 2u);
  EXPECT_EQ(config.base.demonstrator, Demonstrator::kScripted);  // the tiny config's
}

TEST(ExperimentConfig, ReadsTheRlFromDemonstrationsSettingsAndTheDemonstrator) {
  const fs::path dir = scratch("rlfd");
  fs::create_directories(dir);
  std::ofstream(dir / "rlfd.conf") << "[experiment]\ntask = pick-and-place\nmethods = dqfd, nac, ga-gail-state-action-dd\n"
                                      "seeds = 1\nout = x\n[learner]\ndemonstration_pretraining_updates = 50\n"
                                      "dqfd_margin = 0.5\nnac_temperature = 0.2\n";
  const auto config = load_experiment_config(dir / "rlfd.conf");
  EXPECT_EQ(config.base.demonstrator, Demonstrator::kRl);  // the default: the paper's
  EXPECT_EQ(config.base.settings.demonstration_pretraining_updates, 50);
  EXPECT_DOUBLE_EQ(config.base.settings.dqfd.margin, 0.5);
  EXPECT_DOUBLE_EQ(config.base.settings.nac.temperature, 0.2);
  const std::string dqfd = config.run_spec(learner::Method::kDqfd, 1).describe();
  EXPECT_NE(dqfd.find("dqfd_margin = 0.5\n"), std::string::npos) << dqfd;
  EXPECT_EQ(dqfd.find("nac_temperature"), std::string::npos) << dqfd;
}

TEST(ExperimentConfig, ReadsTheDiscriminatorRegularisersAndWritesThemToRunTxtOnlyWhenSet) {
  const auto [shifted, paper] =
      with_and_without("shift", "[experiment]\ntask = twice-reaching\nmethods = ga-gail\nseeds = 1\nout = x\n",
                       "[learner]\ndiscriminator_input_shift_px = 4\ndiscriminator_gradient_penalty = 10\n");
  EXPECT_EQ(shifted.base.settings.discriminator_input_shift_px, 4);
  EXPECT_EQ(paper.base.settings.discriminator_input_shift_px, 0);  // the paper's: none
  const std::string with = shifted.run_spec(learner::Method::kGaGail, 1).describe();
  EXPECT_NE(with.find("discriminator_input_shift_px = 4\n"), std::string::npos) << with;
  EXPECT_DOUBLE_EQ(shifted.base.settings.discriminator_gradient_penalty, 10);
  EXPECT_NE(with.find("discriminator_gradient_penalty = 10\n"), std::string::npos) << with;
  EXPECT_EQ(with.find("gradient_penalty_on"), std::string::npos) << with;  // both: the default, not written
  const auto [goal_only, both] =
      with_and_without("penalty_on", "[experiment]\ntask = twice-reaching\nmethods = ga-gail\nseeds = 1\nout = x\n",
                       "[learner]\ndiscriminator_gradient_penalty = 1\ndiscriminator_gradient_penalty_on = goal\n");
  EXPECT_EQ(goal_only.base.settings.discriminator_gradient_penalty_on, learner::PenalisedDiscriminators::kGoal);
  EXPECT_EQ(both.base.settings.discriminator_gradient_penalty_on, learner::PenalisedDiscriminators::kBoth);
  const std::string on_goal = goal_only.run_spec(learner::Method::kGaGail, 1).describe();
  EXPECT_NE(on_goal.find("discriminator_gradient_penalty_on = goal\n"), std::string::npos) << on_goal;
  // The run.txt of the paper's settings is as before the keys existed (--resume still matches).
  const std::string without = paper.run_spec(learner::Method::kGaGail, 1).describe();
  EXPECT_EQ(without.find("input_shift"), std::string::npos);
  EXPECT_EQ(without.find("gradient_penalty"), std::string::npos);
}

TEST(ExperimentConfig, ReadsThePerfectDemonstratorsExplorationAndWritesItToRunTxtOnlyWhenSet) {
  const auto [exploring, greedy] = with_and_without(
      "perfect_exploration",
      "[experiment]\ntask = pick-and-place\nmethods = ga-gail\nseeds = 1\nout = x\ndemonstrations = perfect\n",
      "perfect_exploration = 0.1\n");
  EXPECT_DOUBLE_EQ(exploring.base.perfect_exploration, 0.1);
  EXPECT_LT(greedy.base.perfect_exploration, 0);  // absent: the demonstrator's own (greedy)
  const RunSpec run = exploring.run_spec(learner::Method::kGaGail, 1);
  EXPECT_NE(run.describe().find("perfect_exploration = 0.1\n"), std::string::npos) << run.describe();
  EXPECT_EQ(greedy.run_spec(learner::Method::kGaGail, 1).describe().find("perfect_exploration"), std::string::npos);
  EXPECT_EQ(run.demonstrations().trajectories[1].actions,
            rl_demonstrator("pick-and-place").record(true, 5, 30, 1001, 0.1).trajectories[1].actions);
}

TEST(ExperimentConfig, ReadsTheImperfectDemonstratorsLeastSuccessAndWritesItToRunTxtOnlyWhenSet) {
  const auto [surer, paper] = with_and_without(
      "imperfect_min_success", "[experiment]\ntask = pick-and-place\nmethods = ga-gail\nseeds = 1\nout = x\n",
      "imperfect_min_success = 0.7\n");
  EXPECT_DOUBLE_EQ(surer.base.imperfect_min_success, 0.7);
  EXPECT_LT(paper.base.imperfect_min_success, 0);  // absent: the demonstrator's own band (0.2)
  const RunSpec run = surer.run_spec(learner::Method::kGaGail, 1);
  EXPECT_NE(run.describe().find("imperfect_min_success = 0.7\n"), std::string::npos) << run.describe();
  EXPECT_EQ(paper.run_spec(learner::Method::kGaGail, 1).describe().find("imperfect_min_success"), std::string::npos);
  // A later snapshot that reaches the goal more often, trained from the same seed.
  const RlDemonstrator& later = rl_demonstrator("pick-and-place", {}, 0.7);
  const RlDemonstrator& first = rl_demonstrator("pick-and-place");
  EXPECT_GT(later.imperfect_snapshot(), first.imperfect_snapshot());
  EXPECT_GE(later.snapshots()[later.imperfect_snapshot()].success_rate, 0.7);
  EXPECT_EQ(run.demonstrations().trajectories[0].actions, later.record(false, 5, 30, 1001).trajectories[0].actions);
}

TEST(ExperimentConfig, DrawsTheStepCountWhenAskedInTheDemonstrationsAndTheLearnersObservations) {
  const auto [counted, paper] = with_and_without(
      "step_count", "[experiment]\ntask = twice-reaching\nmethods = ga-gail\nseeds = 1\nout = x\n", "draw_step_count = true\n");
  EXPECT_TRUE(counted.base.view.step_count);
  EXPECT_FALSE(paper.base.view.step_count);
  const RunSpec run = counted.run_spec(learner::Method::kGaGail, 1), plain = paper.run_spec(learner::Method::kGaGail, 1);
  EXPECT_NE(run.describe().find("draw_step_count = true\n"), std::string::npos) << run.describe();
  EXPECT_EQ(plain.describe().find("step_count"), std::string::npos);  // older run.txt files still match
  // The same RL demonstrator's moves, recorded in the counted view: the frames differ only in
  // the upper-left corner, where the count is (rows and columns below 14 and 26 px).
  const auto with = run.demonstrations(), without = plain.demonstrations();
  ASSERT_EQ(with.trajectories[0].actions, without.trajectories[0].actions);
  const auto& a = with.trajectories[0].states, &b = without.trajectories[0].states;
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t t = 0; t < a.size(); ++t) {
    int corner = 0, elsewhere = 0;
    for (std::size_t i = 0; i < a[t].size(); ++i) {
      if (a[t][i] == b[t][i]) continue;
      const std::size_t row = i / (3 * 84), col = i / 3 % 84;
      ++(row < 14 && col < 26 ? corner : elsewhere);
    }
    EXPECT_GT(corner, 0) << "step " << t;
    EXPECT_EQ(elsewhere, 0) << "step " << t;
  }
}

TEST(ExperimentConfig, BadLinesNameFileLineAndFix) {
  const std::string head = "[experiment]\ntask = twice-reaching\nmethods = ga-gail\nseeds = 1\nout = x\n";
  const std::string file = (scratch_root() / "config_error" / "bad.conf").string();
  struct Case {
    std::string text, where, says;
  };
  const std::vector<Case> cases = {
      {head + "iteratons = 5\n", ":6:", "key 'iteratons': unknown key (fix:"},
      {head + "iterations = many\n", ":6:", "'many' is not a whole number (fix:"},
      {head + "iterations = 0\n", ":6:", "outside [1,"},
      {"[experiment]\ntask = twice-reaching\nmethods = ga-gail, gial\nseeds = 1\nout = x\n", ":3:",
       "'gial' is not a method (fix: use some of ga-gail, gail-edpn"},
      {"[experiment]\ntask = twice-reaching\nmethods = ga-gail, gial\nseeds = 1\nout = x\n", ":3:",
       "ga-gail-state-action-dd, dqfd, nac, edpn-task-reward)"},  // every method, as learner::method_keys() lists them
      {"[experiment]\ntask = twice-reaching\nmethods = bc\nseeds = 1, x\nout = x\n", ":4:", "'x' is not a whole number"},
      {"[experiment]\ntask = twice-reaching\nmethods = bc\nseeds = 1, 1\nout = x\n", ":4:", "appears twice (fix:"},
      {"[experiment]\ntask = twice-reachin\n", ":2:", "is not one of: twice-reaching, pick-and-place"},
      {"[experiment]\ntask = twice-reaching\nseeds = 1\nout = x\n", ":1:", "has no 'methods' (fix: add e.g."},
      {head + "demonstrations = perfekt\n", ":6:", "is not one of: imperfect, perfect"},
      {head + "demonstrator = human\n", ":6:", "is not one of: rl, scripted"},
      {head + "perfect_exploration = 2\n", ":6:", "outside [0"},
      {head + "perfect_exploration = 0.1\n", ":6:", "perfect demonstrations only (fix: set demonstrations = perfect"},
      {head + "imperfect_min_success = 0.9\n", ":6:", "outside [0, 0.8]"},
      {head + "imperfect_min_success = most\n", ":6:", "(fix: write e.g. imperfect_min_success = 0.2)"},
      {head + "perfect_exploration = some\n", ":6:", "(fix: write e.g. perfect_exploration = 0.02)"},
      {head + "demonstrator = scripted\nimperfect_min_success = 0.3\n", ":7:", "imperfect demonstrations only"},
      {head + "demonstrations = perfect\nimperfect_min_success = 0.5\n", ":7:",
       "imperfect demonstrations only (fix: set demonstrations = imperfect"},
      {"[experiment]\ntask = pick-and-place\nmethods = ga-gail\nseeds = 1\nout = x\ndraw_step_count = true\n", ":6:",
       "key 'draw_step_count': task pick-and-place has no step count to draw (fix: remove the line"},
      {head + "draw_step_count = maybe\n", ":6:", "draw_step_count"},
      {head + "[learner]\nT = 8\nsigma = -1\n", ":8:", "outside [0"},
      {head + "[learner]\nE = 4\nT = 8\n", ":6:", "[learner]: GA-GAIL setting memory_transitions (E) = 4"},
      {head + "[learner]\ndiscriminator_input_shift_px = 30\n", ":7:", "outside [0, 20]"},
      {head + "[learner]\ndiscriminator_gradient_penalty = -1\n", ":7:", "outside [0"},
      {head + "[learner]\ndiscriminator_gradient_penalty_on = d_d\n", ":7:", "discriminator_gradient_penalty_on"},
      {head + "[learner]\ndiscriminator_gradient_penalty_on = goal\n", ":6:",
       "discriminator_gradient_penalty_on = goal without a penalty (fix: set discriminator_gradient_penalty > 0)"},
      {"[experiment]\ntask = twice-reaching\nmethods = gail-edpn\nseeds = 1\nout = x\n[learner]\n"
       "discriminator_gradient_penalty = 1\ndiscriminator_gradient_penalty_on = goal\n",
       ":6:", "GAIL (EDPN) has no D_G to penalise (fix: penalise both, or the other)"},
      {head + "[lerner]\n", ":6:", "unknown section [lerner] (fix: use one of: experiment, learner)"},
  };
  for (const auto& c : cases) {
    const std::string error = config_error(c.text);
    EXPECT_NE(error.find(file + c.where), std::string::npos) << c.text << "\n-> " << error;
    EXPECT_NE(error.find(c.says), std::string::npos) << c.text << "\n-> " << error;
  }
  try {
    load_experiment_config("/nonexistent/experiment.conf");
    FAIL() << "no error";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/experiment.conf: no such experiment config (fix:"),
              std::string::npos)
        << e.what();
  }
}

TEST(LearningCurves, DrawsOneColouredBandPerMethod) {
  std::vector<RunCurve> curves;
  for (unsigned long long seed : {1, 2, 3}) {
    RunCurve c;
    c.method = learner::Method::kGaGail;
    c.seed = seed;
    for (int i = 1; i <= 20; ++i) {
      c.iterations.push_back(i);
      c.scores.push_back(0.06 * i + 0.05 * static_cast<double>(seed));
    }
    curves.push_back(c);
    c.method = learner::Method::kBehaviouralCloning;
    for (auto& s : c.scores) s = 0.3 - 0.02 * static_cast<double>(seed);
    curves.push_back(c);
  }
  const fs::path png = scratch("plot") / "curves.png";
  plot_learning_curves(curves, {learner::Method::kGaGail, learner::Method::kBehaviouralCloning}, "test", png);
  const cv::Mat img = cv::imread(png.string());
  ASSERT_FALSE(img.empty());
  // Pure mean-line colours of both methods are there (BGR: red, blue).
  int red = 0, blue = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const auto p = img.at<cv::Vec3b>(y, x);
      red += p == cv::Vec3b(40, 40, 214);
      blue += p == cv::Vec3b(180, 119, 31);
    }
  EXPECT_GT(red, 100);
  EXPECT_GT(blue, 100);
  for (const auto& entry : fs::directory_iterator(png.parent_path()))
    EXPECT_EQ(entry.path().filename().string().find(".partial"), std::string::npos) << entry.path();
}

TEST(LearningCurves, TheReferenceLinesNamesHideNoCurve) {
  // One flat curve just above the "demonstrations" line, where its name is written, and one
  // far from both names: each is drawn over the plot's whole width.
  const auto flat = [](learner::Method method, double score) {
    RunCurve c;
    c.method = method;
    c.seed = 1;
    for (int i = 1; i <= 30; ++i) {
      c.iterations.push_back(i);
      c.scores.push_back(score);
    }
    return c;
  };
  const fs::path png = scratch("plot_names") / "curves.png";
  plot_learning_curves({flat(learner::Method::kGaGail, 1.03), flat(learner::Method::kBehaviouralCloning, 0.5)},
                       {learner::Method::kGaGail, learner::Method::kBehaviouralCloning}, "test", png);
  const cv::Mat img = cv::imread(png.string());
  ASSERT_FALSE(img.empty());
  const auto columns_with = [&](cv::Vec3b colour) {
    int columns = 0;
    for (int x = 0; x < img.cols; ++x) {
      bool found = false;
      for (int y = 0; y < img.rows && !found; ++y) found = img.at<cv::Vec3b>(y, x) == colour;
      columns += found;
    }
    return columns;
  };
  const int near_name = columns_with(cv::Vec3b(40, 40, 214)), far = columns_with(cv::Vec3b(180, 119, 31));
  EXPECT_GT(far, 300);
  EXPECT_GE(near_name, far - 2);  // the legend's swatch aside, as many columns
}

}  // namespace
}  // namespace nuno::sim::tasks
