// nuno train and nuno eval as a user runs them, against the simulated robot's services on a
// private domain: a dataset from nuno teach, a goal label, two GA-GAIL iterations of 2
// episodes x 2 pick-and-drops through the topics (followed on rt/nuno/learner/status), a
// checkpoint, the learning curve, a resumed third iteration, and the policy's trials; and the
// folding task the same way.

#include <algorithm>
#include <csignal>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "simulated_robot.hpp"
#include "simulated_robot_suite.hpp"

namespace nuno {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr const char* kNuno = NUNO_BIN_DIR "/nuno";
constexpr const char* kLearner = NUNO_BIN_DIR "/nuno-learner";

std::vector<std::string> lines_of(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

class TrainTest : public testing::SimulatedRobotSuite<13> {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nuno_train_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  static testing::RunResult nuno(const std::vector<std::string>& args) {
    return testing::run(kNuno, args, robot_->environment(), 600s);
  }
  fs::path dir_;
};

TEST_F(TrainTest, TrainsThroughTheTopicsCheckpointsAndResumes) {
  const std::string demos = (dir_ / "demos").string(), run = (dir_ / "run").string();
  auto r = nuno({"teach", "--dataset", demos, "--scripted", "--seed", "5", "--episodes", "2", "--max-steps", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  r = nuno({"dataset", "label", demos, "--episode", "0", "--frame", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

  const std::vector<std::string> train{"train", "--demos", demos, "--method", "ga-gail", "--episodes", "2", "--steps",
                                       "2", "--threads", "1", "--out", run};
  auto args = train;
  args.insert(args.end(), {"--iterations", "2"});
  testing::ChildProcess status(kNuno, {"topic", "echo", "rt/nuno/learner/status", "--no-arr", "--wait", "120"},
                               robot_->environment());
  r = nuno(args);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  EXPECT_NE(r.err.find("iteration 2/2:"), std::string::npos) << r.err;
  auto rows = lines_of(fs::path(run) / "metrics.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_NE(rows[0].find("success_rate"), std::string::npos);
  EXPECT_TRUE(fs::exists(fs::path(run) / "checkpoint" / "trainer.txt"));
  EXPECT_GT(fs::file_size(fs::path(run) / "curve.png"), 1000u);
  status.stop();
  const std::string seen = status.stdout_text();
  EXPECT_NE(seen.find("method: GA-GAIL"), std::string::npos) << seen.substr(0, 2000);
  EXPECT_NE(seen.find("state: collecting"), std::string::npos) << seen.substr(0, 2000);
  EXPECT_NE(seen.find("state: done"), std::string::npos) << seen.substr(seen.size() > 2000 ? seen.size() - 2000 : 0);
  EXPECT_NE(seen.find("samples_planned: 8"), std::string::npos);
  // The states as they came, repeats folded: collecting, then updating, once per iteration
  // (a "latest" topic may fold away a short state, never reorder them), and done last.
  std::vector<std::string> states;
  for (std::size_t at = seen.find("state: "); at != std::string::npos; at = seen.find("state: ", at + 1)) {
    const std::size_t from = at + 7, to = seen.find('\n', from);
    const std::string state = seen.substr(from, to == std::string::npos ? std::string::npos : to - from);
    if (states.empty() || states.back() != state) states.push_back(state);
  }
  std::string sequence;
  for (const auto& state : states) sequence += state + " ";
  ASSERT_FALSE(states.empty()) << seen.substr(0, 2000);
  EXPECT_EQ(states.back(), "done") << sequence;
  EXPECT_EQ(std::count(states.begin(), states.end(), "updating"), 2) << sequence;
  EXPECT_EQ(std::count(states.begin(), states.end(), "done"), 1) << sequence;
  for (std::size_t i = 0; i + 1 < states.size(); ++i) {
    const std::string& now = states[i];
    const std::string& next = states[i + 1];
    EXPECT_TRUE((now == "starting" && next == "collecting") || (now == "collecting" && next == "updating") ||
                (now == "updating" && (next == "collecting" || next == "done")))
        << now << " -> " << next << " in " << sequence;
  }

  args = train;
  args.insert(args.end(), {"--iterations", "3", "--resume"});
  r = nuno(args);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  EXPECT_NE(r.err.find("resumed"), std::string::npos) << r.err;
  rows = lines_of(fs::path(run) / "metrics.csv");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[3].rfind("3,", 0), 0u) << rows[3];

  // The same folder without --resume, and a dataset that is not there.
  r = nuno(args = train);
  EXPECT_EQ(r.exit_code, 2);  // a setting to fix
  EXPECT_NE(r.err.find("is not empty; continue it with --resume"), std::string::npos) << r.err;
  // (--domain after the command is nuno-learner's, as in `nuno train --domain D ...`.)
  r = nuno({"train", "--domain", std::to_string(robot_->domain()), "--demos", (dir_ / "missing").string(), "--out",
            (dir_ / "other").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("does not exist; record one with nuno teach"), std::string::npos) << r.err;

  // Ctrl-C twice in the middle of an iteration: it stops after the running pick-and-drop,
  // saving nothing of that iteration; the folder can be resumed.
  const std::string stopped = (dir_ / "stopped").string();
  testing::ChildProcess slow(kNuno,
                             {"train", "--demos", demos, "--method", "gail-edpn", "--episodes", "4", "--steps", "30",
                              "--iterations", "1", "--threads", "1", "--out", stopped},
                             robot_->environment());
  bool collecting = false;
  for (int i = 0; i < 600 && !collecting && slow.running(); ++i) {
    std::this_thread::sleep_for(100ms);
    collecting = slow.stderr_text().find("status on") != std::string::npos;
  }
  ASSERT_TRUE(collecting) << slow.stderr_text();
  std::this_thread::sleep_for(2s);
  ::kill(slow.pid(), SIGINT);
  // The second once the first was seen (signals arriving together count once).
  bool announced = false;
  for (int i = 0; i < 600 && !announced && slow.running(); ++i) {
    std::this_thread::sleep_for(100ms);
    announced = slow.stderr_text().find("Ctrl-C again") != std::string::npos;
  }
  ASSERT_TRUE(announced) << slow.stderr_text();
  ::kill(slow.pid(), SIGINT);
  const auto code = slow.wait(60s);
  ASSERT_TRUE(code.has_value()) << "still running after two Ctrl-C: " << slow.stderr_text();
  EXPECT_EQ(*code, 130) << slow.stderr_text();
  EXPECT_NE(slow.stderr_text().find("which is lost"), std::string::npos) << slow.stderr_text();
  EXPECT_EQ(lines_of(fs::path(stopped) / "metrics.csv").size(), 1u);  // the header only
  EXPECT_TRUE(fs::exists(fs::path(stopped) / "run.txt"));

  // The policy tried from the paper's reset and from a flat green-up cloth, 2 steps each.
  r = nuno({"eval", run, "--init", "random,flat-green", "--trials", "1", "--steps", "2", "--threads", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  EXPECT_NE(r.out.find("flat-green"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("after 3 iterations"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(fs::path(run) / "eval" / "random-trial-1.png"));
  EXPECT_TRUE(fs::exists(fs::path(run) / "eval" / "flat-green-trial-1.png"));
  EXPECT_EQ(lines_of(fs::path(run) / "eval" / "trials.csv").size(), 3u);
  r = nuno({"eval", (dir_ / "demos").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("run.txt cannot be read (fix: give the --out folder of a nuno train run)"), std::string::npos)
      << r.err;
}

// --scenes 2: a second simulated robot on the next domain, an episode on each at once; and
// --test-trials: a trial from flat green-up after the iteration, in test.csv and metrics.csv.
TEST_F(TrainTest, TrainsOnTwoScenesAtOnceAndTestsFromFlatGreenUp) {
  testing::SimulatedRobot second(14, "train-second-scene");
  ASSERT_EQ(second.domain(), robot_->domain() + 1);
  const std::string demos = (dir_ / "demos").string(), run = (dir_ / "run").string();
  auto r = nuno({"teach", "--dataset", demos, "--scripted", "--seed", "5", "--episodes", "1", "--max-steps", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  r = nuno({"dataset", "label", demos, "--episode", "0", "--frame", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // With the discriminators' input shifts and a gradient penalty on D_G (not the paper's): run.txt keeps
  // them, a resume without is refused.
  r = nuno({"train", "--demos", demos, "--episodes", "2", "--steps", "2", "--threads", "1", "--iterations", "1",
            "--scenes", "2", "--test-trials", "1", "--discriminator-input-shift", "4",
            "--discriminator-gradient-penalty", "2.5", "--discriminator-gradient-penalty-on", "goal", "--out", run});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs() << second.logs();
  const auto settings = lines_of(fs::path(run) / "run.txt");
  EXPECT_NE(std::find(settings.begin(), settings.end(), "discriminator_input_shift_px = 4"), settings.end());
  EXPECT_NE(std::find(settings.begin(), settings.end(), "discriminator_gradient_penalty = 2.5"), settings.end());
  EXPECT_NE(std::find(settings.begin(), settings.end(), "discriminator_gradient_penalty_on = goal"), settings.end());
  const auto unshifted = nuno({"train", "--demos", demos, "--episodes", "2", "--steps", "2", "--iterations", "2",
                               "--resume", "--out", run});
  EXPECT_EQ(unshifted.exit_code, 2);
  EXPECT_NE(unshifted.err.find("--seed, --discriminator-input-shift, --discriminator-gradient-penalty and "
                               "--discriminator-gradient-penalty-on"),
            std::string::npos)
      << unshifted.err;
  EXPECT_NE(r.err.find("2 scenes at once, domains " + std::to_string(robot_->domain())), std::string::npos) << r.err;
  const auto rows = lines_of(fs::path(run) / "metrics.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].rfind("1,", 0), 0u) << rows[1];
  EXPECT_NE(rows[0].find(",test_success_rate,test_mean_final_red_share_of_cloth"), std::string::npos) << rows[0];
  EXPECT_EQ(rows[1].find("nan"), std::string::npos) << "the test columns are empty: " << rows[1];
  const auto tests = lines_of(fs::path(run) / "test.csv");
  ASSERT_EQ(tests.size(), 2u);
  EXPECT_EQ(tests[1].rfind("1,1,", 0), 0u) << tests[1];  // iteration 1, trial 1
  EXPECT_NE(r.err.find("test trial 1/1 from flat green-up"), std::string::npos) << r.err;
  // The paper's figure from the test trials; a run without them is refused with the fix.
  const std::string png = (dir_ / "tests.png").string();
  auto plot = testing::run(kLearner, {"plot", run, "--test-only", "--out", png});
  EXPECT_EQ(plot.exit_code, 0) << plot.err;
  EXPECT_GT(fs::exists(png) ? fs::file_size(png) : 0, 1000u);
  const fs::path untested = dir_ / "untested";
  fs::create_directories(untested);
  std::ofstream(untested / "run.txt") << "task = handkerchief\ndemos = " << demos << "\nmethod = ga-gail\nM = 2\nT = 2\nseed = 1\n";
  std::ofstream(untested / "metrics.csv") << "iteration,success_rate,mean_final_red_share_of_cloth\n1,0.5,0.6\n";
  plot = testing::run(kLearner, {"plot", run, untested.string(), "--test-only", "--out", png});
  EXPECT_NE(plot.exit_code, 0);
  EXPECT_NE(plot.err.find(untested.string() + " has no test trials (fix: train it with --test-trials"), std::string::npos)
      << plot.err;
  // The second robot did its episode: its reset and at least one pick-and-drop.
  const std::string served = second.logs();
  std::size_t requests = 0;
  for (auto at = served.find("] request "); at != std::string::npos; at = served.find("] request ", at + 1)) ++requests;
  EXPECT_GE(requests, 2u) << served;
  std::string why;
  EXPECT_TRUE(second.stop(why)) << why;
}

// The folding task as a user runs it: shirt demonstrations from nuno teach's scripted
// demonstrator, a GA-GAIL iteration with the paper's folding settings through the topics, a
// test trial from the shirt laid out straight, nuno eval's table from both initial states,
// and nuno explain naming a fold line; and the refusals of a dataset or a method the task
// cannot use. Last in this file: it leaves a shirt on the table.
TEST_F(TrainTest, TeachesTrainsTestsAndEvaluatesTheShirt) {
  const std::string demos = (dir_ / "demos").string(), run = (dir_ / "run").string();
  // Without mistakes the demonstrator folds left-side, right-side, bottom-half.
  auto r = nuno({"teach", "--task", "shirt", "--dataset", demos, "--scripted", "--error-rate", "0", "--seed", "4",
                 "--episodes", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  EXPECT_NE(r.out.find("folds left-side, right-side, bottom-half"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("step 0: fold left-side"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("step 2: fold bottom-half"), std::string::npos) << r.out;
  r = nuno({"dataset", "info", demos});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("shirt"), std::string::npos) << r.out;
  // The operator's goal label (the simulation's "folded" is not guaranteed on the fast clock).
  r = nuno({"dataset", "label", demos, "--episode", "0", "--frame", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

  r = nuno({"train", "--task", "shirt", "--demos", demos, "--episodes", "2", "--iterations", "1", "--test-trials", "1",
            "--threads", "1", "--out", run});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  EXPECT_NE(r.err.find("on the shirt task: M 2 x T 3, 1 iterations"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("test trial 1/1 from laid out straight: goal silhouette IoU"), std::string::npos) << r.err;
  const auto metrics = lines_of(fs::path(run) / "metrics.csv");
  ASSERT_EQ(metrics.size(), 2u);
  EXPECT_NE(metrics[0].find(",mean_final_goal_silhouette_iou,"), std::string::npos) << metrics[0];
  EXPECT_EQ(lines_of(fs::path(run) / "test.csv").size(), 2u);
  const auto run_txt = lines_of(fs::path(run) / "run.txt");
  EXPECT_NE(std::find(run_txt.begin(), run_txt.end(), "task = shirt"), run_txt.end());
  EXPECT_NE(std::find(run_txt.begin(), run_txt.end(), "T = 3"), run_txt.end());
  EXPECT_GT(fs::file_size(fs::path(run) / "curve.png"), 1000u);

  r = nuno({"eval", run, "--init", "straight,turned", "--trials", "1", "--threads", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << robot_->logs();
  EXPECT_NE(r.out.find("on the shirt task after 1 iterations"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("turned"), std::string::npos) << r.out;
  const auto trials = lines_of(fs::path(run) / "eval" / "trials.csv");
  ASSERT_EQ(trials.size(), 3u);
  EXPECT_NE(trials[0].find("final_goal_silhouette_iou"), std::string::npos) << trials[0];
  EXPECT_TRUE(fs::exists(fs::path(run) / "eval" / "straight-trial-1.png"));
  r = nuno({"eval", run, "--init", "flat-green"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("not an initial state of the shirt task (fix: one of straight,turned)"), std::string::npos)
      << r.err;

  r = nuno({"explain", run, "--image", (fs::path(demos) / "episodes" / "episode-000000" / "frame-000.png").string(),
            "--threads", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("(fold line "), std::string::npos) << r.out;

  // A shirt dataset is no shorts one, and folding has no task reward for DQfD.
  r = nuno({"train", "--task", "shorts", "--demos", demos, "--out", (dir_ / "shorts").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("holds shirt demonstrations, not shorts ones (fix: --task shirt"), std::string::npos) << r.err;
  r = nuno({"train", "--task", "shirt", "--method", "dqfd", "--demos", demos, "--out", (dir_ / "dqfd").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("method dqfd does not run on the shirt task"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace nuno
