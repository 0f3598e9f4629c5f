// Environment steps per second of the benchmark tasks, rendering every 84 x 84 observation
// (the learner reads one after every step), with uniformly random actions. A figure, not
// an assertion.
//
//   build/bin/nuno_sim_tasks_bench [steps]      (default 200000)

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "nuno/sim/tasks/pick_and_place.hpp"
#include "nuno/sim/tasks/twice_reaching.hpp"

namespace {

// Steps `env` with random actions, resetting every `episode_steps`; prints steps per second.
void measure(const char* name, nuno::learner::Environment& env, long steps, long episode_steps) {
  std::mt19937_64 rng(1);
  unsigned checksum = 0;  // reads the image so that nothing is optimised away
  const auto actions = static_cast<std::uint64_t>(env.action_count());
  const auto start = std::chrono::steady_clock::now();
  for (long i = 0; i < steps; ++i) {
    if (i % episode_steps == 0) env.reset(rng());
    env.step(static_cast<int>(rng() % actions));
    checksum += env.observation()[static_cast<std::size_t>(i) % env.observation().size()];
  }
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  std::printf("%-15s %ld steps with rendering in %.3f s: %.0f steps/s (checksum %u)\n", name, steps, elapsed.count(),
              steps / elapsed.count(), checksum);
}

}  // namespace

int main(int argc, char** argv) {
  const long steps = argc > 1 ? std::atol(argv[1]) : 200000;
  if (steps < 1) {
    std::fprintf(stderr, "usage: %s [steps > 0]\n", argv[0]);
    return 2;
  }
  nuno::sim::tasks::TwiceReaching twice;
  measure("twice-reaching", twice, steps, 300);  // T = 300 as in the paper's table
  nuno::sim::tasks::PickAndPlace pick;
  measure("pick-and-place", pick, steps, 150);  // T = 150
  return 0;
}
