#pragma once
// The paper's imperfect demonstrator for a simulation task: the task's scripted action, or,
// with probability `mistake_probability` at each step, a uniformly random one.

#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>

#include "nuno/learner/demonstrations.hpp"

namespace nuno::sim::tasks {

/// `Task` has scripted_action() and is a learner::Environment. `caller` names the function
/// in the error for a probability outside [0, 1].
template <typename Task>
learner::Demonstrations record_scripted_demonstrations(Task& env, double mistake_probability, int count, int steps,
                                                       std::uint64_t seed, const std::string& caller) {
  if (!(mistake_probability >= 0.0 && mistake_probability <= 1.0)) {
    throw std::invalid_argument(caller + ": mistake_probability = " + std::to_string(mistake_probability) +
                                ": must be in [0, 1]");
  }
  std::mt19937_64 rng(seed);
  const auto policy = [&](const learner::Environment&) {
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;  // uniform in [0, 1)
    if (u < mistake_probability) return static_cast<int>(rng() % static_cast<std::uint64_t>(env.action_count()));
    return env.scripted_action();
  };
  return learner::record_demonstrations(env, policy, count, steps, seed);
}

}  // namespace nuno::sim::tasks
