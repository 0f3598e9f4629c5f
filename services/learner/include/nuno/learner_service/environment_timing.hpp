#pragma once
// Where a task environment's wall time went (HandkerchiefEnvironment, FoldingEnvironment):
// nuno train's metrics.csv columns reset_seconds, skill_seconds, skill_planning_seconds and
// scene_seconds.

namespace nuno::learner_service {

/// Summed since the environment's construction.
struct EnvironmentTiming {
  double reset_s = 0;          // episode resets: the random pick-and-drops or the lay-out, and their scene
  double step_skill_s = 0;     // steps: SkillRequest to SkillResult (planning, motion, settle wait)
  double step_planning_s = 0;  // ... of which the skill service planned (SkillResult.planning_s)
  double step_scene_s = 0;     // steps: SkillResult to the next image with its candidates (and fold lines)
  int resets = 0, steps = 0;

  /// This minus `earlier`: the time between two readings.
  EnvironmentTiming since(const EnvironmentTiming& earlier) const {
    return {.reset_s = reset_s - earlier.reset_s,
            .step_skill_s = step_skill_s - earlier.step_skill_s,
            .step_planning_s = step_planning_s - earlier.step_planning_s,
            .step_scene_s = step_scene_s - earlier.step_scene_s,
            .resets = resets - earlier.resets,
            .steps = steps - earlier.steps};
  }
  void add(const EnvironmentTiming& other) {
    reset_s += other.reset_s, step_skill_s += other.step_skill_s, step_planning_s += other.step_planning_s;
    step_scene_s += other.step_scene_s, resets += other.resets, steps += other.steps;
  }
};

}  // namespace nuno::learner_service
