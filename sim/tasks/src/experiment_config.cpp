// The experiment config: [experiment] (what to run) and [learner] (overrides of the task's
// table), every key checked with its file and line.

#include <algorithm>
#include <charconv>
#include <sstream>

#include "nuno/common/config.hpp"
#include "nuno/sim/tasks/experiment.hpp"

namespace nuno::sim::tasks {
namespace {

using common::ConfigError;
using common::ConfigSection;

std::string trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  return s.substr(begin, s.find_last_not_of(" \t") - begin + 1);
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) items.push_back(trim(item));
  return items;
}

// Where `key` is set ("FILE:LINE"), or the section's header when it is not.
std::string source_of(const ConfigSection& section, const std::string& key) {
  for (const auto& entry : section.entries())
    if (entry.key == key) return entry.source;
  return section.source();
}

[[noreturn]] void fail(const ConfigSection& section, const std::string& key, const std::string& problem) {
  throw ConfigError(source_of(section, key) + ": [" + section.name() + "] key '" + key + "': " + problem);
}

// `key` in [min, max] when the section sets it, `absent` otherwise: for settings whose
// absence means "the demonstrator's own", so that a bad value's example is a valid one.
double take_optional_double(ConfigSection& section, const std::string& key, double absent, double example, double min,
                            double max) {
  for (const auto& entry : section.entries())
    if (entry.key == key) return section.take_double(key, example, min, max);
  return absent;
}

std::string take_required(ConfigSection& section, const std::string& key, const std::string& example) {
  auto value = section.take(key);
  if (!value || value->empty())
    throw ConfigError(section.source() + ": [" + section.name() + "] has no '" + key + "' (fix: add e.g. " + key + " = " +
                      example + ")");
  return *value;
}

std::vector<learner::Method> parse_methods(ConfigSection& section) {
  const std::string text = take_required(section, "methods", "ga-gail, gail-edpn");
  std::vector<learner::Method> methods;
  for (const auto& item : split_list(text)) {
    learner::Method m{};
    try {
      m = learner::parse_method(item);
    } catch (const std::invalid_argument&) {
      fail(section, "methods", "'" + item + "' is not a method (fix: use some of " + learner::method_keys() + ")");
    }
    if (std::find(methods.begin(), methods.end(), m) != methods.end())
      fail(section, "methods", "'" + item + "' appears twice (fix: list each method once)");
    methods.push_back(m);
  }
  return methods;
}

std::vector<unsigned long long> parse_seeds(ConfigSection& section) {
  const std::string text = take_required(section, "seeds", "1, 2, 3");
  std::vector<unsigned long long> seeds;
  for (const auto& item : split_list(text)) {
    unsigned long long seed = 0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), seed);
    if (item.empty() || ec != std::errc() || ptr != item.data() + item.size())
      fail(section, "seeds", "'" + item + "' is not a whole number >= 0 (fix: write e.g. seeds = 1, 2, 3)");
    if (std::find(seeds.begin(), seeds.end(), seed) != seeds.end())
      fail(section, "seeds", "seed " + item + " appears twice (fix: list each seed once)");
    seeds.push_back(seed);
  }
  return seeds;
}

void read_optimiser(ConfigSection& learner, const std::string& prefix, learner::RmsPropSettings& o) {
  o.learning_rate = learner.take_double(prefix + "_learning_rate", o.learning_rate, 1e-12, 1.0);
  o.momentum = learner.take_double(prefix + "_momentum", o.momentum, 0.0, 0.999999);
  o.decay = learner.take_double(prefix + "_decay", o.decay, 0.0, 0.999999);
  o.epsilon = learner.take_double(prefix + "_epsilon", o.epsilon, 1e-12, 1.0);
  o.gradient_clip_norm = learner.take_double(prefix + "_gradient_clip_norm", o.gradient_clip_norm, 0.0, 1e9);
}

}  // namespace

RunSpec ExperimentConfig::run_spec(learner::Method method, unsigned long long seed) const {
  RunSpec spec = base;
  spec.settings.method = method;
  spec.settings.random_seed = seed;
  return spec;
}

