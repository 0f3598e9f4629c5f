// run_experiment(): methods x seeds, each run resumable from its folder.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "nuno/learner/files.hpp"
#include "nuno/learner/runtime.hpp"
#include "nuno/sim/tasks/experiment.hpp"

namespace nuno::sim::tasks {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char text[32];
  if (s >= 3600) std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else if (s >= 60) std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
  else std::snprintf(text, sizeof text, "%lds", s);
  return text;
}

struct Stats {
  double mean = 0, std = 0;
  int count = 0;
};

// Mean and sample standard deviation (0 for one value).
Stats stats_of(const std::vector<double>& v) {
  Stats s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  if (v.size() > 1) {
    double ss = 0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.std = std::sqrt(ss / static_cast<double>(v.size() - 1));
  }
  return s;
}

std::string summary_csv(const ExperimentConfig& config, const std::vector<RunCurve>& curves,
                        const Normalisation& normalisation) {
  std::ostringstream out;
  out.precision(9);
  out << "method,method_name,seeds,runs_finished,iterations,final_score_mean,final_score_std,last_tenth_score_mean,"
         "last_tenth_score_std,final_evaluation_return_mean,random_return,demonstrator_return,"
         "final_goal_episode_share_mean,last_tenth_goal_episode_share_mean\n";
  const double episodes = config.base.settings.episodes_per_iteration;
  for (auto method : config.methods) {
    std::vector<double> final_scores, last_tenth, final_returns, final_goal, last_tenth_goal;
    bool goal_known = true;  // false when a run's window holds rows from before goal_episodes
    int finished = 0, iterations = config.iterations;
    for (const auto& c : curves) {
      if (c.method != method || c.scores.empty()) continue;
      final_scores.push_back(c.scores.back());
      final_returns.push_back(c.evaluation_returns.back());
      const std::size_t tail = std::max<std::size_t>(1, c.scores.size() / 10);
      double sum = 0, goal_sum = 0;
      goal_known = goal_known && c.goal_episodes.size() == c.scores.size();
      for (std::size_t i = c.scores.size() - tail; i < c.scores.size(); ++i) {
        sum += c.scores[i];
        goal_known = goal_known && c.goal_episodes[i] >= 0;
        if (goal_known) goal_sum += c.goal_episodes[i] / episodes;
      }
      last_tenth.push_back(sum / static_cast<double>(tail));
      if (goal_known) {
        final_goal.push_back(c.goal_episodes.back() / episodes);
        last_tenth_goal.push_back(goal_sum / static_cast<double>(tail));
      }
      iterations = std::min(iterations, static_cast<int>(c.scores.size()));
      if (static_cast<int>(c.scores.size()) >= config.iterations) ++finished;
    }
    if (final_scores.empty()) iterations = 0;
    const Stats f = stats_of(final_scores), l = stats_of(last_tenth), r = stats_of(final_returns);
    out << learner::method_key(method) << ",\"" << learner::method_name(method) << "\"," << final_scores.size() << ','
        << finished << ',' << iterations << ',' << f.mean << ',' << f.std << ',' << l.mean << ',' << l.std << ','
        << r.mean << ',' << normalisation.random_return << ',' << normalisation.demonstrator_return << ',';
    if (goal_known && !final_goal.empty())
      out << stats_of(final_goal).mean << ',' << stats_of(last_tenth_goal).mean;
    else
      out << ',';  // unknown: empty
    out << '\n';
  }
  return out.str();
}

struct PlannedRun {
  learner::Method method{};
  unsigned long long seed = 0;
  fs::path dir;
  int done = 0;       // metrics rows at the start
  bool mine = true;   // in this call's share (ExperimentOptions::methods, seeds); else only read
};

