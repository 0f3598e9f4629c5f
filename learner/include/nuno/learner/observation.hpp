#pragma once
// The learner's view of a state: an 84 x 84 RGB image, as in the paper's tables
// ("Input state is a 84 x 84 px color image", 21,168 dimensions).

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace nuno::learner {

inline constexpr int kObservationHeight_px = 84;
inline constexpr int kObservationWidth_px = 84;
inline constexpr int kObservationChannels = 3;  // R, G, B
inline constexpr std::size_t kObservationBytes =
    std::size_t{kObservationHeight_px} * kObservationWidth_px * kObservationChannels;  // 21,168

/// One observation: rgb8, row-major, channels last (HWC), row 0 at the top:
/// byte (row * 84 + col) * 3 + channel. The networks scale it to [0, 1].
using Observation = std::array<std::uint8_t, kObservationBytes>;

/// A minibatch of observations by reference (no copies): the networks read each one once.
using ObservationRefs = std::span<const Observation* const>;

}  // namespace nuno::learner
