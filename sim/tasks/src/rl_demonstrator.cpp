#include "nuno/sim/tasks/rl_demonstrator.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "nuno/learner/number_text.hpp"

namespace nuno::sim::tasks {
namespace {

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

void check(bool ok, const char* field, double value, const char* range) {
  if (!ok) {
    throw std::invalid_argument(std::string("Q-learning setting ") + field + " = " + learner::number_text(value) +
                                ": must be " + range);
  }
}

}  // namespace

void QLearningSettings::validate() const {
  check(episodes >= 1, "episodes", episodes, ">= 1");
  check(steps_per_episode >= 1, "steps_per_episode", steps_per_episode, ">= 1");
  check(learning_rate > 0 && learning_rate <= 1, "learning_rate", learning_rate, "in (0, 1]");
  check(discount >= 0 && discount < 1, "discount", discount, "in [0, 1)");
  check(exploration >= 0 && exploration <= 1, "exploration", exploration, "in [0, 1]");
  check(perfect_exploration >= 0 && perfect_exploration <= 1, "perfect_exploration", perfect_exploration, "in [0, 1]");
  check(snapshot_every >= 1, "snapshot_every", snapshot_every, ">= 1");
  check(test_episodes >= 1, "test_episodes", test_episodes, ">= 1");
  check(test_steps >= 1, "test_steps", test_steps, ">= 1");
  check(imperfect_min_success >= 0 && imperfect_min_success <= imperfect_max_success && imperfect_max_success <= 1,
        "imperfect_min_success", imperfect_min_success, "in [0, imperfect_max_success] with imperfect_max_success <= 1");
  check(perfect_min_success >= 0 && perfect_min_success <= 1, "perfect_min_success", perfect_min_success, "in [0, 1]");
}

// Action values per state key, A per state in one flat array.
struct QTablePolicy::Table {
  int action_count = 0;
  std::unordered_map<std::uint64_t, std::size_t> row;  // key -> first index into values
  std::vector<double> values;

