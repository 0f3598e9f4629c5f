#pragma once
// `nuno experiment run CONFIG`: methods x seeds of one task (task_run.hpp), each run in its
// own folder with a per-iteration metrics.csv and a checkpoint, the normalised learning
// curves (mean +- std over seeds, one colour per method) in curves.png after every
// iteration, a summary.csv, and a progress line with an ETA. docs/learner.md, "Running the
// paper's comparisons", lists the config keys and the outputs.
//
//   [experiment]
//   task = twice-reaching
//   methods = ga-gail, gail-edpn, ga-gail-dqn, bc
//   seeds = 1, 2, 3
//   demonstrations = imperfect
//   iterations = 50
//   out = runs/twice-reaching
//   [learner]            # optional overrides of the task's table
//   M = 10

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "nuno/sim/tasks/task_run.hpp"

namespace nuno::sim::tasks {

/// A parsed experiment config.
struct ExperimentConfig {
  std::filesystem::path source;            // the config file
  std::vector<learner::Method> methods;    // in the config's order
  std::vector<unsigned long long> seeds;   // in the config's order
  int iterations = 50;                     // I of every run
  std::filesystem::path out;               // relative paths are relative to the current directory
  int threads = 1;                         // torch threads (OpenBLAS stays at 1)
  /// Keep a finished run's checkpoint (about 60 MB) so that a larger `iterations` can
  /// extend it; false removes it when the run finishes (its metrics.csv stays).
  bool keep_checkpoints = true;
  /// Everything but method and seed, which each run sets.
  RunSpec base;

  /// The spec of one run.
  RunSpec run_spec(learner::Method method, unsigned long long seed) const;
};

/// Reads an experiment config. Throws common::ConfigError ("FILE:LINE: ... (fix: ...)")
/// for a missing file, an unknown section or key, a bad value, or settings the trainer
/// refuses.
ExperimentConfig load_experiment_config(const std::filesystem::path& path);

/// Where a run's files go: out/<method key>/seed-<seed>/ (metrics.csv, run.txt, checkpoint/).
std::filesystem::path run_directory(const ExperimentConfig& config, learner::Method method, unsigned long long seed);

/// One run's learning curve as read back from its metrics.csv.
struct RunCurve {
  learner::Method method{};
  unsigned long long seed = 0;
  std::vector<int> iterations;
  std::vector<double> scores;  // normalised
  std::vector<double> evaluation_returns;
  std::vector<long long> samples;
  std::vector<double> seconds;
  std::vector<int> goal_episodes;  // -1: a row written before the column was added
};

/// Reads a metrics.csv (header metrics_csv_header() or previous_metrics_csv_header()); throws
/// std::runtime_error naming the file and line of a malformed row.
RunCurve read_metrics(const std::filesystem::path& csv);

/// What run_experiment() reports.
struct ExperimentReport {
  int runs = 0;             // methods x seeds (of ExperimentOptions' share, if it names one)
  int runs_skipped = 0;     // finished before (--resume)
  int runs_resumed = 0;     // continued from a checkpoint
  int iterations_run = 0;   // in this call
};

/// Options of one call.
struct ExperimentOptions {
  bool resume = false;      // skip finished runs, continue partial ones; without it an out folder holding runs is refused
  std::ostream* progress = nullptr;  // the progress line (stderr in the program); nullptr: none
  bool progress_in_place = false;    // rewrite one line with '\r' (a terminal) instead of a line per iteration
  std::ostream* log = nullptr;       // a line per run and the normalisation (stdout in the program)
  /// Called after every iteration; return false to stop (the run stays resumable).
  std::function<bool()> keep_going;
  /// Run only these of the config's methods and seeds (empty: all of them), e.g. one process
  /// per core on one out folder. curves.png and summary.csv still cover every run of the
  /// config: the other runs are read from the folder as their processes write them, so the
  /// process that finishes last draws them all.
  std::vector<learner::Method> methods;
  std::vector<unsigned long long> seeds;
};

/// Runs every method x seed of `config` (or the options' share of them). Throws
/// std::runtime_error for an out folder that cannot be used (holds runs without --resume,
/// holds a run of other settings) and std::invalid_argument for a share outside the config.
ExperimentReport run_experiment(const ExperimentConfig& config, const ExperimentOptions& options);

/// Draws the normalised learning curves of `curves` (mean +- std over each method's seeds
/// per iteration, one colour per method, the 0 and 1 lines, a legend) into a PNG, replacing
/// `png` whole. `title` goes above the plot.
void plot_learning_curves(const std::vector<RunCurve>& curves, const std::vector<learner::Method>& methods,
                          const std::string& title, const std::filesystem::path& png);

/// Draws, the same way, the share of each iteration's generated episodes that pass through a
/// goal state (RunCurve::goal_episodes over `episodes_per_iteration`, M), 0 to 1; rows from
/// before the goal columns are left out.
void plot_goal_episodes(const std::vector<RunCurve>& curves, const std::vector<learner::Method>& methods,
                        int episodes_per_iteration, const std::string& title, const std::filesystem::path& png);

}  // namespace nuno::sim::tasks