ExperimentConfig load_experiment_config(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw ConfigError(path.string() + ": no such experiment config (fix: pass an existing file, e.g. "
                                      "deploy/config/experiments/twice-reaching.conf)");
  auto file = common::ConfigFile::load(path);
  file.check_sections({"experiment", "learner"});
  ExperimentConfig config;
  config.source = path;

  ConfigSection& ex = file.section("experiment");
  const auto task_names = paper_task_names();
  const std::string task = ex.take_choice("task", "", task_names);
  if (task.empty())
    throw ConfigError(ex.source() + ": [experiment] has no 'task' (fix: add task = twice-reaching or task = pick-and-place)");
  RunSpec& spec = config.base;
  spec.task = task;
  spec.settings = paper_task(task).table_settings;
  config.methods = parse_methods(ex);
  config.seeds = parse_seeds(ex);
  spec.demonstrator = ex.take_choice("demonstrator", "rl", {"rl", "scripted"}) == "rl" ? Demonstrator::kRl
                                                                                     : Demonstrator::kScripted;
  spec.perfect_demonstrations = ex.take_choice("demonstrations", "imperfect", {"imperfect", "perfect"}) == "perfect";
  spec.imperfect_mistakes = ex.take_double("imperfect_mistakes", paper_task(task).imperfect_mistakes, 0.0, 1.0);
  spec.perfect_exploration = take_optional_double(ex, "perfect_exploration", -1, 0.02, 0.0, 1.0);  // absent: greedy
  if (spec.perfect_exploration >= 0 && !(spec.perfect_demonstrations && spec.demonstrator == Demonstrator::kRl))
    fail(ex, "perfect_exploration", "applies to the rl demonstrator's perfect demonstrations only (fix: set "
                                    "demonstrations = perfect and demonstrator = rl, or remove the line)");
  // At most the band's upper end (QLearningSettings::imperfect_max_success).
  const QLearningSettings& band = paper_task(task).demonstrator_settings;
  spec.imperfect_min_success = take_optional_double(ex, "imperfect_min_success", -1, band.imperfect_min_success, 0.0,
                                                    band.imperfect_max_success);  // absent: the band's own
  if (spec.imperfect_min_success >= 0 && !(!spec.perfect_demonstrations && spec.demonstrator == Demonstrator::kRl))
    fail(ex, "imperfect_min_success", "applies to the rl demonstrator's imperfect demonstrations only (fix: set "
                                      "demonstrations = imperfect and demonstrator = rl, or remove the line)");
  spec.view.step_count = ex.take_bool("draw_step_count", false);
  if (spec.view.step_count && !paper_task(task).draws_step_count)
    fail(ex, "draw_step_count", "task " + task + " has no step count to draw (fix: remove the line; only "
                                "twice-reaching draws one)");
  spec.goal_labels = learner::parse_goal_label_selection(
      ex.take_choice("goal_labels", "all-goal-states", {"all-goal-states", "last-frames-of-best", "one-best-goal-state"}));
  config.iterations = static_cast<int>(ex.take_int("iterations", 50, 1, 1000000));
  config.out = take_required(ex, "out", "runs/" + task);
  spec.environments = static_cast<int>(ex.take_int("environments", 0, 0, 10000));
  config.threads = static_cast<int>(ex.take_int("threads", 1, 1, 256));
  config.keep_checkpoints = ex.take_bool("keep_checkpoints", true);
  spec.normalisation_episodes = static_cast<int>(ex.take_int("normalisation_episodes", 20, 1, 100000));
  ex.finish();

  ConfigSection& ls = file.section("learner");
  auto& s = spec.settings;
  s.temperature.eta = ls.take_double("eta", s.temperature.eta, 1e-9, 1e9);
  s.temperature.sigma = ls.take_double("sigma", s.temperature.sigma, 0.0, 1e9);
  s.episodes_per_iteration = static_cast<int>(ls.take_int("M", s.episodes_per_iteration, 1, 1000000));
  s.steps_per_episode = static_cast<int>(ls.take_int("T", s.steps_per_episode, 1, 1000000));
  s.discriminator_epochs = static_cast<int>(ls.take_int("J", s.discriminator_epochs, 1, 100000));
  s.generator_epochs = static_cast<int>(ls.take_int("K", s.generator_epochs, 1, 100000));
  s.minibatch_size = static_cast<int>(ls.take_int("minibatch_size", s.minibatch_size, 1, 65536));
  s.memory_transitions = static_cast<int>(ls.take_int("E", s.memory_transitions, 0, 1 << 24));
  s.discount = ls.take_double("discount", s.discount, 0.0, 0.999999);
  s.dqn_exploration_epsilon = ls.take_double("dqn_exploration_epsilon", s.dqn_exploration_epsilon, 0.0, 1.0);
  s.fixed_goal_random_states =
      static_cast<int>(ls.take_int("fixed_goal_random_states", s.fixed_goal_random_states, 1, 10000000));
  s.fixed_goal_epochs = static_cast<int>(ls.take_int("fixed_goal_epochs", s.fixed_goal_epochs, 1, 100000));
  s.demonstration_pretraining_updates = static_cast<int>(
      ls.take_int("demonstration_pretraining_updates", s.demonstration_pretraining_updates, 0, 100000000));
  s.dqfd.margin = ls.take_double("dqfd_margin", s.dqfd.margin, 0.0, 1e9);
  s.dqfd.supervised_weight = ls.take_double("dqfd_supervised_weight", s.dqfd.supervised_weight, 0.0, 1e9);
  s.dqfd.exploration_epsilon = ls.take_double("dqfd_exploration_epsilon", s.dqfd.exploration_epsilon, 0.0, 1.0);
  s.nac.temperature = ls.take_double("nac_temperature", s.nac.temperature, 1e-9, 1e9);
  read_optimiser(ls, "discriminator", s.discriminator_optimiser);
  s.discriminator_input_shift_px = static_cast<int>(ls.take_int(
      "discriminator_input_shift_px", s.discriminator_input_shift_px, 0, learner::DiscriminatorSettings::kMaxInputShift_px));
  s.discriminator_gradient_penalty =
      ls.take_double("discriminator_gradient_penalty", s.discriminator_gradient_penalty, 0.0,
                     learner::DiscriminatorSettings::kMaxGradientPenalty);
  s.discriminator_gradient_penalty_on = learner::parse_penalised_discriminators(
      ls.take_choice("discriminator_gradient_penalty_on", "both", {"both", "demonstration", "goal"}));
  read_optimiser(ls, "generator", s.generator_optimiser);
  ls.finish();
  for (auto method : config.methods) {
    try {
      config.run_spec(method, 0).settings.validate();
    } catch (const std::invalid_argument& e) {
      throw ConfigError(ls.source() + ": [learner]: " + e.what() + " (fix: change the [learner] values it names)");
    }
  }
  return config;
}

std::filesystem::path run_directory(const ExperimentConfig& config, learner::Method method, unsigned long long seed) {
  return config.out / learner::method_key(method) / ("seed-" + std::to_string(seed));
}

}  // namespace nuno::sim::tasks
