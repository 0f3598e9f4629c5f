// The garments: their outlines on the solver's grid, their folds and the ground truth of
// folding (nuno::sim::fold_truth), checked by folding them in the solver itself with two
// grips carried over each line along an arc, the way nuno-skills folds with two hands.

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "nuno/sim/cloth.hpp"
#include "nuno/sim/garment.hpp"

namespace nuno::sim {
namespace {

constexpr double kDt = 1.0 / 60.0;

void run(Cloth& cloth, double seconds) {
  for (int k = 0, steps = static_cast<int>(std::lround(seconds / kDt)); k < steps; ++k) ASSERT_TRUE(cloth.step(kDt));
}

void settle(Cloth& cloth) {
  run(cloth, 1.0);
  for (int k = 0; k < 300 && !cloth.asleep(); ++k) cloth.step(kDt);
}

Cloth laid_garment(Garment g, const GarmentLayout& layout) {
  Cloth cloth(garment_cloth_settings(g, ClothSettings{}));
  cloth.reset_flat(layout.center_xy_m, layout.yaw_rad, true);
  settle(cloth);
  return cloth;
}

// The line of `fold` on the table: a point on it and its unit normal toward the moving side.
struct TableLine {
  Eigen::Vector2d point, normal;
};
TableLine table_line(const Cloth& cloth, const GridFold& fold, const GarmentLayout& layout) {
  const double half[2] = {0.5 * (cloth.grid_columns() - 1), 0.5 * (cloth.grid_rows() - 1)};
  Eigen::Vector2d local = Eigen::Vector2d::Zero(), normal = Eigen::Vector2d::Zero();
  local[fold.axis] = (fold.at - half[fold.axis]) * cloth.spacing_m();
  normal[fold.axis] = fold.moving_side;
  const Eigen::Rotation2Dd yaw(layout.yaw_rad);
  return {layout.center_xy_m + yaw * local, yaw * normal};
}

// Folds over `line` as two hands would: on the moving side's outer edge at a quarter and
// three quarters along the line, 1 cm in from the edge, carried to their mirror images.
void fold_with_two_grips(Cloth& cloth, const TableLine& line) {
  const Eigen::Vector2d along(-line.normal.y(), line.normal.x());
  const auto x = cloth.positions();
  double t_lo = 1e9, t_hi = -1e9;
  for (const auto& p : x) {
    const double t = (p.head<2>() - line.point).dot(along);
    t_lo = std::min(t_lo, t);
    t_hi = std::max(t_hi, t);
  }
  std::vector<Eigen::Vector3d> picks, drops;
  for (const double share : {0.25, 0.75}) {
    const double t_grip = t_lo + share * (t_hi - t_lo);
    double outer = 0;
    for (const auto& p : x) {
      const Eigen::Vector2d d = p.head<2>() - line.point;
      if (std::abs(d.dot(along) - t_grip) <= cloth.spacing_m()) outer = std::max(outer, d.dot(line.normal));
    }
    ASSERT_GT(outer, 0.01) << "no cloth on the moving side at " << share << " along the line";
    const Eigen::Vector2d pick = line.point + t_grip * along + (outer - 0.01) * line.normal;
    const Eigen::Vector2d drop = line.point + t_grip * along - (outer - 0.01) * line.normal;
    picks.emplace_back(pick.x(), pick.y(), 0.8);
    drops.emplace_back(drop.x(), drop.y(), 0.8);
  }
  ASSERT_TRUE(fold_by_hand(cloth, picks, drops));
}

TEST(GarmentTest, OutlinesAreCutFromTheHandkerchiefsGrid) {
  const Cloth shirt(garment_cloth_settings(Garment::Shirt, ClothSettings{}));
  const Cloth shorts(garment_cloth_settings(Garment::Shorts, ClothSettings{}));
  EXPECT_EQ(shirt.grid_columns(), 17);
  EXPECT_EQ(shirt.grid_rows(), 23);
  EXPECT_EQ(shorts.grid_columns(), 17);
  EXPECT_EQ(shorts.grid_rows(), 21);
  EXPECT_DOUBLE_EQ(shirt.spacing_m(), Cloth().spacing_m());
  // Shirt: 14 x 16 body cells + 2 x 4 x 6 sleeve cells - 2 x 6 neck cells; two triangles each.
  EXPECT_EQ(shirt.triangles().size(), 2u * (14 * 16 + 2 * 4 * 6 - 2 * 6));
  // Shorts: 20 x 16 cells less the 2 x 9 gap between the legs.
  EXPECT_EQ(shorts.triangles().size(), 2u * (20 * 16 - 2 * 9));
  // The gap holds no particle in its middle: the legs' edges either side are apart.
  const int a = shorts.particle_at(0, 9), b = shorts.particle_at(0, 11), gap = shorts.particle_at(0, 10);
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  EXPECT_EQ(gap, -1);
  // A sleeve's edge particle is no body particle's neighbour below the armpit.
  EXPECT_EQ(shirt.particle_at(5, 2), -1);
  EXPECT_GE(shirt.particle_at(12, 2), 0);
}

TEST(GarmentTest, ASpreadGarmentRestsAndIsNotFolded) {
  for (const Garment g : {Garment::Shirt, Garment::Shorts}) {
    const GarmentLayout layout;
    Cloth cloth = laid_garment(g, layout);
    EXPECT_TRUE(cloth.asleep()) << to_string(g);
    const FoldTruth truth = fold_truth(cloth, g, layout);
    EXPECT_FALSE(truth.folded) << to_string(g);
    for (const double d : truth.fold_distances_m) EXPECT_GT(d, 0.05) << to_string(g);
    EXPECT_LT(truth.goal_silhouette_iou, 0.5) << to_string(g);
    // It lies flat on the table top (z = 0.80 m), in one layer.
    for (std::uint32_t p = 0; p < cloth.particle_count(); ++p) ASSERT_LT(std::abs(cloth.positions()[p].z() - 0.80), 0.01);
  }
}

TEST(GarmentTest, TheGoalFoldsAreFoldedByTwoGripsOverEachLine) {
  for (const Garment g : {Garment::Shirt, Garment::Shorts}) {
    for (const GarmentLayout& layout : {GarmentLayout{}, GarmentLayout{{0.39, 0.02}, 0.10}}) {
      Cloth cloth = laid_garment(g, layout);
      std::vector<double> before = fold_truth(cloth, g, layout).fold_distances_m;
      const auto folds = garment_folds(g);
      for (std::size_t f = 0; f < folds.size(); ++f) {
        fold_with_two_grips(cloth, table_line(cloth, folds[f], layout));
        const FoldTruth truth = fold_truth(cloth, g, layout);
        EXPECT_LT(truth.fold_distances_m[f], kFoldedDistance_m) << to_string(g) << " fold " << folds[f].name;
        EXPECT_LT(truth.fold_distances_m[f], 0.3 * before[f]) << to_string(g) << " fold " << folds[f].name;
      }
      const FoldTruth truth = fold_truth(cloth, g, layout);
      EXPECT_TRUE(truth.folded) << to_string(g) << ": iou " << truth.goal_silhouette_iou;
      EXPECT_GT(truth.goal_silhouette_iou, kFoldedIou) << to_string(g);
      std::printf("%s yaw %.2f: iou %.3f, distances", std::string(to_string(g)).c_str(), layout.yaw_rad,
                  truth.goal_silhouette_iou);
      for (const double d : truth.fold_distances_m) std::printf(" %.4f", d);
      std::printf("\n");
    }
  }
}

TEST(GarmentTest, AFoldLeftOutIsNotTheGoal) {
  // The shirt's left side and bottom folded, its right side not.
  const GarmentLayout layout;
  Cloth cloth = laid_garment(Garment::Shirt, layout);
  const auto folds = garment_folds(Garment::Shirt);
  fold_with_two_grips(cloth, table_line(cloth, folds[0], layout));
  fold_with_two_grips(cloth, table_line(cloth, folds[2], layout));
  const FoldTruth truth = fold_truth(cloth, Garment::Shirt, layout);
  EXPECT_FALSE(truth.folded);
  EXPECT_GT(truth.fold_distances_m[1], 0.05);
  EXPECT_LT(truth.goal_silhouette_iou, kFoldedIou);
}

}  // namespace
}  // namespace nuno::sim

