#pragma once
// The folding task's actions (GA-GAIL, "Folding a shirt and a pair of shorts"): the fold
// lines of a garment computed from its current shape in the head-camera image, each with the
// direction its moving side goes (toward the centre) and the grasp and put-down points of
// the fold. Pure functions on cv::Mat, no DDS. docs/perception.md, "Fold lines", describes
// every step and figure.

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "nuno/perception/camera_model.hpp"
#include "nuno/perception/grasp_detector.hpp"

namespace nuno::perception {

/// The six fold lines, in action order: three along the garment's length (its sides and its
/// centre) and three across it (its bottom quarter and half, its top quarter).
inline constexpr int kFoldLineCount = 6;
inline constexpr std::array<std::string_view, kFoldLineCount> kFoldLineNames{
    "left-side", "centre", "right-side", "bottom-quarter", "bottom-half", "top-quarter"};

/// Where the lines lie, as shares of the garment's current extent (docs/perception.md).
struct FoldSettings {
  ColorThresholds colors;            // a garment pixel is any colour with this saturation and value
  int min_garment_pixels = 1000;     // fewer: no garment in view
  double side_fold_of_length = 0.44; // the side lines lie this share of the garment's length in from its sides
  double quarter_of_length = 0.25;   // the quarter lines lie this share of its length in from its bottom and top
  std::array<double, 2> grasp_along{0.25, 0.75};  // the two grasps, as shares of the line's length along it
  double grasp_inset_m = 0.01;       // grasp this far in from the garment's edge, toward the line
  double table_z_m = 0.80;           // the table-top plane, world z
};

/// "" when `settings` can be used, else what is wrong with which field and the valid range.
std::string check_settings(const FoldSettings& settings);

/// One fold line on the table (world frame, metres).
struct FoldLineProposal {
  std::string_view name;
  bool valid = false;          // the line crosses the garment and both grasps were found
  TablePoint start, end;       // the line across the garment's whole extent along it
  Eigen::Vector2d direction = Eigen::Vector2d::Zero();  // unit: where the moving side goes
  std::array<TablePoint, 2> picks{};  // on the moving side's outer edge at grasp_along of the line, grasp_inset_m in
  std::array<TablePoint, 2> drops{};  // the picks mirrored across the line
};

/// The garment and its fold lines in one image.
struct FoldDetection {
  bool garment_found = false;
  std::size_t garment_px = 0;
  // The garment's frame on the table: its length along `length_axis` (the axis of the
  // silhouette's minimum-area rectangle nearest world x), across along `width_axis` (world
  // +y at yaw 0); extents of the silhouette in that frame, metres.
  double yaw_rad = 0;
  double length_m = 0, width_m = 0;
  std::vector<Eigen::Vector2d> silhouette_xy;  // the outline on the table, world x y (closed polygon)
  std::array<FoldLineProposal, kFoldLineCount> lines{};
};

/// Finds the garment (the largest coloured region) in `image` (CV_8UC3 in `order`, the size
/// of `camera`), maps its outline to the table plane and computes the six lines. Throws
/// std::invalid_argument when the image is not CV_8UC3 or its size differs from the camera's.
FoldDetection detect_fold_lines(const cv::Mat& image, ChannelOrder order, const CameraModel& camera,
                                const FoldSettings& settings = {});

/// The six lines of a silhouette already on the table (world x y polygon): the geometric
/// half of detect_fold_lines, for tests and tools. Pixels of the points are left at 0.
std::array<FoldLineProposal, kFoldLineCount> fold_lines_of(const std::vector<Eigen::Vector2d>& silhouette_xy,
                                                           const FoldSettings& settings, double* yaw_rad = nullptr,
                                                           double* length_m = nullptr, double* width_m = nullptr);

}  // namespace nuno::perception
