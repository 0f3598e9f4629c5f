#include "nuno/perception/grasp_detector.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace nuno::perception {

namespace {

int quantise(double x) { return static_cast<int>(std::lround(x * 1024.0)); }

bool in_range(double x, double lo, double hi) { return std::isfinite(x) && x >= lo && x <= hi; }

}  // namespace

ColorClassifier::ColorClassifier(const ColorThresholds& t)
    : min_value_(static_cast<int>(std::ceil(t.min_value * 255.0 - 1e-9))),
      saturation_q_(quantise(t.min_saturation)),
      red_q_(quantise(t.red_hue_half_width_deg / 60.0)),
      green_min_q_(quantise((t.green_hue_min_deg - 120.0) / 60.0)),
      green_max_q_(quantise((t.green_hue_max_deg - 120.0) / 60.0)) {}

std::string check_settings(const DetectorSettings& s) {
  std::ostringstream problems;
  const auto& c = s.colors;
  if (!in_range(c.min_saturation, 0.01, 1.0))
    problems << "min_saturation = " << c.min_saturation << " must be in 0.01..1; ";
  if (!in_range(c.min_value, 0.0, 1.0)) problems << "min_value = " << c.min_value << " must be in 0..1; ";
  // Within a hue sector the classifier needs only one channel order: red's sector is where r
  // is the largest channel (hue -60..60), green's where g is (60..180).
  if (!in_range(c.red_hue_half_width_deg, 0.0, 59.0))
    problems << "red_hue_half_width_deg = " << c.red_hue_half_width_deg << " must be in 0..59; ";
  if (!in_range(c.green_hue_min_deg, 61.0, 179.0) || !in_range(c.green_hue_max_deg, 61.0, 179.0) ||
      c.green_hue_min_deg > c.green_hue_max_deg)
    problems << "green hue range " << c.green_hue_min_deg << ".." << c.green_hue_max_deg
             << " deg must lie within 61..179 with min <= max; ";
  if (s.min_cloth_pixels < 1) problems << "min_cloth_pixels = " << s.min_cloth_pixels << " must be >= 1; ";
  if (s.min_line_pixels < 1) problems << "min_line_pixels = " << s.min_line_pixels << " must be >= 1; ";
  if (!std::isfinite(s.table_z_m)) problems << "table_z_m must be finite; ";
  for (double x : s.drop_row_x_m)
    if (!std::isfinite(x)) problems << "drop_row_x_m must be finite; ";
  for (double y : s.drop_column_y_m)
    if (!std::isfinite(y)) problems << "drop_column_y_m must be finite; ";
  std::string text = problems.str();
  if (text.size() >= 2) text.resize(text.size() - 2);
  return text;
}

ClothExtent segment_cloth(const cv::Mat& image, ChannelOrder order, const ColorClassifier& classifier,
                          int min_line_pixels, cv::Mat& labels, std::vector<int>& column_counts) {
  if (image.type() != CV_8UC3) throw std::invalid_argument("segment_cloth: the image must be CV_8UC3");
  const int w = image.cols, h = image.rows;
  labels.create(h, w, CV_8UC1);  // no-op when the size and type already match
  column_counts.assign(static_cast<std::size_t>(w), 0);
  const int ri = order == ChannelOrder::kRgb ? 0 : 2, bi = 2 - ri;
  ClothExtent extent;
  extent.image_px = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  extent.min_row = h;
  extent.max_row = -1;
  int* counts = column_counts.data();
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* px = image.ptr<std::uint8_t>(y);
    std::uint8_t* out = labels.ptr<std::uint8_t>(y);
    int red = 0, green = 0;
    for (int x = 0; x < w; ++x, px += 3) {
      const PixelLabel label = classifier.classify(px[ri], px[1], px[bi]);
      out[x] = label;
      red += label == kRedPixel;
      green += label == kGreenPixel;
      counts[x] += label != kOtherPixel;
    }
    extent.red_px += static_cast<std::size_t>(red);
    extent.green_px += static_cast<std::size_t>(green);
    if (red + green >= min_line_pixels) {
      extent.min_row = std::min(extent.min_row, y);
      extent.max_row = y;
    }
  }
  extent.min_column = w;
  extent.max_column = -1;
  for (int x = 0; x < w; ++x) {
    if (counts[x] >= min_line_pixels) {
      extent.min_column = std::min(extent.min_column, x);
      extent.max_column = x;
    }
  }
  return extent;
}

