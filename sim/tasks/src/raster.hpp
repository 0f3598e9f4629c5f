#pragma once
// Private to sim/tasks: the few drawing primitives the benchmark tasks need on an 84 x 84
// RGB learner::Observation (HWC, row 0 at the top). Everything clips to the image.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "nuno/learner/observation.hpp"

namespace nuno::sim::tasks::raster {

struct Rgb {
  std::uint8_t r, g, b;
};

inline void set(learner::Observation& image, int row, int col, Rgb c) {
  auto* px = &image[(static_cast<std::size_t>(row) * learner::kObservationWidth_px + col) * learner::kObservationChannels];
  px[0] = c.r;
  px[1] = c.g;
  px[2] = c.b;
}

inline void fill(learner::Observation& image, Rgb c) {
  for (int row = 0; row < learner::kObservationHeight_px; ++row) {
    for (int col = 0; col < learner::kObservationWidth_px; ++col) set(image, row, col, c);
  }
}

/// Axis-aligned rectangle [row0, row1) x [col0, col1).
inline void rectangle(learner::Observation& image, int row0, int col0, int row1, int col1, Rgb c) {
  for (int row = std::max(row0, 0); row < std::min(row1, learner::kObservationHeight_px); ++row) {
    for (int col = std::max(col0, 0); col < std::min(col1, learner::kObservationWidth_px); ++col) set(image, row, col, c);
  }
}

/// Every pixel whose centre lies within `radius` px of (row, col) (pixel coordinates, centres at +0.5).
inline void disc(learner::Observation& image, double row, double col, double radius, Rgb c) {
  const int r0 = std::max(0, static_cast<int>(std::floor(row - radius)));
  const int r1 = std::min(learner::kObservationHeight_px - 1, static_cast<int>(std::ceil(row + radius)));
  const int c0 = std::max(0, static_cast<int>(std::floor(col - radius)));
  const int c1 = std::min(learner::kObservationWidth_px - 1, static_cast<int>(std::ceil(col + radius)));
  for (int y = r0; y <= r1; ++y) {
    for (int x = c0; x <= c1; ++x) {
      const double dy = y + 0.5 - row, dx = x + 0.5 - col;
      if (dy * dy + dx * dx <= radius * radius) set(image, y, x, c);
    }
  }
}

/// A segment of half-width `half_width` px from (row0, col0) to (row1, col1), round caps.
inline void thick_line(learner::Observation& image, double row0, double col0, double row1, double col1,
                       double half_width, Rgb c) {
  const int r_lo = std::max(0, static_cast<int>(std::floor(std::min(row0, row1) - half_width)));
  const int r_hi = std::min(learner::kObservationHeight_px - 1, static_cast<int>(std::ceil(std::max(row0, row1) + half_width)));
  const int c_lo = std::max(0, static_cast<int>(std::floor(std::min(col0, col1) - half_width)));
  const int c_hi = std::min(learner::kObservationWidth_px - 1, static_cast<int>(std::ceil(std::max(col0, col1) + half_width)));
  const double dr = row1 - row0, dc = col1 - col0, length2 = dr * dr + dc * dc;
  for (int y = r_lo; y <= r_hi; ++y) {
    for (int x = c_lo; x <= c_hi; ++x) {
      const double py = y + 0.5 - row0, px = x + 0.5 - col0;
      const double t = length2 > 0 ? std::clamp((py * dr + px * dc) / length2, 0.0, 1.0) : 0.0;
      const double ey = py - t * dr, ex = px - t * dc;
      if (ey * ey + ex * ex <= half_width * half_width) set(image, y, x, c);
    }
  }
}

/// The decimal digits of `value` (>= 0) in a 3 x 5 pixel font, each font pixel a
/// `scale` x `scale` square, one font pixel between digits; (row, col) is the top-left corner.
inline void number(learner::Observation& image, int row, int col, int value, int scale, Rgb c) {
  // Rows of each digit, top to bottom, 3 bits each (4 = left column).
  static constexpr std::uint8_t kFont[10][5] = {
      {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
      {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7}};
  const std::string digits = std::to_string(std::max(value, 0));
  for (std::size_t d = 0; d < digits.size(); ++d) {
    const int left = col + static_cast<int>(d) * 4 * scale;
    for (int y = 0; y < 5; ++y) {
      for (int x = 0; x < 3; ++x) {
        if ((kFont[digits[d] - '0'][y] >> (2 - x) & 1) == 0) continue;
        rectangle(image, row + y * scale, left + x * scale, row + (y + 1) * scale, left + (x + 1) * scale, c);
      }
    }
  }
}

}  // namespace nuno::sim::tasks::raster
