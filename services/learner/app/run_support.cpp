// RunSpec, the trainer a run is built with, the status board and the run plots.

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "learner_app.hpp"
#include "nuno/common/config.hpp"
#include "nuno/common/topics.hpp"
#include "nuno/learner/curve_plot.hpp"
#include "nuno/learner/dataset.hpp"

namespace nuno::learner_app {

namespace fs = std::filesystem;

std::string RunSpec::describe() const {
  std::ostringstream out;
  out << "task = " << task << "\ndemos = " << fs::absolute(demos).string() << "\nmethod = " << method
      << "\nM = " << episodes << "\nT = " << steps << "\nseed = " << seed << "\n";
  if (discriminator_input_shift_px > 0) out << "discriminator_input_shift_px = " << discriminator_input_shift_px << "\n";
  if (discriminator_gradient_penalty > 0)
    out << "discriminator_gradient_penalty = " << common::config_number(discriminator_gradient_penalty) << "\n";
  if (discriminator_gradient_penalty_on != "both")
    out << "discriminator_gradient_penalty_on = " << discriminator_gradient_penalty_on << "\n";
  return out.str();
}

RunSpec RunSpec::read(const fs::path& run) {
  const fs::path file = run / "run.txt";
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + " cannot be read (fix: give the --out folder of a nuno train run)");
  std::map<std::string, std::string> values;
  for (std::string line; std::getline(in, line);) {
    const auto eq = line.find(" = ");
    if (eq != std::string::npos) values[line.substr(0, eq)] = line.substr(eq + 3);
  }
  const auto get = [&](const std::string& key) {
    const auto it = values.find(key);
    if (it == values.end()) throw std::runtime_error(file.string() + " has no '" + key + " = ' line (fix: it was not written by nuno train)");
    return it->second;
  };
  RunSpec spec;
  try {
    spec.task = get("task");
    spec.demos = get("demos");
    spec.method = get("method");
    spec.episodes = std::stoi(get("M"));
    spec.steps = std::stoi(get("T"));
    spec.seed = std::stoull(get("seed"));
    if (const auto shift = values.find("discriminator_input_shift_px"); shift != values.end())
      spec.discriminator_input_shift_px = std::stoi(shift->second);
    if (const auto penalty = values.find("discriminator_gradient_penalty"); penalty != values.end())
      spec.discriminator_gradient_penalty = std::stod(penalty->second);
    if (const auto on = values.find("discriminator_gradient_penalty_on"); on != values.end())
      spec.discriminator_gradient_penalty_on = on->second;
  } catch (const std::invalid_argument&) {
    throw std::runtime_error(file.string() + " holds a value that is not a number (fix: it was not written by nuno train)");
  }
  return spec;
}

fs::path run_checkpoint(const fs::path& run) {
  const fs::path checkpoint = run / "checkpoint";
  if (!fs::exists(checkpoint / "trainer.txt"))
    throw std::runtime_error(run.string() + " has no checkpoint yet (fix: let nuno train finish at least one iteration)");
  return checkpoint;
}

namespace {

// "a, b,c" -> {"a", "b", "c"}: the items of a comma-separated list, spaces around them dropped.
std::vector<std::string> comma_list(const std::string& text) {
  std::vector<std::string> items;
  for (std::string rest = text; !rest.empty();) {
    const auto comma = rest.find(',');
    std::string item = rest.substr(0, comma);
    rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
    item.erase(0, item.find_first_not_of(' '));
    item.erase(item.find_last_not_of(' ') + 1);
    items.push_back(item);
  }
  return items;
}

}  // namespace

