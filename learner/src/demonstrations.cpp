#include "nuno/learner/demonstrations.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <numeric>
#include <stdexcept>

#include "nuno/learner/files.hpp"

namespace nuno::learner {
namespace {

// File layout (little-endian, as written on the machines nuno runs on):
//   "NUNODEMO" u32 version u32 trajectory_count, then per trajectory
//   u32 step_count n, u8 terminal, (n + 1) x 21,168 bytes of states, n x i32 actions,
//   (n + 1) x u8 goal flags, (n + 1) x f64 evaluation rewards.
constexpr char kMagic[8] = {'N', 'U', 'N', 'O', 'D', 'E', 'M', 'O'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint32_t kMaxSteps = 1u << 20;  // refuses a corrupt count before allocating

template <typename T>
void put(std::ostream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof value);
}

template <typename T>
void put_array(std::ostream& out, const std::vector<T>& values) {
  out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(T)));
}

struct Reader {
  std::ifstream in;
  std::string file;
  void read(void* dst, std::size_t bytes, const char* what) {
    in.read(static_cast<char*>(dst), static_cast<std::streamsize>(bytes));
    if (!in) {
      throw std::runtime_error("load_demonstrations: " + file + " ends inside " + what +
                               "; the file is truncated: record or copy it again");
    }
  }
  template <typename T>
  T get(const char* what) {
    T v;
    read(&v, sizeof v, what);
    return v;
  }
};

}  // namespace

double Trajectory::evaluation_return() const {
  return evaluation_reward.size() < 2 ? 0.0 : std::accumulate(evaluation_reward.begin() + 1, evaluation_reward.end(), 0.0);
}

void Trajectory::validate(const std::string& what, int action_count) const {
  const std::size_t n = actions.size();
  if (states.size() != n + 1 || goal.size() != n + 1 || evaluation_reward.size() != n + 1) {
    throw std::invalid_argument(what + ": a trajectory of " + std::to_string(n) + " actions needs " + std::to_string(n + 1) +
                                " states, goal flags and evaluation rewards; has " + std::to_string(states.size()) + ", " +
                                std::to_string(goal.size()) + ", " + std::to_string(evaluation_reward.size()));
  }
  if (action_count > 0) {
    for (int a : actions) {
      if (a < 0 || a >= action_count) {
        throw std::invalid_argument(what + ": action " + std::to_string(a) + " is outside 0.." +
                                    std::to_string(action_count - 1) +
                                    "; the demonstrations were recorded in another task");
      }
    }
  }
}

std::size_t Demonstrations::step_count() const {
  std::size_t n = 0;
  for (const auto& t : trajectories) n += t.step_count();
  return n;
}

double Demonstrations::mean_evaluation_return() const {
  if (trajectories.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& t : trajectories) sum += t.evaluation_return();
  return sum / static_cast<double>(trajectories.size());
}

void Demonstrations::validate(const std::string& what, int action_count) const {
  if (trajectories.empty() || step_count() == 0) {
    throw std::invalid_argument(what + ": the demonstrations hold no steps; record demonstrations first");
  }
  for (std::size_t i = 0; i < trajectories.size(); ++i) {
    trajectories[i].validate(what + " (trajectory " + std::to_string(i) + ")", action_count);
  }
}

void save_demonstrations(const Demonstrations& demonstrations, const std::filesystem::path& path) {
  demonstrations.validate("save_demonstrations(" + path.string() + ")");
  try {
    write_file_whole(path, [&](std::ostream& out) {
      out.write(kMagic, sizeof kMagic);
      put(out, kVersion);
      put(out, static_cast<std::uint32_t>(demonstrations.trajectories.size()));
      for (const auto& t : demonstrations.trajectories) {
        put(out, static_cast<std::uint32_t>(t.step_count()));
        put(out, static_cast<std::uint8_t>(t.terminal));
        for (const auto& s : t.states) out.write(reinterpret_cast<const char*>(s.data()), kObservationBytes);
        const std::vector<std::int32_t> actions(t.actions.begin(), t.actions.end());
        put_array(out, actions);
        put_array(out, t.goal);
        put_array(out, t.evaluation_reward);
      }
    });
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("save_demonstrations: ") + e.what());
  }
}

Demonstrations load_demonstrations(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) {
    throw std::runtime_error("load_demonstrations: demonstration file " + path.string() +
                             " does not exist; record demonstrations first or fix the path");
  }
  Reader r{std::ifstream(path, std::ios::binary), path.string()};
  if (!r.in) throw std::runtime_error("load_demonstrations: cannot open " + path.string() + " (permissions?)");
  char magic[sizeof kMagic] = {};
  r.in.read(magic, sizeof magic);
  if (!r.in || std::memcmp(magic, kMagic, sizeof kMagic) != 0) {
    throw std::runtime_error("load_demonstrations: " + path.string() +
                             " is not a nuno demonstration file (it does not start with NUNODEMO)");
  }
  const auto version = r.get<std::uint32_t>("the header");
  if (version != kVersion) {
    throw std::runtime_error("load_demonstrations: " + path.string() + " is format version " + std::to_string(version) +
                             ", this build reads version " + std::to_string(kVersion) + "; record it again");
  }
  Demonstrations out;
  const auto count = r.get<std::uint32_t>("the header");
  for (std::uint32_t i = 0; i < count; ++i) {
    Trajectory t;
    const auto n = r.get<std::uint32_t>("a trajectory header");
    if (n > kMaxSteps) {
      throw std::runtime_error("load_demonstrations: " + path.string() + " claims a trajectory of " + std::to_string(n) +
                               " steps; the file is corrupt: record it again");
    }
    t.terminal = r.get<std::uint8_t>("a trajectory header") != 0;
    t.states.resize(n + 1);
    for (auto& s : t.states) r.read(s.data(), kObservationBytes, "the states");
    std::vector<std::int32_t> actions(n);
    r.read(actions.data(), n * sizeof(std::int32_t), "the actions");
    t.actions.assign(actions.begin(), actions.end());
    t.goal.resize(n + 1);
    r.read(t.goal.data(), n + 1, "the goal flags");
    t.evaluation_reward.resize(n + 1);
    r.read(t.evaluation_reward.data(), (n + 1) * sizeof(double), "the evaluation rewards");
    out.trajectories.push_back(std::move(t));
  }
  if (r.in.peek() != std::char_traits<char>::eof()) {
    throw std::runtime_error("load_demonstrations: " + path.string() +
                             " has bytes after its last trajectory; the file is corrupt: record it again");
  }
  out.validate("load_demonstrations(" + path.string() + ")");
  return out;
}

