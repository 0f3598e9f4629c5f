// A policy's trial on the run's task: shared by eval (the success table) and train
// (--test-trials, the paper's learning curves).

#include "learner_app.hpp"
#include "nuno/perception/scene_watch.hpp"

namespace nuno::learner_app {

Trial run_trial(TaskRobot& robot, std::uint64_t seed, const learner::Generator& policy, int steps, std::mt19937_64& rng) {
  learner::Environment& env = robot.environment();
  env.reset(seed);
  Trial t;
  const auto take_frame = [&] {
    t.frames_rgb.push_back(perception::rgb8_view(robot.image()).clone());
    t.measure.push_back(robot.measure());
  };
  take_frame();
  if (env.is_goal()) t.goal_reached_at_step = 0;
  for (; t.steps < steps; ++t.steps) {
    const int action = policy.sample_action(env.observation(), rng);
    const learner::StepResult r = env.step(action);
    if (r.aborted) {
      t.abort_reason = r.abort_reason;
      return t;
    }
    t.actions.push_back(action);
    take_frame();
    if (t.goal_reached_at_step < 0 && env.is_goal()) t.goal_reached_at_step = t.steps + 1;
  }
  t.success = env.is_goal();
  return t;
}

}  // namespace nuno::learner_app
