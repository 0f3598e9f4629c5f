#pragma once
// Laying a simulated scene out and waiting for the cloth to settle: nuno sim reset, and nuno
// teach before each folding episode (the paper's "spread by a human").

#include <cstdint>
#include <optional>
#include <string>

#include "cli.hpp"
#include "nuno_msgs/msg/ClothState.h"

namespace nuno::cli {

struct SimReset {
  std::string scene = "flat-green";  // hal::kSceneNames
  std::uint32_t seed = 1;
  std::uint32_t count = 3;      // crumpled: random pick-and-drops
  double timeout_s = 120.0;     // a 50-action crumple takes about 50 s
  bool wait_settled = true;     // false: return once the reset is done
};

struct SimResetOutcome {
  std::optional<nuno_msgs::msg::ClothState> state;  // after the reset (settled when asked); nullopt on failure
  std::string error;                                // why it failed, with the fix
};

/// Sends SimControl RESET_SCENE to the context's robot and waits for the simulation to report
/// it done (and the cloth settled). Prints nothing; Ctrl-C ends the wait with an error.
SimResetOutcome reset_sim_scene(Context& context, const SimReset& reset);

}  // namespace nuno::cli