Square enclosing_square(const ClothExtent& e) {
  // Pixel i covers i - 0.5 .. i + 0.5.
  const double width = e.max_column - e.min_column + 1, height = e.max_row - e.min_row + 1;
  const double side = std::max(width, height);
  const double centre_u = 0.5 * (e.min_column + e.max_column), centre_v = 0.5 * (e.min_row + e.max_row);
  return {centre_u - 0.5 * side, centre_v - 0.5 * side, side};
}

std::array<ScanLine, kPickCount> scan_lines(const Square& sq) {
  std::array<ScanLine, kPickCount> lines;
  const double u0 = sq.u_px, v0 = sq.v_px, u1 = sq.u_px + sq.side_px, v1 = sq.v_px + sq.side_px;
  int k = 0;
  for (int i = 1; i <= kPicksPerSide[0]; ++i)  // top, left to right, scanning down
    lines[k++] = {{u0 + sq.side_px * i / (kPicksPerSide[0] + 1), v0}, {0, 1}};
  for (int i = 1; i <= kPicksPerSide[1]; ++i)  // right, top to bottom, scanning left
    lines[k++] = {{u1, v0 + sq.side_px * i / (kPicksPerSide[1] + 1)}, {-1, 0}};
  for (int i = 1; i <= kPicksPerSide[2]; ++i)  // bottom, right to left, scanning up
    lines[k++] = {{u1 - sq.side_px * i / (kPicksPerSide[2] + 1), v1}, {0, -1}};
  for (int i = 1; i <= kPicksPerSide[3]; ++i)  // left, bottom to top, scanning right
    lines[k++] = {{u0, v1 - sq.side_px * i / (kPicksPerSide[3] + 1)}, {1, 0}};
  return lines;
}

std::array<ScanHit, kPickCount> scan_to_edge(const cv::Mat& labels, const Square& sq) {
  std::array<ScanHit, kPickCount> hits;
  const int w = labels.cols, h = labels.rows;
  // Pixels whose centres lie in the square, clipped to the image.
  constexpr double kEps = 1e-9;
  const int col_lo = std::max(0, static_cast<int>(std::ceil(sq.u_px - kEps)));
  const int col_hi = std::min(w - 1, static_cast<int>(std::floor(sq.u_px + sq.side_px + kEps)));
  const int row_lo = std::max(0, static_cast<int>(std::ceil(sq.v_px - kEps)));
  const int row_hi = std::min(h - 1, static_cast<int>(std::floor(sq.v_px + sq.side_px + kEps)));
  if (col_lo > col_hi || row_lo > row_hi) return hits;

  const auto lines = scan_lines(sq);
  for (int k = 0; k < kPickCount; ++k) {
    const ScanLine& line = lines[static_cast<std::size_t>(k)];
    const bool vertical = line.direction.x() == 0;  // scanning along a column
    // The line's position across the scan (a column for vertical scans, a row otherwise).
    const int lo = vertical ? col_lo : row_lo, hi = vertical ? col_hi : row_hi;
    const double across = vertical ? line.start_px.x() : line.start_px.y();
    const int base = std::clamp(static_cast<int>(std::lround(across)), lo, hi);
    const double middle = vertical ? sq.u_px + 0.5 * sq.side_px : sq.v_px + 0.5 * sq.side_px;
    const int towards_middle = across <= middle ? 1 : -1;
    // Along the scan: from the side inward.
    const int step = vertical ? line.direction.y() : line.direction.x();
    const int along_lo = vertical ? row_lo : col_lo, along_hi = vertical ? row_hi : col_hi;
    const int first = step > 0 ? along_lo : along_hi, last = step > 0 ? along_hi : along_lo;

    auto scan = [&](int position) -> int {  // index along the scan of the first cloth pixel, or -1
      for (int a = first;; a += step) {
        const std::uint8_t label = vertical ? labels.ptr<std::uint8_t>(a)[position] : labels.ptr<std::uint8_t>(position)[a];
        if (label != kOtherPixel) return a;
        if (a == last) return -1;
      }
    };
    ScanHit& hit = hits[static_cast<std::size_t>(k)];
    for (int d = 0; d <= hi - lo; ++d) {
      bool tried = false;
      for (const int sign : {towards_middle, -towards_middle}) {
        const int position = base + sign * d;
        if (position < lo || position > hi) continue;
        tried = true;
        if (const int a = scan(position); a >= 0) {
          hit.pixel = vertical ? Eigen::Vector2i(position, a) : Eigen::Vector2i(a, position);
          hit.shift_px = d;
          break;
        }
        if (d == 0) break;  // the unshifted line once
      }
      if (hit.pixel.x() >= 0 || !tried) break;
    }
  }
  return hits;
}