TrainOptions read_train_config(const fs::path& file, RunSpec& spec, Connection& connection) {
  auto config = common::ConfigFile::load(file);
  config.check_sections({"train"});
  auto& train = config.section("train");
  const fs::path base = fs::absolute(file).parent_path();
  const auto path_of = [&](const std::string& key, const std::string& what) {
    const auto value = train.take(key);
    if (!value || value->empty())
      throw common::ConfigError(file.string() + ": [train] needs " + key + " = (" + what + ")");
    const fs::path p(*value);
    return (p.is_absolute() ? p : base / p).lexically_normal();
  };
  spec.task = train.take_choice("task", spec.task, comma_list(kTaskNames));
  const TaskParameters& task = task_parameters(spec.task);
  spec.demos = path_of("demos", "the dataset recorded with nuno teach").string();
  spec.method = train.take_choice("method", spec.method, comma_list(learner::method_keys()));
  spec.episodes = static_cast<int>(train.take_int("episodes", spec.episodes, 1, 1000));
  spec.steps = static_cast<int>(train.take_int("steps", task.steps, 1, 1000));
  spec.seed = static_cast<unsigned long long>(train.take_int("seed", static_cast<std::int64_t>(spec.seed), 0, INT64_MAX));
  spec.discriminator_input_shift_px = static_cast<int>(train.take_int(
      "discriminator_input_shift_px", spec.discriminator_input_shift_px, 0, learner::DiscriminatorSettings::kMaxInputShift_px));
  spec.discriminator_gradient_penalty =
      train.take_double("discriminator_gradient_penalty", spec.discriminator_gradient_penalty, 0.0,
                        learner::DiscriminatorSettings::kMaxGradientPenalty);
  spec.discriminator_gradient_penalty_on = train.take_choice(
      "discriminator_gradient_penalty_on", spec.discriminator_gradient_penalty_on, {"both", "demonstration", "goal"});
  TrainOptions options;
  options.service = true;
  options.out = path_of("out", "the run folder; a restart continues the run in it");
  options.iterations = static_cast<int>(train.take_int("iterations", task.iterations, 1, 100000));
  options.test_trials = static_cast<int>(train.take_int("test_trials", options.test_trials, 0, 100));
  connection.scenes = static_cast<int>(train.take_int("scenes", connection.scenes, 1, 16));
  if (const auto robots = train.take("robots")) connection.robots = comma_list(*robots);
  connection.threads = static_cast<int>(train.take_int("threads", connection.threads, 1, 64));
  train.finish();
  return options;
}

std::unique_ptr<learner::GaGailTrainer> make_trainer(const RunSpec& spec, std::vector<learner::Environment*> envs) {
  const TaskParameters& task = task_parameters(spec.task);
  const learner::DatasetInfo info = learner::read_dataset_info(spec.demos);
  if (info.task != spec.task)
    throw std::runtime_error(spec.demos + " holds " + info.task + " demonstrations, not " + spec.task +
                             " ones (fix: --task " + info.task + ", or record " + spec.task +
                             " demonstrations with nuno teach --task " + spec.task + ")");
  const auto method = learner::parse_method(spec.method);
  // The folding task has no reward on the robot (its "folded" is the simulation's truth, for
  // evaluation only), and a fixed D_G(s) pre-trains on thousands of random folds.
  if (task.folding && (learner::uses_task_reward(method) || method == learner::Method::kGaGailFixedDg))
    throw std::runtime_error(std::string("method ") + learner::method_key(method) + " does not run on the " + spec.task +
                             " task: " +
                             (learner::uses_task_reward(method) ? "it learns from a task reward, which folding has not"
                                                                : "its D_G(s) pre-trains on 4,500 states of random folds, "
                                                                  "1,500 episodes on the robot") +
                             " (fix: ga-gail, gail-edpn, bc or another discriminator method)");
  learner::Demonstrations demos = learner::dataset_demonstrations(spec.demos);
  std::vector<learner::Observation> goals;
  if (learner::uses_goal_discriminator(method)) {
    goals = learner::dataset_goal_labels(spec.demos);
    if (goals.empty())
      throw std::runtime_error(spec.demos + " has no goal labels; mark them with nuno dataset label (by hand or --method)");
  }
  learner::GaGailSettings settings;
  settings.method = method;
  settings.episodes_per_iteration = spec.episodes;
  settings.steps_per_episode = spec.steps;
  settings.temperature = {.eta = task.eta, .sigma = task.sigma};
  settings.discriminator_epochs = task.discriminator_epochs;
  settings.generator_epochs = task.generator_epochs;
  settings.random_seed = spec.seed;
  settings.discriminator_input_shift_px = spec.discriminator_input_shift_px;
  settings.discriminator_gradient_penalty = spec.discriminator_gradient_penalty;
  settings.discriminator_gradient_penalty_on = learner::parse_penalised_discriminators(spec.discriminator_gradient_penalty_on);
  settings.validate();
  return std::make_unique<learner::GaGailTrainer>(std::move(envs), std::move(demos), std::move(goals), settings);
}

