#include "nuno/learner/ga_gail.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <span>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "nuno/learner/files.hpp"
#include "nuno/learner/number_text.hpp"

namespace nuno::learner {
namespace {

constexpr const char* kCheckpointFormat = "nuno-ga-gail-checkpoint";
constexpr int kCheckpointVersion = 2;  // 2: the networks and memory in the subfolder trainer.txt names

constexpr Method kMethods[] = {Method::kGaGail,          Method::kGailEdpn,           Method::kGaGailDqn,
                               Method::kGailDqn,         Method::kBehaviouralCloning, Method::kGaGailWithoutDd,
                               Method::kGaGailFixedDg,   Method::kGaGailStateActionDd, Method::kDqfd,
                               Method::kNac,             Method::kEdpnTaskReward};

// Index in [0, n) from the generator, the same on every standard library (n > 0).
std::size_t below(std::mt19937_64& rng, std::size_t n) { return static_cast<std::size_t>(rng() % n); }

// Fisher-Yates with below(): std::shuffle's sequence differs between standard libraries.
template <typename T>
void shuffle(std::vector<T>& v, std::mt19937_64& rng) {
  for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[below(rng, i)]);
}

void check_positive(const char* field, int value) {
  if (value < 1) {
    throw std::invalid_argument(std::string("GA-GAIL setting ") + field + " = " + std::to_string(value) + ": must be >= 1");
  }
}

// Running mean of a discriminator or generator figure over an iteration's minibatches.
struct Mean {
  double sum = 0;
  int count = 0;
  void add(double v) {
    sum += v;
    ++count;
  }
  double get() const { return count ? sum / count : 0.0; }
};

}  // namespace

const char* method_name(Method m) {
  switch (m) {
    case Method::kGaGail: return "GA-GAIL";
    case Method::kGailEdpn: return "GAIL (EDPN)";
    case Method::kGaGailDqn: return "GA-GAIL (DQN)";
    case Method::kGailDqn: return "GAIL (DQN)";
    case Method::kBehaviouralCloning: return "BC";
    case Method::kGaGailWithoutDd: return "GA-GAIL w/o D_D(s)";
    case Method::kGaGailFixedDg: return "GA-GAIL w/ D_D(s) and fixed D_G(s)";
    case Method::kGaGailStateActionDd: return "GA-GAIL w/ D_D(s,a) and D_G(s)";
    case Method::kDqfd: return "DQfD";
    case Method::kNac: return "NAC";
    case Method::kEdpnTaskReward: return "EDPN (task reward)";
  }
  return "?";
}

const char* method_key(Method m) {
  switch (m) {
    case Method::kGaGail: return "ga-gail";
    case Method::kGailEdpn: return "gail-edpn";
    case Method::kGaGailDqn: return "ga-gail-dqn";
    case Method::kGailDqn: return "gail-dqn";
    case Method::kBehaviouralCloning: return "bc";
    case Method::kGaGailWithoutDd: return "ga-gail-without-dd";
    case Method::kGaGailFixedDg: return "ga-gail-fixed-dg";
    case Method::kGaGailStateActionDd: return "ga-gail-state-action-dd";
    case Method::kDqfd: return "dqfd";
    case Method::kNac: return "nac";
    case Method::kEdpnTaskReward: return "edpn-task-reward";
  }
  return "?";
}

std::string method_keys() {
  std::string keys;
  for (Method m : kMethods) keys += std::string(keys.empty() ? "" : ", ") + method_key(m);
  return keys;
}

Method parse_method(const std::string& text) {
  for (Method m : kMethods) {
    if (text == method_key(m) || text == method_name(m)) return m;
  }
  throw std::invalid_argument("method '" + text + "' is unknown; use one of " + method_keys());
}

bool uses_demonstration_discriminator(Method m) {
  return m == Method::kGaGail || m == Method::kGailEdpn || m == Method::kGaGailDqn || m == Method::kGailDqn ||
         m == Method::kGaGailFixedDg || m == Method::kGaGailStateActionDd;
}
bool uses_goal_discriminator(Method m) {
  return m == Method::kGaGail || m == Method::kGaGailDqn || m == Method::kGaGailWithoutDd || m == Method::kGaGailFixedDg ||
         m == Method::kGaGailStateActionDd;
}
bool uses_dqn(Method m) { return m == Method::kGaGailDqn || m == Method::kGailDqn; }
bool uses_task_reward(Method m) { return m == Method::kDqfd || m == Method::kNac || m == Method::kEdpnTaskReward; }
bool pretrains_on_demonstrations(Method m) { return m == Method::kDqfd || m == Method::kNac; }
bool learns_from_demonstrations(Method m) {
  return uses_demonstration_discriminator(m) || uses_goal_discriminator(m) || pretrains_on_demonstrations(m) ||
         m == Method::kBehaviouralCloning;
}

int GaGailSettings::memory_capacity() const {
  return memory_transitions > 0 ? memory_transitions : episodes_per_iteration * steps_per_episode;
}

