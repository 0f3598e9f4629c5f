// Fold lines on garments the simulator draws: where the lines lie against the garment's own
// particles, and the closed loop — the lines perception finds, folded by hand in the cloth
// solver, fold the shirt and the shorts to their goals, and the wrong order does not.

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nuno/perception/fold_lines.hpp"
#include "nuno/sim/garment.hpp"
#include "scene.hpp"

namespace nuno::perception {
namespace {

constexpr double kDt = 1.0 / 60.0;

class FoldLinesTest : public ::testing::Test {
 protected:
  static sim::Cloth spread(sim::Garment g, const sim::GarmentLayout& layout) {
    sim::Cloth cloth(sim::garment_cloth_settings(g, sim::ClothSettings{}));
    cloth.reset_flat(layout.center_xy_m, layout.yaw_rad, true);
    for (int k = 0; k < 600 && !cloth.asleep(); ++k) cloth.step(kDt);
    return cloth;
  }

  FoldDetection detect(const sim::Cloth& cloth, sim::Garment g) {
    scene_.render(&cloth, rgb_, labels_, sim::garment_front_color(g), sim::garment_back_color(g));
    return detect_fold_lines(rgb_, ChannelOrder::kRgb, scene_.camera());
  }

  // The mean world position of the spread garment's particles on grid column (axis 0) or row
  // (axis 1) `at`: a point of the GridFold's line.
  static Eigen::Vector2d grid_line_point(const sim::Cloth& cloth, int axis, int at) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int count = 0;
    for (std::uint32_t p = 0; p < cloth.particle_count(); ++p)
      if ((axis == 0 ? cloth.grid_column(p) : cloth.grid_row(p)) == at) {
        sum += cloth.positions()[p].head<2>();
        ++count;
      }
    return sum / count;
  }

  static double distance_to_line(const FoldLineProposal& line, const Eigen::Vector2d& point) {
    const Eigen::Vector2d a = line.start.position_m.head<2>(), b = line.end.position_m.head<2>();
    const Eigen::Vector2d d = (b - a).normalized();
    const Eigen::Vector2d r = point - a;
    return std::abs(r.x() * d.y() - r.y() * d.x());
  }

  static bool fold(sim::Cloth& cloth, const FoldLineProposal& line) {
    std::vector<Eigen::Vector3d> picks, drops;
    for (std::size_t k = 0; k < 2; ++k) {
      picks.push_back(line.picks[k].position_m);
      drops.push_back(line.drops[k].position_m);
    }
    return sim::fold_by_hand(cloth, picks, drops);
  }

