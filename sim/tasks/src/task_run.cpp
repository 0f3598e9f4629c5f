#include "nuno/sim/tasks/task_run.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "nuno/sim/tasks/pick_and_place.hpp"
#include "nuno/sim/tasks/twice_reaching.hpp"

namespace nuno::sim::tasks {
namespace {

template <typename Task>
int scripted_of(const learner::Environment& env) {
  return dynamic_cast<const Task&>(env).scripted_action();
}

// Whether a trajectory passes through a goal state (the goal labels' source), not only ends on one.
bool reaches_goal(const learner::Trajectory& t) {
  return std::any_of(t.goal.begin(), t.goal.end(), [](std::uint8_t g) { return g != 0; });
}

template <typename Task>
std::uint64_t state_key_of(const learner::Environment& env) {
  return dynamic_cast<const Task&>(env).state_key();
}

std::vector<PaperTask> make_paper_tasks() {
  std::vector<PaperTask> tasks(2);
  PaperTask& reaching = tasks[0];
  reaching.name = "twice-reaching";
  const auto reaching_settings = [](const TaskView& view) {
    TwiceReachingSettings settings;
    settings.draw_step_count = view.step_count;
    return settings;
  };
  reaching.make = [=](const TaskView& view) { return std::make_unique<TwiceReaching>(reaching_settings(view)); };
  reaching.draws_step_count = true;
  reaching.scripted_action = scripted_of<TwiceReaching>;
  reaching.demonstrations = [=](double p, std::uint64_t seed, const TaskView& view) {
    return twice_reaching_demonstrations(p, 5, 30, seed, reaching_settings(view));
  };
  reaching.imperfect_mistakes = 0.35;
  reaching.state_key = state_key_of<TwiceReaching>;
  reaching.table_settings.temperature = {.eta = 0.25, .sigma = 0.04};
  reaching.table_settings.episodes_per_iteration = 10;
  reaching.table_settings.steps_per_episode = 300;

  PaperTask& pick = tasks[1];
  pick.name = "pick-and-place";
  pick.make = [](const TaskView&) { return std::make_unique<PickAndPlace>(); };
  pick.scripted_action = scripted_of<PickAndPlace>;
  pick.demonstrations = [](double p, std::uint64_t seed, const TaskView&) {
    return pick_and_place_demonstrations(p, 5, 30, seed);
  };
  pick.imperfect_mistakes = 0.6;
  pick.state_key = state_key_of<PickAndPlace>;
  // It learns in tens of episodes instead of thousands (from 5 % to 65 % success within
  // 5 episodes): snapshots after every episode.
  pick.demonstrator_settings.episodes = 500;
  pick.demonstrator_settings.snapshot_every = 1;
  pick.table_settings.temperature = {.eta = 0.2, .sigma = 0.05};
  pick.table_settings.episodes_per_iteration = 30;
  pick.table_settings.steps_per_episode = 150;
  return tasks;
}

const std::vector<PaperTask>& paper_tasks() {
  static const std::vector<PaperTask> tasks = make_paper_tasks();
  return tasks;
}

// The demonstrator's mean return over T-step episodes: the scripted policy with its mistakes.
double demonstrator_return(const PaperTask& task, const TaskView& view, double mistake_probability, int episodes,
                           int steps, std::uint64_t seed) {
  auto env = task.factory(view)();
  std::mt19937_64 rng(seed);
  double total = 0.0;
  const auto actions = static_cast<std::uint64_t>(env->action_count());
  for (int e = 0; e < episodes; ++e) {
    env->reset(rng());
    for (int t = 0; t < steps; ++t) {
      const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
      env->step(u < mistake_probability ? static_cast<int>(rng() % actions) : task.scripted_action(*env));
      total += env->evaluation_reward();
    }
  }
  return total / episodes;
}

}  // namespace

std::function<std::unique_ptr<learner::Environment>()> PaperTask::factory(const TaskView& view) const {
  if (view.step_count && !draws_step_count)
    throw std::invalid_argument("task " + name + " has no step count to draw (only twice-reaching draws one)");
  return [make = make, view] { return make(view); };
}

std::vector<std::string> paper_task_names() {
  std::vector<std::string> names;
  for (const auto& t : paper_tasks()) names.push_back(t.name);
  return names;
}

const PaperTask& paper_task(const std::string& name) {
  for (const auto& t : paper_tasks())
    if (t.name == name) return t;
  throw std::invalid_argument("task '" + name + "' is unknown; use twice-reaching or pick-and-place");
}

const RlDemonstrator& rl_demonstrator(const std::string& task, const TaskView& view, double imperfect_min_success) {
  static std::mutex mutex;
  static std::map<std::tuple<std::string, double, TaskView>, std::unique_ptr<RlDemonstrator>> trained;
  const PaperTask& t = paper_task(task);
  QLearningSettings settings = t.demonstrator_settings;
  if (imperfect_min_success >= 0) settings.imperfect_min_success = imperfect_min_success;
  const std::lock_guard lock(mutex);
  // Another band trains again (seconds): only the choice of the imperfect snapshot differs.
  auto& plain = trained[{t.name, settings.imperfect_min_success, TaskView{}}];
  if (!plain) plain = std::make_unique<RlDemonstrator>(t.factory({}), t.state_key, settings, 1);
  if (view == TaskView{}) return *plain;
  // The same tables in another view: the Q-learning never sees an image.
  auto& drawn = trained[{t.name, settings.imperfect_min_success, view}];
  if (!drawn) drawn = std::make_unique<RlDemonstrator>(*plain, t.factory(view));
  return *drawn;
}

const char* demonstrator_name(Demonstrator d) { return d == Demonstrator::kRl ? "rl" : "scripted"; }

learner::Demonstrations RunSpec::demonstrations() const {
  const std::uint64_t seed = 1000 + settings.random_seed;
  if (demonstrator == Demonstrator::kScripted) return paper_task(task).demonstrations(mistakes(), seed, view);
  // The imperfect twice-reaching demonstrator reaches the goal in about 1 of 5 tries, so a
  // third of the sets of 5 hold no goal state and give GA-GAIL no goal label: a run takes
  // the first set (seeds seed, seed + 100, ...) in which at least one reaches the goal, the
  // same set for every method of that seed.
  constexpr int kTries = 20;
  const RlDemonstrator& recorder = rl_demonstrator(task, view, imperfect_min_success);
  for (int k = 0; k < kTries; ++k) {
    auto demos = recorder.record(perfect_demonstrations, 5, 30, seed + 100 * static_cast<std::uint64_t>(k), perfect_exploration);
    if (std::any_of(demos.trajectories.begin(), demos.trajectories.end(), reaches_goal)) return demos;
  }
  throw std::runtime_error("none of " + std::to_string(kTries) + " sets of 5 demonstrations of " + task +
                           " reaches a goal state (fix: " +
                           (perfect_demonstrations ? "a lower perfect_exploration" : "a higher imperfect_min_success") + ")");
}

std::string demonstrator_summary(const RunSpec& spec) {
  std::ostringstream out;
  if (spec.demonstrator == Demonstrator::kScripted) {
    out << "scripted demonstrator with a random-action rate of " << spec.mistakes();
    return out.str();
  }
  const RlDemonstrator& d = rl_demonstrator(spec.task, spec.view, spec.imperfect_min_success);
  const auto& imperfect = d.snapshots()[d.imperfect_snapshot()];
  const auto& s = d.settings();
  out << "RL demonstrator (Q-learning on the evaluation reward): imperfect = the table after " << imperfect.episodes
      << " of " << s.episodes << " episodes (reaches the goal within " << s.test_steps << " steps in "
      << static_cast<int>(imperfect.success_rate * 100 + 0.5) << " % of tries), perfect = after " << s.episodes << " ("
      << static_cast<int>(d.perfect_success_rate() * 100 + 0.5) << " %)";
  if (spec.perfect_demonstrations && spec.perfect_exploration >= 0)
    out << ", recording perfect demonstrations at epsilon " << spec.perfect_exploration;
  return out.str();
}

double RunSpec::mistakes() const {
  if (perfect_demonstrations) return 0.0;
  return imperfect_mistakes >= 0 ? imperfect_mistakes : paper_task(task).imperfect_mistakes;
}

std::string RunSpec::describe() const {
  const auto& s = settings;
  std::ostringstream out;
  out.precision(12);
  const auto optimiser = [&](const char* name, const learner::RmsPropSettings& o) {
    out << name << "_learning_rate = " << o.learning_rate << '\n'
        << name << "_decay = " << o.decay << '\n'
        << name << "_momentum = " << o.momentum << '\n'
        << name << "_epsilon = " << o.epsilon << '\n'
        << name << "_gradient_clip_norm = " << o.gradient_clip_norm << '\n';
  };
  out << "task = " << task << '\n'
      << "method = " << learner::method_key(s.method) << '\n'
      << "seed = " << s.random_seed << '\n'
      << "demonstrator = " << demonstrator_name(demonstrator) << '\n'
      << "demonstrations = " << (perfect_demonstrations ? "perfect" : "imperfect") << '\n';
  if (demonstrator == Demonstrator::kScripted) out << "demonstrator_mistakes = " << mistakes() << '\n';
  // Only when set, so that the run.txt of runs from before the key still matches on --resume.
  if (demonstrator == Demonstrator::kRl && perfect_demonstrations && perfect_exploration >= 0)
    out << "perfect_exploration = " << perfect_exploration << '\n';
  if (demonstrator == Demonstrator::kRl && !perfect_demonstrations && imperfect_min_success >= 0)
    out << "imperfect_min_success = " << imperfect_min_success << '\n';
  // Only when set, so that the run.txt of runs from before the key still matches on --resume.
  if (view.step_count) out << "draw_step_count = true\n";
  out << "goal_labels = " << learner::goal_label_selection_name(goal_labels) << '\n'
      << "environments = " << environments << '\n'
      << "normalisation_episodes = " << normalisation_episodes << '\n'
      << "eta = " << s.temperature.eta << '\n'
      << "sigma = " << s.temperature.sigma << '\n'
      << "M = " << s.episodes_per_iteration << '\n'
      << "T = " << s.steps_per_episode << '\n'
      << "J = " << s.discriminator_epochs << '\n'
      << "K = " << s.generator_epochs << '\n'
      << "minibatch_size = " << s.minibatch_size << '\n'
      << "memory_transitions = " << s.memory_transitions << '\n'
      << "discount = " << s.discount << '\n'
      << "dqn_exploration_epsilon = " << s.dqn_exploration_epsilon << '\n'
      << "fixed_goal_random_states = " << s.fixed_goal_random_states << '\n'
      << "fixed_goal_epochs = " << s.fixed_goal_epochs << '\n';
  optimiser("discriminator", s.discriminator_optimiser);
  // Only when set, so that the run.txt of runs from before the key still matches on --resume.
  if (s.discriminator_input_shift_px > 0) out << "discriminator_input_shift_px = " << s.discriminator_input_shift_px << '\n';
  if (s.discriminator_gradient_penalty > 0)
    out << "discriminator_gradient_penalty = " << s.discriminator_gradient_penalty << '\n';
  if (s.discriminator_gradient_penalty_on != learner::PenalisedDiscriminators::kBoth)
    out << "discriminator_gradient_penalty_on = " << learner::penalised_discriminators_name(s.discriminator_gradient_penalty_on)
        << '\n';
  optimiser("generator", s.generator_optimiser);
  if (learner::pretrains_on_demonstrations(s.method)) out << "demonstration_pretraining_updates = " << s.demonstration_pretraining_updates << '\n';
  if (s.method == learner::Method::kDqfd) {
    out << "dqfd_margin = " << s.dqfd.margin << '\n'
        << "dqfd_supervised_weight = " << s.dqfd.supervised_weight << '\n'
        << "dqfd_exploration_epsilon = " << s.dqfd.exploration_epsilon << '\n';
  }
  if (s.method == learner::Method::kNac) out << "nac_temperature = " << s.nac.temperature << '\n';
  return out.str();
}

double Normalisation::score(double evaluation_return) const {
  return (evaluation_return - random_return) / (demonstrator_return - random_return);
}

Normalisation normalisation_for(const RunSpec& spec) {
  const PaperTask& task = paper_task(spec.task);
  const int steps = spec.settings.steps_per_episode;
  const int episodes = std::max(1, spec.normalisation_episodes);
  auto env = task.factory(spec.view)();
  Normalisation n;
  n.random_return = learner::random_policy_return(*env, episodes, steps, 7);
  n.demonstrator_return = spec.demonstrator == Demonstrator::kRl
                              ? rl_demonstrator(spec.task, spec.view, spec.imperfect_min_success)
                                    .mean_return(spec.perfect_demonstrations, episodes, steps, 7, spec.perfect_exploration)
                              : demonstrator_return(task, spec.view, spec.mistakes(), episodes, steps, 7);
  if (!(n.demonstrator_return != n.random_return)) {
    throw std::invalid_argument("the demonstrator's return equals the random policy's (" +
                                std::to_string(n.random_return) +
                                "): the normalised score is undefined (fix: use better demonstrations or a longer T)");
  }
  return n;
}

TaskRun::TaskRun(const RunSpec& spec, const Normalisation& normalisation) : spec_(spec), normalisation_(normalisation) {
  const PaperTask& task = paper_task(spec_.task);
  spec_.settings.validate();
  demonstrations_ = spec_.demonstrations();
  const auto& demos = demonstrations_;
  demonstrations_reaching_goal_ =
      static_cast<int>(std::count_if(demos.trajectories.begin(), demos.trajectories.end(), reaches_goal));
  std::vector<learner::Observation> goals;
  if (learner::uses_goal_discriminator(spec_.settings.method)) goals = learner::select_goal_labels(demos, spec_.goal_labels);
  goal_label_count_ = goals.size();
  std::vector<learner::Environment*> envs;
  const int count = spec_.environments > 0 ? spec_.environments : spec_.settings.episodes_per_iteration;
  const auto make = task.factory(spec_.view);
  for (int i = 0; i < count; ++i) {
    instances_.push_back(make());
    envs.push_back(instances_.back().get());
  }
  trainer_ = std::make_unique<learner::GaGailTrainer>(envs, demos, std::move(goals), spec_.settings);
}

TaskRun::~TaskRun() = default;

int TaskRun::iteration() const { return trainer_->iteration(); }

ScoredIteration TaskRun::run_iteration() {
  ScoredIteration result;
  result.log = trainer_->run_iteration();
  result.normalised_score = normalisation_.score(result.log.mean_evaluation_return);
  return result;
}

void TaskRun::save_checkpoint(const std::filesystem::path& directory) const { trainer_->save_checkpoint(directory); }
void TaskRun::load_checkpoint(const std::filesystem::path& directory) { trainer_->load_checkpoint(directory); }

std::string metrics_csv_header() {
  return "iteration,samples,normalised_score,evaluation_return,demonstration_accuracy,"
         "demonstration_generated_accuracy,goal_accuracy,goal_generated_accuracy,demonstration_loss,goal_loss,"
         "mean_reward,generator_loss,mean_teaching_signal,mean_episode_length,policy_entropy,seconds,"
         "generation_seconds,discriminator_seconds,generator_seconds,goal_episodes,goal_steps";
}

std::string previous_metrics_csv_header() {
  const std::string header = metrics_csv_header();
  return header.substr(0, header.rfind(",goal_episodes"));
}

std::string metrics_csv_kept(const std::filesystem::path& csv, std::size_t rows) {
  std::ifstream in(csv);  // absent: no rows yet
  std::string kept = metrics_csv_header() + "\n", line;
  if (!std::getline(in, line)) return kept;
  const bool previous = line == previous_metrics_csv_header();  // its rows get the new columns empty
  if (!previous && line != metrics_csv_header())
    throw std::runtime_error(csv.string() + ":1: not a metrics.csv of this version (fix: move it and its run's checkpoint away)");
  for (std::size_t i = 0; i < rows && std::getline(in, line); ++i) kept += line + (previous ? ",,\n" : "\n");
  return kept;
}

std::string metrics_csv_row(const ScoredIteration& it) {
  const auto& l = it.log;
  std::ostringstream out;
  out.precision(9);
  out << l.iteration << ',' << l.environment_steps << ',' << it.normalised_score << ',' << l.mean_evaluation_return
      << ',' << l.demonstration_accuracy << ',' << l.demonstration_generated_accuracy << ',' << l.goal_accuracy << ','
      << l.goal_generated_accuracy << ',' << l.demonstration_loss << ',' << l.goal_loss << ',' << l.mean_reward << ','
      << l.generator_loss << ',' << l.mean_teaching_signal << ',' << l.mean_episode_length << ','
      << l.mean_policy_entropy << ',' << l.seconds << ',' << l.generation_seconds << ',' << l.discriminator_seconds
      << ',' << l.generator_seconds << ',' << l.goal_episodes << ',' << l.goal_steps;
  return out.str();
}

}  // namespace nuno::sim::tasks