template <typename T>
bool contains(const std::vector<T>& v, const T& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

// "a, b, c" from name(item) of each item.
template <typename T, typename Name>
std::string joined(const std::vector<T>& items, Name name) {
  std::string text;
  for (const auto& item : items) text += (text.empty() ? "" : ", ") + std::string(name(item));
  return text;
}

// The share must be part of the config: a method or seed outside it would run where no
// figure of the config looks.
void check_share(const ExperimentConfig& config, const ExperimentOptions& options) {
  for (auto m : options.methods)
    if (!contains(config.methods, m))
      throw std::invalid_argument(std::string("method ") + learner::method_key(m) + " is not among the methods of " +
                                  config.source.string() + " (" + joined(config.methods, learner::method_key) +
                                  "; fix: name one of these, or add it to the config)");
  for (auto seed : options.seeds)
    if (!contains(config.seeds, seed))
      throw std::invalid_argument("seed " + std::to_string(seed) + " is not among the seeds of " +
                                  config.source.string() + " (" +
                                  joined(config.seeds, [](unsigned long long seed) { return std::to_string(seed); }) +
                                  "; fix: name one of these, or add it to the config)");
}

}  // namespace

RunCurve read_metrics(const fs::path& csv) {
  RunCurve curve;
  std::ifstream in(csv);
  if (!in) throw std::runtime_error(csv.string() + ": cannot read");
  std::string line;
  int line_number = 0;
  std::size_t field_count = 0;
  bool goal_columns = false;  // false: a file from before goal_episodes and goal_steps
  while (std::getline(in, line)) {
    ++line_number;
    if (line_number == 1) {
      goal_columns = line == metrics_csv_header();
      if (!goal_columns && line != previous_metrics_csv_header())
        throw std::runtime_error(csv.string() + ":1: not a metrics.csv of this version (fix: move the run folder away)");
      field_count = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
      continue;
    }
    if (line.empty()) continue;
    std::vector<std::string> fields;
    std::stringstream row(line);
    std::string field;
    while (std::getline(row, field, ',')) fields.push_back(field);
    if (!line.empty() && line.back() == ',') fields.emplace_back();  // getline drops a last empty field
    try {
      if (fields.size() != field_count) throw std::invalid_argument("field count");
      const int iteration = std::stoi(fields[0]);
      if (iteration != static_cast<int>(curve.iterations.size()) + 1) throw std::invalid_argument("iteration order");
      curve.iterations.push_back(iteration);
      curve.samples.push_back(std::stoll(fields[1]));
      curve.scores.push_back(std::stod(fields[2]));
      curve.evaluation_returns.push_back(std::stod(fields[3]));
      curve.seconds.push_back(std::stod(fields[15]));
      // Empty in the rows a resumed run kept from before the column (and in every row of such a file).
      curve.goal_episodes.push_back(goal_columns && !fields[19].empty() ? std::stoi(fields[19]) : -1);
    } catch (const std::exception&) {
      // A row cut short by a crash: the run continues from its checkpoint, which rewrites it.
      if (in.peek() == std::char_traits<char>::eof()) break;
      throw std::runtime_error(csv.string() + ":" + std::to_string(line_number) +
                               ": malformed row (fix: move the run folder away and run it again)");
    }
  }
  return curve;
}

