#include "nuno/perception/fold_lines.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace nuno::perception {
namespace {

// A line of the garment's frame: coordinate `axis` (0: u along the length, 1: w across) equal
// to `at`; the side where (coordinate - at) * moving_side > 0 moves.
struct FrameLine {
  int axis = 0;
  double at = 0;
  int moving_side = 1;
};

// Where the closed polygon `uw` (frame coordinates) crosses coordinate `axis` = `at`: the
// other coordinate of each crossing.
std::vector<double> crossings(const std::vector<Eigen::Vector2d>& uw, int axis, double at) {
  std::vector<double> found;
  const int other = 1 - axis;
  for (std::size_t k = 0; k < uw.size(); ++k) {
    const Eigen::Vector2d& a = uw[k];
    const Eigen::Vector2d& b = uw[(k + 1) % uw.size()];
    if ((a[axis] - at) * (b[axis] - at) > 0 || a[axis] == b[axis]) continue;
    const double s = (at - a[axis]) / (b[axis] - a[axis]);
    found.push_back(a[other] + s * (b[other] - a[other]));
  }
  return found;
}

}  // namespace

std::string check_settings(const FoldSettings& s) {
  std::ostringstream problem;
  if (!(s.colors.min_saturation > 0 && s.colors.min_saturation < 1))
    problem << "colors.min_saturation = " << s.colors.min_saturation << ": must be within (0, 1)";
  else if (!(s.colors.min_value >= 0 && s.colors.min_value < 1))
    problem << "colors.min_value = " << s.colors.min_value << ": must be within [0, 1)";
  else if (s.min_garment_pixels < 1)
    problem << "min_garment_pixels = " << s.min_garment_pixels << ": must be at least 1";
  else if (!(s.side_fold_of_length > 0 && s.side_fold_of_length < 1))
    problem << "side_fold_of_length = " << s.side_fold_of_length << ": must be within (0, 1)";
  else if (!(s.quarter_of_length > 0 && s.quarter_of_length < 0.5))
    problem << "quarter_of_length = " << s.quarter_of_length << ": must be within (0, 0.5)";
  else if (!(s.grasp_along[0] > 0 && s.grasp_along[0] < s.grasp_along[1] && s.grasp_along[1] < 1))
    problem << "grasp_along = " << s.grasp_along[0] << " " << s.grasp_along[1]
            << ": must be two shares within (0, 1), the first the smaller";
  else if (!(s.grasp_inset_m >= 0 && s.grasp_inset_m < 0.1))
    problem << "grasp_inset_m = " << s.grasp_inset_m << ": must be within [0, 0.1) m";
  else if (!std::isfinite(s.table_z_m))
    problem << "table_z_m must be finite";
  return problem.str();
}

std::array<FoldLineProposal, kFoldLineCount> fold_lines_of(const std::vector<Eigen::Vector2d>& silhouette_xy,
                                                           const FoldSettings& settings, double* yaw_out,
                                                           double* length_out, double* width_out) {
  std::array<FoldLineProposal, kFoldLineCount> lines{};
  for (int k = 0; k < kFoldLineCount; ++k) lines[static_cast<std::size_t>(k)].name = kFoldLineNames[static_cast<std::size_t>(k)];
  if (silhouette_xy.size() < 3) return lines;

  // The garment's orientation: the side of its minimum-area rectangle nearest world x.
  std::vector<cv::Point2f> points;
  points.reserve(silhouette_xy.size());
  for (const auto& p : silhouette_xy) points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  cv::Point2f corners[4];
  cv::minAreaRect(points).points(corners);
  double yaw = std::atan2(corners[1].y - corners[0].y, corners[1].x - corners[0].x);
  while (yaw > M_PI / 4) yaw -= M_PI / 2;
  while (yaw <= -M_PI / 4) yaw += M_PI / 2;
  const Eigen::Vector2d e_u(std::cos(yaw), std::sin(yaw)), e_w(-std::sin(yaw), std::cos(yaw));

  std::vector<Eigen::Vector2d> uw;
  uw.reserve(silhouette_xy.size());
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = Eigen::Vector2d::Constant(-1e9);
  for (const auto& p : silhouette_xy) {
    uw.emplace_back(p.dot(e_u), p.dot(e_w));
    lo = lo.cwiseMin(uw.back());
    hi = hi.cwiseMax(uw.back());
  }
  const double length = hi[0] - lo[0], width = hi[1] - lo[1];
  if (yaw_out) *yaw_out = yaw;
  if (length_out) *length_out = length;
  if (width_out) *width_out = width;

  const double side = settings.side_fold_of_length * length, quarter = settings.quarter_of_length * length;
  const std::array<FrameLine, kFoldLineCount> frame_lines{{
      {1, hi[1] - side, +1},             // left-side: the garment's left (+w) over toward the centre
      {1, 0.5 * (lo[1] + hi[1]), +1},    // centre: the left half over the right
      {1, lo[1] + side, -1},             // right-side
      {0, lo[0] + quarter, -1},          // bottom-quarter: the hem up
      {0, 0.5 * (lo[0] + hi[0]), -1},    // bottom-half
      {0, hi[0] - quarter, +1},          // top-quarter: the collar or waistband down
  }};
  auto to_world = [&](int axis, double along_axis, double other) {
    Eigen::Vector2d c;
    c[axis] = along_axis;
    c[1 - axis] = other;
    return c[0] * e_u + c[1] * e_w;
  };
  auto table_point = [&](const Eigen::Vector2d& xy) {
    TablePoint t;
    t.position_m = Eigen::Vector3d(xy.x(), xy.y(), settings.table_z_m);
    t.on_table = true;
    return t;
  };
  for (std::size_t k = 0; k < frame_lines.size(); ++k) {
    const FrameLine& f = frame_lines[k];
    FoldLineProposal& line = lines[k];
    Eigen::Vector2d axis_unit = Eigen::Vector2d::Zero();
    axis_unit[f.axis] = 1;
    line.direction = -f.moving_side * (axis_unit[0] * e_u + axis_unit[1] * e_w);
    // The line must cross the garment; it runs the garment's whole extent along it (the
    // shorts' centre line crosses cloth only at the waistband, yet folds the legs too).
    if (crossings(uw, f.axis, f.at).size() < 2) continue;
    const int other = 1 - f.axis;
    const double t0 = lo[other], t1 = hi[other];
    line.start = table_point(to_world(f.axis, f.at, t0));
    line.end = table_point(to_world(f.axis, f.at, t1));
    bool grasps = true;
    for (std::size_t g = 0; g < 2; ++g) {
      const double t = t0 + settings.grasp_along[g] * (t1 - t0);
      double outer = 0;  // farthest reach of the moving side at t, from the line
      for (const double c : crossings(uw, 1 - f.axis, t)) outer = std::max(outer, (c - f.at) * f.moving_side);
      const double reach = outer - settings.grasp_inset_m;
      if (reach <= 0) {
        grasps = false;
        break;
      }
      line.picks[g] = table_point(to_world(f.axis, f.at + f.moving_side * reach, t));
      line.drops[g] = table_point(to_world(f.axis, f.at - f.moving_side * reach, t));
    }
    line.valid = grasps;
  }
  return lines;
}