  testing::HeadCameraScene scene_;
  cv::Mat rgb_;
  std::vector<std::uint8_t> labels_;
};

int line_index(std::string_view name) {
  for (int k = 0; k < kFoldLineCount; ++k)
    if (kFoldLineNames[static_cast<std::size_t>(k)] == name) return k;
  return -1;
}

TEST_F(FoldLinesTest, LinesOfASpreadGarmentLieOnItsGoalFolds) {
  for (const sim::Garment g : {sim::Garment::Shirt, sim::Garment::Shorts}) {
    for (const sim::GarmentLayout& layout : {sim::GarmentLayout{}, sim::GarmentLayout{{0.395, -0.015}, -0.10}}) {
      const sim::Cloth cloth = spread(g, layout);
      const FoldDetection found = detect(cloth, g);
      const std::string what = std::string(sim::to_string(g)) + " at yaw " + std::to_string(layout.yaw_rad);
      ASSERT_TRUE(found.garment_found) << what;
      EXPECT_NEAR(found.yaw_rad, layout.yaw_rad, 0.03) << what;
      EXPECT_NEAR(found.length_m, 16 * cloth.spacing_m(), 0.015) << what;
      for (const FoldLineProposal& line : found.lines) EXPECT_TRUE(line.valid) << what << ": " << line.name;
      for (const sim::GridFold& f : sim::garment_folds(g)) {
        const int k = line_index(f.name);
        ASSERT_GE(k, 0) << f.name;
        const FoldLineProposal& line = found.lines[static_cast<std::size_t>(k)];
        EXPECT_LT(distance_to_line(line, grid_line_point(cloth, f.axis, static_cast<int>(f.at))), 0.01) << what << ": " << f.name;
        // The moving side is the GridFold's: the direction points from it across the line.
        const Eigen::Vector2d pick = line.picks[0].position_m.head<2>(), drop = line.drops[0].position_m.head<2>();
        EXPECT_GT((drop - pick).normalized().dot(line.direction), 0.99) << what << ": " << f.name;
        for (const auto& p : line.picks) EXPECT_NEAR(p.position_m.z(), 0.80, 1e-9);
      }
    }
  }
}

TEST_F(FoldLinesTest, NoGarmentInAnEmptyScene) {
  scene_.render(nullptr, rgb_, labels_);
  const FoldDetection found = detect_fold_lines(rgb_, ChannelOrder::kRgb, scene_.camera());
  EXPECT_FALSE(found.garment_found);
  for (const FoldLineProposal& line : found.lines) EXPECT_FALSE(line.valid);
}

TEST_F(FoldLinesTest, RefusesAnImageOfTheWrongSize) {
  cv::Mat small(10, 10, CV_8UC3, cv::Scalar(0, 0, 0));
  EXPECT_THROW(detect_fold_lines(small, ChannelOrder::kRgb, scene_.camera()), std::invalid_argument);
}

// The closed loop: each fold uses the lines found in the image after the previous one.
struct Sequence {
  sim::Garment garment;
  std::vector<std::string_view> lines;
  bool reaches_goal;
};

TEST_F(FoldLinesTest, FoldingAlongTheFoundLinesReachesTheGoalInTheRightOrder) {
  const std::vector<Sequence> sequences = {
      {sim::Garment::Shirt, {"left-side", "right-side", "bottom-half"}, true},
      {sim::Garment::Shirt, {"right-side", "left-side", "bottom-half"}, true},
      {sim::Garment::Shirt, {"bottom-half", "left-side", "right-side"}, false},  // sides found on the halved length: too narrow
      {sim::Garment::Shirt, {"bottom-quarter", "left-side", "right-side"}, false},
      {sim::Garment::Shorts, {"centre", "bottom-half"}, true},
      {sim::Garment::Shorts, {"bottom-half", "centre"}, true},
      {sim::Garment::Shorts, {"centre", "top-quarter"}, false},
  };
  for (const Sequence& s : sequences) {
    const sim::GarmentLayout layout;
    sim::Cloth cloth = spread(s.garment, layout);
    std::string what = std::string(sim::to_string(s.garment)) + ":";
    for (const std::string_view name : s.lines) {
      what += " " + std::string(name);
      const FoldDetection found = detect(cloth, s.garment);
      ASSERT_TRUE(found.garment_found) << what;
      const FoldLineProposal& line = found.lines[static_cast<std::size_t>(line_index(name))];
      ASSERT_TRUE(line.valid) << what;
      for (std::size_t k = 0; k < 2; ++k)
        std::printf("  %s grasp %zu: (%.3f, %.3f) -> (%.3f, %.3f)\n", std::string(name).c_str(), k, line.picks[k].position_m.x(),
                    line.picks[k].position_m.y(), line.drops[k].position_m.x(), line.drops[k].position_m.y());
      ASSERT_TRUE(fold(cloth, line)) << what;
    }
    const sim::FoldTruth truth = sim::fold_truth(cloth, s.garment, layout);
    std::printf("%s -> iou %.3f, fold distances", what.c_str(), truth.goal_silhouette_iou);
    for (const double d : truth.fold_distances_m) std::printf(" %.3f", d);
    std::printf(" m: %s\n", truth.folded ? "folded" : "not folded");
    EXPECT_EQ(truth.folded, s.reaches_goal) << what;
  }
}

}  // namespace
}  // namespace nuno::perception
