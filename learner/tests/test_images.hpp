#pragma once
// Synthetic observation sets for the network tests: coloured squares of random size and
// place on a dim noisy background, seeded.

#include <algorithm>
#include <random>
#include <vector>

#include "nuno/learner/observation.hpp"

namespace nuno::learner::testing {

enum class Colour { kRed, kGreen, kBlue };

/// `count` images, each with one square of `colour` (10..24 px) somewhere on grey noise.
inline std::vector<Observation> coloured_squares(Colour colour, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> noise(0, 70), bright(190, 255), dark(0, 60), side(10, 24);
  std::vector<Observation> out(static_cast<std::size_t>(count));
  for (auto& image : out) {
    for (auto& byte : image) byte = static_cast<std::uint8_t>(noise(rng));
    const int s = side(rng);
    const int row0 = std::uniform_int_distribution<int>(0, kObservationHeight_px - s)(rng);
    const int col0 = std::uniform_int_distribution<int>(0, kObservationWidth_px - s)(rng);
    const int lit = colour == Colour::kRed ? 0 : colour == Colour::kGreen ? 1 : 2;
    for (int row = row0; row < row0 + s; ++row) {
      for (int col = col0; col < col0 + s; ++col) {
        auto* px = &image[(static_cast<std::size_t>(row) * kObservationWidth_px + col) * kObservationChannels];
        for (int c = 0; c < 3; ++c) px[c] = static_cast<std::uint8_t>(c == lit ? bright(rng) : dark(rng));
      }
    }
  }
  return out;
}

/// Pointers to images [first, first + n) of `images`, wrapping around.
inline std::vector<const Observation*> refs(const std::vector<Observation>& images, std::size_t first, std::size_t n) {
  std::vector<const Observation*> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = &images[(first + i) % images.size()];
  return out;
}

}  // namespace nuno::learner::testing