namespace nuno::sim {
namespace {

// Not in CI (about a minute): how often two grips per line fold a garment into its goal over
// 42 layouts, shirt and shorts, yaw -0.15..0.15 rad, centre +-2 cm along x; the spread
// docs/benchmarks.md gives for solver changes ("Pick-and-drop under 150 ms"). Run with
//   build/bin/nuno_sim_tests --gtest_also_run_disabled_tests --gtest_filter='*FoldsOverManyLayouts*'
TEST(GarmentTest, DISABLED_FoldsOverManyLayouts) {
  int layouts = 0, folded = 0;
  double iou_sum = 0, iou_min = 1;
  for (const Garment g : {Garment::Shirt, Garment::Shorts})
    for (const double yaw : {-0.15, -0.1, -0.05, 0.0, 0.05, 0.1, 0.15})
      for (const double dx : {-0.02, 0.0, 0.02}) {
        const GarmentLayout layout{GarmentLayout{}.center_xy_m + Eigen::Vector2d(dx, 0), yaw};
        Cloth cloth = laid_garment(g, layout);
        for (const auto& fold : garment_folds(g)) fold_with_two_grips(cloth, table_line(cloth, fold, layout));
        const FoldTruth truth = fold_truth(cloth, g, layout);
        ++layouts;
        folded += truth.folded;
        iou_sum += truth.goal_silhouette_iou;
        iou_min = std::min(iou_min, truth.goal_silhouette_iou);
      }
  std::printf("%d layouts: %d folded, goal silhouette IoU mean %.3f, min %.3f\n", layouts, folded, iou_sum / layouts,
              iou_min);
  EXPECT_GT(folded, layouts / 2);
}

}  // namespace
}  // namespace nuno::sim