double demonstration_success_rate(const fs::path& demos) {
  const learner::DatasetInfo info = learner::read_dataset_info(demos);
  int episodes = 0, successes = 0;
  for (int index : learner::dataset_episode_indices(demos)) {
    const learner::DatasetEpisode e = learner::read_dataset_episode(demos, index, false);
    ++episodes;
    if (e.frames.empty()) continue;
    successes += info.fold_lines() ? e.frames.back().goal_label
                                   : e.frames.back().red_share_of_cloth > info.goal_red_share_of_cloth;
  }
  return episodes ? static_cast<double>(successes) / episodes : 0.0;
}

// ---- the status board ----------------------------------------------------------------------

StatusBoard::StatusBoard(common::DdsNode& node, nuno_msgs::msg::LearnerStatus initial)
    : writer_(node, common::topics::learner_status(), common::topics::kLatest),
      status_(std::move(initial)),
      terminal_(isatty(STDERR_FILENO) == 1) {}

namespace {

std::string minutes(double s) {
  char text[32];
  if (s < 0) return "?";
  if (s < 60) std::snprintf(text, sizeof text, "%.0f s", s);
  else std::snprintf(text, sizeof text, "%.0f min", s / 60);
  return text;
}

}  // namespace

void StatusBoard::publish(std::int64_t samples_this_process) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  status_.elapsed_s(elapsed);
  const auto planned = static_cast<std::int64_t>(status_.samples_planned());
  const auto done = static_cast<std::int64_t>(status_.samples());
  if (samples_this_process > 0) status_.remaining_s(elapsed / samples_this_process * std::max<std::int64_t>(0, planned - done));
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  status_.header().stamp().sec(static_cast<std::int32_t>(std::chrono::duration_cast<std::chrono::seconds>(now).count()));
  status_.header().stamp().nanosec(static_cast<std::uint32_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(now).count() % 1000000000));
  writer_.write(status_);
  if (!terminal_) return;
  constexpr int kBar = 30;
  const int filled = planned > 0 ? static_cast<int>(kBar * std::min<std::int64_t>(done, planned) / planned) : 0;
  std::fprintf(stderr, "\r[%s%s] %lld/%lld samples  iteration %u/%u  episode %u/%u  %s, %s left  ",
               std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(kBar - filled), '.').c_str(), static_cast<long long>(done),
               static_cast<long long>(planned), std::min(status_.iteration() + 1, status_.iterations()),
               status_.iterations(), status_.episode(), status_.episodes_per_iteration(), minutes(elapsed).c_str(),
               minutes(status_.remaining_s()).c_str());
  std::fflush(stderr);
  line_open_ = true;
}

void StatusBoard::break_line() {
  if (line_open_) std::fputc('\n', stderr);
  line_open_ = false;
}

// ---- plots ---------------------------------------------------------------------------------

namespace {

struct RunMetrics {
  std::vector<double> samples, success, red_share, reached;
  std::vector<double> test_success;  // NaN for an iteration without test trials; empty: no such column
  bool has_test() const {
    return std::any_of(test_success.begin(), test_success.end(), [](double v) { return std::isfinite(v); });
  }
};

RunMetrics read_run_metrics(const fs::path& run, int samples_per_iteration, const TaskParameters& task) {
  const fs::path csv = run / "metrics.csv";
  std::ifstream in(csv);
  std::string header;
  if (!in || !std::getline(in, header)) throw std::runtime_error(csv.string() + " cannot be read (fix: is it a nuno train run?)");
  std::vector<std::string> names;
  {
    std::stringstream h(header);
    for (std::string name; std::getline(h, name, ',');) names.push_back(name);
  }
  const auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return i;
    throw std::runtime_error(csv.string() + " has no column " + name + " (fix: it was written by another version)");
  };
  const std::size_t it = column("iteration"), success = column("success_rate"),
                    red = column(std::string("mean_final_") + task.measure_column);
  // Runs before the column was added have no goal_reached_rate.
  const auto reached = std::find(names.begin(), names.end(), "goal_reached_rate");
  const auto test = std::find(names.begin(), names.end(), "test_success_rate");  // ... and none of the test columns
  RunMetrics m;
  int line_number = 1;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    std::vector<std::string> cells;
    std::stringstream l(line);
    for (std::string cell; std::getline(l, cell, ',');) cells.push_back(cell);
    if (cells.size() != names.size())
      throw std::runtime_error(csv.string() + ":" + std::to_string(line_number) + ": " + std::to_string(cells.size()) +
                               " cells, the header has " + std::to_string(names.size()));
    try {
      m.samples.push_back(std::stod(cells[it]) * samples_per_iteration);
      m.success.push_back(std::stod(cells[success]));
      m.red_share.push_back(std::stod(cells[red]));
      if (reached != names.end())
        m.reached.push_back(std::stod(cells[static_cast<std::size_t>(reached - names.begin())]));
      if (test != names.end()) m.test_success.push_back(std::stod(cells[static_cast<std::size_t>(test - names.begin())]));
    } catch (const std::logic_error&) {  // stod's invalid_argument and out_of_range
      throw std::runtime_error(csv.string() + ":" + std::to_string(line_number) + ": a cell is not a number");
    }
  }
  return m;
}

}  // namespace

