#pragma once
// The paper's "image processing of picking up points" (GA-GAIL, turning a handkerchief over),
// as pure functions on cv::Mat and no DDS: segment the two-coloured cloth, enclose it in a
// square, divide the square's sides at equal intervals, scan inward from each division point
// to the cloth's edge (10 pick candidates), place the 2 x 3 drop points on the table, and
// measure both red ratios. docs/perception.md describes every step and threshold.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "nuno/perception/camera_model.hpp"

namespace nuno::perception {

/// Pick candidates, the paper's 10 points "over the cloth's current area".
inline constexpr int kPickCount = 10;
/// How many picks come from each side of the square, in the order top, right, bottom, left
/// (numbered clockwise in the image from the top side's leftmost point: top 0-2 left to
/// right, right 3-4 top to bottom, bottom 5-7 right to left, left 8-9 bottom to top).
inline constexpr std::array<int, 4> kPicksPerSide = {3, 2, 3, 2};
/// Drop points: 2 rows (near, far from the robot) x 3 columns (left to right in the image).
inline constexpr int kDropRows = 2;
inline constexpr int kDropColumns = 3;
inline constexpr int kDropCount = kDropRows * kDropColumns;

/// What a pixel of the label image holds.
enum PixelLabel : std::uint8_t {
  kOtherPixel = 0,  // table, robot, floor, background
  kRedPixel = 1,    // the cloth's front
  kGreenPixel = 2,  // the cloth's back
};

/// HSV thresholds of the two cloth colours (hue in degrees 0..360, saturation and value 0..1,
/// value = max(r, g, b) / 255, saturation = (max - min) / max). A pixel is cloth when its
/// saturation and value reach the minimums; it is red when its hue is within
/// red_hue_half_width_deg of 0 deg, green when its hue is within [green_hue_min_deg,
/// green_hue_max_deg]. Shading scales r, g and b alike, which keeps hue and saturation and
/// lowers only the value: the minimum value is what separates shadowed cloth from dark
/// robot parts. check_settings() states the valid ranges.
struct ColorThresholds {
  double min_saturation = 0.45;         // cloth 0.78-0.84; table 0.22, robot, floor and background < 0.1
  double min_value = 0.15;              // cloth >= 0.25 in shadow; the camera lens 0.08 at most
  double red_hue_half_width_deg = 25;   // the front is hue 0
  double green_hue_min_deg = 75;        // the back is hue 124
  double green_hue_max_deg = 165;
};

/// Classifies rgb pixels by ColorThresholds in integer arithmetic, without computing HSV.
/// Exact up to the thresholds' quantisation to 1/1024.
class ColorClassifier {
 public:
  explicit ColorClassifier(const ColorThresholds& thresholds = {});

  /// Whether one 8-bit pixel reaches the minimum saturation and value, whatever its hue
  /// (cloth of any colour; the garments' mask uses this alone). Channel order does not matter.
  bool coloured(int r, int g, int b) const {
    const int mx = std::max(r, std::max(g, b));
    const int chroma = mx - std::min(r, std::min(g, b));
    return mx >= min_value_ && chroma > 0 && chroma * 1024 >= saturation_q_ * mx;
  }

  /// kRedPixel, kGreenPixel or kOtherPixel for one 8-bit rgb pixel.
  PixelLabel classify(int r, int g, int b) const {
    const int mx = std::max(r, std::max(g, b));
    const int mn = std::min(r, std::min(g, b));
    const int chroma = mx - mn;
    const bool coloured = this->coloured(r, g, b);
    // Red: max is r, hue = 60 (g - b) / chroma degrees. Green: max is g, hue = 120 + 60 (b - r) / chroma.
    const bool red = coloured && r == mx && std::abs(g - b) * 1024 <= red_q_ * chroma;
    const int green_offset = (b - r) * 1024;
    const bool green = coloured && g == mx && green_offset >= green_min_q_ * chroma && green_offset <= green_max_q_ * chroma;
    return red ? kRedPixel : (green ? kGreenPixel : kOtherPixel);
  }