ExperimentReport run_experiment(const ExperimentConfig& config, const ExperimentOptions& options) {
  learner::set_compute_threads(config.threads, 1);
  learner::reuse_freed_memory();
  check_share(config, options);
  ExperimentReport report;
  std::vector<PlannedRun> plan;
  for (auto seed : config.seeds) {
    for (auto method : config.methods) {
      const bool mine = (options.methods.empty() || contains(options.methods, method)) &&
                        (options.seeds.empty() || contains(options.seeds, seed));
      plan.push_back({method, seed, run_directory(config, method, seed), 0, mine});
      report.runs += mine ? 1 : 0;
    }
  }

  // Check the whole out folder before running anything (the other processes' runs too: a
  // run of other settings would be drawn beside these).
  std::vector<RunCurve> curves;
  for (auto& run : plan) {
    const fs::path spec_file = run.dir / "run.txt", metrics = run.dir / "metrics.csv";
    const bool exists = fs::exists(spec_file) || fs::exists(metrics);
    if (exists && !options.resume && run.mine)
      throw std::runtime_error(run.dir.string() + " already holds a run (fix: add --resume to continue the experiment, "
                                                  "or set another out in " + config.source.string() + ")");
    if (fs::exists(spec_file)) {
      const std::string want = config.run_spec(run.method, run.seed).describe();
      if (read_file(spec_file) != want)
        throw std::runtime_error(spec_file.string() + " was made with other settings than " + config.source.string() +
                                 " now gives (fix: restore the config, or set another out)");
    }
    RunCurve curve;
    if (fs::exists(metrics)) curve = read_metrics(metrics);
    curve.method = run.method;
    curve.seed = run.seed;
    run.done = static_cast<int>(curve.iterations.size());
    curves.push_back(std::move(curve));
  }

  fs::create_directories(config.out);
  const Normalisation normalisation = normalisation_for(config.base);
  if (options.log) {
    *options.log << "experiment " << config.source.string() << ": " << config.base.task << ", "
                 << (config.base.perfect_demonstrations ? "perfect" : "imperfect") << " demonstrations, "
                 << config.methods.size() << " methods x " << config.seeds.size() << " seeds, " << config.iterations
                 << " iterations, out " << config.out.string() << '\n'
                 << demonstrator_summary(config.base) << '\n'
                 << "T-step returns: random " << normalisation.random_return << " (score 0), demonstrator "
                 << normalisation.demonstrator_return << " (score 1)" << std::endl;
  }
  // Methods that never see the demonstrations (EDPN (task reward)) are only scored against them.
  const bool any_learns_from_demonstrations =
      std::any_of(config.methods.begin(), config.methods.end(), learner::learns_from_demonstrations);
  const std::string demonstrations = config.base.task + ", " + (any_learns_from_demonstrations ? "" : "scored against ") +
                                     (config.base.perfect_demonstrations ? "perfect" : "imperfect") +
                                     " demonstrations: ";
  const std::string over_seeds =
      ", mean +- std over " + std::to_string(config.seeds.size()) + (config.seeds.size() == 1 ? " seed" : " seeds");
  const std::string title = demonstrations + "normalised score" + over_seeds;
  const auto publish = [&] {
    for (std::size_t k = 0; k < plan.size(); ++k) {  // the other processes' runs, as far as they are
      if (plan[k].mine || !fs::exists(plan[k].dir / "metrics.csv")) continue;
      curves[k] = read_metrics(plan[k].dir / "metrics.csv");
      curves[k].method = plan[k].method;
      curves[k].seed = plan[k].seed;
    }
    // Runs from before the goal columns have none to show (the legend counts those that do).
    const bool all_with_goals = std::all_of(curves.begin(), curves.end(), [](const RunCurve& c) {
      return c.scores.empty() || std::any_of(c.goal_episodes.begin(), c.goal_episodes.end(), [](int g) { return g >= 0; });
    });
    const std::string goal_title = demonstrations + "generated episodes reaching a goal state" +
                                   (all_with_goals ? over_seeds : ", mean +- std over runs that log it");
    plot_learning_curves(curves, config.methods, title, config.out / "curves.png");
    plot_goal_episodes(curves, config.methods, config.base.settings.episodes_per_iteration, goal_title,
                       config.out / "goal-episodes.png");
    learner::write_file_whole(config.out / "summary.csv", summary_csv(config, curves, normalisation));
  };
  publish();

  long remaining = 0;
  for (const auto& run : plan)
    if (run.mine) remaining += std::max(0, config.iterations - run.done);
  const auto started = Clock::now();
  int number = 0;  // of this call's runs, for the log and the progress line
  for (std::size_t k = 0; k < plan.size(); ++k) {
    PlannedRun& planned = plan[k];
    RunCurve& curve = curves[k];
    if (!planned.mine) continue;
    ++number;
    if (planned.done >= config.iterations) {
      ++report.runs_skipped;
      continue;
    }
    const RunSpec spec = config.run_spec(planned.method, planned.seed);
    TaskRun run(spec, normalisation);
    fs::create_directories(planned.dir);
    const fs::path checkpoint = planned.dir / "checkpoint";
    if (options.resume && fs::exists(checkpoint / "trainer.txt")) {
      run.load_checkpoint(checkpoint);
      ++report.runs_resumed;
    }
    // The CSV keeps exactly the iterations the checkpoint holds (a crash may have left one more).
    const auto keep = static_cast<std::size_t>(std::min(run.iteration(), planned.done));
    if (static_cast<int>(keep) != run.iteration())
      throw std::runtime_error(checkpoint.string() + " is at iteration " + std::to_string(run.iteration()) + " but " +
                               (planned.dir / "metrics.csv").string() + " has " + std::to_string(planned.done) +
                               " rows (fix: move the run folder away and run it again)");
    remaining += planned.done - static_cast<long>(keep);  // rows dropped are run again
    {
      const fs::path csv = planned.dir / "metrics.csv";
      learner::write_file_whole(csv, metrics_csv_kept(csv, keep));
      curve.iterations.resize(keep);
      curve.samples.resize(keep);
      curve.scores.resize(keep);
      curve.evaluation_returns.resize(keep);
      curve.seconds.resize(keep);
      curve.goal_episodes.resize(keep);
    }
    learner::write_file_whole(planned.dir / "run.txt", spec.describe());
    // What the run learns from, on disk for anyone who wants to look (the run makes them again from its seed).
    learner::save_demonstrations(run.demonstrations(), planned.dir / "demonstrations.bin");
    if (options.log) {
      *options.log << "run " << number << '/' << report.runs << ": " << learner::method_name(planned.method) << ", seed "
                   << planned.seed << " (" << run.demonstrations_reaching_goal() << " of 5 demonstrations reach the goal, "
                   << run.goal_label_count() << " goal labels)"
                   << (run.iteration() > 0 ? ", from iteration " + std::to_string(run.iteration()) : std::string())
                   << std::endl;
    }
    std::ofstream csv(planned.dir / "metrics.csv", std::ios::app);
    if (!csv) throw std::runtime_error("cannot append to " + (planned.dir / "metrics.csv").string());
    while (run.iteration() < config.iterations) {
      const ScoredIteration it = run.run_iteration();
      csv << metrics_csv_row(it) << '\n' << std::flush;
      run.save_checkpoint(checkpoint);
      curve.iterations.push_back(it.log.iteration);
      curve.samples.push_back(it.log.environment_steps);
      curve.scores.push_back(it.normalised_score);
      curve.evaluation_returns.push_back(it.log.mean_evaluation_return);
      curve.seconds.push_back(it.log.seconds);
      curve.goal_episodes.push_back(it.log.goal_episodes);
      publish();
      ++report.iterations_run;
      --remaining;
      if (options.progress) {
        const double elapsed = std::chrono::duration<double>(Clock::now() - started).count();
        const double eta = elapsed / report.iterations_run * static_cast<double>(remaining);
        char text[256];
        std::snprintf(text, sizeof text,
                      "run %d/%d (%s, seed %llu): iteration %d/%d, score %.3f, goal %d/%d episodes, elapsed %s, ETA %s",
                      number, report.runs, learner::method_key(planned.method), planned.seed, it.log.iteration,
                      config.iterations, it.normalised_score, it.log.goal_episodes, it.log.episodes,
                      format_duration(elapsed).c_str(), format_duration(eta).c_str());
        if (options.progress_in_place) *options.progress << "\r\033[K" << text << std::flush;
        else *options.progress << text << std::endl;
      }
      if (options.keep_going && !options.keep_going()) {
        if (!config.keep_checkpoints && run.iteration() >= config.iterations) fs::remove_all(checkpoint);
        if (options.progress && options.progress_in_place) *options.progress << std::endl;
        return report;
      }
    }
    if (!config.keep_checkpoints) fs::remove_all(checkpoint);
    if (options.log) {
      *options.log << "run " << number << '/' << report.runs << " done: " << learner::method_key(planned.method)
                   << ", seed " << planned.seed << ", final score " << curve.scores.back() << std::endl;
    }
  }
  if (options.progress && options.progress_in_place && report.iterations_run > 0) *options.progress << std::endl;
  return report;
}

}  // namespace nuno::sim::tasks