void GaGailSettings::validate() const {
  check_positive("episodes_per_iteration (M)", episodes_per_iteration);
  check_positive("steps_per_episode (T)", steps_per_episode);
  check_positive("discriminator_epochs (J)", discriminator_epochs);
  check_positive("generator_epochs (K)", generator_epochs);
  check_positive("minibatch_size", minibatch_size);
  if (memory_transitions < 0) {
    throw std::invalid_argument("GA-GAIL setting memory_transitions (E) = " + std::to_string(memory_transitions) +
                                ": must be >= 0 (0: M x T)");
  }
  if (static_cast<long long>(episodes_per_iteration) * steps_per_episode > (1LL << 24)) {
    throw std::invalid_argument("GA-GAIL settings: M x T = " +
                                std::to_string(static_cast<long long>(episodes_per_iteration) * steps_per_episode) +
                                " transitions per iteration is more than the memory can hold (16,777,216)");
  }
  if (memory_transitions > 0 && memory_transitions < steps_per_episode) {
    throw std::invalid_argument("GA-GAIL setting memory_transitions (E) = " + std::to_string(memory_transitions) +
                                ": must hold at least one episode (T = " + std::to_string(steps_per_episode) + ")");
  }
  temperature.validate();
  if (!(discount >= 0.0 && discount < 1.0)) {
    throw std::invalid_argument("GA-GAIL setting discount = " + number_text(discount) + ": must be in [0, 1)");
  }
  if (!(dqn_exploration_epsilon >= 0.0 && dqn_exploration_epsilon <= 1.0)) {
    throw std::invalid_argument("GA-GAIL setting dqn_exploration_epsilon = " + number_text(dqn_exploration_epsilon) +
                                ": must be in [0, 1]");
  }
  if (discriminator_input_shift_px < 0 || discriminator_input_shift_px > DiscriminatorSettings::kMaxInputShift_px) {
    throw std::invalid_argument("GA-GAIL setting discriminator_input_shift_px = " +
                                std::to_string(discriminator_input_shift_px) + ": must be in [0, " +
                                std::to_string(DiscriminatorSettings::kMaxInputShift_px) + "] (0: the paper, no shift)");
  }
  if (!(discriminator_gradient_penalty >= 0.0 &&
        discriminator_gradient_penalty <= DiscriminatorSettings::kMaxGradientPenalty)) {
    throw std::invalid_argument("GA-GAIL setting discriminator_gradient_penalty = " +
                                number_text(discriminator_gradient_penalty) + ": must be in [0, " +
                                number_text(DiscriminatorSettings::kMaxGradientPenalty) + "] (0: the paper, none)");
  }
  if (discriminator_gradient_penalty_on != PenalisedDiscriminators::kBoth) {
    const bool goal = discriminator_gradient_penalty_on == PenalisedDiscriminators::kGoal;
    const std::string setting = std::string("GA-GAIL setting discriminator_gradient_penalty_on = ") +
                                penalised_discriminators_name(discriminator_gradient_penalty_on);
    if (discriminator_gradient_penalty == 0)
      throw std::invalid_argument(setting + " without a penalty (fix: set discriminator_gradient_penalty > 0)");
    const bool exists = goal ? uses_goal_discriminator(method)
                             : uses_demonstration_discriminator(method) && method != Method::kGaGailStateActionDd;
    if (!exists)
      throw std::invalid_argument(setting + ": " + method_name(method) + " has no " + (goal ? "D_G" : "D_D(s)") +
                                  " to penalise (fix: penalise both, or the other)");
  }
  discriminator_optimiser.validate();
  generator_optimiser.validate();
  if (method == Method::kGaGailFixedDg) {
    check_positive("fixed_goal_random_states", fixed_goal_random_states);
    check_positive("fixed_goal_epochs", fixed_goal_epochs);
  }
  if (pretrains_on_demonstrations(method) && demonstration_pretraining_updates < 0) {
    throw std::invalid_argument("GA-GAIL setting demonstration_pretraining_updates = " +
                                std::to_string(demonstration_pretraining_updates) + ": must be >= 0");
  }
  if (method == Method::kDqfd) dqfd.validate();
  if (method == Method::kNac) nac.validate();
}

std::string IterationLog::csv_header() {
  return "iteration,environment_steps,episodes,mean_evaluation_return,mean_episode_length,memory_transitions,"
         "demonstration_loss,goal_loss,demonstration_accuracy,demonstration_generated_accuracy,goal_accuracy,"
         "goal_generated_accuracy,mean_reward,generator_loss,mean_teaching_signal,seconds,generation_seconds,"
         "discriminator_seconds,generator_seconds,mean_policy_entropy,aborted_episodes";
}

std::string IterationLog::csv_row() const {
  std::ostringstream out;
  out.precision(9);
  out << iteration << ',' << environment_steps << ',' << episodes << ',' << mean_evaluation_return << ','
      << mean_episode_length << ',' << memory_transitions << ',' << demonstration_loss << ',' << goal_loss << ','
      << demonstration_accuracy << ',' << demonstration_generated_accuracy << ',' << goal_accuracy << ','
      << goal_generated_accuracy << ',' << mean_reward << ',' << generator_loss << ',' << mean_teaching_signal << ','
      << seconds << ',' << generation_seconds << ',' << discriminator_seconds << ',' << generator_seconds << ','
      << mean_policy_entropy << ',' << aborted_episodes;
  return out.str();
}

double random_policy_return(Environment& env, int episodes, int steps, std::uint64_t seed) {
  if (episodes < 1 || steps < 1) throw std::invalid_argument("random_policy_return: episodes and steps must be >= 1");
  std::mt19937_64 rng(seed);
  const auto actions = static_cast<std::size_t>(env.action_count());
  double total = 0.0;
  for (int e = 0; e < episodes; ++e) {
    env.reset(rng());
    for (int t = 0; t < steps; ++t) {
      const StepResult r = env.step(static_cast<int>(below(rng, actions)));
      if (r.aborted) break;
      total += env.evaluation_reward();
      if (r.terminal) break;
    }
  }
  return total / episodes;
}

struct GaGailTrainer::Impl {
  // One stored transition: episode e of the memory, step t (s = states[t], s' = states[t + 1]).
  struct Index {
    std::uint32_t episode, step;
  };