FoldDetection detect_fold_lines(const cv::Mat& image, ChannelOrder order, const CameraModel& camera,
                                const FoldSettings& settings) {
  if (image.type() != CV_8UC3) throw std::invalid_argument("detect_fold_lines: the image is not 8-bit, 3 channels");
  if (image.cols != camera.width_px || image.rows != camera.height_px) {
    std::ostringstream m;
    m << "detect_fold_lines: the image is " << image.cols << "x" << image.rows << " but camera_info says "
      << camera.width_px << "x" << camera.height_px;
    throw std::invalid_argument(m.str());
  }
  FoldDetection detection;
  for (int k = 0; k < kFoldLineCount; ++k) detection.lines[static_cast<std::size_t>(k)].name = kFoldLineNames[static_cast<std::size_t>(k)];

  // Garment pixels: saturated and bright enough, whatever the hue (the table is blue-grey at
  // saturation 0.22, the robot, floor and background below 0.1).
  const ColorClassifier classifier(settings.colors);
  cv::Mat mask(image.rows, image.cols, CV_8UC1);
  for (int v = 0; v < image.rows; ++v) {
    const std::uint8_t* px = image.ptr<std::uint8_t>(v);
    std::uint8_t* out = mask.ptr<std::uint8_t>(v);
    for (int u = 0; u < image.cols; ++u, px += 3) out[u] = classifier.coloured(px[0], px[1], px[2]) ? 255 : 0;
  }
  (void)order;  // the mask does not depend on the channel order

  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  const std::vector<cv::Point>* largest = nullptr;
  double largest_area = 0;
  for (const auto& c : contours) {
    const double area = cv::contourArea(c);
    if (area > largest_area) {
      largest_area = area;
      largest = &c;
    }
  }
  if (!largest || largest_area < settings.min_garment_pixels) return detection;
  detection.garment_px = static_cast<std::size_t>(largest_area);
  for (const cv::Point& p : *largest)
    if (const auto xyz = pixel_to_plane(camera, p.x, p.y, settings.table_z_m)) detection.silhouette_xy.push_back(xyz->head<2>());
  if (detection.silhouette_xy.size() < 3) return detection;
  detection.garment_found = true;
  detection.lines = fold_lines_of(detection.silhouette_xy, settings, &detection.yaw_rad, &detection.length_m,
                                  &detection.width_m);
  auto with_pixel = [&](TablePoint& t) {
    if (!t.on_table) return;
    if (const auto uv = world_to_pixel(camera, t.position_m)) {
      t.u_px = uv->x();
      t.v_px = uv->y();
    }
  };
  for (FoldLineProposal& line : detection.lines) {
    with_pixel(line.start);
    with_pixel(line.end);
    for (TablePoint& t : line.picks) with_pixel(t);
    for (TablePoint& t : line.drops) with_pixel(t);
  }
  return detection;
}

}  // namespace nuno::perception