  const double* find(std::uint64_t key) const {
    const auto it = row.find(key);
    return it == row.end() ? nullptr : values.data() + it->second;
  }
  /// The row of `key`, added with every value `initial` when new.
  double* at(std::uint64_t key, double initial) {
    const auto [it, fresh] = row.try_emplace(key, values.size());
    if (fresh) values.resize(values.size() + static_cast<std::size_t>(action_count), initial);
    return values.data() + it->second;
  }
};

namespace {

int greedy(const double* q, int actions) {
  if (!q) return 0;
  return static_cast<int>(std::max_element(q, q + actions) - q);  // the first maximum
}

int epsilon_greedy(const double* q, int actions, double epsilon, std::mt19937_64& rng) {
  if (uniform01(rng) < epsilon) return static_cast<int>(rng() % static_cast<std::uint64_t>(actions));
  return greedy(q, actions);
}

}  // namespace

QTablePolicy::QTablePolicy(std::shared_ptr<const Table> table, int action_count, double exploration)
    : table_(std::move(table)), action_count_(action_count), exploration_(exploration) {}

int QTablePolicy::action(const learner::Environment& env, const StateKey& key, std::mt19937_64& rng) const {
  return epsilon_greedy(table_->find(key(env)), action_count_, exploration_, rng);
}

std::size_t QTablePolicy::state_count() const { return table_->row.size(); }

namespace {

// Success rate and mean return of `policy` over test episodes on `env`.
DemonstratorSnapshot score(learner::Environment& env, const QTablePolicy& policy, const StateKey& key,
                           const QLearningSettings& s, std::mt19937_64& rng) {
  DemonstratorSnapshot out;
  int reached = 0;
  double total = 0;
  for (int e = 0; e < s.test_episodes; ++e) {
    env.reset(rng());
    bool goal = env.is_goal();
    for (int t = 0; t < s.test_steps; ++t) {
      const bool done = env.step(policy.action(env, key, rng)).terminal;
      total += env.evaluation_reward();
      goal = goal || env.is_goal();
      if (done) break;
    }
    reached += goal ? 1 : 0;
  }
  out.success_rate = static_cast<double>(reached) / s.test_episodes;
  out.mean_return = total / s.test_episodes;
  return out;
}

}  // namespace

RlDemonstrator::RlDemonstrator(const std::function<std::unique_ptr<learner::Environment>()>& make, StateKey key,
                               const QLearningSettings& settings, std::uint64_t seed)
    : make_(make), key_(std::move(key)), settings_(settings) {
  settings_.validate();
  auto env = make_();
  auto tester = make_();
  const int actions = env->action_count();
  auto table = std::make_shared<QTablePolicy::Table>();
  table->action_count = actions;
  std::mt19937_64 rng(seed), test_rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::shared_ptr<const QTablePolicy::Table> imperfect_table;
  const auto& s = settings_;
  struct Step {
    std::uint64_t state, next;
    int action;
    double reward;
    bool terminal;
  };
  std::vector<Step> episode_steps;
  const auto update = [&](const Step& x) {  // both rows exist (row_of below)
    const double* q_next = table->find(x.next);
    const double bootstrap = x.terminal ? 0.0 : *std::max_element(q_next, q_next + actions);
    double& q = table->at(x.state, 0.0)[x.action];
    q += s.learning_rate * (x.reward + s.discount * bootstrap - q);
  };
  // A state's values start at what staying in it forever would earn, r(s) / (1 - gamma):
  // neither optimistic (zeros under negative rewards send the learner through every one
  // of the twice-reaching task's 260,000 lattice states) nor blind to the reward.
  const auto row_of = [&](const learner::Environment& e) {
    return table->at(key_(e), e.evaluation_reward() / (1.0 - s.discount));
  };
  for (int episode = 1; episode <= s.episodes; ++episode) {
    env->reset(rng());
    std::uint64_t state = key_(*env);
    row_of(*env);
    episode_steps.clear();
    for (int t = 0; t < s.steps_per_episode; ++t) {
      const int a = epsilon_greedy(table->find(state), actions, s.exploration, rng);
      const bool terminal = env->step(a).terminal;
      const double r = env->evaluation_reward();  // r_s': the reward of the state reached, as GA-GAIL's
      row_of(*env);
      const std::uint64_t next = key_(*env);
      episode_steps.push_back({state, next, a, r, terminal});
      update(episode_steps.back());
      state = next;
      if (terminal) break;
    }
    // The episode once more from its end (backward replay): a reward found late reaches
    // the states before it in one episode instead of one step per episode.
    for (auto it = episode_steps.rbegin(); it != episode_steps.rend(); ++it) update(*it);
    if (episode % s.snapshot_every == 0 || episode == s.episodes) {
      const QTablePolicy current(table, actions, s.exploration);
      DemonstratorSnapshot snap = score(*tester, current, key_, s, test_rng);
      snap.episodes = episode;
      const auto in_band = [&](double rate) { return rate >= s.imperfect_min_success && rate <= s.imperfect_max_success; };
      // The first snapshot to land in the band is biased towards a lucky score: it must
      // land there again on five times as many fresh episodes.
      if (!imperfect_table && in_band(snap.success_rate)) {
        QLearningSettings confirm = s;
        confirm.test_episodes *= 5;
        if (in_band(score(*tester, current, key_, confirm, test_rng).success_rate)) {
          imperfect_table = std::make_shared<QTablePolicy::Table>(*table);
          imperfect_ = snapshots_.size();
        }
      }
      snapshots_.push_back(snap);
    }
  }
  // The snapshots in a few figures: a rate per snapshot would be thousands of numbers.
  const auto best = std::max_element(snapshots_.begin(), snapshots_.end(),
                                     [](const auto& a, const auto& b) { return a.success_rate < b.success_rate; });
  std::ostringstream rates;
  rates << snapshots_.size() << " snapshots, one every ";
  if (s.snapshot_every > 1) rates << s.snapshot_every << ' ';
  rates << (s.snapshot_every > 1 ? "episodes" : "episode") << ": success rates up to " << best->success_rate
        << " (after " << best->episodes << (best->episodes == 1 ? " episode), " : " episodes), ")
        << snapshots_.back().success_rate << " at the last";
  if (!imperfect_table) {
    throw std::runtime_error("RL demonstrator: no snapshot's success rate lies in [" +
                             learner::number_text(s.imperfect_min_success) + ", " +
                             learner::number_text(s.imperfect_max_success) + "] (" + rates.str() +
                             "); fix: a lower imperfect_min_success (--imperfect-min-success), or snapshots more often");
  }
  perfect_table_ = table;
  action_count_ = actions;
  perfect_policy_ = std::make_shared<const QTablePolicy>(table, actions, s.perfect_exploration);
  imperfect_policy_ = std::make_shared<const QTablePolicy>(imperfect_table, actions, s.exploration);
  const DemonstratorSnapshot perfect = score(*tester, *perfect_policy_, key_, s, test_rng);
  perfect_success_rate_ = perfect.success_rate;
  if (perfect.success_rate < s.perfect_min_success) {
    throw std::runtime_error("RL demonstrator: after " + std::to_string(s.episodes) +
                             " episodes the perfect demonstrator reaches the goal in " +
                             learner::number_text(perfect.success_rate) + " of its test episodes, below " +
                             learner::number_text(s.perfect_min_success) + " (" + rates.str() +
                             "); fix: train for more episodes");
  }
}

RlDemonstrator::RlDemonstrator(const RlDemonstrator& trained, std::function<std::unique_ptr<learner::Environment>()> make)
    : RlDemonstrator(trained) {
  make_ = std::move(make);
}

learner::RecordingPolicy RlDemonstrator::policy(bool perfect, std::uint64_t seed, double perfect_exploration) const {
  if (perfect_exploration > 1) {
    throw std::invalid_argument("RlDemonstrator: perfect_exploration " + std::to_string(perfect_exploration) +
                                " is outside [0, 1] (fix: an epsilon in [0, 1], or < 0 for the settings')");
  }
  auto rng = std::make_shared<std::mt19937_64>(seed);
  // The closure keeps its policy alive (the perfect table at another epsilon is one of its own).
  const std::shared_ptr<const QTablePolicy> p =
      perfect && perfect_exploration >= 0
          ? std::make_shared<const QTablePolicy>(perfect_table_, action_count_, perfect_exploration)
          : perfect ? perfect_policy_ : imperfect_policy_;
  return [p, rng, key = key_](const learner::Environment& env) { return p->action(env, key, *rng); };
}

learner::Demonstrations RlDemonstrator::record(bool perfect, int count, int steps, std::uint64_t seed,
                                               double perfect_exploration) const {
  auto env = make_();
  return learner::record_demonstrations(*env, policy(perfect, seed, perfect_exploration), count, steps, seed);
}

double RlDemonstrator::mean_return(bool perfect, int episodes, int steps, std::uint64_t seed,
                                   double perfect_exploration) const {
  if (episodes < 1 || steps < 1) throw std::invalid_argument("RlDemonstrator::mean_return: episodes and steps must be >= 1");
  auto env = make_();
  const auto act = policy(perfect, seed, perfect_exploration);
  std::mt19937_64 rng(seed);
  double total = 0;
  for (int e = 0; e < episodes; ++e) {
    env->reset(rng());
    for (int t = 0; t < steps; ++t) {
      const bool done = env->step(act(*env)).terminal;
      total += env->evaluation_reward();
      if (done) break;
    }
  }
  return total / episodes;
}

}  // namespace nuno::sim::tasks