  Impl(std::vector<Environment*> e, Demonstrations d, std::vector<Observation> g, const GaGailSettings& s)
      : envs(std::move(e)), demos(std::move(d)), goals(std::move(g)), settings(s), rng(s.random_seed) {
    settings.validate();
    if (envs.empty() || std::find(envs.begin(), envs.end(), nullptr) != envs.end()) {
      throw std::invalid_argument("GaGailTrainer: give at least one environment, and no null ones");
    }
    const int actions = envs.front()->action_count();
    if (actions < 1) throw std::invalid_argument("GaGailTrainer: the environment has no actions");
    for (const Environment* other : envs) {
      if (other->action_count() != actions) {
        throw std::invalid_argument("GaGailTrainer: the environments differ in action count (" + std::to_string(actions) +
                                    " and " + std::to_string(other->action_count()) + "); give instances of one task");
      }
    }
    concurrent = std::all_of(envs.begin(), envs.end(), [](const Environment* e) { return e->steps_concurrently(); });
    const Method m = settings.method;
    const bool need_demos =
        uses_demonstration_discriminator(m) || m == Method::kBehaviouralCloning || pretrains_on_demonstrations(m);
    // Checked whenever given: the index below relies on the shapes.
    if (need_demos || !demos.trajectories.empty()) {
      demos.validate(std::string("GaGailTrainer (") + method_name(m) + ")", actions);
    }
    if (uses_goal_discriminator(m) && goals.empty()) {
      throw std::invalid_argument(std::string("GaGailTrainer (") + method_name(m) +
                                  "): no goal labels; pick them with select_goal_labels()");
    }
    for (const auto& t : demos.trajectories) {
      for (std::size_t i = 1; i < t.states.size(); ++i) demo_states.push_back(&t.states[i]);
      for (std::size_t i = 0; i < t.actions.size(); ++i) {
        demo_pairs_states.push_back(&t.states[i]);
        demo_pairs_actions.push_back(t.actions[i]);
        demo_next_states.push_back(&t.states[i + 1]);
        demo_rewards.push_back(static_cast<float>(t.evaluation_reward[i + 1]));  // the task reward of s' (DQfD, NAC)
        demo_terminal.push_back(t.terminal && i + 1 == t.actions.size());
      }
    }
    for (const auto& o : goals) goal_states.push_back(&o);

    GeneratorSettings gs{.action_count = actions,
                         .discount = settings.discount,
                         .optimiser = settings.generator_optimiser,
                         .random_seed = settings.random_seed * 2 + 1};
    if (uses_dqn(m)) {
      generator = std::make_unique<DqnGenerator>(gs, settings.dqn_exploration_epsilon);
    } else if (m == Method::kDqfd) {
      generator = std::make_unique<DqfdGenerator>(gs, settings.dqfd);
    } else if (m == Method::kNac) {
      generator = std::make_unique<NacGenerator>(gs, settings.nac);
    } else {
      generator = std::make_unique<EdpnGenerator>(gs, settings.temperature);
    }
    if (m != Method::kBehaviouralCloning && !uses_task_reward(m)) {
      discriminators = std::make_unique<Discriminators>(DiscriminatorSettings{
          .demonstration = uses_demonstration_discriminator(m),
          .demonstration_action_count = m == Method::kGaGailStateActionDd ? actions : 0,
          .goal = uses_goal_discriminator(m) && m != Method::kGaGailFixedDg,
          .shared_conv = true,
          .optimiser = settings.discriminator_optimiser,
          .random_seed = settings.random_seed * 2 + 2,
          .input_shift_px = settings.discriminator_input_shift_px,
          .gradient_penalty = settings.discriminator_gradient_penalty,
          .gradient_penalty_on = settings.discriminator_gradient_penalty_on});
    }
    if (m == Method::kGaGailFixedDg) {
      fixed_goal = std::make_unique<Discriminators>(DiscriminatorSettings{.demonstration = false,
                                                                          .goal = true,
                                                                          .optimiser = settings.discriminator_optimiser,
                                                                          .random_seed = settings.random_seed * 2 + 3,
                                                                          .input_shift_px = settings.discriminator_input_shift_px,
                                                                          .gradient_penalty = settings.discriminator_gradient_penalty,
                                                                          .gradient_penalty_on = settings.discriminator_gradient_penalty_on});
    }
  }

  bool adversarial_goal() const { return uses_goal_discriminator(settings.method) && !fixed_goal; }
  bool state_action_dd() const { return settings.method == Method::kGaGailStateActionDd; }

  // A minibatch of demonstration transitions (s, a, s', task reward), drawn with
  // replacement; the spans point into `demo_batch`'s storage.
  struct DemoBatch {
    std::vector<const Observation*> s, s2;
    std::vector<int> a;
    std::vector<float> r;
    std::vector<std::uint8_t> done;
    TransitionBatch view() const { return {s, a, s2, r, done}; }
  };
  void sample_demonstration_transitions(DemoBatch& b) {
    b.s.clear(), b.s2.clear(), b.a.clear(), b.r.clear(), b.done.clear();
    for (int k = 0; k < settings.minibatch_size; ++k) {
      const std::size_t i = below(rng, demo_pairs_states.size());
      b.s.push_back(demo_pairs_states[i]);
      b.a.push_back(demo_pairs_actions[i]);
      b.s2.push_back(demo_next_states[i]);
      b.r.push_back(demo_rewards[i]);
      b.done.push_back(demo_terminal[i]);
    }
  }

