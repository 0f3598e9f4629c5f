#pragma once
// A tiny environment for tests: an agent on a 1-D corridor of cells, drawn as a red
// square on an 84 x 84 image; the goal is the rightmost cell, drawn with a green floor.

#include <cstdint>

#include "nuno/learner/environment.hpp"

namespace nuno::learner {

/// Settings of the toy corridor; defaults give 7 cells and a start in the leftmost one.
struct ToyCorridorSettings {
  int cell_count = 7;        // corridor length (>= 2); the goal is cell cell_count - 1
  bool random_start = false;  // true: reset(seed) starts in a seeded random non-goal cell
};

/// Actions: 0 = left, 1 = stay, 2 = right (walls hold the agent in the corridor). Never
/// terminal. Evaluation reward: 1 in the goal cell, otherwise -distance / (cell_count - 1).
class ToyCorridor final : public Environment {
 public:
  /// Throws std::invalid_argument when cell_count < 2 or too many cells to draw (> 12).
  explicit ToyCorridor(ToyCorridorSettings settings = {});

  /// Current cell, 0 .. cell_count - 1.
  int cell() const { return cell_; }

 private:
  int do_action_count() const override { return 3; }
  void do_reset(std::uint64_t seed) override;
  StepResult do_step(int action) override;
  const Observation& do_observation() const override { return image_; }
  bool do_is_goal() const override { return cell_ == settings_.cell_count - 1; }
  double do_evaluation_reward() const override;
  void render();

  ToyCorridorSettings settings_;
  int cell_ = 0;
  Observation image_{};
};

}  // namespace nuno::learner