void plot_runs(const std::vector<fs::path>& runs, const fs::path& png, bool test_only) {
  if (runs.empty()) throw std::invalid_argument("plot_runs: no runs");
  std::vector<learner::CurveSeries> series;
  std::map<std::string, std::size_t> series_of_method, test_series_of_method;
  RunMetrics last;
  std::string first_demos, first_task;  // the reference line's dataset, and the runs' task
  const TaskParameters* task = nullptr;  // first_task's, looked up once
  for (const auto& run : runs) {
    const RunSpec spec = RunSpec::read(run);
    if (!task) first_demos = spec.demos, first_task = spec.task, task = &task_parameters(spec.task);
    if (spec.task != first_task)
      throw std::runtime_error(run.string() + " is a " + spec.task + " run, " + runs.front().string() + " a " +
                               first_task + " one (fix: plot the runs of one task together)");
    const std::string method = learner::method_name(learner::parse_method(spec.method));
    last = read_run_metrics(run, spec.episodes * spec.steps, *task);
    if (test_only && !last.has_test()) {
      throw std::runtime_error(run.string() + " has no test trials (fix: train it with --test-trials 3, or plot "
                                              "without --test-only)");
    }
    if (!test_only && !series_of_method.count(method)) {
      series_of_method[method] = series.size();
      series.push_back({.label = method + " success rate", .runs = {}});
    }
    if (!test_only) {
      auto& points = series[series_of_method[method]].runs.emplace_back();
      for (std::size_t i = 0; i < last.samples.size(); ++i) points.emplace_back(last.samples[i], last.success[i]);
    }
    if (last.has_test()) {  // the paper's curves: test trials from the task's test_init after every iteration
      if (!test_series_of_method.count(method)) {
        test_series_of_method[method] = series.size();
        series.push_back({.label = test_only ? method : method + " test from " + task->test_init_text,
                          .runs = {}});
      }
      auto& tests = series[test_series_of_method[method]].runs.emplace_back();
      for (std::size_t i = 0; i < last.samples.size(); ++i) tests.emplace_back(last.samples[i], last.test_success[i]);
    }
  }
  if (runs.size() == 1 && !test_only) {
    series.push_back({.label = std::string("final ") + task->measure, .runs = {{}}});
    auto& points = series.back().runs[0];
    for (std::size_t i = 0; i < last.samples.size(); ++i) points.emplace_back(last.samples[i], last.red_share[i]);
    if (!last.reached.empty()) {
      series.push_back({.label = "goal reached at some step", .runs = {{}}});
      auto& reached = series.back().runs[0];
      for (std::size_t i = 0; i < last.samples.size(); ++i) reached.emplace_back(last.samples[i], last.reached[i]);
    }
  }
  const double demo = demonstration_success_rate(first_demos);
  char demo_label[64];
  std::snprintf(demo_label, sizeof demo_label, "demonstrations' own success %.0f %%", 100 * demo);
  learner::plot_curves(series,
                       {.title = first_task + ": success (" + task->success + ")" +
                                 (test_only ? std::string(", test trials from ") + task->test_init_text : ""),
                        .x_label = "samples",
                        .y_label = test_only ? "test success rate" : "success rate",
                        .reference_lines = {{demo_label, demo}},
                        .y_min = 0,
                        .y_max = 1},
                       png);
}

}  // namespace nuno::learner_app