  // DQfD and NAC before iteration 1: updates on demonstration transitions only, the target
  // copied as often as during training (once per M x T / minibatch updates).
  void pretrain_on_demonstrations() {
    const int per_target = std::max(1, settings.memory_capacity() / settings.minibatch_size);
    DemoBatch b;
    for (int u = 1; u <= settings.demonstration_pretraining_updates; ++u) {
      sample_demonstration_transitions(b);
      if (auto* dqfd = dynamic_cast<DqfdGenerator*>(generator.get())) {
        dqfd->demonstration_update(b.view(), nullptr);
      } else {
        generator->update(b.view());
      }
      if (u % per_target == 0) generator->update_target();
    }
    generator->update_target();
    demonstrations_pretrained = true;
  }

  // The fixed D_G: goal labels against states of uniformly random episodes, before the first
  // iteration (the paper: "pre-trained from goal labels and 4500 data collected from a random policy").
  void pretrain_fixed_goal() {
    std::vector<Observation> random_states;
    random_states.reserve(static_cast<std::size_t>(settings.fixed_goal_random_states));
    Environment& env = *envs.front();
    const auto actions = static_cast<std::size_t>(env.action_count());
    while (random_states.size() < static_cast<std::size_t>(settings.fixed_goal_random_states)) {
      env.reset(rng());
      for (int t = 0; t < settings.steps_per_episode; ++t) {
        const StepResult r = env.step(static_cast<int>(below(rng, actions)));
        if (r.aborted) break;
        random_states.push_back(env.observation());
        if (r.terminal || random_states.size() == static_cast<std::size_t>(settings.fixed_goal_random_states)) break;
      }
    }
    std::vector<const Observation*> generated;
    for (int epoch = 0; epoch < settings.fixed_goal_epochs; ++epoch) {
      for (const auto& batch : minibatches(random_states.size())) {
        generated.clear();
        for (std::size_t k : batch) generated.push_back(&random_states[k]);
        fixed_goal->update(generated, {}, sample(goal_states));
      }
    }
    fixed_goal_trained = true;
  }

  std::size_t memory_size() const { return transitions.size(); }

  void rebuild_index() {
    transitions.clear();
    for (std::size_t e = 0; e < memory.size(); ++e) {
      for (std::size_t t = 0; t < memory[e].step_count(); ++t) {
        transitions.push_back({static_cast<std::uint32_t>(e), static_cast<std::uint32_t>(t)});
      }
    }
    rewards.assign(transitions.size(), 0.0f);
  }

  // Step 1 of Algorithm 1: M episodes with the behaviour policy into the memory.
  void generate(IterationLog& log) {
    std::vector<Episode> episodes = concurrent && envs.size() > 1 ? episodes_on_robots() : episodes_in_lockstep();
    const auto capacity = static_cast<std::size_t>(settings.memory_capacity());
    std::size_t stored = 0;
    for (const auto& t : memory) stored += t.step_count();
    double returns = 0.0, lengths = 0.0, entropy = 0.0;
    for (Episode& e : episodes) {
      returns += e.evaluation_return;
      lengths += static_cast<double>(e.trajectory.step_count());
      entropy += e.entropy;
      environment_steps += static_cast<std::int64_t>(e.trajectory.step_count());
      log.goal_episodes += e.goal_steps > 0 ? 1 : 0;
      log.goal_steps += e.goal_steps;
      if (!e.abort_reason.empty()) {
        ++log.aborted_episodes;
        log.abort_reasons.push_back(e.abort_reason);
      }
      if (e.trajectory.step_count() == 0) continue;  // aborted at its first step: nothing to learn from
      stored += e.trajectory.step_count();
      memory.push_back(std::move(e.trajectory));
      while (stored > capacity && memory.size() > 1) {
        stored -= memory.front().step_count();
        memory.pop_front();
      }
    }
    rebuild_index();
    log.episodes = settings.episodes_per_iteration;
    log.mean_evaluation_return = returns / settings.episodes_per_iteration;
    log.mean_episode_length = lengths / settings.episodes_per_iteration;
    log.mean_policy_entropy = lengths > 0 ? entropy / lengths : 0.0;
    log.memory_transitions = static_cast<int>(memory_size());
  }

  // One generated episode and what the log counts of it.
  struct Episode {
    Trajectory trajectory;
    double evaluation_return = 0.0;
    double entropy = 0.0;      // summed over its steps' policies
    int goal_steps = 0;        // steps ending in a goal state (evaluation only, as evaluation_return)
    std::string abort_reason;  // not empty: it ended at an aborted step
  };

  // Starts `e` at the environment's first observation after a reset.
  static void begin(Episode& e, const Environment& env) {
    e.trajectory.states.push_back(env.observation());
    e.trajectory.goal.push_back(0);  // goal labels come from demonstrations only (the test is counted, not stored)
    e.trajectory.evaluation_reward.push_back(env.evaluation_reward());
  }

  // Applies step result `r` of action `a`, chosen by a policy of entropy `step_entropy`, to
  // `e`; false when the episode has ended. An aborted step is not stored, nor its entropy
  // (the mean entropy is per stored step).
  static bool record(Episode& e, const Environment& env, int a, double step_entropy, const StepResult& r) {
    if (r.aborted) {  // the episode ends at its last good state, cut like a time limit
      e.abort_reason = r.abort_reason;
      return false;
    }
    e.entropy += step_entropy;
    Trajectory& t = e.trajectory;
    t.terminal = r.terminal;
    t.actions.push_back(a);
    t.states.push_back(env.observation());
    t.goal.push_back(0);
    t.evaluation_reward.push_back(env.evaluation_reward());
    e.evaluation_return += t.evaluation_reward.back();
    e.goal_steps += env.is_goal() ? 1 : 0;
    return !t.terminal;
  }