 private:
  int min_value_;     // 0..255
  int saturation_q_;  // min_saturation * 1024
  int red_q_;         // red_hue_half_width_deg / 60 * 1024
  int green_min_q_;   // (green_hue_min_deg - 120) / 60 * 1024
  int green_max_q_;   // (green_hue_max_deg - 120) / 60 * 1024
};

/// The byte order of a CV_8UC3 image's pixels.
enum class ChannelOrder { kRgb, kBgr };

/// Settings of the detector, with their defaults (docs/perception.md, config keys in brackets).
struct DetectorSettings {
  ColorThresholds colors;
  int min_cloth_pixels = 300;  // fewer red + green pixels: no cloth in view
  int min_line_pixels = 2;     // the square encloses the rows and columns holding at least this many cloth pixels (drops specks)
  double table_z_m = 0.80;     // the table-top plane, world z, metres (deploy/urdf/nextage.urdf)
  // Drop points on the table plane, world frame, metres: drop r * 3 + c is at
  // (drop_row_x_m[r], drop_column_y_m[c]). Rows near then far; columns left to right in the
  // head camera's image at its initial pose (world +y is the image's left). Each within reach
  // of the arm on its side with the tool straight down (docs/skills.md, reach map).
  std::array<double, kDropRows> drop_row_x_m{0.35, 0.45};
  std::array<double, kDropColumns> drop_column_y_m{0.20, 0.0, -0.20};
};

/// "" when `settings` can be used, else what is wrong with which field and the valid range.
std::string check_settings(const DetectorSettings& settings);

/// The square enclosing the cloth: top-left corner (u_px, v_px) and side, in pixel
/// coordinates (pixel (i, j) is centred at (i, j)). It may reach beyond the image.
struct Square {
  double u_px = 0;
  double v_px = 0;
  double side_px = 0;
};

/// Where the cloth is in a label image and how many pixels of each colour it has.
struct ClothExtent {
  std::size_t red_px = 0;    // over the whole image
  std::size_t green_px = 0;  // over the whole image
  std::size_t image_px = 0;  // width * height
  // Bounding box (inclusive pixel indices) of the columns and rows holding at least
  // min_line_pixels cloth pixels; empty (min > max) when there is none.
  int min_column = 0, max_column = -1, min_row = 0, max_row = -1;
  bool empty() const { return min_column > max_column || min_row > max_row; }
};

/// Labels every pixel of `image` (CV_8UC3) into `labels` (CV_8UC1, kOtherPixel/kRedPixel/
/// kGreenPixel; reallocated only when the size changes) and measures the cloth's extent.
/// `column_counts` is scratch (resized to the width). Throws std::invalid_argument when
/// `image` is not CV_8UC3.
ClothExtent segment_cloth(const cv::Mat& image, ChannelOrder order, const ColorClassifier& classifier,
                          int min_line_pixels, cv::Mat& labels, std::vector<int>& column_counts);

/// The square around `extent`'s bounding box: side = the longer of its width and height,
/// centred on it. Precondition: !extent.empty().
Square enclosing_square(const ClothExtent& extent);

/// The scan of one pick candidate: where it starts on the square's side and which way it runs.
struct ScanLine {
  Eigen::Vector2d start_px;      // the division point on the side
  Eigen::Vector2i direction;     // one pixel step inward: (0, 1) from the top side, (-1, 0) from the right, ...
};

/// The 10 scan lines of `square`: side k (top, right, bottom, left) is divided into
/// kPicksPerSide[k] + 1 equal intervals, and each inner division point scans perpendicular
/// to the side, into the square. In pick order (see kPicksPerSide).
std::array<ScanLine, kPickCount> scan_lines(const Square& square);

/// One pick candidate in the image.
struct ScanHit {
  Eigen::Vector2i pixel{-1, -1};  // the first cloth pixel met (column, row); (-1, -1) when none
  int shift_px = 0;               // how far the scan line was moved sideways to meet the cloth (0: it met it as drawn)
};

/// Scans `labels` along each line of scan_lines(square), within the square and the image,
/// for the first cloth pixel. A line that crosses the square without meeting the cloth is
/// moved sideways, parallel to itself, 1, 2, 3 ... pixels (towards the middle of its side
/// first, then away) until it meets the cloth, so every pick lands on the cloth's edge as
/// long as the square holds cloth. Allocation-free.
std::array<ScanHit, kPickCount> scan_to_edge(const cv::Mat& labels, const Square& square);

/// A point in the image and where its ray meets the table plane.
struct TablePoint {
  double u_px = 0;
  double v_px = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  // world; NaN when not on_table
  bool on_table = false;  // false when the ray does not meet the table plane in front of the camera
};

/// Everything the detector found in one image.
struct Detection {
  bool cloth_found = false;  // at least min_cloth_pixels red + green pixels, and a non-empty extent
  ClothExtent extent;
  Square square;                                 // meaningful when cloth_found
  std::array<TablePoint, kPickCount> picks{};    // meaningful when cloth_found
  std::array<int, kPickCount> pick_shift_px{};   // ScanHit::shift_px of each pick
  std::array<TablePoint, kDropCount> drops{};    // always: fixed table points and their pixels (NaN pixel when behind the camera)

  /// red / (red + green) pixels: the share of the visible cloth showing its front; 0 without cloth.
  double red_share_of_cloth() const {
    const std::size_t cloth = extent.red_px + extent.green_px;
    return cloth == 0 ? 0.0 : static_cast<double>(extent.red_px) / static_cast<double>(cloth);
  }
  /// red pixels / all pixels: the paper's evaluation reward; 0 for an empty image.
  double red_share_of_image() const {
    return extent.image_px == 0 ? 0.0 : static_cast<double>(extent.red_px) / static_cast<double>(extent.image_px);
  }
};

/// The whole pipeline with its buffers: after the first image of a size, detect() does not
/// allocate. Not thread-safe (one caller at a time).
class GraspDetector {
 public:
  /// Throws std::invalid_argument with check_settings()'s text when `settings` are bad.
  explicit GraspDetector(const DetectorSettings& settings = {});

  /// Runs every step on `image` (CV_8UC3 in `order`) seen by `camera`. Throws
  /// std::invalid_argument when the image is not CV_8UC3, its size differs from the
  /// camera's, or the camera is not valid().
  const Detection& detect(const cv::Mat& image, ChannelOrder order, const CameraModel& camera);

  /// The label image of the last detect() (CV_8UC1, PixelLabel values).
  const cv::Mat& labels() const { return labels_; }
  const Detection& detection() const { return detection_; }
  const DetectorSettings& settings() const { return settings_; }

 private:
  DetectorSettings settings_;
  ColorClassifier classifier_;
  cv::Mat labels_;
  std::vector<int> column_counts_;
  Detection detection_;
};

/// The fixed drop points of `settings` with their pixels in `camera` (row-major, see DetectorSettings).
std::array<TablePoint, kDropCount> drop_points(const DetectorSettings& settings, const CameraModel& camera);

}  // namespace nuno::perception
