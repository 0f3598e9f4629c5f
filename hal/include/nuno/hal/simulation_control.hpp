#pragma once
// What only a simulation can do. A driver that is a simulation also implements this
// interface; the HAL service serves rt/<robot>/sim/... topics only for such a driver, so
// nothing else ever depends on the simulation being there. Plain types only: no simulator
// or message type appears here (docs/simulation.md defines every figure).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "nuno/hal/driver.hpp"

namespace nuno::hal {

/// How a scene reset lays out the cloth.
enum class SceneKind {
  FlatGreen,  // flat on the table, back (green) up
  FlatRed,    // flat on the table, front (red) up
  Crumpled,   // flat green-up, then `count` random pick-and-drops from `seed`
  Shirt,      // the folding task's shirt spread on the table, front up (`seed` 0: straight; others: turned and shifted)
  Shorts,     // the folding task's shorts, likewise
};

/// The scene names of SimControl's `scene` field, in SceneKind order.
inline constexpr std::array<std::string_view, 5> kSceneNames{"flat-green", "flat-red", "crumpled", "shirt", "shorts"};

inline std::string_view to_string(SceneKind kind) { return kSceneNames[static_cast<std::size_t>(kind)]; }

/// The scene kind of a name in kSceneNames; nullopt for any other name.
inline std::optional<SceneKind> scene_kind_from_string(std::string_view name) {
  for (std::size_t k = 0; k < kSceneNames.size(); ++k)
    if (kSceneNames[k] == name) return static_cast<SceneKind>(k);
  return std::nullopt;
}

/// A scene reset: the robot back to its initial pose, then the cloth laid out.
struct SceneReset {
  SceneKind kind = SceneKind::FlatGreen;
  std::uint64_t seed = 0;  // Crumpled: the same seed gives the same cloth; Shirt, Shorts: 0 straight, others turned and shifted
  int count = 3;           // Crumpled: random pick-and-drops (0..kMaxCrumpleActions; the paper's reset is 3)
  static constexpr int kMaxCrumpleActions = 50;
};

/// Ground truth about the cloth that only a simulation has (nuno_msgs/ClothState).
struct ClothStateSample {
  double stamp_s = 0;              // simulation time of the cloth state (and of the render)
  double red_share_of_cloth = 0;   // head camera: front pixels / (front + back) cloth pixels; 0 when none shows
  double red_share_of_image = 0;   // head camera: front pixels / all pixels of the image
  double front_up_share = 0;       // area-weighted share of cloth triangles whose front normal has z > 0
  double covered_area_m2 = 0;      // table-top area under the cloth, seen from above
  double max_speed_mps = 0;        // fastest particle
  bool settled = false;            // at rest (asleep) and not grasped
  bool grasped = false;            // a gripper holds the cloth
  std::vector<std::string> grasped_by;  // the hands holding it (lhand, rhand)
  std::uint32_t fallen_cloth_put_back = 0;  // times it came to rest off the table and was put back (SimSettings)
  int particles_per_side = 0;      // n of the handkerchief's grid; 0 for a garment
  std::vector<double> positions_m;  // particle positions, world frame, metres (3 per particle: x y z)
  // Garments only (empty, 0 and false for the handkerchief): docs/folding-task.md.
  std::vector<std::string> fold_names;  // the garment's goal folds, in order
  std::vector<double> fold_distances_m;  // per goal fold: moving-side particles' mean distance to their mirror particles
  double goal_silhouette_iou = 0;       // silhouette from above against the perfectly folded garment's
  bool folded = false;                  // the success rule on the two
};

class SimulationControl {
 public:
  virtual ~SimulationControl() = default;
  /// Robot back to its initial pose at rest, trajectories aborted ("reset"), grippers open
  /// (a cloth they held is let go).
  virtual Status reset_robot() = 0;
  /// Robot reset, then the cloth laid out as `reset` says. Blocks until done (a crumple
  /// computes its pick-and-drops first: about a second of wall time per action). Fails
  /// with a reason, changing nothing, when `reset.count` is outside 0..kMaxCrumpleActions.
  virtual Status reset_scene(const SceneReset& reset) = 0;
  /// Fills `out` with the cloth's latest state; false when the simulation has no cloth.
  /// Sizes `out` on first use. May render the camera (a few ms) when the scene changed
  /// since the last image.
  virtual bool read_cloth_state(ClothStateSample& out) = 0;
  /// Simulated seconds per wall second since the last call (for HalState and benchmarks).
  virtual double real_time_factor() = 0;
};

}  // namespace nuno::hal