  // Its mean shows a generator going back to the uniform policy (a collapse).
  static double entropy_of(std::span<const float> pi) {
    double h = 0.0;
    for (const float p : pi) h -= p > 0 ? p * std::log(static_cast<double>(p)) : 0.0;
    return h;
  }

  // In-process tasks: N episodes at a time in lockstep, the policy seeing their states as
  // one batch (one forward pass per step for all of them).
  std::vector<Episode> episodes_in_lockstep() {
    std::vector<Episode> out;
    const auto n_actions = static_cast<std::size_t>(envs.front()->action_count());
    std::vector<const Observation*> batch;
    std::vector<float> pi;
    for (int first = 0; first < settings.episodes_per_iteration; first += static_cast<int>(envs.size())) {
      const auto n = std::min(envs.size(), static_cast<std::size_t>(settings.episodes_per_iteration - first));
      std::vector<Episode> episodes(n);
      std::vector<bool> ended(n, false);  // terminal or aborted
      for (std::size_t i = 0; i < n; ++i) {
        envs[i]->reset(rng());
        begin(episodes[i], *envs[i]);
      }
      for (int step = 0; step < settings.steps_per_episode; ++step) {
        batch.clear();
        for (std::size_t i = 0; i < n; ++i) {
          if (!ended[i]) batch.push_back(&episodes[i].trajectory.states.back());
        }
        if (batch.empty()) break;
        pi.resize(batch.size() * n_actions);
        generator->policy(batch, pi);  // Eq. 24 (EDPN) or epsilon-greedy (DQN)
        std::size_t row = 0;
        for (std::size_t i = 0; i < n; ++i) {
          if (ended[i]) continue;
          const auto pi_s = std::span<const float>(pi).subspan(row++ * n_actions, n_actions);
          const int a = sample(pi_s, rng);
          ended[i] = !record(episodes[i], *envs[i], a, entropy_of(pi_s), envs[i]->step(a));
        }
      }
      for (Episode& e : episodes) out.push_back(std::move(e));
    }
    return out;
  }

  // Robots (Environment::steps_concurrently): every environment runs its share of the M
  // episodes — episode e on environment e % N — on a thread of its own, without waiting for
  // the others between steps. Each episode has its own random numbers, drawn in order
  // beforehand, and the policy does not change during the M episodes, so the episodes do
  // not depend on which robot is faster; only the forward passes take turns. An
  // environment that throws stops the others before their next reset or step.
  std::vector<Episode> episodes_on_robots() {
    const auto m = static_cast<std::size_t>(settings.episodes_per_iteration), n = envs.size();
    const auto n_actions = static_cast<std::size_t>(envs.front()->action_count());
    std::vector<std::uint64_t> reset_seeds(m), action_seeds(m);
    for (std::size_t e = 0; e < m; ++e) reset_seeds[e] = rng(), action_seeds[e] = rng();
    std::vector<Episode> episodes(m);
    std::mutex policy_mutex;
    std::atomic<bool> failed{false};
    std::vector<std::exception_ptr> errors(n);
    auto run = [&](std::size_t i) {
      try {
        Environment& env = *envs[i];
        std::vector<float> pi(n_actions);
        for (std::size_t e = i; e < m && !failed; e += n) {
          Episode& episode = episodes[e];
          std::mt19937_64 actions(action_seeds[e]);
          env.reset(reset_seeds[e]);
          begin(episode, env);
          for (int step = 0; step < settings.steps_per_episode && !failed; ++step) {
            {
              const Observation* state = &episode.trajectory.states.back();
              std::lock_guard lock(policy_mutex);
              generator->policy({&state, 1}, pi);
            }
            const int a = sample(pi, actions);
            if (!record(episode, env, a, entropy_of(pi), env.step(a))) break;
          }
        }
      } catch (...) {
        errors[i] = std::current_exception();
        failed = true;
      }
    };
    std::vector<std::thread> threads;
    for (std::size_t i = 1; i < n; ++i) threads.emplace_back(run, i);
    run(0);
    for (auto& t : threads) t.join();
    for (const auto& error : errors)
      if (error) std::rethrow_exception(error);
    return episodes;
  }

  // An action from the probabilities `pi` by inverse CDF on 53 random bits (the same on
  // every standard library); the last action takes any rounding remainder.
  static int sample(std::span<const float> pi, std::mt19937_64& random) {
    const double u = static_cast<double>(random() >> 11) * 0x1.0p-53;
    double cumulative = 0.0;
    for (std::size_t a = 0; a + 1 < pi.size(); ++a) {
      cumulative += pi[a];
      if (u < cumulative) return static_cast<int>(a);
    }
    return static_cast<int>(pi.size()) - 1;
  }

  // Minibatches of indices 0..n-1 after a shuffle: B = n / minibatch (at least one batch).
  std::vector<std::vector<std::size_t>> minibatches(std::size_t n) {
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    shuffle(order, rng);
    const auto size = static_cast<std::size_t>(settings.minibatch_size);
    const std::size_t count = std::max<std::size_t>(1, n / size);
    std::vector<std::vector<std::size_t>> out(count);
    for (std::size_t b = 0; b < count; ++b) {
      const std::size_t first = b * size, last = std::min(n, first + size);
      out[b].assign(order.begin() + static_cast<long>(first), order.begin() + static_cast<long>(last));
    }
    return out;
  }