std::array<TablePoint, kDropCount> drop_points(const DetectorSettings& settings, const CameraModel& camera) {
  std::array<TablePoint, kDropCount> drops;
  for (int r = 0; r < kDropRows; ++r) {
    for (int c = 0; c < kDropColumns; ++c) {
      TablePoint& d = drops[static_cast<std::size_t>(r * kDropColumns + c)];
      d.position_m = {settings.drop_row_x_m[static_cast<std::size_t>(r)],
                      settings.drop_column_y_m[static_cast<std::size_t>(c)], settings.table_z_m};
      d.on_table = true;
      const auto pixel = world_to_pixel(camera, d.position_m);
      d.u_px = pixel ? pixel->x() : std::numeric_limits<double>::quiet_NaN();
      d.v_px = pixel ? pixel->y() : std::numeric_limits<double>::quiet_NaN();
    }
  }
  return drops;
}

GraspDetector::GraspDetector(const DetectorSettings& settings) : settings_(settings), classifier_(settings.colors) {
  if (const std::string problem = check_settings(settings); !problem.empty())
    throw std::invalid_argument("perception settings: " + problem);
}

const Detection& GraspDetector::detect(const cv::Mat& image, ChannelOrder order, const CameraModel& camera) {
  if (image.type() != CV_8UC3) throw std::invalid_argument("GraspDetector::detect: the image must be CV_8UC3");
  if (!camera.valid()) throw std::invalid_argument("GraspDetector::detect: the camera model has no intrinsics");
  if (image.cols != camera.width_px || image.rows != camera.height_px)
    throw std::invalid_argument("GraspDetector::detect: image " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + " but the camera is " + std::to_string(camera.width_px) +
                                "x" + std::to_string(camera.height_px));
  Detection& d = detection_;
  d.extent = segment_cloth(image, order, classifier_, settings_.min_line_pixels, labels_, column_counts_);
  d.cloth_found = !d.extent.empty() &&
                  d.extent.red_px + d.extent.green_px >= static_cast<std::size_t>(settings_.min_cloth_pixels);
  d.drops = drop_points(settings_, camera);
  d.picks = {};
  d.pick_shift_px = {};
  d.square = {};
  if (!d.cloth_found) return d;
  d.square = enclosing_square(d.extent);
  const auto hits = scan_to_edge(labels_, d.square);
  // Only specks scattered so thinly that no row or column of the square holds cloth can make
  // a scan miss: that is no cloth to grasp.
  for (const ScanHit& hit : hits) {
    if (hit.pixel.x() < 0) {
      d.cloth_found = false;
      d.square = {};
      return d;
    }
  }
  for (std::size_t k = 0; k < hits.size(); ++k) {
    TablePoint& p = d.picks[k];
    p.u_px = hits[k].pixel.x();
    p.v_px = hits[k].pixel.y();
    d.pick_shift_px[k] = hits[k].shift_px;
    const auto on_plane = pixel_to_plane(camera, p.u_px, p.v_px, settings_.table_z_m);
    p.on_table = on_plane.has_value();
    if (on_plane) p.position_m = *on_plane;
  }
  return d;
}

}  // namespace nuno::perception