Demonstrations record_demonstrations(Environment& env, const RecordingPolicy& policy, int count, int steps,
                                     std::uint64_t seed) {
  if (count < 1 || steps < 1) {
    throw std::invalid_argument("record_demonstrations: count and steps must be >= 1 (got " + std::to_string(count) +
                                ", " + std::to_string(steps) + ")");
  }
  Demonstrations out;
  for (int i = 0; i < count; ++i) {
    Trajectory t;
    env.reset(seed + static_cast<std::uint64_t>(i));
    auto note = [&] {
      t.states.push_back(env.observation());
      t.goal.push_back(env.is_goal());
      t.evaluation_reward.push_back(env.evaluation_reward());
    };
    note();
    for (int step = 0; step < steps && !t.terminal; ++step) {
      const int a = policy(env);
      const StepResult r = env.step(a);
      if (r.aborted) break;  // the trajectory ends at its last good state
      t.actions.push_back(a);
      t.terminal = r.terminal;
      note();
    }
    if (t.step_count() > 0) out.trajectories.push_back(std::move(t));
  }
  return out;
}

const char* goal_label_selection_name(GoalLabelSelection selection) {
  switch (selection) {
    case GoalLabelSelection::kAllGoalStates: return "all-goal-states";
    case GoalLabelSelection::kLastFramesOfBest: return "last-frames-of-best";
    case GoalLabelSelection::kOneBestGoalState: return "one-best-goal-state";
  }
  return "?";
}

GoalLabelSelection parse_goal_label_selection(const std::string& name) {
  for (auto s : {GoalLabelSelection::kAllGoalStates, GoalLabelSelection::kLastFramesOfBest,
                 GoalLabelSelection::kOneBestGoalState}) {
    if (name == goal_label_selection_name(s)) return s;
  }
  throw std::invalid_argument("goal label selection '" + name +
                              "' is unknown; use all-goal-states, last-frames-of-best or one-best-goal-state");
}

std::vector<StateIndex> select_goal_states(const Demonstrations& demonstrations, GoalLabelSelection selection,
                                           int best_count) {
  std::vector<StateIndex> out;
  const auto& ts = demonstrations.trajectories;
  switch (selection) {
    case GoalLabelSelection::kAllGoalStates:
      for (std::size_t t = 0; t < ts.size(); ++t) {
        for (std::size_t i = 0; i < ts[t].goal.size(); ++i) {
          if (ts[t].goal[i]) out.push_back({t, i});
        }
      }
      break;
    case GoalLabelSelection::kLastFramesOfBest: {
      if (best_count < 1) throw std::invalid_argument("select_goal_labels: best_count must be >= 1");
      std::vector<std::size_t> order;
      for (std::size_t i = 0; i < ts.size(); ++i) {
        if (std::any_of(ts[i].goal.begin(), ts[i].goal.end(), [](auto g) { return g != 0; })) order.push_back(i);
      }
      std::stable_sort(order.begin(), order.end(),
                       [&](std::size_t a, std::size_t b) { return ts[a].evaluation_return() > ts[b].evaluation_return(); });
      order.resize(std::min(order.size(), static_cast<std::size_t>(best_count)));
      for (std::size_t t : order) {
        const std::size_t n = ts[t].goal.size();
        for (std::size_t k = n >= 2 ? n - 2 : 0; k < n; ++k) out.push_back({t, k});
      }
      break;
    }
    case GoalLabelSelection::kOneBestGoalState: {
      bool found = false;
      StateIndex best;
      double best_reward = 0.0;
      for (std::size_t t = 0; t < ts.size(); ++t) {
        for (std::size_t i = 0; i < ts[t].goal.size(); ++i) {
          if (ts[t].goal[i] && (!found || ts[t].evaluation_reward[i] > best_reward)) {
            found = true;
            best = {t, i};
            best_reward = ts[t].evaluation_reward[i];
          }
        }
      }
      if (found) out.push_back(best);
      break;
    }
  }
  if (out.empty()) {
    throw std::invalid_argument(std::string("select_goal_labels(") + goal_label_selection_name(selection) +
                                "): no demonstration reaches a goal state, so there is no goal label; record "
                                "demonstrations of which at least one reaches the goal");
  }
  return out;
}

std::vector<Observation> select_goal_labels(const Demonstrations& demonstrations, GoalLabelSelection selection,
                                            int best_count) {
  std::vector<Observation> out;
  for (const StateIndex& s : select_goal_states(demonstrations, selection, best_count)) {
    out.push_back(demonstrations.trajectories[s.trajectory].states[s.state]);
  }
  return out;
}

}  // namespace nuno::learner