  std::vector<const Observation*> sample(const std::vector<const Observation*>& pool) {
    std::vector<const Observation*> out(static_cast<std::size_t>(settings.minibatch_size));
    for (auto& p : out) p = pool[below(rng, pool.size())];
    return out;
  }

  const Observation* next_state(const Index& i) const { return &memory[i.episode].states[i.step + 1]; }
  const Observation* state(const Index& i) const { return &memory[i.episode].states[i.step]; }
  int action(const Index& i) const { return memory[i.episode].actions[i.step]; }

  // Step 2: J epochs of discriminator updates.
  void update_discriminators(IterationLog& log) {
    Mean j_d, j_g, acc_d, acc_dg, acc_g, acc_gg;
    const bool use_d = uses_demonstration_discriminator(settings.method);
    const bool use_g = adversarial_goal();
    std::vector<const Observation*> generated;
    std::vector<float> fixed_gen, fixed_goal_logits;
    for (int j = 0; j < settings.discriminator_epochs; ++j) {
      for (const auto& batch : minibatches(memory_size())) {
        generated.clear();
        for (std::size_t k : batch) generated.push_back(next_state(transitions[k]));
        DiscriminatorStep s;
        if (state_action_dd()) {  // D_D on the pairs (s, a), D_G on s' as ever
          generated_states.clear(), generated_actions.clear(), demo_pair_batch.clear(), demo_action_batch.clear();
          for (std::size_t k : batch) {
            generated_states.push_back(state(transitions[k]));
            generated_actions.push_back(action(transitions[k]));
          }
          for (int i = 0; i < settings.minibatch_size; ++i) {
            const std::size_t d = below(rng, demo_pairs_states.size());
            demo_pair_batch.push_back(demo_pairs_states[d]);
            demo_action_batch.push_back(demo_pairs_actions[d]);
          }
          const auto goal = sample(goal_states);
          s = discriminators->update(DiscriminatorBatch{.generated_states = generated_states,
                                                        .generated_actions = generated_actions,
                                                        .generated_next_states = generated,
                                                        .demonstration_states = demo_pair_batch,
                                                        .demonstration_actions = demo_action_batch,
                                                        .goal_states = goal});
        } else {
          const auto demo = use_d ? sample(demo_states) : std::vector<const Observation*>{};
          const auto goal = use_g ? sample(goal_states) : std::vector<const Observation*>{};
          s = discriminators->update(generated, demo, goal);
        }
        j_d.add(s.demonstration_loss);
        j_g.add(s.goal_loss);
        acc_d.add(s.demonstration_accuracy);
        acc_dg.add(s.demonstration_generated_accuracy);
        if (use_g) {  // else a fixed D_G's (below), or none: its zeros would halve the fixed one's
          acc_g.add(s.goal_accuracy);
          acc_gg.add(s.goal_generated_accuracy);
        }
        if (fixed_goal) {  // not trained, but watched: how it scores this iteration's states
          const auto goal_batch = sample(goal_states);
          fixed_gen.resize(generated.size());
          fixed_goal_logits.resize(goal_batch.size());
          fixed_goal->logits(generated, {}, fixed_gen);
          fixed_goal->logits(goal_batch, {}, fixed_goal_logits);
          acc_g.add(static_cast<double>(std::count_if(fixed_goal_logits.begin(), fixed_goal_logits.end(),
                                                      [](float x) { return x > 0; })) / goal_batch.size());
          acc_gg.add(static_cast<double>(std::count_if(fixed_gen.begin(), fixed_gen.end(), [](float x) { return x < 0; })) /
                     generated.size());
        }
      }
    }
    log.demonstration_loss = j_d.get();
    log.goal_loss = j_g.get();
    log.demonstration_accuracy = acc_d.get();
    log.demonstration_generated_accuracy = acc_dg.get();
    log.goal_accuracy = acc_g.get();
    log.goal_generated_accuracy = acc_gg.get();
  }

  // Step 3: r_s' for every stored transition from the updated discriminators.
  void compute_rewards(IterationLog& log) {
    std::vector<const Observation*> next(memory_size());
    for (std::size_t k = 0; k < next.size(); ++k) next[k] = next_state(transitions[k]);
    if (uses_task_reward(settings.method)) {  // DQfD, NAC, EDPN (task reward): the task's reward of s'
      for (std::size_t k = 0; k < rewards.size(); ++k) {
        const Index& x = transitions[k];
        rewards[k] = static_cast<float>(memory[x.episode].evaluation_reward[x.step + 1]);
      }
    } else if (state_action_dd()) {  // Eq. 19 with D_D(s, a) of the pair that led to s'
      std::vector<const Observation*> now(memory_size());
      std::vector<int> taken(memory_size());
      for (std::size_t k = 0; k < now.size(); ++k) {
        now[k] = state(transitions[k]);
        taken[k] = action(transitions[k]);
      }
      discriminators->rewards(now, taken, next, rewards);
    } else {
      discriminators->rewards(next, rewards);
    }
    if (fixed_goal) {  // Eq. 19 with the fixed D_G's term added
      std::vector<float> goal_term(next.size());
      fixed_goal->rewards(next, goal_term);
      for (std::size_t k = 0; k < rewards.size(); ++k) rewards[k] += goal_term[k];
    }
    double sum = 0.0;
    for (float r : rewards) sum += r;
    log.mean_reward = rewards.empty() ? 0.0 : sum / static_cast<double>(rewards.size());
  }

