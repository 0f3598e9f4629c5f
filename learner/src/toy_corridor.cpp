#include "nuno/learner/toy_corridor.hpp"

#include <algorithm>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>

namespace nuno::learner {
namespace {

constexpr int kCellPitch_px = 6;   // horizontal distance between cell centres
constexpr int kSquare_px = 6;      // the agent's square
constexpr int kMaxCells = kObservationWidth_px / kCellPitch_px - 2;

void fill(Observation& image, int row0, int col0, int rows, int cols, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  for (int row = std::max(row0, 0); row < std::min(row0 + rows, kObservationHeight_px); ++row) {
    for (int col = std::max(col0, 0); col < std::min(col0 + cols, kObservationWidth_px); ++col) {
      auto* px = &image[(static_cast<std::size_t>(row) * kObservationWidth_px + col) * kObservationChannels];
      px[0] = r;
      px[1] = g;
      px[2] = b;
    }
  }
}

}  // namespace

ToyCorridor::ToyCorridor(ToyCorridorSettings settings) : settings_(settings) {
  if (settings_.cell_count < 2 || settings_.cell_count > kMaxCells) {
    throw std::invalid_argument("ToyCorridor: cell_count " + std::to_string(settings_.cell_count) +
                                " must be in 2.." + std::to_string(kMaxCells));
  }
  render();
}

void ToyCorridor::do_reset(std::uint64_t seed) {
  cell_ = 0;
  if (settings_.random_start) {
    std::mt19937_64 rng(seed);
    cell_ = static_cast<int>(rng() % static_cast<std::uint64_t>(settings_.cell_count - 1));
  }
  render();
}

StepResult ToyCorridor::do_step(int action) {
  cell_ = std::clamp(cell_ + (action - 1), 0, settings_.cell_count - 1);
  render();
  return {};
}

double ToyCorridor::do_evaluation_reward() const {
  const int last = settings_.cell_count - 1;
  if (cell_ == last) return 1.0;
  return -static_cast<double>(last - cell_) / last;
}

void ToyCorridor::render() {
  fill(image_, 0, 0, kObservationHeight_px, kObservationWidth_px, 40, 40, 40);
  const int row0 = kObservationHeight_px / 2 - kSquare_px / 2;
  const int last = settings_.cell_count - 1;
  // The goal cell's floor, so that a goal state looks different from every other state.
  fill(image_, row0 + kSquare_px, kCellPitch_px * (last + 1) - 1, 3, kSquare_px + 2, 0, 200, 0);
  fill(image_, row0, kCellPitch_px * (cell_ + 1), kSquare_px, kSquare_px, 220, 30, 30);
}

}  // namespace nuno::learner
