// nuno-learner eval: a trained run's policy on its task, the paper's success table and an
// image strip per trial. Success: handkerchief, the red share of the cloth above 0.8 at the
// end of the trial, measured from the image by nuno-perception, as on the real robot;
// shirt and shorts, the simulation's "folded" (ClothState) at the end.
//
// Initial states (lay_out_init): handkerchief random = the paper's reset (three random
// pick-and-drops by the robot); flat-green, flat-red and crumpled, and the garments'
// straight and turned, are laid out by the simulation (`nuno sim reset`, run as a child
// process: only the simulation has rt/<robot>/sim/control).

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "learner_app.hpp"
#include "nuno/learner/generators.hpp"
#include "nuno/learner/runtime.hpp"
#include "nuno/perception/fold_lines.hpp"

namespace nuno::learner_app {
namespace {

namespace fs = std::filesystem;

// "a, b,c" -> {"a", "b", "c"}.
std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    item.erase(0, item.find_first_not_of(' '));
    item.erase(item.find_last_not_of(' ') + 1);
    out.push_back(item);
  }
  return out;
}

// --init's states, each one of the task's; the task's first when empty.
std::vector<std::string> split_inits(const std::string& text, const std::string& task) {
  const std::vector<std::string> known = split(task_parameters(task).eval_inits);
  if (text.empty()) return {known.front()};
  const std::vector<std::string> out = split(text);
  for (const std::string& item : out)
    if (std::find(known.begin(), known.end(), item) == known.end())
      throw std::invalid_argument("--init " + item + ": not an initial state of the " + task + " task (fix: one of " +
                                  task_parameters(task).eval_inits + ")");
  return out;
}