  // Step 4: K epochs of generator updates, then the target update.
  void update_generator(IterationLog& log) {
    Mean loss, target;
    std::vector<const Observation*> s, s2;
    std::vector<int> a;
    std::vector<float> r;
    std::vector<std::uint8_t> done;
    for (int k = 0; k < settings.generator_epochs; ++k) {
      for (const auto& batch : minibatches(memory_size())) {
        s.clear(), s2.clear(), a.clear(), r.clear(), done.clear();
        for (std::size_t i : batch) {
          const Index& x = transitions[i];
          const Trajectory& t = memory[x.episode];
          s.push_back(state(x));
          s2.push_back(next_state(x));
          a.push_back(t.actions[x.step]);
          r.push_back(rewards[i]);
          done.push_back(t.terminal && x.step + 1 == t.step_count());
        }
        if (auto* dqfd = dynamic_cast<DqfdGenerator*>(generator.get())) {  // a demonstration minibatch in every update
          sample_demonstration_transitions(demo_batch);
          const TransitionBatch generated{s, a, s2, r, done};
          const DemonstrationStep step = dqfd->demonstration_update(demo_batch.view(), &generated);
          loss.add(step.td_loss);
          target.add(step.mean_target);
          continue;
        }
        const GeneratorStep step = generator->update({s, a, s2, r, done});
        loss.add(step.loss);
        target.add(step.mean_target);
      }
    }
    generator->update_target();
    log.generator_loss = loss.get();
    log.mean_teaching_signal = target.get();
  }

  // Behavioural cloning: K epochs of cross-entropy on the demonstrations' (s, a).
  void clone(IterationLog& log) {
    Mean loss;
    std::vector<const Observation*> s;
    std::vector<int> a;
    for (int k = 0; k < settings.generator_epochs; ++k) {
      for (const auto& batch : minibatches(demo_pairs_states.size())) {
        s.clear(), a.clear();
        for (std::size_t i : batch) {
          s.push_back(demo_pairs_states[i]);
          a.push_back(demo_pairs_actions[i]);
        }
        loss.add(generator->clone_update(s, a).loss);
      }
    }
    log.generator_loss = loss.get();
  }

  std::string state_text() const {
    std::ostringstream out;
    out << kCheckpointFormat << ' ' << kCheckpointVersion << '\n'
        << "method " << method_key(settings.method) << '\n'
        << "action_count " << envs.front()->action_count() << '\n'
        << "iteration " << iteration << '\n'
        << "environment_steps " << environment_steps << '\n'
        << "rng " << rng << '\n';
    return out.str();
  }

  std::vector<Environment*> envs;  // instances of one task; episodes run on them in lockstep
  bool concurrent = false;          // every one steps_concurrently(): episodes_on_robots()
  Demonstrations demos;
  std::vector<Observation> goals;
  GaGailSettings settings;
  std::mt19937_64 rng;
  std::vector<const Observation*> demo_states, goal_states, demo_pairs_states;
  std::vector<int> demo_pairs_actions;
  // The demonstrations' transitions (s = demo_pairs_states, a = demo_pairs_actions): s', task reward, end.
  std::vector<const Observation*> demo_next_states;
  std::vector<float> demo_rewards;
  std::vector<std::uint8_t> demo_terminal;
  bool demonstrations_pretrained = false;  // DQfD, NAC
  DemoBatch demo_batch;
  // D_D(s,a) minibatch storage, reused.
  std::vector<const Observation*> generated_states, demo_pair_batch;
  std::vector<int> generated_actions, demo_action_batch;
  std::unique_ptr<Generator> generator;
  std::unique_ptr<Discriminators> discriminators;
  std::unique_ptr<Discriminators> fixed_goal;  // the fixed D_G variant's D_G
  bool fixed_goal_trained = false;
  std::deque<Trajectory> memory;  // the local memory M: whole episodes
  std::vector<Index> transitions;
  std::vector<float> rewards;  // r_s' per transition, from the last compute_rewards()
  int iteration = 0;
  std::int64_t environment_steps = 0;
};

GaGailTrainer::GaGailTrainer(Environment& environment, Demonstrations demonstrations,
                             std::vector<Observation> goal_labels, const GaGailSettings& settings)
    : GaGailTrainer(std::vector<Environment*>{&environment}, std::move(demonstrations), std::move(goal_labels),
                    settings) {}

GaGailTrainer::GaGailTrainer(std::vector<Environment*> environments, Demonstrations demonstrations,
                             std::vector<Observation> goal_labels, const GaGailSettings& settings)
    : impl_(std::make_unique<Impl>(std::move(environments), std::move(demonstrations), std::move(goal_labels),
                                   settings)) {}
GaGailTrainer::~GaGailTrainer() = default;

const GaGailSettings& GaGailTrainer::settings() const { return impl_->settings; }
int GaGailTrainer::iteration() const { return impl_->iteration; }
const Generator& GaGailTrainer::generator() const { return *impl_->generator; }
const Discriminators* GaGailTrainer::discriminators() const { return impl_->discriminators.get(); }

