#pragma once
// The garments of the paper's folding task — a shirt and a pair of shorts — as outlines cut
// from the cloth solver's grid, the folds that fold each one, and the ground truth of how
// well a garment is folded (docs/folding-task.md defines every figure).
//
// A garment's local frame (Cloth::reset_flat): local x runs along its length, from the hem
// (shirt) or the legs' hems (shorts) at grid column 0 to the collar or waistband; local y
// across it, grid row 0 on the robot's right. Laid with yaw 0, front up, the hem is nearest
// the robot. "Left" and "right" (the fold lines' names too) are always the robot's — world
// +y is left — not the wearer's: a shirt lying front up has the wearer's left sleeve on
// the robot's right.

#include <array>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "nuno/sim/cloth.hpp"
#include "nuno/sim/renderer.hpp"

namespace nuno::sim {

enum class Garment { Shirt, Shorts };

/// Scene and config names, in Garment order.
inline constexpr std::array<std::string_view, 2> kGarmentNames{"shirt", "shorts"};
inline std::string_view to_string(Garment g) { return kGarmentNames[static_cast<std::size_t>(g)]; }
std::optional<Garment> garment_from_string(std::string_view name);

/// The garment's cells on a grid of the handkerchief's spacing (0.35 m / 24 = 14.6 mm),
/// child-sized so that the arms reach every fold (the table's near edge is at x = 0.25 m,
/// grasps reach to x = 0.50): shirt 16 x 22 cells (0.23 m long, 0.32 m across the sleeves,
/// body 14 cells = 0.20 m wide, sleeves 6 cells = 0.09 m deep, a neck cut 2 x 6 cells);
/// shorts 16 x 20 cells (0.23 m x 0.29 m, legs below column 9 with a 2-cell gap between them).
ClothOutline garment_outline(Garment g);

/// `base` (the world's table, the solver's tuning) made into the garment: its outline and mass.
ClothSettings garment_cloth_settings(Garment g, const ClothSettings& base);

/// Front and back colours (the outside and the inside of the fabric): saturated, far from
/// the table's blue-grey and the robot's greys, as the handkerchief's red and green are.
Rgb garment_front_color(Garment g);
Rgb garment_back_color(Garment g);

/// One fold in the garment's grid: the line local x = at (axis 0) or local y = at (axis 1),
/// in grid places (half-integers allowed); the side with coordinates below the line
/// (moving_side -1) or above it (+1) is laid over the other, mirrored.
struct GridFold {
  std::string_view name;  // as nuno-perception names its fold lines
  int axis = 0;
  double at = 0;
  int moving_side = -1;
};

/// The folds that fold the garment, in the order the goal needs (the order matters where
/// one fold changes the shape the next line is found from: docs/folding-task.md):
/// shirt: left-side and right-side (either first), then bottom-half; shorts: centre and
/// bottom-half, in either order.
std::span<const GridFold> garment_folds(Garment g);

/// Where a garment lies flat: the arguments given to Cloth::reset_flat.
struct GarmentLayout {
  Eigen::Vector2d center_xy_m{0.385, 0.0};
  double yaw_rad = 0;
};

/// The table-plane positions (world x, y) every particle would have if the garment, laid out
/// flat as `layout` says, were folded perfectly by garment_folds(): each particle's grid place
/// mirrored by every fold it lies on the moving side of, then laid as reset_flat lays it.
std::vector<Eigen::Vector2d> folded_goal_xy(const Cloth& cloth, Garment g, const GarmentLayout& layout);
/// The same from the particles' grid places (Cloth::grid_column, grid_row), the grid's places
/// (grid_columns, grid_rows) and its spacing.
std::vector<Eigen::Vector2d> folded_goal_xy(std::span<const int> grid_columns, std::span<const int> grid_rows, int columns,
                                            int rows, double spacing_m, Garment g, const GarmentLayout& layout);

/// How folded the garment is, from the simulation's own particles.
struct FoldTruth {
  /// Per garment_folds() entry: the mean table-plane distance between each particle on the
  /// moving side and its mirror particle across the line (the grid place mirrored, where
  /// the garment has one), metres. About 0 once that fold is made; about the mean distance
  /// to the line times two while the garment lies spread.
  std::vector<double> fold_distances_m;
  /// The garment's silhouette seen from above against the perfectly folded one's
  /// (folded_goal_xy, turned and shifted in the table plane to fit the particles best):
  /// intersection over union, 0..1. Pose-free: a folded garment lying turned is folded.
  double goal_silhouette_iou = 0;
  /// The success rule of docs/folding-task.md: goal_silhouette_iou >= kFoldedIou and every
  /// fold distance <= kFoldedDistance_m.
  bool folded = false;
};
inline constexpr double kFoldedIou = 0.70;
inline constexpr double kFoldedDistance_m = 0.04;

/// The garment's FoldTruth. `positions_m` and the grid places are the cloth's particles
/// (Cloth::positions, grid_column, grid_row); `goal_xy` is folded_goal_xy's; `scratch` is
/// reused between calls. Silhouettes are sampled on a 2.5 mm grid.
FoldTruth fold_truth(std::span<const Eigen::Vector3d> positions_m, std::span<const int> grid_columns,
                     std::span<const int> grid_rows, int columns, int rows, std::span<const GridFold> folds,
                     std::span<const std::array<std::uint32_t, 3>> triangles, std::span<const Eigen::Vector2d> goal_xy,
                     std::vector<std::uint8_t>& scratch);
/// The same for a Cloth (tests, tools).
FoldTruth fold_truth(const Cloth& cloth, Garment g, const GarmentLayout& layout);

/// Folds `cloth` as hands would, without a robot (tests, tools, benchmarks): grips the
/// particles within 2 cm of each of `picks` (world, z ignored: the cloth's top there), turns
/// them in 2 s half a circle about the fold line (the perpendicular bisector of pick and
/// drop) onto `drops`, 1 cm higher than they started, lets go and lets the cloth settle (at
/// most 6 s).
/// False, the cloth untouched, when a pick has no particle within 2 cm or the lengths differ.
bool fold_by_hand(Cloth& cloth, std::span<const Eigen::Vector3d> picks, std::span<const Eigen::Vector3d> drops);

}  // namespace nuno::sim