// The trial's frames in rows of 8, each 160 x 120 with its step and measure.
void write_strip(const std::vector<cv::Mat>& frames_rgb, const std::vector<double>& measure, const fs::path& png) {
  constexpr int kW = 160, kH = 120, kPerRow = 8;
  const int n = static_cast<int>(frames_rgb.size());
  const int rows = (n + kPerRow - 1) / kPerRow;
  cv::Mat strip(rows * kH, std::min(n, kPerRow) * kW, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int i = 0; i < n; ++i) {
    cv::Mat bgr, small;
    cv::cvtColor(frames_rgb[static_cast<std::size_t>(i)], bgr, cv::COLOR_RGB2BGR);
    cv::resize(bgr, small, {kW, kH}, 0, 0, cv::INTER_AREA);
    char label[32];
    std::snprintf(label, sizeof label, "%d: %.2f", i, measure[static_cast<std::size_t>(i)]);
    cv::rectangle(small, {0, 0}, {kW, 16}, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::putText(small, label, {3, 12}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    small.copyTo(strip(cv::Rect((i % kPerRow) * kW, (i / kPerRow) * kH, kW, kH)));
  }
  if (!cv::imwrite(png.string(), strip)) throw std::runtime_error("cannot write " + png.string());
}

// "left-side right-side bottom-half" for a folding task, "17 3 42" (pick x 6 + drop) for the handkerchief.
std::string actions_text(const std::vector<int>& actions, const TaskParameters& task) {
  std::string text;
  for (int a : actions)
    text += (text.empty() ? "" : " ") +
            (task.folding ? std::string(perception::kFoldLineNames[static_cast<std::size_t>(a)]) : std::to_string(a));
  return text;
}

struct InitResult {
  int trials = 0, successes = 0, reached = 0, aborted = 0;
  double final_measure_sum = 0;
};

}  // namespace

int eval_command(const fs::path& run, const EvalOptions& o, const Connection& connection,
                 common::ShutdownSignal& shutdown) {
  const RunSpec spec = RunSpec::read(run);
  const TaskParameters& task = task_parameters(spec.task);
  const auto inits = split_inits(o.inits, spec.task);
  const int steps = o.steps > 0 ? o.steps : spec.steps;
  const fs::path checkpoint = run_checkpoint(run);
  const fs::path out = o.out.empty() ? run / "eval" : fs::path(o.out);
  fs::create_directories(out);
  learner::set_compute_threads(connection.threads, 1);
  learner::reuse_freed_memory();

  common::DdsNode node("nuno-learner", connection.domain);
  const RobotAt where{.domain = connection.domain, .robot = connection.robot};
  // The handkerchief's random initial state is its own reset; every other one is laid out first.
  const auto random_robot = make_task_robot(spec.task, node, where, /*laid_out=*/false, &shutdown);
  const auto laid_out_robot = make_task_robot(spec.task, node, where, /*laid_out=*/true, &shutdown);
  const auto trainer = make_trainer(spec, {&random_robot->environment()});
  trainer->load_checkpoint(checkpoint);
  const learner::Generator& policy = trainer->generator();
  std::fprintf(stderr, "%s policy of %s after %d iterations: %d trial(s) of %d steps from %s\n",
               learner::method_name(learner::parse_method(spec.method)), run.c_str(), trainer->iteration(), o.trials,
               steps, o.inits.c_str());

  std::mt19937_64 rng(o.seed);
  std::vector<InitResult> results(inits.size());
  std::ofstream csv(out / "trials.csv");
  csv << "init,trial,seed,steps,aborted,final_" << task.measure_column << ",success,goal_reached_at_step,actions\n";
  for (std::size_t k = 0; k < inits.size(); ++k) {
    const std::string& init = inits[k];
    for (int trial = 1; trial <= o.trials; ++trial) {
      if (shutdown.received()) return 130;
      const unsigned long long seed = o.seed * 1000 + static_cast<unsigned long long>(k * 100 + trial);
      TaskRobot& robot = init == "random" ? *random_robot : *laid_out_robot;
      try {
        lay_out_init(spec.task, init, seed, where);
      } catch (const std::exception& e) {
        throw std::runtime_error(std::string(e.what()) + (task.folding ? "" : "; on a real robot use --init random"));
      }
      const Trial t = run_trial(robot, seed, policy, steps, rng);
      if (t.aborted())
        std::fprintf(stderr, "  %s trial %d: step %d aborted: %s\n", init.c_str(), trial, t.steps, t.abort_reason.c_str());
      const double final_measure = t.measure.back();
      InitResult& result = results[k];
      ++result.trials;
      result.successes += t.success;
      result.reached += t.goal_reached_at_step >= 0;
      result.aborted += t.aborted();
      result.final_measure_sum += final_measure;
      const fs::path strip = out / (init + "-trial-" + std::to_string(trial) + ".png");
      write_strip(t.frames_rgb, t.measure, strip);
      csv << init << ',' << trial << ',' << seed << ',' << t.steps << ',' << t.aborted() << ',' << final_measure << ','
          << t.success << ',' << t.goal_reached_at_step << ',' << actions_text(t.actions, task) << "\n" << std::flush;
      std::fprintf(stderr, "  %s trial %d/%d: %s %.2f -> %.2f after %d steps (%s): %s%s (%s)\n", init.c_str(), trial,
                   o.trials, task.measure, t.measure.front(), final_measure, t.steps,
                   actions_text(t.actions, task).c_str(),
                   t.success ? "success" : (t.aborted() ? "aborted" : "failure"),
                   t.goal_reached_at_step >= 0 ? (", goal first reached at step " + std::to_string(t.goal_reached_at_step)).c_str() : "",
                   strip.c_str());
    }
  }
  std::printf("\n%s on the %s task after %d iterations (%s), %d steps per trial; success: %s;\n"
              "reached: a goal state at some step (the policy has no stop action)\n\n",
              learner::method_name(learner::parse_method(spec.method)), spec.task.c_str(), trainer->iteration(),
              run.c_str(), steps, task.success);
  const std::string mean_title = task.folding ? "final IoU mean" : "final red mean";
  std::printf("%-12s %8s %6s %8s %14s %8s\n", "initial", "success", "rate", "reached", mean_title.c_str(), "aborted");
  for (std::size_t k = 0; k < inits.size(); ++k) {
    const InitResult& r = results[k];
    char count[16], reached[16];
    std::snprintf(count, sizeof count, "%d/%d", r.successes, r.trials);
    std::snprintf(reached, sizeof reached, "%d/%d", r.reached, r.trials);
    std::printf("%-12s %8s %5.0f%% %8s %14.2f %8d\n", inits[k].c_str(), count, 100.0 * r.successes / r.trials, reached,
                r.final_measure_sum / r.trials, r.aborted);
  }
  std::printf("\nimage strips and trials.csv in %s\n", out.c_str());
  return 0;
}


}  // namespace nuno::learner_app