IterationLog GaGailTrainer::run_iteration() {
  auto& m = *impl_;
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  const auto start = Clock::now();
  IterationLog log;
  log.iteration = m.iteration + 1;
  if (m.fixed_goal && !m.fixed_goal_trained) m.pretrain_fixed_goal();
  if (pretrains_on_demonstrations(m.settings.method) && !m.demonstrations_pretrained) m.pretrain_on_demonstrations();
  const auto generation_start = Clock::now();
  m.generate(log);
  log.generation_seconds = since(generation_start);
  if (m.memory_size() == 0) {
    // Nothing to learn from: every episode so far ended at its first step.
    std::string reasons;
    for (const auto& r : log.abort_reasons) reasons += "; " + r;
    throw std::runtime_error("iteration " + std::to_string(log.iteration) + ": all " + std::to_string(log.episodes) +
                             " episodes were aborted before their first step" + reasons);
  }
  if (m.settings.method == Method::kBehaviouralCloning) {
    const auto t = Clock::now();
    m.clone(log);
    log.generator_seconds = since(t);
  } else if (uses_task_reward(m.settings.method)) {
    m.compute_rewards(log);
    const auto t = Clock::now();
    m.update_generator(log);
    log.generator_seconds = since(t);
  } else {
    auto t = Clock::now();
    m.update_discriminators(log);
    m.compute_rewards(log);
    log.discriminator_seconds = since(t);
    t = Clock::now();
    m.update_generator(log);
    log.generator_seconds = since(t);
  }
  ++m.iteration;
  log.environment_steps = m.environment_steps;
  log.seconds = since(start);
  return log;
}

namespace {

/// The subfolder of `directory` that its trainer.txt names ("files ..."); empty without one.
std::string checkpoint_files_of(const std::filesystem::path& directory) {
  std::ifstream in(directory / "trainer.txt");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("files ", 0) == 0) return line.substr(6);
  return {};
}

}  // namespace

void GaGailTrainer::save_checkpoint(const std::filesystem::path& directory) const {
  // All or nothing: the networks and the memory go into a fresh subfolder, then trainer.txt,
  // which names it, is replaced by a rename (atomic); only then is the previous subfolder
  // removed. A save killed at any point leaves the previous checkpoint whole.
  const auto& m = *impl_;
  const std::string what = "GaGailTrainer::save_checkpoint: ";
  std::error_code ec;
  const std::string previous = checkpoint_files_of(directory);
  std::string files = "iteration-" + std::to_string(m.iteration);
  if (files == previous) files += "-again";
  const auto folder = directory / files;
  std::filesystem::remove_all(folder, ec);  // what a killed save left
  std::filesystem::create_directories(folder, ec);
  if (ec) throw std::runtime_error(what + "cannot create " + folder.string() + ": " + ec.message());
  m.generator->save(folder / "generator.pt");
  if (m.discriminators) m.discriminators->save(folder / "discriminators.pt");
  if (m.fixed_goal) m.fixed_goal->save(folder / "fixed_goal.pt");
  if (!m.memory.empty()) save_demonstrations(Demonstrations{{m.memory.begin(), m.memory.end()}}, folder / "memory.bin");
  try {
    write_file_whole(directory / "trainer.txt", m.state_text() + "files " + files + '\n');
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(what + e.what());
  }
  if (!previous.empty() && previous != files) std::filesystem::remove_all(directory / previous, ec);
}

void GaGailTrainer::load_checkpoint(const std::filesystem::path& directory) {
  auto& m = *impl_;
  const auto state_file = directory / "trainer.txt";
  const std::string what = "GaGailTrainer::load_checkpoint(" + directory.string() + ")";
  std::ifstream in(state_file);
  if (!in) {
    throw std::runtime_error(what + ": " + state_file.string() +
                             " does not exist; is this a checkpoint directory written by save_checkpoint()?");
  }
  std::map<std::string, std::string> fields;
  std::string format, line;
  int version = 0;
  in >> format >> version;
  std::getline(in, line);
  if (format != kCheckpointFormat || version != kCheckpointVersion) {
    throw std::runtime_error(what + ": " + state_file.string() + " is not a version " + std::to_string(kCheckpointVersion) +
                             " GA-GAIL checkpoint; resume with the build that wrote it or start afresh");
  }
  while (std::getline(in, line)) {
    const auto space = line.find(' ');
    if (space != std::string::npos) fields[line.substr(0, space)] = line.substr(space + 1);
  }
  for (const char* key : {"method", "action_count", "iteration", "environment_steps", "rng", "files"}) {
    if (!fields.count(key)) throw std::runtime_error(what + ": " + state_file.string() + " has no '" + key + "' line");
  }
  if (fields["method"] != method_key(m.settings.method)) {
    throw std::runtime_error(what + ": the checkpoint is of method " + fields["method"] + ", this trainer runs " +
                             method_key(m.settings.method) + "; resume with the method the checkpoint was written by");
  }
  if (std::stoi(fields["action_count"]) != m.envs.front()->action_count()) {
    throw std::runtime_error(what + ": the checkpoint has " + fields["action_count"] + " actions, the environment " +
                             std::to_string(m.envs.front()->action_count()) + "; resume on the task it was trained on");
  }
  std::mt19937_64 rng;
  std::istringstream(fields["rng"]) >> rng;
  const auto folder = directory / fields["files"];
  m.generator->load(folder / "generator.pt");
  if (m.discriminators) m.discriminators->load(folder / "discriminators.pt");
  if (m.fixed_goal) m.fixed_goal->load(folder / "fixed_goal.pt");
  const auto memory_file = folder / "memory.bin";
  std::deque<Trajectory> memory;
  if (std::filesystem::exists(memory_file)) {
    auto stored = load_demonstrations(memory_file);
    memory.assign(std::make_move_iterator(stored.trajectories.begin()), std::make_move_iterator(stored.trajectories.end()));
  }
  m.memory = std::move(memory);
  m.rebuild_index();
  m.rng = rng;
  m.iteration = std::stoi(fields["iteration"]);
  m.fixed_goal_trained = m.fixed_goal && m.iteration > 0;  // pre-training happens at the start of iteration 1
  m.demonstrations_pretrained = pretrains_on_demonstrations(m.settings.method) && m.iteration > 0;
  m.environment_steps = std::stoll(fields["environment_steps"]);
}

}  // namespace nuno::learner
